"""build_problem on its own (no solve): which agents and constraints the planner's game keeps."""
import dataclasses

import pytest

from potgame_planner.receding import LookaheadClearance, PlannerConfig, PlannerConfigError
from potgame_planner.receding import build_problem
from potgame_planner.scenario import ConstraintSpec


def _types(spec):
    return sorted(c.type for c in spec.constraints)


def test_names_outside_the_scenario_are_listed_with_what_it_has(rod_two_humans):
    with pytest.raises(PlannerConfigError) as e:
        build_problem(rod_two_humans, PlannerConfig(drones=["cf1", "cf7"]))
    assert str(e.value) == ("drones[1]: 'cf7' is not a drone of scenario 'rod_two_humans' "
                            "(drones: cf1, cf2)")
    no_people = dataclasses.replace(
        rod_two_humans, agents=[a for a in rod_two_humans.agents if a.name.startswith("cf")],
        constraints=[c for c in rod_two_humans.constraints
                     if not set(c.agents) & {"h1", "h2"} and c.type != "cylinder_clearance"])
    with pytest.raises(PlannerConfigError) as e:
        build_problem(no_people, PlannerConfig(humans=["h1"]))
    assert str(e.value).endswith("(humans: none)")


def test_a_scenario_without_drones_or_with_other_agents_is_refused(rod_two_humans):
    people = [a for a in rod_two_humans.agents if not a.name.startswith("cf")]
    only_people = dataclasses.replace(rod_two_humans, agents=people, constraints=[])
    with pytest.raises(PlannerConfigError, match=r"^drones: scenario 'rod_two_humans' has no "
                                                 r"drone \(6-D integrator agent\)$"):
        build_problem(only_people, PlannerConfig())
    cf1 = rod_two_humans.agents[0]
    odd = dataclasses.replace(cf1, name="cart", dim=4, x0=cf1.x0[:4], goal=cf1.goal[:4],
                              Q=cf1.Q[:4], R=cf1.R[:4], Qf=cf1.Qf[:4], u_min=None,
                              u_max=None)
    odd2 = dataclasses.replace(odd, name="sled")
    with_cart = dataclasses.replace(rod_two_humans, agents=rod_two_humans.agents + [odd, odd2])
    with pytest.raises(PlannerConfigError, match=r"^scenario: agents cart, sled of "
                                                 r"'rod_two_humans' are neither drones"):
        build_problem(with_cart, PlannerConfig())


def test_human_weights_are_overridden_for_people_only(rod_two_humans):
    cfg = PlannerConfig(human_Q=[2.0, 3.0, 0.0, 0.0], human_R=[4.0, 5.0],
                        human_Qf=[6.0, 7.0, 0.0, 0.0], human_lookahead_s=0.0)
    prob = build_problem(rod_two_humans, cfg)
    by_name = {a.name: a for a in prob.spec.agents}
    for h in ("h1", "h2"):
        assert (by_name[h].Q, by_name[h].R, by_name[h].Qf) == (
            [2.0, 3.0, 0.0, 0.0], [4.0, 5.0], [6.0, 7.0, 0.0, 0.0])
    original = {a.name: a for a in rod_two_humans.agents}
    for d in ("cf1", "cf2"):
        assert by_name[d] == original[d]
    kept = build_problem(rod_two_humans, PlannerConfig(human_lookahead_s=0.0))
    assert {a.name: (a.Q, a.R, a.Qf) for a in kept.spec.agents} == {
        n: (a.Q, a.R, a.Qf) for n, a in original.items()}


