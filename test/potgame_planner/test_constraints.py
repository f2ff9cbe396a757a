"""The constraint records on numbers: the sign convention g <= 0, the distances they bound.

Evaluated directly with CasADi numbers (no OCP, no solver), at asymmetric
positions away from the origin, so that a wrong sign, a swapped or dropped
component or a wrong scale changes the value.
"""
from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from potgame_planner.constraints import (INPUT, STATE, Constraint, CylinderClearance,
                                         CylinderObstacle, FixedDistance, MaxSpeed,
                                         MinDistance, SphereObstacle, max_speed_caps,
                                         pairwise_min_distance)

RNG_SEEDS = range(5)


def _value(c, x, u=None):
    """g (or h) of ``c`` at the NumPy states ``x`` and inputs ``u`` (dicts of name -> array)."""
    dm = {n: ca.DM(np.asarray(v, float)) for n, v in x.items()}
    du = None if u is None else {n: ca.DM(np.asarray(v, float)) for n, v in u.items()}
    return float(c.expr(dm, du))


def _pair(rng, n=4):
    """Two states of length ``n`` far from the origin, all components different."""
    a = rng.uniform(2.0, 6.0, n) * rng.choice([-1, 1], n)
    return {"a": a, "b": a + rng.uniform(-1.5, 1.5, n)}


def _squared_form(bound, dist):
    # the module docstring's definition: (d_min^2 - |p_i - p_j|^2) / (2 d_min)
    return (bound ** 2 - dist ** 2) / (2 * bound)


@pytest.mark.parametrize("seed", RNG_SEEDS)
@pytest.mark.parametrize("dims", [(0, 1), (0, 1, 2), (1, 3)])
def test_min_distance_is_the_squared_form_over_its_dims(seed, dims):
    rng = np.random.default_rng(seed)
    x = _pair(rng)
    c = MinDistance("a", "b", 1.3, dims)
    dist = np.linalg.norm(x["a"][list(dims)] - x["b"][list(dims)])
    assert _value(c, x) == pytest.approx(_squared_form(1.3, dist), rel=1e-12, abs=1e-12)
    assert c.distance(x) == pytest.approx(dist, rel=1e-12)
    assert c.distance({"a": x["b"], "b": x["a"]}) == pytest.approx(dist, rel=1e-12)


def _placed(offset, direction, dist, n=3):
    """States a, b with b at ``dist`` from a along ``direction`` (planar), a at ``offset``."""
    a = np.array(offset, float)
    b = a.copy()
    b[:2] += dist * np.asarray(direction, float) / np.linalg.norm(direction)
    return {"a": a, "b": b}


@pytest.mark.parametrize("cls, args", [
    (MinDistance, ("a", "b", 0.8)),
    (CylinderClearance, ("a", "b", 0.8, 2.0)),
])
def test_keep_apart_constraints_are_satisfied_exactly_outside_the_bound(cls, args):
    c = cls(*args)
    assert c.equality is False and c.stage == STATE
    for offset, direction in [((3.0, -2.0, 1.0), (1, 2)), ((-4.0, 5.0, 0.5), (-3, 1))]:
        for dist, sign in [(0.5, 1), (0.8, 0), (1.4, -1)]:
            g = _value(c, _placed(offset, direction, dist))
            assert np.sign(round(g, 12)) == sign, (offset, dist, g)
        # near the boundary it reads in metres: g ~ d_min - distance
        for eps in (1e-3, -1e-3):
            g = _value(c, _placed(offset, direction, 0.8 + eps))
            assert g == pytest.approx(-eps, abs=1e-5)


