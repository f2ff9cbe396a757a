"""Safety against people who do not yield: exogenous predictions, longer horizons,
the evasive fallback and arena bounds (issue 9, part 3)."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from potgame_planner.estimation import PoseSample, yaw_to_quaternion
from potgame_planner.setpoints import Setpoint
from potgame_planner.receding import PlannerConfig, RecedingPlanner, SolveOutcome
from potgame_planner.receding.planner import WALL_OVERSHOOT_M
from potgame_planner.receding import safety_filter
from potgame_planner.receding.safety_filter import (Person, choose_evasion, evasive_plan,
                                                    person_hypotheses, ramp,
                                                    rigid_paths)
from potgame_planner.scenario import (ConstraintSpec, ScenarioError, load_scenario,
                                     parse_scenario)
from walker_scenes import FailingSolver, one_walker

RADIUS = math.sqrt(0.4)


def _walk(planner, spec, t0, n, speed, heading, start):
    """Run ``n`` cycles every 0.1 s: drones at their starts, h1 walking straight."""
    res = None
    for i in range(n):
        t = t0 + 0.1 * i
        drones = {a.name: PoseSample(t, np.array(a.x0[:3], float), yaw_to_quaternion(a.x0[5]))
                  for a in spec.drones}
        p = np.array([start[0] + speed * t * math.cos(heading),
                      start[1] + speed * t * math.sin(heading), 1.0])
        res = planner.update(t, drones, {"h1": PoseSample(t, p, yaw_to_quaternion(heading))})
    return res


HEAD_ON = dict(start=(1.5, 0.0), heading=math.pi, speed=1.0)     # 3.5 m ahead, walking at us
SAFE = dict(human_lookahead_s=0.0, horizon_steps=20, human_model="exogenous",
            human_filter_tau_s=1e-3)


def test_exogenous_prediction_is_exact_for_a_constant_velocity_walker(rod_two_humans):
    spec = one_walker(rod_two_humans, (1.5, 2.0), -math.pi / 2)     # crossing ahead
    pl = RecedingPlanner(spec, PlannerConfig(**SAFE))
    try:
        res = _walk(pl, spec, 0.0, 3, 0.8, -math.pi / 2, (1.5, 2.0))
        assert res.status == "solved", res.reason
        X = res.plan.states["h1"]
        t = res.plan.t0 + pl.dt * np.arange(X.shape[0])
        expect = np.stack([np.full_like(t, 1.5), 2.0 - 0.8 * t], axis=1)
        assert np.max(np.abs(X[:, :2] - expect)) < 1e-4
        assert np.max(np.abs(X[:, 3] + math.pi / 2)) < 1e-6
    finally:
        pl.close()


KEPT = dict(human_lookahead_s=0.0, evasive_fallback=True)     # planner_node's defaults


@pytest.mark.parametrize("config", [KEPT, SAFE], ids=["kept", "2s-exogenous"])
def test_head_on_walker_no_longer_makes_the_first_solve_infeasible(rod_two_humans, config):
    spec = one_walker(rod_two_humans, HEAD_ON["start"], HEAD_ON["heading"])
    old = RecedingPlanner(spec, PlannerConfig(human_lookahead_s=4.0, keepout_margin_m=0.15))
    try:       # the measured failure of the old defaults (the 4 s swept keep-out)
        assert _walk(old, spec, 0.0, 1, **HEAD_ON).status != "solved"
    finally:
        old.close()
    pl = RecedingPlanner(spec, PlannerConfig(**config))
    try:
        res = _walk(pl, spec, 0.0, 1, **HEAD_ON)
        assert res.status == "solved", res.reason
        assert res.plan.horizon == (config.get("horizon_steps") or spec.horizon)
        # every planned step keeps every drone out of the inflated keep-out
        # around the person's predicted position at that step
        ph = res.plan.states["h1"][:, :2]
        for d in ("cf1", "cf2"):
            dist = np.linalg.norm(res.plan.states[d][1:, :2] - ph[1:], axis=1)
            assert dist.min() >= RADIUS + pl.config.keepout_margin_m - 1e-3
    finally:
        pl.close()


# ------------------------------------------------------------ evasion
def test_ramp_is_exact_for_constant_velocity_and_reaches_the_target():
    t = np.linspace(0, 2, 21)
    v = np.array([0.3, -0.4, 0.0])
    assert np.allclose(ramp(v, v, t, 3.0), t[:, None] * v)
    d = ramp(np.zeros(3), np.array([1.2, 0, 0]), t, 3.0)
    vel = np.diff(d[:, 0]) / np.diff(t)
    assert np.all(np.diff(vel) >= -1e-12) and abs(vel[-1] - 1.2) < 1e-9
    assert np.max(np.abs(np.diff(vel) / np.diff(t)[1:])) <= 3.0 + 1e-9


def _pair(x=0.0):
    return {"cf1": np.array([x, -0.25, 1.0]), "cf2": np.array([x, 0.25, 1.0])}


@pytest.mark.parametrize("block", [1, 3 * 7 * 31 * 5, 10 ** 9])   # 1, 3 (11 = 3+3+3+2), all candidates
def test_entry_clearance_is_each_persons_distance_to_the_nearest_drone(block, monkeypatch):
    """The clearance table, computed in blocks of candidates (the last one short),
    is per candidate, time and person the nearest drone's distance minus the radius."""
    rng = np.random.default_rng(4)
    pos = rng.uniform(-3.0, 3.0, size=(11, 7, 31, 3))               # (C, D, J, 3)
    people = [Person(rng.uniform(-3, 3, 2), rng.uniform(-1.5, 1.5, 2), r)
              for r in (0.5, 0.8, 0.9, 0.6, 0.7)]
    times = 0.1 * np.arange(31)
    monkeypatch.setattr(safety_filter, "_CHUNK_ELEMENTS", block)
    got = safety_filter._entry_clearance(pos, people, times)
    assert got.shape == (11, 31, 5)
    for e, q in enumerate(people):
        where = q.position[None, :] + times[:, None] * q.velocity[None, :]     # (J, 2)
        dist = np.linalg.norm(pos[:, :, :, :2] - where[None, None], axis=-1).min(axis=1)
        np.testing.assert_allclose(got[:, :, e], dist - q.radius, rtol=0, atol=1e-12)


