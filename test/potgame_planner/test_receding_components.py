"""``decompose: true``: the receding planner solves its interaction components separately.

Properties: on a scene whose agents fall into separate components, the
decomposed plan equals the joint plan to solver tolerance, no component OCP
has a row between agents of two components, and the status reports the
component sizes; a component whose solve fails falls back alone (its drones
stop or evade rigidly, so a rod keeps its length) while the others fly
their solved plans.
"""
import math
import time

import numpy as np
import pytest

from potgame_planner.estimation import PoseSample, yaw_to_quaternion
from potgame_planner.receding import PlannerConfig, PlannerConfigError, RecedingPlanner
from potgame_planner.scenario import parse_scenario

_U = {"u_min": [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], "u_max": [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
ROD_A, ROD_B, FREE, PERSON = ("ra1", "ra2"), ("rb1", "rb2"), "cf5", "h1"


def _scene(obstacle=False, all_stuck=False, person_y=-2.0):
    """Rod A far west, rod B far east with a person walking by, a free drone north.

    Reach over the horizon (0.5 s): drones 0.6 m each, the person 0.55 m at
    most (bounded model, walking 1 m/s): rod B and h1 (1.75 m apart, keep-out
    0.632 + 0.15 m) can meet, nothing else can.  ``obstacle``: a sphere
    around rod A's start that it cannot leave in one step (infeasible).
    ``all_stuck``: such a sphere around every drone group, and the person
    far away (a component of its own, which solves).  ``person_y``: the
    person's start north of the rods' line (m; -2 = in rod B's reach).
    """
    def drone(name, x, y):
        return {"name": name, "dynamics": "integrator", "dim": 6, "x0": [x, y, 1.0, 0, 0, 0],
                "goal": [x + (1.0 if x < 0 else -1.0), y, 1.0, 0, 0, 0], **_U}
    agents = [drone("ra1", -4.0, -0.25), drone("ra2", -4.0, 0.25),
              drone("rb1", 4.0, -0.25), drone("rb2", 4.0, 0.25), drone(FREE, 0.0, 3.0),
              {"name": PERSON, "dynamics": "human", "height": 1.0,
               "x0": [4.0, person_y, 1.0, math.pi / 2], "goal": [4.0, 3.0, 1.0, math.pi / 2],
               "Q": [0.1, 0.1, 0, 0], "R": [1, 1], "Qf": [1, 1, 0, 0],
               "u_min": [0.0, -2.0], "u_max": [1.5, 2.0]}]
    drones = [a["name"] for a in agents[:5]]
    cons = [{"type": "fixed_distance", "agents": list(ROD_A), "distance": 0.5},
            {"type": "fixed_distance", "agents": list(ROD_B), "distance": 0.5},
            {"type": "min_distance", "agents": drones, "distance": 0.3, "dims": [0, 1, 2]},
            {"type": "cylinder_clearance", "agents": drones, "around": [PERSON],
             "radius": 0.6324555320, "height": 2.0},
            {"type": "max_speed", "agents": drones, "speed": 1.2, "dims": [0, 1, 2]}]
    if obstacle or all_stuck:
        cons.append({"type": "sphere_obstacle", "agents": list(ROD_A),
                     "center": [-4.0, 0.0, 1.0], "radius": 0.6})
    if all_stuck:
        cons += [{"type": "sphere_obstacle", "agents": list(ROD_B),
                  "center": [4.0, 0.0, 1.0], "radius": 0.6},
                 {"type": "sphere_obstacle", "agents": [FREE],
                  "center": [0.0, 3.0, 1.0], "radius": 0.6}]
        agents[-1]["x0"][0] = agents[-1]["goal"][0] = 12.0
    return parse_scenario({"name": "components", "dt": 0.1, "horizon": 5, "agents": agents,
                           "constraints": cons, "solver": {"backend": "ipopt"}})


def _config(**kw):
    # every field the test relies on, set (main's safety defaults are changing)
    base = dict(backend="ipopt", fallback_backend="", tol=1e-9, max_iter=500,
                max_solve_time_s=0.0, certify=False, human_model="bounded",
                human_lookahead_s=0.0, keepout_margin_m=0.15, evasive_fallback=False,
                evasive_guess=False, warm_start=True, human_speed_tol_mps=0.1)
    base.update(kw)
    return PlannerConfig(**base)


def _poses(spec, t, at=None):
    """Drones at ``at`` (name -> position) or their starts; the person walking 1 m/s."""
    drones, humans = {}, {}
    for a in spec.drones:
        p = np.asarray((at or {}).get(a.name, a.x0[:3]), float)
        drones[a.name] = PoseSample(t, p, yaw_to_quaternion(0.0))
    for a in spec.people:
        th = a.x0[3]
        p = np.array([a.x0[0] + t * math.cos(th), a.x0[1] + t * math.sin(th), a.x0[2]])
        humans[a.name] = PoseSample(t, p, yaw_to_quaternion(th))
    return drones, humans


def _fly(planner, spec, cycles=3, groups=None):
    """Lockstep cycles; the drones are where the previous plan put them.

    ``groups``: a set collecting every component's agents (decompose only).
    """
    results, at = [], None
    for k in range(cycles):
        t = 0.1 * k
        # the estimator needs two poses for a heading: one pose before the first cycle
        if k == 0:
            planner.update(-0.1, *_poses(spec, -0.1))
            if groups is not None:
                groups.update(tuple(c["agents"]) for c in planner.status()["components"])
        results.append(planner.update(t, *_poses(spec, t, at)))
        if groups is not None:
            groups.update(tuple(c["agents"]) for c in planner.status()["components"])
        plan = planner.active_plan
        at = {d: plan.states[d][1][:3] for d in planner.drones}
    return results


def test_decomposed_plan_equals_joint_plan_and_reports_components():
    spec = _scene()
    joint = RecedingPlanner(spec, _config(decompose=False))
    split = RecedingPlanner(spec, _config(decompose=True))
    try:
        seen = set()
        for rj, rs in zip(_fly(joint, spec, cycles=6), _fly(split, spec, cycles=6, groups=seen)):
            assert rj.solved and rs.solved
            for n, X in rj.plan.states.items():
                assert np.max(np.abs(rs.plan.states[n] - X)) < 1e-5, n
                assert np.max(np.abs(rs.plan.inputs[n] - rj.plan.inputs[n])) < 1e-4, n
        st = split.status()
        assert st["decompose"] is True and "component_sizes" not in joint.status()
        groups = [set(c["agents"]) for c in st["components"]]
        assert {frozenset(g) for g in groups} == {frozenset(ROD_A), frozenset(ROD_B + (PERSON,)),
                                                  frozenset({FREE})}
        assert st["component_sizes"] == [len(c["agents"]) for c in st["components"]]
        assert st["pruned_rows"] > 0
        assert {str(n) for n in st["component_sizes"]} <= set(st["component_solve_time_s"])
        # pairs that cannot interact get no rows: no kept row spans two components
        comps = split.solver.components.primary
        # one OCP per group of agents, whatever rows the cycles pruned (and
        # those of the scenario's start, built before the first cycle)
        seen |= {c.agents for c in comps.model.graph(spec.x0).components}
        assert {key[0] for key in comps._cache} == seen
        assert len(seen) > len(st["components"])     # the groups changed meanwhile
        # groups of one shape (the two rod pairs) share one build
        shared = {id(view.ocp) for view in comps._cache.values()}
        assert comps.built == len(shared) == st["component_ocps_built"] < len(seen)
        assert comps._cache[(ROD_A, ())].ocp is comps._cache[(ROD_B, ())].ocp
        for ocp in comps._cache.values():
            members = set(ocp.game.names)
            assert all(set(c.agents) <= members for c in ocp.game.constraints)
    finally:
        joint.close()
        split.close()


def test_decomposed_plan_is_certified_in_flight():
    spec = _scene()
    planner = RecedingPlanner(spec, _config(decompose=True, certify=True))
    try:
        _fly(planner, spec, cycles=1)
        deadline = time.monotonic() + 120.0
        while planner.counters["plans_certified"] + planner.counters["plans_not_certified"] \
                == 0 and time.monotonic() < deadline:
            time.sleep(0.2)
            planner.collect_certificates()
        assert planner.counters["plans_certified"] == 1, planner.certificate
    finally:
        planner.close()


@pytest.mark.parametrize("evade", [False, True], ids=["stop", "evade"])
def test_failed_component_falls_back_alone(evade):
    spec = _scene(obstacle=True)
    planner = RecedingPlanner(spec, _config(decompose=True, evasive_fallback=evade))
    reference = RecedingPlanner(_scene(), _config(decompose=True))
    try:
        r, ref = _fly(planner, spec, cycles=1)[0], _fly(reference, _scene(), cycles=1)[0]
        assert r.solved and r.mode == "plan", r.reason
        st = planner.status()
        # every cycle (the warm-up pose cycle too): rod A alone fails
        assert st["partial_plans"] == st["component_fallbacks"] == st["solves"] == 2
        assert ("evade" if evade else "stop") in st["partial_plan"]
        failed = [c for c in st["components"] if c["status"] != "solved"]
        assert [set(c["agents"]) for c in failed] == [set(ROD_A)]
        # the other components fly exactly what they fly without the obstacle
        for n in ROD_B + (FREE, PERSON):
            assert np.max(np.abs(r.plan.states[n] - ref.plan.states[n])) < 1e-5, n
        # rod A moves rigidly: one displacement for both drones, length kept
        A, B = (r.plan.states[n][:, :3] for n in ROD_A)
        np.testing.assert_allclose(A - A[0], B - B[0], atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(A - B, axis=1), 0.5, atol=1e-9)
        moved = np.linalg.norm(A[-1] - A[0])
        assert (moved > 0.0) if evade else (moved == 0.0)
    finally:
        planner.close()
        reference.close()


def test_a_cycle_without_any_solved_drone_component_falls_back_as_a_whole():
    spec = _scene(all_stuck=True)
    planner = RecedingPlanner(spec, _config(decompose=True))
    try:
        planner.update(-0.1, *_poses(spec, -0.1))
        r = planner.update(0.0, *_poses(spec, 0.0))
        st = planner.status()
        # only the person's component solved: no partial plan, the usual fallback
        assert [c["agents"] for c in st["components"] if c["status"] == "solved"] == [[PERSON]]
        assert not r.solved and r.mode == "hover" and st["partial_plans"] == 0
    finally:
        planner.close()


class _Slow:
    """A component OCP whose every solve takes ``delay_s`` longer (a loaded machine)."""

    def __init__(self, ocp, delay_s):
        self.ocp, self.delay_s = ocp, delay_s

    def solve(self, *args, **kw):
        time.sleep(self.delay_s)
        return self.ocp.solve(*args, **kw)


def test_components_left_when_the_cycle_budget_is_spent_are_skipped_and_fall_back():
    spec = _scene()
    planner = RecedingPlanner(spec, _config(decompose=True, max_solve_time_s=0.25))
    reference = RecedingPlanner(spec, _config(decompose=True))
    try:
        comps = planner.solver.components.primary
        build = comps.component_ocp
        comps.component_ocp = lambda comp: _Slow(build(comp), 0.3)
        # the first cycle (a later one would put the groups this one skipped first)
        r, ref = planner.update(-0.1, *_poses(spec, -0.1)), \
            reference.update(-0.1, *_poses(spec, -0.1))
        st = planner.status()
        # the smallest component (the free drone) first; then the budget is spent
        assert [(c["agents"], c["status"]) for c in st["components"] if c["status"] != "skipped"] \
            == [([FREE], "solved")]
        assert r.solved and st["partial_plans"] >= 1
        # skipped components took no solve time: only the solved sizes are timed
        assert set(st["component_solve_time_s"]) == {"1"}
        assert np.max(np.abs(r.plan.states[FREE] - ref.plan.states[FREE])) < 1e-5
        for rod in (ROD_A, ROD_B):               # skipped: the rods stop, rigidly
            for n in rod:
                assert np.all(r.plan.states[n][:, :3] == r.plan.states[n][0, :3])
    finally:
        planner.close()
        reference.close()


def test_a_component_skipped_for_want_of_budget_goes_first_in_the_next_cycle():
    spec = _scene()
    planner = RecedingPlanner(spec, _config(decompose=True, max_solve_time_s=0.25))
    try:
        comps = planner.solver.components.primary
        build = comps.component_ocp
        comps.component_ocp = lambda comp: _Slow(build(comp), 0.3)
        solved = []
        for k in range(3):
            planner.update(0.1 * (k - 1), *_poses(spec, 0.1 * (k - 1)))
            st = planner.status()
            solved.append({tuple(c["agents"]) for c in st["components"]
                           if c["status"] != "skipped"})
        # one component per cycle fits the budget: the free drone (smallest),
        # then each group the previous cycle skipped, never the same one twice
        assert solved[0] == {(FREE,)}
        assert all(len(s) == 1 for s in solved)
        assert solved[1] != solved[0] and solved[2] != solved[1] and (FREE,) not in solved[1]
    finally:
        planner.close()



@pytest.mark.parametrize("every_guest", [True, False], ids=["every_person", "reach_only"])
def test_a_person_walking_into_reach_builds_no_new_component_ocp(every_guest, monkeypatch):
    """People as data (``exogenous``): a component's OCP holds rows against every
    person, not only those in reach this horizon, so one OCP per group of drones
    serves while a person walks into reach (each new set of people was a new
    build during the flight: ``reach_only``, the graph's sets), and the plan is
    still the joint plan."""
    from potgame_planner.receding.components import _AgentKeyedOCP
    if not every_guest:
        monkeypatch.setattr(_AgentKeyedOCP, "with_every_guest", lambda self, comp, pinned: comp)
    spec = _scene(person_y=-3.5)         # out of rod B's reach at first, in reach later
    joint = RecedingPlanner(spec, _config(decompose=False, human_model="exogenous"))
    split = RecedingPlanner(spec, _config(decompose=True, human_model="exogenous"))
    try:
        for rj, rs in zip(_fly(joint, spec, cycles=18), _fly(split, spec, cycles=18)):
            assert rj.solved and rs.solved
            for n, X in rj.plan.states.items():
                assert np.max(np.abs(rs.plan.states[n] - X)) < 1e-5, n
        keys = list(split.solver.components.primary._cache)
        rod_b = [fixed for agents, fixed in keys if agents == ROD_B]
        if every_guest:
            assert rod_b == [(PERSON,)]
            assert all(fixed == (PERSON,) for _, fixed in keys)
        else:                               # the person walked into reach: a second OCP
            assert sorted(rod_b) == [(), (PERSON,)]
    finally:
        joint.close()
        split.close()


def test_components_past_the_size_limit_are_solved_by_the_fallback_backend_alone():
    """``decompose_primary_max_agents: 2``: rod A and the free drone (1-2 drones)
    are solved by altro, rod B with its person (3 agents) by IPOPT alone, with
    the whole wall-time cap; the plan is still the joint one."""
    spec = _scene()
    cfg = dict(backend="altro", fallback_backend="ipopt", max_solve_time_s=5.0)
    joint = RecedingPlanner(spec, _config(decompose=False, **cfg))
    split = RecedingPlanner(spec, _config(decompose=True, decompose_primary_max_agents=2, **cfg))
    try:
        for rj, rs in zip(_fly(joint, spec, cycles=3), _fly(split, spec, cycles=3)):
            assert rj.solved and rs.solved
            for n, X in rj.plan.states.items():
                assert np.max(np.abs(rs.plan.states[n] - X)) < 1e-4, n
        comps = split.status()["components"]
        used = {tuple(c["agents"]): (c["backend"], c["attempts"]) for c in comps}
        assert used[ROD_B + (PERSON,)] == ("ipopt", 1)
        assert used[ROD_A][0] == used[(FREE,)][0] == "altro"
        large = split.solver.components.large
        assert large.settings.backend == "ipopt" and large.settings.max_wall_time_s == 5.0
        assert all(len(key[0]) > 2 for key in large._cache)
        assert all(len(key[0]) <= 2 for key in split.solver.components.primary._cache)
    finally:
        joint.close()
        split.close()


@pytest.mark.parametrize("fields", [dict(decompose=False, fallback_backend="ipopt"),
                                    dict(decompose=True, fallback_backend=""),
                                    dict(decompose=True, fallback_backend="altro")],
                         ids=["no_decompose", "no_fallback", "fallback_is_backend"])
def test_a_size_limit_without_a_second_backend_is_an_error_naming_it(fields):
    with pytest.raises(PlannerConfigError, match="^decompose_primary_max_agents: needs"):
        PlannerConfig(backend="altro", decompose_primary_max_agents=4, **fields).validate()