def test_min_distance_and_clearance_are_horizontal_by_default():
    # stacked vertically: the planar constraints are violated at any height difference
    x = {"a": np.array([2.0, -3.0, 4.0]), "b": np.array([2.0, -3.0, 1.0])}
    assert _value(MinDistance("a", "b", 0.5), x) == pytest.approx(0.25)
    assert _value(CylinderClearance("a", "b", 0.5, 1.0), x) == pytest.approx(0.25)
    assert _value(MinDistance("a", "b", 0.5, (0, 1, 2)), x) < 0


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_cylinder_clearance_reads_each_agents_own_components(seed):
    # a drone (x, y, z, ...) around a unicycle person whose position is in (1, 2)
    rng = np.random.default_rng(seed)
    drone = rng.uniform(-5, 5, 6)
    person = rng.uniform(-5, 5, 4)
    c = CylinderClearance("d", "p", 0.7, 1.8, dims_a=(0, 1), dims_around=(1, 2))
    dist = np.hypot(drone[0] - person[1], drone[1] - person[2])
    assert _value(c, {"d": drone, "p": person}) == pytest.approx(_squared_form(0.7, dist))
    assert c.distance({"d": drone, "p": person}) == pytest.approx(dist)
    assert c.agents == ("d", "p") and c.shared


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_distance_of_trajectories_is_the_distance_at_every_step(seed):
    # one array operation over (K, n) trajectories = the per-state distance, step by step
    rng = np.random.default_rng(seed)
    traj = {"a": rng.uniform(-5, 5, (7, 6)), "b": rng.uniform(-5, 5, (7, 4))}
    for c in (MinDistance("a", "b", 0.3, dims=(0, 1)), FixedDistance("a", "b", 0.5, (0, 1, 2)),
              CylinderClearance("a", "b", 0.7, 1.8, dims_a=(0, 1), dims_around=(1, 2))):
        d = c.distance(traj)
        assert d.shape == (7,)
        per_step = [c.distance({n: v[k] for n, v in traj.items()}) for k in range(7)]
        assert all(isinstance(v, float) for v in per_step)
        assert np.allclose(d, per_step, rtol=1e-14, atol=0.0)


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_fixed_distance_is_zero_at_the_rod_length_and_signed_by_stretch(seed):
    rng = np.random.default_rng(seed)
    x = _pair(rng, 6)
    c = FixedDistance("a", "b", 0.9)
    assert c.equality is True and c.stage == STATE
    dist = np.linalg.norm(x["a"][:3] - x["b"][:3])      # 3-D by default
    assert _value(c, x) == pytest.approx(-_squared_form(0.9, dist), rel=1e-12, abs=1e-12)
    assert c.distance(x) == pytest.approx(dist)
    up = {"a": np.array([1.0, -2.0, 3.0]), "b": np.array([1.0, -2.0, 3.9])}
    assert _value(c, up) == pytest.approx(0.0, abs=1e-12)          # length along z
    assert _value(c, {"a": up["a"], "b": up["b"] + [0, 0, 0.01]}) > 0   # stretched
    assert _value(c, {"a": up["a"], "b": up["b"] - [0, 0, 0.01]}) < 0   # compressed


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_static_obstacles_measure_from_their_centre(seed):
    rng = np.random.default_rng(seed)
    p = rng.uniform(-5, 5, 4)
    centre = tuple(rng.uniform(-5, 5, 3))
    sphere = SphereObstacle("a", centre, 1.1)
    dist3 = np.linalg.norm(p[:3] - np.asarray(centre))
    assert sphere.equality is False and sphere.stage == STATE and not sphere.shared
    assert _value(sphere, {"a": p}) == pytest.approx(_squared_form(1.1, dist3))
    assert sphere.distance({"a": p}) == pytest.approx(dist3)
    cyl = CylinderObstacle("a", centre[:2], 1.1)
    dist2 = np.linalg.norm(p[:2] - np.asarray(centre[:2]))
    assert cyl.dims == (0, 1) and cyl.height == float("inf")
    assert _value(cyl, {"a": p}) == pytest.approx(_squared_form(1.1, dist2))
    assert cyl.distance({"a": p}) == pytest.approx(dist2)


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_max_speed_bounds_the_norm_of_its_input_components(seed):
    rng = np.random.default_rng(seed)
    u = rng.uniform(-2, 2, 4)
    c = MaxSpeed("a", 1.2)
    assert c.equality is False and c.stage == INPUT and c.agents == ("a",)
    speed = np.linalg.norm(u[:3])
    assert _value(c, {}, {"a": u}) == pytest.approx(-_squared_form(1.2, speed))
    planar = MaxSpeed("a", 1.2, (0, 1))
    assert _value(planar, {}, {"a": u}) == pytest.approx(-_squared_form(1.2, np.hypot(*u[:2])))
    assert _value(c, {}, {"a": [1.2, 0, 0, 9]}) == pytest.approx(0.0, abs=1e-12)
    assert _value(c, {}, {"a": [0, -1.3, 0, 0]}) > 0 > _value(c, {}, {"a": [0, 0, 1.1, 0]})
    assert c.distance({"a": u}) is None