def test_evasion_escapes_a_head_on_walker_that_hovering_would_not():
    drones, still = _pair(), {n: np.zeros(3) for n in ("cf1", "cf2")}
    goals = {n: p + [4.0, 0, 0] for n, p in drones.items()}
    walker = [Person(np.array([2.5, 0.1]), np.array([-1.2, 0.0]), RADIUS + 0.15)]
    ev = choose_evasion(drones, still, goals, walker, 1.2, 3.0, 2.0, 0.1)
    hover = choose_evasion(drones, still, goals, walker, 0.0, 3.0, 2.0, 0.1)
    assert hover.clearance_m < 0 and np.allclose(hover.velocity, 0)
    assert ev.safe and ev.clearance_m >= 0
    assert abs(ev.velocity[1]) > 0.5           # it steps aside
    assert ev.velocity[2] == 0.0


def test_evasion_keeps_clear_of_people_and_prefers_the_goal_when_safe():
    drones, still = _pair(), {n: np.zeros(3) for n in ("cf1", "cf2")}
    goals = {n: p + [4.0, 0, 0] for n, p in drones.items()}
    far = [Person(np.array([0.0, 8.0]), np.array([0.0, 0.5]), RADIUS + 0.15)]
    ev = choose_evasion(drones, still, goals, far, 1.2, 3.0, 2.0, 0.1)
    assert ev.safe and ev.velocity[0] == pytest.approx(1.2)


def test_evasion_inside_a_keepout_takes_the_quickest_way_out():
    """Already inside a (margin-inflated) keep-out, every candidate "enters" at
    once and the window's worst clearance is the present one for all: the
    choice must still be the way out, not an arbitrary candidate."""
    drones, still = _pair(), {n: np.zeros(3) for n in ("cf1", "cf2")}
    goals = {n: p + [4.0, 0, 0] for n, p in drones.items()}
    person = [Person(np.array([0.3, -0.9]), np.array([0.0, 0.0]), RADIUS + 0.25)]
    ev = choose_evasion(drones, still, goals, person, 1.2, 3.0, 2.0, 0.1)
    assert not ev.safe and ev.violation_s == 0.0
    away = np.array([-0.3, 0.9]) / np.hypot(0.3, 0.9)
    assert ev.velocity[:2] @ away > 0.9 * 1.2        # straight out, at full speed


def test_evasion_stays_in_the_arena():
    # the walker comes head-on slightly left of centre: the natural escape is
    # to the right (-y), which the arena's wall 0.5 m away forbids
    drones, still = _pair(), {n: np.zeros(3) for n in ("cf1", "cf2")}
    goals = {n: p + [4.0, 0, 0] for n, p in drones.items()}
    walker = [Person(np.array([2.5, 0.3]), np.array([-1.2, 0.0]), RADIUS + 0.15)]
    arena = (np.array([-5.0, -0.75, 0.2]), np.array([5.0, 5.0, 2.5]))
    free = choose_evasion(drones, still, goals, walker, 1.2, 3.0, 2.0, 0.1)
    boxed = choose_evasion(drones, still, goals, walker, 1.2, 3.0, 2.0, 0.1, arena)
    assert free.velocity[1] < 0                  # without walls it would go right
    assert boxed.safe and boxed.velocity[1] > 0  # to the wall on the right it would be hit
    t = np.arange(0.0, 2.0 + 1e-9, 0.1)
    paths = rigid_paths(np.array(list(drones.values())), np.zeros((2, 3)),
                        boxed.velocity[None, :], t, 3.0, arena)[0]
    assert np.all(paths >= arena[0]) and np.all(paths <= arena[1])


def test_a_stop_at_the_wall_leaves_the_braking_distance():
    """A drone flying at 1.2 m/s toward the box's x = 1 m face, 0.5 m ahead.
    Flying on, the candidate stops where the drone would still come to rest
    inside when braking at the ramp's 3 m/s^2 (0.24 m from 1.2 m/s), i.e.
    the held position is at least that far from the face; reversing is not
    stopped at all (its rest point moves away from the face)."""
    accel, v = 3.0, 1.2
    p, v0 = np.array([[0.5, 0.0, 1.0]]), np.array([[v, 0.0, 0.0]])
    box = (np.array([-5.0, -5.0, 0.0]), np.array([1.0, 5.0, 3.0]))
    t = np.arange(0.0, 2.0 + 1e-9, 0.1)
    on, back = rigid_paths(p, v0, np.array([[v, 0, 0], [-v, 0, 0]]), t, accel, box)[:, 0]
    assert np.allclose(on[-1], on[-2])                          # held
    assert on[:, 0].max() <= box[1][0] - v * v / (2 * accel) + 1e-9
    assert on[:, 0].max() > box[1][0] - v * v / (2 * accel) - v * 0.1   # not earlier than needed
    # reversing: the ramp carries it 0.24 m on, back to where it started after 0.8 s
    free = p[0] + ramp(v0[0], np.array([-v, 0, 0]), t, accel)
    assert np.allclose(back, free)