def test_constraints_keep_only_planned_agents_and_need_enough_of_them(rod_two_humans):
    one = build_problem(rod_two_humans, PlannerConfig(drones=["cf1"], humans=["h2"],
                                                      human_lookahead_s=0.0))
    assert one.drones == ("cf1",) and one.humans == ("h2",)
    assert [a.name for a in one.spec.agents] == ["cf1", "h2"]   # past the unplanned cf2, h1
    # rod (needs both drones) and the human pair (needs two humans) are gone
    assert _types(one.spec) == ["cylinder_clearance", "max_speed"]
    cyl = next(c for c in one.spec.constraints if c.type == "cylinder_clearance")
    assert cyl.agents == ["cf1"] and cyl.around == ["h2"]
    speed = next(c for c in one.spec.constraints if c.type == "max_speed")
    assert speed.agents == ["cf1"] and speed.around is None
    full = build_problem(rod_two_humans, PlannerConfig(human_lookahead_s=0.0))
    assert full.drones == ("cf1", "cf2") and full.humans == ("h1", "h2")
    assert _types(full.spec) == ["cylinder_clearance", "fixed_distance", "max_speed",
                                 "min_distance"]
    rod = next(c for c in full.spec.constraints if c.type == "fixed_distance")
    assert rod.agents == ["cf1", "cf2"]


def test_a_rod_over_three_drones_or_a_keep_out_around_nobody_is_dropped(rod_two_humans):
    cf1 = rod_two_humans.agents[0]
    cf3 = dataclasses.replace(cf1, name="cf3", x0=[0.0, 3.0, 1.0, 0, 0, 0])
    extra = [ConstraintSpec("fixed_distance", ["cf1", "cf2", "cf3"], distance=0.5),
             ConstraintSpec("min_distance", ["cf1", "cf2", "cf3"], distance=0.3, dims=[0, 1])]
    nobody = ConstraintSpec("cylinder_clearance", ["cf3"], around=["h1"], radius=0.5,
                            height=2.0)                 # first: the rest must still be kept
    spec = dataclasses.replace(rod_two_humans, agents=rod_two_humans.agents + [cf3],
                               constraints=[nobody] + rod_two_humans.constraints + extra)
    prob = build_problem(spec, PlannerConfig(humans=["h2"], human_lookahead_s=0.0))
    rods = [c for c in prob.spec.constraints if c.type == "fixed_distance"]
    assert [c.agents for c in rods] == [["cf1", "cf2"]]           # the 3-drone one dropped
    apart = [c for c in prob.spec.constraints if c.type == "min_distance"]
    assert [c.agents for c in apart] == [["cf1", "cf2", "cf3"]]   # 3 kept names suffice
    around = [c.around for c in prob.spec.constraints if c.type == "cylinder_clearance"]
    assert around == [["h2"]]                                     # around h1 only: dropped


@pytest.mark.parametrize("margin", [0.0, 0.15, 0.4])
def test_keep_out_radius_is_inflated_by_the_margin(rod_two_humans, margin):
    prob = build_problem(rod_two_humans, PlannerConfig(keepout_margin_m=margin,
                                                       human_lookahead_s=0.0))
    (cyl,) = [c for c in prob.spec.constraints if c.type == "cylinder_clearance"]
    assert cyl.radius == pytest.approx(0.6324555320 + margin, abs=1e-12)


def test_swept_keep_outs_pair_every_planned_drone_with_every_planned_human(rod_two_humans):
    cfg = PlannerConfig(human_lookahead_s=1.5, human_lookahead_points=3,
                        human_lookahead_min_speed_mps=0.2, keepout_margin_m=0.1)
    prob = build_problem(rod_two_humans, cfg)
    swept = [c for c in prob.game.constraints if isinstance(c, LookaheadClearance)]
    assert sorted((c.a, c.around) for c in swept) == [("cf1", "h1"), ("cf1", "h2"),
                                                      ("cf2", "h1"), ("cf2", "h2")]
    for c in swept:
        assert c.radius == pytest.approx(0.6324555320 + 0.1)
        assert (c.lookahead_s, c.points, c.min_speed) == (1.5, 3, 0.2)
        assert (c.dims_a, c.dims_around, c.heading_index) == ((0, 1), (0, 1), 3)
    assert len(prob.game.constraints) == len(prob.spec.game().constraints) + 4
    one = build_problem(rod_two_humans, dataclasses.replace(cfg, drones=["cf2"],
                                                            humans=["h1"]))
    assert [(c.a, c.around) for c in one.game.constraints
            if isinstance(c, LookaheadClearance)] == [("cf2", "h1")]
    off = build_problem(rod_two_humans, dataclasses.replace(cfg, human_lookahead_s=0.0))
    assert not [c for c in off.game.constraints if isinstance(c, LookaheadClearance)]
    slow = build_problem(dataclasses.replace(rod_two_humans, dt=0.2, horizon=7), cfg)
    assert (slow.game.dt, slow.game.horizon) == (0.2, 7)
    assert all(c.dt == 0.2 for c in slow.game.constraints if isinstance(c, LookaheadClearance))