def test_labels_name_the_agents_and_the_bound():
    assert MinDistance("cf1", "cf2", 0.35).label() == "min_distance(cf1, cf2) >= 0.35 m"
    assert FixedDistance("cf1", "cf2", 0.5).label() == "fixed_distance(cf1, cf2) = 0.5 m"
    assert (CylinderClearance("cf1", "h1", 0.6, 2.0).label()
            == "cylinder_clearance(cf1 around h1) >= 0.6 m")
    assert SphereObstacle("cf1", (0, 0, 1), 0.25).label() == "sphere_obstacle(cf1) >= 0.25 m"
    assert CylinderObstacle("cf1", (0, 0), 0.25).label() == "cylinder_obstacle(cf1) >= 0.25 m"
    assert MaxSpeed("cf1", 1.5).label() == "max_speed(cf1) <= 1.5"


@dataclass(frozen=True)
class _Plain(Constraint):
    """A subclass with only the base-class report methods."""

    agents: tuple = ("p", "q", "p")


def test_base_record_label_shared_and_distance():
    c = _Plain()
    assert c.label() == "_Plain(p, q, p)"
    assert c.shared and c.distance({}) is None
    assert not _Plain(("p", "p")).shared
    assert not MinDistance("a", "a", 1.0).shared and MinDistance("a", "b", 1.0).shared
    with pytest.raises(NotImplementedError):
        c.expr({}, None)


def _agent(name, m):
    return SimpleNamespace(name=name, dynamics=SimpleNamespace(input_dim=m))


def test_max_speed_caps_take_the_smallest_bound_per_component():
    agents = [_agent("a", 3), _agent("b", 4)]
    rows = [MaxSpeed("b", 2.0, (0, 1)), MaxSpeed("b", 1.5, (1, 3)), MaxSpeed("a", 0.7, (2,)),
            MaxSpeed("ghost", 0.1), MinDistance("a", "b", 0.01),
            MaxSpeed("b", 3.0, (3,))]               # a looser bound later changes nothing
    caps = max_speed_caps(rows, agents)
    inf = np.inf
    np.testing.assert_array_equal(caps, [inf, inf, 0.7, 2.0, 1.5, inf, 1.5])
    np.testing.assert_array_equal(max_speed_caps([], agents), np.full(7, inf))


def test_pairwise_min_distance_makes_every_unordered_pair_once():
    rows = pairwise_min_distance(["a", "b", "c", "d"], 1, dims=[0, 2])
    assert [(r.a, r.b) for r in rows] == [("a", "b"), ("a", "c"), ("a", "d"), ("b", "c"),
                                          ("b", "d"), ("c", "d")]
    assert all(type(r.min_distance) is float and r.min_distance == 1.0 for r in rows)
    assert all(r.dims == (0, 2) for r in rows)
    assert pairwise_min_distance(["a", "b"], 0.5)[0].dims == (0, 1)
    assert pairwise_min_distance(["a"], 0.5) == []