def test_evasion_stops_at_the_wall_instead_of_dropping_the_escape():
    """In a small arena every moving candidate reaches a wall within the window.
    Dropping them (the first version) left standing still, in the walker's
    path; stopping at the wall out of the walker's way is the escape."""
    drones, still = _pair(), {n: np.zeros(3) for n in ("cf1", "cf2")}
    goals = {n: p + [4.0, 0, 0] for n, p in drones.items()}
    walker = [Person(np.array([2.5, 0.1]), np.array([-1.2, 0.0]), RADIUS + 0.15)]
    arena = (np.array([-0.6, -1.5, 0.2]), np.array([0.6, 1.5, 2.5]))
    ev = choose_evasion(drones, still, goals, walker, 1.2, 3.0, 2.0, 0.1, arena)
    assert ev.safe and ev.clearance_m >= 0 and np.linalg.norm(ev.velocity) > 0
    t = np.arange(0.0, 2.0 + 1e-9, 0.1)
    paths = rigid_paths(np.array(list(drones.values())), np.zeros((2, 3)),
                        ev.velocity[None, :], t, 3.0, arena)[0]
    assert np.all(paths >= arena[0] - 1e-12) and np.all(paths <= arena[1] + 1e-12)
    assert np.allclose(paths[0] - paths[0, 0], paths[1] - paths[1, 0])   # rigid stop
    assert np.allclose(paths[:, -1], paths[:, -2])                       # stopped
    # and the stop is real: ramping on would have left the box
    free = np.array(list(drones.values()))[:, None, :] + ramp(np.zeros(3), ev.velocity, t, 3.0)
    assert np.any(free < arena[0]) or np.any(free > arena[1])


def test_evasive_plan_is_rigid_and_consistent():
    x0 = {"cf1": np.array([0, -0.25, 1, 0, 0, 0.3]), "cf2": np.array([0, 0.25, 1, 0, 0, 0.3])}
    v0 = {"cf1": np.array([0.5, 0, 0]), "cf2": np.array([0.5, 0, 0])}
    plan = evasive_plan(2.0, 0.1, 10, x0, v0, np.array([0, 1.2, 0]), 3.0,
                        {"h1": np.array([1.0, 0.0, 1.0, math.pi])}, {"h1": 1.0})
    a, b = plan.states["cf1"], plan.states["cf2"]
    assert np.allclose(np.linalg.norm(a[:, :3] - b[:, :3], axis=1), 0.5)
    for d in ("cf1", "cf2"):        # the integrator's states follow from its inputs
        X, U = plan.states[d], plan.inputs[d]
        assert np.allclose(X[1:, :3], X[:-1, :3] + 0.1 * U[:, :3])
        assert np.allclose(X[:, 3:], x0[d][3:])
    assert np.allclose(plan.states["h1"][-1, :2], [0.0, 0.0])


@pytest.mark.parametrize("evasive", [False, True])
def test_failed_cycles_evade_a_head_on_walker_as_one_rigid_body(rod_two_humans, evasive):
    """Every solve fails; the drones track their setpoints perfectly for 4 s
    while the walker comes straight at them: hovering is walked into, the
    evasion keeps both drones out of the keep-out and the rod's length."""
    spec = one_walker(rod_two_humans, HEAD_ON["start"], HEAD_ON["heading"])
    pl = RecedingPlanner(spec, PlannerConfig(evasive_fallback=evasive), solver=FailingSolver())
    pos = {a.name: np.array(a.x0[:3], float) for a in spec.drones}
    closest, modes = np.inf, set()
    for i in range(40):
        t = 0.1 * i
        drones = {d: PoseSample(t, p, yaw_to_quaternion(0.0)) for d, p in pos.items()}
        ph = np.array([HEAD_ON["start"][0] - HEAD_ON["speed"] * t, 0.0, 1.0])
        res = pl.update(t, drones, {"h1": PoseSample(t, ph, yaw_to_quaternion(math.pi))})
        modes.add(res.mode)
        for k in range(1, 3):      # setpoints streamed until the next cycle
            sp = pl.setpoint(t + 0.05 * k)
            pos = {d: sp[d].position.copy() for d in pos}
            assert np.linalg.norm(pos["cf1"] - pos["cf2"]) == pytest.approx(0.5)
            walker = ph[:2] - [HEAD_ON["speed"] * 0.05 * k, 0.0]
            closest = min(closest, min(np.linalg.norm(p[:2] - walker) for p in pos.values()))
    if evasive:
        assert modes == {"evade"}
        assert closest >= RADIUS
    else:           # the old answer: hover where the drones are, and be hit
        assert modes == {"hover"}
        assert closest < RADIUS


# ------------------------------------------------------------ arena
def _with_arena(spec, lower, upper):
    cons = list(spec.constraints) + [ConstraintSpec("arena", ["cf1", "cf2"],
                                                    lower=list(lower), upper=list(upper))]
    return dataclasses.replace(spec, constraints=cons)


def test_arena_is_a_hard_constraint_of_the_plan(rod_two_humans):
    # the goal (x = 2) lies beyond the arena's wall at x = -1.5
    spec = _with_arena(rod_two_humans, (-3.0, -2.0, 0.8), (-1.5, 2.0, 1.2))
    pl = RecedingPlanner(spec, PlannerConfig(horizon_steps=20, human_lookahead_s=0.0))
    try:
        assert pl.arena is not None
        res = None
        for i in range(3):
            t = 0.1 * i
            drones = {a.name: PoseSample(t, np.array(a.x0[:3], float), yaw_to_quaternion(0.0))
                      for a in spec.drones}
            humans = {h.name: PoseSample(t, np.array([h.x0[0], h.x0[1], 1.0]),
                                         yaw_to_quaternion(h.x0[3])) for h in spec.people}
            res = pl.update(t, drones, humans)
        assert res.status == "solved", res.reason
        X = np.vstack([res.plan.states[d][1:, :3] for d in ("cf1", "cf2")])
        assert X[:, 0].max() <= -1.5 + 1e-3
        assert X[:, 0].max() >= -1.6          # it does fly up to the wall
        assert np.all(X[:, 2] >= 0.8 - 1e-3) and np.all(X[:, 2] <= 1.2 + 1e-3)
    finally:
        pl.close()