def test_solver_settings_take_the_configs_overrides(rod_two_humans):
    base = rod_two_humans.solver
    kept = build_problem(rod_two_humans, PlannerConfig(backend="", tol=0.0, max_iter=0,
                                                       fallback_backend=""))
    assert (kept.settings.backend, kept.settings.tol, kept.settings.max_iter) == (
        base.backend, base.tol, base.max_iter)
    assert kept.fallback_settings is None
    cfg = PlannerConfig(backend="ipopt", tol=1e-4, max_iter=37, max_solve_time_s=0.08,
                        fallback_backend="altro")
    prob = build_problem(rod_two_humans, cfg)
    s, f = prob.settings, prob.fallback_settings
    assert (s.backend, s.tol, s.max_iter) == ("ipopt", 1e-4, 37)
    assert (f.backend, f.tol, f.max_iter) == ("altro", 1e-4, 37)
    assert s.max_wall_time_s == f.max_wall_time_s == pytest.approx(0.04)
    assert rod_two_humans.solver == base and base.max_iter == 200     # the scenario untouched


def test_only_drone_around_human_keep_outs_are_swept(rod_two_humans):
    # a person kept around a person, a drone around a drone: static keep-outs, no sweep
    extra = [ConstraintSpec("cylinder_clearance", ["h1"], around=["h2"], radius=0.4, height=2.0),
             ConstraintSpec("cylinder_clearance", ["cf1"], around=["cf2", "h1"], radius=0.3,
                            height=2.0)]
    spec = dataclasses.replace(rod_two_humans, constraints=rod_two_humans.constraints + extra)
    prob = build_problem(spec, PlannerConfig(human_lookahead_s=1.0))
    swept = sorted((c.a, c.around) for c in prob.game.constraints
                   if isinstance(c, LookaheadClearance))
    # the scenario's four pairs, and cf1 around h1 once more (after cf2 in its list)
    assert swept == [("cf1", "h1"), ("cf1", "h1"), ("cf1", "h2"), ("cf2", "h1"), ("cf2", "h2")]


def test_a_constraint_on_unplanned_agents_only_is_skipped_not_the_rest(rod_two_humans):
    first = ConstraintSpec("max_speed", ["cf2"], speed=1.0, dims=[0, 1, 2])
    spec = dataclasses.replace(rod_two_humans, constraints=[first] + rod_two_humans.constraints)
    prob = build_problem(spec, PlannerConfig(drones=["cf1"], human_lookahead_s=0.0))
    assert _types(prob.spec) == ["cylinder_clearance", "max_speed", "min_distance"]
    (speed,) = [c for c in prob.spec.constraints if c.type == "max_speed"]
    assert speed.agents == ["cf1"] and speed.speed == 1.2


def test_exogenous_people_share_no_row_among_themselves(rod_two_humans):
    # people as data (exogenous): a distance row between two of them is a
    # constant, and one their straight-line predictions violate would make
    # the OCP infeasible; drone-person rows of the same constraint stay
    mixed = ConstraintSpec(type="min_distance", agents=["cf1", "h1", "h2"], distance=0.4,
                           dims=[0, 1])
    spec = dataclasses.replace(rod_two_humans,
                               constraints=rod_two_humans.constraints + [mixed])

    def pairs(cfg):
        return sorted(tuple(c.agents) for c in build_problem(spec, cfg).spec.constraints
                      if c.type == "min_distance")
    assert pairs(PlannerConfig(human_model="exogenous")) == [("cf1", "h1"), ("cf1", "h2")]
    # bounded people are players: they may keep apart in the plan
    assert pairs(PlannerConfig(human_model="bounded")) == [("cf1", "h1", "h2"), ("h1", "h2")]