@pytest.mark.parametrize("entry, message", [
    ({"min": [0, 0, 0], "max": [1, 1]}, "max"),
    ({"min": [0, 0, 0], "max": [1, -1, 1]}, "max[1]"),
    ({"max": [1, 1, 1]}, "min"),
    ({"min": [0, 0, 0], "max": [1, 1, 1], "height": 2}, "height"),
])
def test_bad_arena_is_a_one_line_error_naming_the_field(entry, message):
    data = {"name": "a", "agents": [{"name": "cf1", "dynamics": "integrator", "dim": 6,
                                     "x0": [0] * 6, "goal": [1] * 6}],
            "constraints": [{"type": "arena", "agents": ["cf1"], **entry}]}
    with pytest.raises(ScenarioError) as e:
        parse_scenario(data)
    assert "arena" in str(e.value) and message in str(e.value)
    assert "\n" not in str(e.value)


def test_bad_planner_fields_name_the_field():
    for kw, name in (({"horizon_steps": -1}, "horizon_steps"),
                     ({"evasion_window_s": 0.0}, "evasion_window_s"),
                     ({"human_model": "yielding"}, "human_model")):
        with pytest.raises(ValueError, match=name):
            PlannerConfig(**kw).validate()


class _Scripted:
    """Fails the first solve, solves the second; keeps the requests."""

    build_time_s = 0.0

    def __init__(self):
        self.requests = []

    def solve(self, req):
        self.requests.append(req)
        if len(self.requests) == 1:
            return SolveOutcome("infeasible", "scripted", 5, 0.001, 1.0, None, None)
        return SolveOutcome("solved", "scripted", 3, 0.001, 0.0, *req.initial)

    def close(self):
        pass


@pytest.mark.parametrize("retry", [False, True])
def test_a_failed_solve_is_retried_from_the_evasive_guess(rod_two_humans, retry):
    spec = one_walker(rod_two_humans, HEAD_ON["start"], HEAD_ON["heading"])
    solver = _Scripted()
    pl = RecedingPlanner(spec, PlannerConfig(evasive_guess=retry, evasive_fallback=False),
                         solver=solver)
    res = _walk(pl, spec, 0.0, 1, **HEAD_ON)
    if not retry:
        assert len(solver.requests) == 1 and res.mode == "hover"
        return
    assert len(solver.requests) == 2 and res.status == "solved"
    assert pl.status()["evasive_guesses"] == 1
    states, _ = solver.requests[1].initial
    a, b = states["cf1"][:, :3], states["cf2"][:, :3]
    assert np.allclose(a - a[0], b - b[0])          # one rigid motion of the pair
    assert np.linalg.norm(a[-1] - a[0]) > 0.1       # away from the walker


class _Straight:
    """Every solve "succeeds" with the drones flying straight on at 1.2 m/s (+x)."""

    build_time_s = 0.0

    def solve(self, req):
        states, inputs = {}, {}
        k = np.arange(6)[:, None]
        for n, x in req.x0.items():
            x = np.asarray(x, float)
            drone = n.startswith("cf")
            step = np.zeros(x.size)
            if drone:
                step[0] = 1.2 * 0.1
            states[n] = x[None, :] + k * step[None, :]
            inputs[n] = np.repeat((step / 0.1)[None, :], 5, axis=0) if drone else np.zeros((5, 2))
        return SolveOutcome("solved", "scripted", 3, 0.001, 0.0, states, inputs)

    def close(self):
        pass


@pytest.mark.parametrize("check_s", [0.0, 0.3])
def test_a_plan_that_leaves_no_escape_is_refused_while_evading_still_can(rod_two_humans,
                                                                         check_s):
    """A person crosses 1.2 m ahead of the drones at 1.5 m/s.  The (scripted)
    plan flies on into the person's path: 0.3 s along it, every escape
    crosses the keep-out, while standing back now is safe.  With the escape
    check the plan is refused and the drones evade; without it the plan is
    flown."""
    spec = one_walker(rod_two_humans, (-0.8, -1.8), math.pi / 2)
    pl = RecedingPlanner(spec, PlannerConfig(evasive_fallback=True, escape_check_s=check_s,
                                             human_filter_tau_s=1e-3, certify=False),
                         solver=_Straight())
    res = _walk(pl, spec, 0.0, 2, speed=1.5, heading=math.pi / 2, start=(-0.8, -1.8))
    status = pl.status()
    if check_s == 0.0:
        assert res.mode == "plan" and status["no_escape_refused"] == 0
        return
    assert res.mode == "evade" and "no escape" in res.reason
    assert status["no_escape_refused"] == 1
    a, b = res.plan.states["cf1"][:, :3], res.plan.states["cf2"][:, :3]
    assert np.allclose(a - a[0], b - b[0])                      # rigid
    t = 0.1 + 0.1 * np.arange(6)
    walker = np.stack([np.full(6, -0.8), -1.8 + 1.5 * t], axis=1)
    for d in ("cf1", "cf2"):                                    # clear of the walker
        gap = np.linalg.norm(res.plan.states[d][:, :2] - walker, axis=1)
        assert np.all(gap >= RADIUS + 0.15)
    assert np.linalg.norm(a[-1] - a[-2]) / 0.1 < 1.2 - 0.3      # not flying on at full speed


@pytest.mark.parametrize("stop", [False, True])
def test_the_escape_check_also_covers_a_person_who_stops_where_they_are(rod_two_humans, stop):
    """A walker crosses 1.2 m ahead at 1.5 m/s, away from the drones' line.
    Walking on, they are gone before the (scripted) straight plan arrives;
    stopping where they are, that plan leaves the drones no escape.  People
    do stop (the standing and stop-and-go families), so with
    ``evade_stopping_people`` the plan is refused."""
    spec = one_walker(rod_two_humans, (-0.8, -0.2), math.pi / 2)
    pl = RecedingPlanner(spec, PlannerConfig(evasive_fallback=True, evade_stopping_people=stop,
                                             escape_turn_deg=0.0, escape_speed_mps=0.0,
                                             human_filter_tau_s=1e-3, certify=False),
                         solver=_Straight())
    res = _walk(pl, spec, 0.0, 2, speed=1.5, heading=math.pi / 2, start=(-0.8, -0.2))
    assert res.mode == ("evade" if stop else "plan")
    assert ("no escape" in res.reason) == stop


# ------------------------------------------------------------ escape hypotheses (session 4)
def test_person_hypotheses_turn_both_ways_and_speed_up():
    v = np.array([1.0, 0.0])
    hyp = person_hypotheses(v, 135.0, 1.5, 0.15)
    speeds = sorted({round(float(np.hypot(*w)), 9) for w in hyp})
    angles = sorted({round(math.degrees(math.atan2(w[1], w[0])), 6) for w in hyp})
    assert speeds == [1.0, 1.5]
    assert angles == [-135.0, -90.0, -45.0, 0.0, 45.0, 90.0, 135.0]
    assert len(hyp) == 7 * 2 - 1                   # every heading x speed but the estimate
    assert not any(np.allclose(w, v) for w in hyp)
    assert person_hypotheses(np.array([0.05, 0.0]), 135.0, 1.5, 0.15) == []   # standing
    assert person_hypotheses(v, 0.0, 0.0, 0.15) == []                        # off
    assert person_hypotheses(v, 0.0, 0.8, 0.15) == []     # "speed up" to less than the estimate


def test_escapable_says_whether_every_hypothesis_has_an_escape_of_its_own():
    """A walker passes the pair 1.1 m to its side, walking parallel: walking on,
    every candidate that does not fly into them is safe.  Turned 90 deg toward
    the drones at 1.5 m/s from there, a candidate must flee; in a narrow arena
    none can, and ``escapable`` must say so while ``safe`` (walking on) holds."""
    drones, still = _pair(), {n: np.zeros(3) for n in ("cf1", "cf2")}
    goals = {n: p + [4.0, 0, 0] for n, p in drones.items()}
    r = RADIUS + 0.125
    walker = Person(np.array([0.0, -1.35]), np.array([1.0, 0.0]), r)
    turned = Person(walker.position, np.array([0.0, 1.5]), r)
    arena = (np.array([-0.6, -2.5, 0.2]), np.array([0.6, 0.8, 2.5]))
    ev = choose_evasion(drones, still, goals, [walker], 1.2, 3.0, 3.0, 0.1, arena,
                        hypotheses=[(0, turned)])
    assert ev.safe and not ev.escapable
    # the same hypothesis as the nominal prediction: indeed no candidate escapes it
    assert not choose_evasion(drones, still, goals, [turned], 1.2, 3.0, 3.0, 0.1, arena).safe
    # a hypothesis that walks away is escapable
    away = Person(walker.position, np.array([0.0, -1.5]), r)
    assert choose_evasion(drones, still, goals, [walker], 1.2, 3.0, 3.0, 0.1, arena,
                          hypotheses=[(0, away)]).escapable


@pytest.mark.parametrize("case", ["turn", "speed"])
def test_the_escape_check_covers_a_person_who_turns_or_speeds_up(rod_two_humans, case):
    """The (scripted) straight plan flies on at 1.2 m/s.  ``turn``: a walker
    0.95 m beside the drones' line walks parallel to it (1 m/s): walking on
    or stopping, the plan keeps an escape; turned toward the drones it does
    not.  ``speed``: a walker crossing ahead at 0.6 m/s is gone before the
    drones arrive; at 1.5 m/s (the estimate lags a person who speeds up)
    they are not.  Only with the hypotheses is the plan refused."""
    start, heading, speed, field = {
        "turn": ((-1.2, -1.2), 0.0, 1.0, {"escape_turn_deg": 135.0}),
        "speed": ((-0.8, -1.6), math.pi / 2, 0.6, {"escape_speed_mps": 1.5})}[case]
    spec = one_walker(rod_two_humans, start, heading)
    modes = {}
    for on in (False, True):
        off = {"escape_turn_deg": 0.0, "escape_speed_mps": 0.0}
        pl = RecedingPlanner(spec, PlannerConfig(evasive_fallback=True, human_filter_tau_s=1e-3,
                                                 certify=False, **{**off, **(field if on else {})}),
                             solver=_Straight())
        res = _walk(pl, spec, 0.0, 2, speed=speed, heading=heading, start=start)
        modes[on] = (res.mode, pl.status()["no_escape_refused"])
    assert modes[False] == ("plan", 0)
    assert modes[True][0] == "evade" and modes[True][1] >= 1


def test_relaxed_evasion_keeps_what_it_can_of_the_margin():
    """The drones are already inside the full margin (0.25 m) of a walker
    coming at them, but outside half of it: at the full radius every
    candidate "enters at once" and the least-penetration rule decides; with
    ``relax`` the choice keeps out of the half-margin keep-out over the
    window, and says by how much it relaxed."""
    drones, still = _pair(), {n: np.zeros(3) for n in ("cf1", "cf2")}
    goals = {n: p + [4.0, 0, 0] for n, p in drones.items()}
    walker = [Person(np.array([-0.2, -1.07]), np.array([1.0, 0.6]), RADIUS + 0.25)]
    half = [Person(walker[0].position, walker[0].velocity, RADIUS + 0.125)]
    full = choose_evasion(drones, still, goals, walker, 1.2, 3.0, 3.0, 0.1)
    relaxed = choose_evasion(drones, still, goals, walker, 1.2, 3.0, 3.0, 0.1,
                             relax=(0.125, 0.19))
    assert not full.safe and full.relaxed_m == 0.0
    assert relaxed.safe and relaxed.relaxed_m == pytest.approx(0.125)
    t = np.arange(0.0, 3.0 + 1e-9, 0.1)
    for ev, ok in ((relaxed, True), (full, False)):
        paths = rigid_paths(np.array(list(drones.values())), np.zeros((2, 3)),
                            ev.velocity[None, :], t, 3.0)[0]
        w = half[0].position + t[:, None] * half[0].velocity
        gap = min(np.linalg.norm(paths[i, :, :2] - w, axis=1).min() for i in range(2))
        assert (gap >= half[0].radius) == ok, (ev, gap)


def test_accept_picks_the_first_accepted_safe_candidate_in_order_of_progress():
    drones, still = _pair(), {n: np.zeros(3) for n in ("cf1", "cf2")}
    goals = {n: p + [4.0, 0, 0] for n, p in drones.items()}
    far = [Person(np.array([0.0, 8.0]), np.array([0.0, 0.5]), RADIUS + 0.15)]
    asked = []

    def not_straight_on(v):
        asked.append(v.copy())
        return v[0] < 1.0                    # refuse the best one: straight to the goal
    ev = choose_evasion(drones, still, goals, far, 1.2, 3.0, 2.0, 0.1, accept=not_straight_on)
    assert ev.safe and np.allclose(ev.velocity, asked[-1])    # the first one accepted ...
    assert asked[0][0] == pytest.approx(1.2)                   # ... asked after the best
    assert all(v[0] >= 1.0 for v in asked[:-1]) and ev.velocity[0] < 1.0
    nobody = choose_evasion(drones, still, goals, far, 1.2, 3.0, 2.0, 0.1,
                            accept=lambda v: False, tries=3)
    assert nobody.velocity[0] == pytest.approx(1.2)          # none accepted: the best


def test_the_evasion_asks_the_escape_check_of_its_candidates(rod_two_humans, monkeypatch):
    """With ``evasion_checked`` every evasion candidate it flies is first put
    through the escape check (the planner's own ``_escapable_along``)."""
    spec = one_walker(rod_two_humans, HEAD_ON["start"], HEAD_ON["heading"])
    calls = []
    for checked in (False, True):
        pl = RecedingPlanner(spec, PlannerConfig(evasive_fallback=True, evasion_checked=checked,
                                                 escape_turn_deg=135.0, certify=False),
                             solver=FailingSolver())
        orig = pl._escapable_along
        monkeypatch.setattr(pl, "_escapable_along",
                            lambda *a, **k: calls.append(checked) or orig(*a, **k))
        assert _walk(pl, spec, 0.0, 3, **HEAD_ON).mode == "evade"
    assert False not in calls and calls.count(True) >= 3


def test_an_evasion_to_the_wall_keeps_the_drones_bodies_inside(rod_two_humans):
    """The walker comes head-on slightly left of the pair; the arena's wall is
    0.2 m to the pair's right.  Stopping the centres at the wall (the first
    version) would put the bodies (0.06 m) through it on the stop's
    overshoot: the evasion's box is inset by both."""
    spec = _with_arena(one_walker(rod_two_humans, (-0.2, 0.35), math.pi),
                       (-3.0, -0.45, 0.5), (3.0, 2.0, 2.0))
    pl = RecedingPlanner(spec, PlannerConfig(evasive_fallback=True, certify=False),
                         solver=FailingSolver())
    inset = pl.config.drone_radius_m + WALL_OVERSHOOT_M
    lowest = np.inf
    for n in range(1, 8):
        res = _walk(pl, spec, 0.0, n, speed=1.2, heading=math.pi, start=(-0.2, 0.35))
        assert res.mode == "evade"
        lowest = min(lowest, min(res.plan.states[d][:, 1].min() for d in ("cf1", "cf2")))
    assert lowest >= -0.45 + inset - 1e-9


def test_the_cycle_time_includes_the_escape_check(rod_two_humans, monkeypatch):
    """The escape check runs after the solve and before the plan is adopted:
    its time is part of the cycle (and of a deadline miss), as it delays the
    plan in the node."""
    import time
    check = RecedingPlanner._refuse_without_escape

    def slow_check(self, *args, **kwargs):
        time.sleep(0.12)
        return check(self, *args, **kwargs)
    monkeypatch.setattr(RecedingPlanner, "_refuse_without_escape", slow_check)
    spec = one_walker(rod_two_humans, (1.5, 3.0), math.pi / 2)      # walking away
    pl = RecedingPlanner(spec, PlannerConfig(certify=False, human_filter_tau_s=1e-3),
                         solver=_Straight())
    res = _walk(pl, spec, 0.0, 1, speed=1.0, heading=math.pi / 2, start=(1.5, 3.0))
    assert res.cycle_time_s >= 0.12 and res.deadline_miss
    assert pl.status()["deadline_misses"] == 1


def test_exogenous_people_walking_at_each_other_leave_the_drones_plan_feasible(rod_two_humans):
    # both people far ahead of the drones, 1 m apart, walking at each other at
    # 1 m/s: their predictions cross, which concerns no drone (before
    # build_problem dropped the person-person rows: timeout, then infeasible,
    # and the drones evaded)
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(human_model="exogenous",
                                                       human_filter_tau_s=1e-3))
    try:
        for i in range(3):
            t = 0.1 * i
            drones = {a.name: PoseSample(t, np.array(a.x0[:3], float),
                                         yaw_to_quaternion(a.x0[5]))
                      for a in rod_two_humans.drones}
            people = {"h1": PoseSample(t, np.array([3.0, -0.5 + t, 1.0]),
                                       yaw_to_quaternion(math.pi / 2)),
                      "h2": PoseSample(t, np.array([3.0, 0.5 - t, 1.0]),
                                       yaw_to_quaternion(-math.pi / 2))}
            res = pl.update(t, drones, people)
            assert (res.status, res.mode) == ("solved", "plan"), res.reason
    finally:
        pl.close()


# ------------------------------------------------------------ standing people (session 5)
def test_a_standing_person_may_start_walking_within_the_turn_of_their_heading():
    still = np.zeros(2)
    hyp = person_hypotheses(still, 10.0, 1.5, 0.15, heading=math.pi, standing_turn_deg=135.0)
    angles = sorted({round(math.degrees(math.atan2(w[1], w[0])) % 360.0, 6) for w in hyp})
    assert angles == [45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0]
    assert np.allclose([np.hypot(*w) for w in hyp], 1.5) and len(hyp) == 7
    assert person_hypotheses(still, 0.0, 1.5, 0.15, heading=0.0)[0] == pytest.approx([1.5, 0])
    # a walker's turns stay escape_turn_deg
    assert len(person_hypotheses(np.array([1.0, 0.0]), 90.0, 1.5, 0.15, 0.0, 0.0)) == 9
    assert person_hypotheses(still, 135.0, 1.5, 0.15) == []               # heading unknown
    assert person_hypotheses(still, 135.0, 0.0, 0.15, heading=0.0) == []  # speed-up off


def test_the_escape_check_covers_a_standing_person_who_walks_on(rod_two_humans):
    """A person stands 0.95 m beside the drones' line, 0.8 m ahead of them,
    facing the way the drones fly; the (scripted) straight plan flies past at
    1.2 m/s.  Standing, they leave it an escape; walking on from there at
    1.5 m/s, turned by 90 deg toward the drones' line, they do not.  Only
    with ``escape_standing_people`` is the plan refused."""
    start = (-1.2, -1.2)
    spec = one_walker(rod_two_humans, start, 0.0)
    modes = {}
    for on in (False, True):
        pl = RecedingPlanner(spec, PlannerConfig(evasive_fallback=True, human_filter_tau_s=1e-3,
                                                 certify=False, escape_standing_people=on,
                                                 escape_standing_turn_deg=90.0),
                             solver=_Straight())
        res = _walk(pl, spec, 0.0, 2, speed=0.0, heading=0.0, start=start)
        modes[on] = (res.mode, pl.status()["no_escape_refused"])
    assert modes[False] == ("plan", 0)
    assert modes[True][0] == "evade" and modes[True][1] >= 1, modes


def test_a_drone_already_outside_the_box_may_move_back_but_no_further_out():
    # 0.1 m beyond the wall at x = 0.9 (the evasion's box is inset from the
    # arena's, and a plan may fly to the arena's wall): before, every
    # candidate stopped at once, so the drone could not evade at all
    t = np.arange(0.0, 1.0 + 1e-9, 0.1)
    arena = (np.array([-2.0, -2.0, 0.0]), np.array([0.9, 2.0, 2.0]))
    pos = rigid_paths(np.array([[1.0, 0.0, 1.0]]), np.zeros((1, 3)),
                      np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), t, 3.0,
                      arena)
    back, out, along = pos[:, 0, -1, :]
    assert back[0] < 0.6                                # back inside
    assert out[0] == pytest.approx(1.0)                 # no further out: stopped
    assert along[1] > 0.5 and along[0] == pytest.approx(1.0)    # along the wall


def test_the_evasion_keeps_drones_flying_at_each_other_apart_during_their_ramps():
    """Two drones 0.8 m apart flying head on at 1.2 m/s each: ramping both to the
    velocity that makes the most progress (north) still closes 0.68 m, to contact;
    with the drone gap (0.3 m) the evasion brakes them instead (0.48 m at 6 m/s^2
    relative)."""
    drones = {"a": np.array([0.0, 0.0, 1.0]), "b": np.array([0.8, 0.0, 1.0])}
    vel = {"a": np.array([1.2, 0.0, 0.0]), "b": np.array([-1.2, 0.0, 0.0])}
    goals = {"a": np.array([0.0, 5.0, 1.0]), "b": np.array([0.8, 5.0, 1.0])}
    times = 0.1 * np.arange(31)

    def closest(ev):
        paths = rigid_paths(np.array(list(drones.values())), np.array(list(vel.values())),
                            ev.velocity[None, :], times, 3.0)[0]
        return float(np.linalg.norm(paths[0] - paths[1], axis=-1).min())

    free = choose_evasion(drones, vel, goals, [], 1.2, 3.0, 3.0, 0.1)
    kept = choose_evasion(drones, vel, goals, [], 1.2, 3.0, 3.0, 0.1, drone_gap=0.3)
    assert closest(free) < 0.15                     # the drones' bodies touch
    assert kept.safe and closest(kept) >= 0.3
    assert np.linalg.norm(kept.velocity) == 0.0


def test_the_planner_takes_the_drone_gap_from_the_swarms_min_distance_row():
    spec = load_scenario(Path(__file__).resolve().parents[2] / "config" / "scenarios"
                         / "swarm_eight.yaml")
    planner = RecedingPlanner(spec, PlannerConfig(backend="ipopt", fallback_backend="",
                                                  certify=False, decompose=True,
                                                  human_model="exogenous"))
    try:
        assert planner.drone_gap_m == 0.3
    finally:
        planner.close()


def _two_drones_two_walkers():
    """Free drones 2 m apart; a person walks at each of them, from the south
    at the west one, from the north at the east one (1.5 m/s, 2.5 m away)."""
    u = {"u_min": [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], "u_max": [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
    person = {"dynamics": "human", "height": 1.0, "Q": [0.1, 0.1, 0, 0], "R": [1, 1],
              "Qf": [1, 1, 0, 0], "u_min": [0.0, -2.0], "u_max": [1.5, 2.0]}
    agents = [{"name": "w", "dynamics": "integrator", "dim": 6, "x0": [-1, 0, 1, 0, 0, 0],
               "goal": [-1, 3, 1, 0, 0, 0], **u},
              {"name": "e", "dynamics": "integrator", "dim": 6, "x0": [1, 0, 1, 0, 0, 0],
               "goal": [1, -3, 1, 0, 0, 0], **u},
              {"name": "hs", "x0": [-1, -2.5, 1, math.pi / 2],
               "goal": [-1, 8, 1, math.pi / 2], **person},
              {"name": "hn", "x0": [1, 2.5, 1, -math.pi / 2],
               "goal": [1, -8, 1, -math.pi / 2], **person}]
    cons = [{"type": "min_distance", "agents": ["w", "e"], "distance": 0.3, "dims": [0, 1, 2]},
            {"type": "cylinder_clearance", "agents": ["w", "e"], "around": ["hs", "hn"],
             "radius": RADIUS, "height": 2.0}]
    return parse_scenario({"name": "two_walkers", "dt": 0.1, "horizon": 5, "agents": agents,
                           "constraints": cons, "solver": {"backend": "ipopt"}})


@pytest.mark.parametrize("per_group", [True, False], ids=["per_group", "common"])
def test_drones_in_two_peoples_paths_evade_each_its_own_way(per_group):
    """One velocity for both drones has no choice clear of the full keep-outs
    (north and south meet one person, east or west crosses the other's lane as
    they pass); each drone alone has one, away from the other."""
    spec = _two_drones_two_walkers()
    planner = RecedingPlanner(spec, PlannerConfig(
        **SAFE, backend="ipopt", fallback_backend="", certify=False, evasion_per_group=per_group),
        solver=FailingSolver())
    try:
        for k in range(3):
            t = 0.1 * k
            drones = {a.name: PoseSample(t, np.array(a.x0[:3], float), yaw_to_quaternion(0.0))
                      for a in spec.drones}
            people = {a.name: PoseSample(t, np.array([a.x0[0], a.x0[1] + 1.5 * t * math.sin(
                a.x0[3]), 1.0]), yaw_to_quaternion(a.x0[3])) for a in spec.people}
            res = planner.update(t, drones, people)
        assert res.mode == "evade"
        x0 = {a.name: np.asarray(a.x0, float) for a in spec.drones}
        x0.update({h: planner.estimators[h].state(1.0) for h in planner.humans})
        plan, ev = planner._evasion(t, x0)
        # one velocity is clear only of keep-outs shrunk by half the margin
        assert ev.safe and (ev.relaxed_m == 0.0) is per_group, ev
        if per_group:
            vw = plan.states["w"][-1, :2] - plan.states["w"][0, :2]
            ve = plan.states["e"][-1, :2] - plan.states["e"][0, :2]
            assert np.dot(vw, ve) < 0          # different ways
        # the escape check asks the same of the drones where a plan leaves them:
        # per group the best escape keeps 0.30 m, one velocity 0.005 m
        ahead = {d: Setpoint(np.asarray(x0[d][:3], float)) for d in planner.drones}
        later = planner._escape_later(x0, 0.0, ahead)
        assert later.safe and (later.clearance_m > 0.2) is per_group, later
    finally:
        planner.close()


def test_the_evasion_keeps_the_gap_from_another_groups_chosen_path():
    """A drone whose goal lies east, and another group's chosen path coming
    west at it along the same line: flying to the goal meets that path, with
    the path as an obstacle the drone keeps the gap."""
    drones, vel = {"a": np.array([0.0, 0.0, 1.0])}, {"a": np.zeros(3)}
    goals = {"a": np.array([4.0, 0.0, 1.0])}
    times = 0.1 * np.arange(31)
    other = np.stack([np.array([1.5, 0.0, 1.0]) - np.array([1.2, 0, 0]) * t for t in times])
    args = (drones, vel, goals, [], 1.2, 3.0, 3.0, 0.1)

    def closest(ev):
        path = safety_filter.evasion_paths(np.array([drones["a"]]), np.zeros((1, 3)),
                                           ev.velocity, 3.0, 3.0, 0.1)[0]
        return float(np.linalg.norm(path - other, axis=-1).min())

    free = choose_evasion(*args)
    kept = choose_evasion(*args, drone_gap=0.3, obstacles=other[None])
    assert closest(free) < 0.1
    assert kept.safe and closest(kept) >= 0.3
