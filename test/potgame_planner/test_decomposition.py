"""Exact decomposition: component-wise solves equal the joint solve.

Properties checked: on scenes whose groups cannot meet within the horizon
the decomposed solution equals the joint one (same backend, to solver
tolerance); groups that can meet stay one component; the pruned rows are
exactly those whose pairs cannot come within their distance (against a
brute-force closest approach); the merged solution certifies; bad input
raises one-line errors naming the field.
"""
import dataclasses

import casadi as ca
import numpy as np
import pytest

from potgame_planner import (Agent, CustomCost, CylinderClearance, Dynamics, FixedDistance, Game,
                             MaxSpeed, MinDistance, NotAPotentialGameError, PotentialOCP,
                             QuadraticCost, SolverSettings, human, integrator, pairwise_min_distance)
from potgame_planner.certificate import EquilibriumCertifier
from potgame_planner.decomposition import DecomposedOCP, _pruned_rows, solve_decomposed
from potgame_planner.decomposition_bench import separated_circles
from potgame_planner.reachability import (InteractionModel, input_norm_bound, interaction_graph,
                                          rate_bound)
from potgame_planner.receding import PlannerConfig, build_problem

T_SHORT = 20


def _same(joint, dec, names, atol):
    for n in names:
        np.testing.assert_allclose(dec.states[n], joint.states[n], atol=atol, err_msg=n)
        np.testing.assert_allclose(dec.inputs[n], joint.inputs[n], atol=10 * atol, err_msg=n)
        assert dec.costs[n] == pytest.approx(joint.costs[n], rel=1e-5, abs=1e-6), n
    assert dec.objective == pytest.approx(joint.objective, rel=1e-5)


@pytest.fixture(scope="module")
def two_circles():
    return separated_circles(2, 4, horizon=T_SHORT)


@pytest.mark.parametrize("backend, atol", [("ipopt", 1e-5), ("altro", 1e-4)])
def test_separated_unicycle_groups_solve_as_the_joint_ocp(two_circles, backend, atol):
    game, x0, goals = two_circles
    settings = SolverSettings(backend=backend)
    joint = PotentialOCP(game, settings).solve(x0, goals)
    dec_ocp = DecomposedOCP(game, settings)
    dec = dec_ocp.solve(x0, goals)
    graph = dec_ocp.last.graph
    assert [len(c.agents) for c in graph.components] == [4, 4]
    assert len(graph.pruned) == 16                      # every cross-group pair
    assert joint.status == dec.status == "solved", (joint.summary(), dec.summary())
    _same(joint, dec, game.names, atol)
    assert dec.max_violation <= settings.feasibility_tol
    # The groups really interact inside: some within-group distance is active.
    assert min(dec.min_distances.values()) == pytest.approx(0.3, abs=1e-3)
    assert list(dec.min_distances) == list(joint.min_distances)
    for label, d in joint.min_distances.items():
        assert dec.min_distances[label] == pytest.approx(d, abs=10 * atol), label
    np.testing.assert_allclose(dec.w, joint.w, atol=10 * atol)


def test_two_threads_give_the_sequential_solution(two_circles):
    game, x0, goals = two_circles
    seq = DecomposedOCP(game, workers=1).solve(x0, goals)
    par = DecomposedOCP(game, workers=2).solve(x0, goals)
    assert seq.status == par.status == "solved"
    for n in game.names:
        np.testing.assert_allclose(par.states[n], seq.states[n], atol=1e-9)


def test_component_ocps_are_built_once_per_structure(two_circles):
    game, x0, goals = two_circles
    dec = DecomposedOCP(game)
    first = dec.solve(x0, goals)
    ocps = list(dec.last.ocps)
    # the two circles have the same shape (weights, bounds, rows up to names):
    # one OCP built, used by both with their own names
    assert dec.built == 1 and len(ocps) == 2 and ocps[0].ocp is ocps[1].ocp
    assert [o.game.names for o in ocps] == [c.agents for c in dec.last.graph.components]
    again = dec.solve(x0, goals, warm_start=first)
    assert dec.built == 1 and all(a is b for a, b in zip(ocps, dec.last.ocps))
    assert again.status == "solved"
    # The groups moved next to each other: a new structure (one component), built once.
    shift = np.array([-8.0, 0, 0])
    near = {n: v + shift if n.startswith("g1") else v for n, v in x0.items()}
    near_goals = {n: v + shift if n.startswith("g1") else v for n, v in goals.items()}
    dec.solve(near, near_goals)
    assert dec.built == 2 and len(dec.last.graph.components) == 1


def test_groups_that_can_meet_are_one_component():
    game, x0, goals = separated_circles(2, 3, horizon=T_SHORT)
    reach = 2 * 3.0 * T_SHORT * 0.1                       # both at 3 m/s for 2 s
    # Nearest cross pair just inside the reach (+ distance): they could touch.
    gap = min(np.linalg.norm(x0[a][:2] - x0[b][:2]) for a in game.names if a.startswith("g0")
              for b in game.names if b.startswith("g1"))
    shift = gap - (reach + 0.3 - 0.05)
    moved = {n: v - np.array([shift, 0, 0]) if n.startswith("g1") else v for n, v in x0.items()}
    graph = interaction_graph(game, moved)
    assert len(graph.components) == 1
    kept_cross = [i for i, c in enumerate(game.constraints) if i not in graph.pruned
                  and c.a[:2] != c.b[:2]]
    assert kept_cross                                      # the near cross pair is kept
    # ... and 10 cm farther apart they separate.
    apart = {n: v + np.array([0.1, 0, 0]) if n.startswith("g1") else v for n, v in moved.items()}
    assert len(interaction_graph(game, apart).components) == 2


# ------------------------------------------------ pruning vs brute force
def _closest_approach_brute(game, x0, a, b, speed):
    """min over k = 1..T of |p_a,k - p_b,k| over all input sequences with
    |u| <= speed (a convex problem per k, solved by IPOPT)."""
    best = np.inf
    T, dt = game.horizon, game.dt
    for k in range(1, T + 1):
        opti = ca.Opti()
        ua, ub = opti.variable(2, k), opti.variable(2, k)
        pa = x0[a][:2] + dt * ca.sum2(ua)
        pb = x0[b][:2] + dt * ca.sum2(ub)
        for j in range(k):
            opti.subject_to(ca.sumsqr(ua[:, j]) <= speed ** 2)
            opti.subject_to(ca.sumsqr(ub[:, j]) <= speed ** 2)
        opti.minimize(ca.sumsqr(pa - pb))
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes",
                                                      "tol": 1e-10})
        sol = opti.solve()
        best = min(best, float(np.sqrt(max(sol.value(ca.sumsqr(pa - pb)), 0.0))))
    return best


def test_pruned_rows_are_exactly_the_pairs_that_cannot_meet():
    rng = np.random.default_rng(3)
    names = [f"p{i}" for i in range(7)]
    speed, dist, margin = 1.0, 0.5, 1e-3
    # Norm-bounded planar integrators: the reachable set after k steps is the
    # disc of radius k dt speed, so the bound is tight and "exactly" holds.
    agents = [Agent(n, integrator(2), QuadraticCost([1, 1], [1, 1], [10, 10]),
                    u_min=[-2, -2], u_max=[2, 2]) for n in names]
    cons = pairwise_min_distance(names, dist) + [MaxSpeed(n, speed, (0, 1)) for n in names]
    game = Game(agents, cons, dt=0.1, horizon=5)
    x0 = {n: rng.uniform(-2.0, 2.0, 2) for n in names}
    graph = interaction_graph(game, x0, margin_m=margin)
    pruned = set(graph.pruned)
    kinds = set()
    for i, c in enumerate(game.constraints):
        if not isinstance(c, MinDistance):
            assert i not in pruned                         # individual rows are never pruned
            continue
        brute = _closest_approach_brute(game, x0, c.a, c.b, speed)
        assert abs(brute - (dist + margin)) > 1e-4, "a pair on the boundary: pick another seed"
        assert (i in pruned) == (brute > dist + margin), (c.label(), brute)
        kinds.add(i in pruned)
    assert kinds == {True, False}                          # both cases occur


def test_pruned_pairs_never_meet_under_random_unicycle_like_motion():
    """Humans (forward-only, bounded turn rate): the bound is conservative;
    no sampled feasible motion brings a pruned pair within its distance."""
    rng = np.random.default_rng(5)
    names = [f"h{i}" for i in range(6)]
    agents = [Agent(n, human(), QuadraticCost([1, 1, 0, 0], [1, 1], [1, 1, 0, 0]),
                    u_min=[0.0, -2.0], u_max=[1.5, 2.0]) for n in names]
    game = Game(agents, pairwise_min_distance(names, 0.4), dt=0.1, horizon=10)
    x0 = {n: np.array([*rng.uniform(-3, 3, 2), 1.0, rng.uniform(-np.pi, np.pi)]) for n in names}
    graph = interaction_graph(game, x0)
    assert graph.pruned and len(graph.pruned) < len(game.constraints)
    step = human().discrete(game.dt)
    for _ in range(300):
        traj = {}
        for n in names:
            x, xs = x0[n], []
            toward = rng.random() < 0.5
            for _k in range(game.horizon):
                u = np.array([1.5 if toward else rng.uniform(0, 1.5), rng.uniform(-2, 2)])
                x = np.asarray(step(x, u)).reshape(-1)
                xs.append(x[:2])
            traj[n] = np.array(xs)
        for i in graph.pruned:
            c = game.constraints[i]
            assert np.min(np.linalg.norm(traj[c.a] - traj[c.b], axis=1)) > 0.4


def test_input_bounds_tighten_the_reach():
    names = ["a", "b"]
    agents = [Agent(n, integrator(2), QuadraticCost([1, 1], [1, 1], [1, 1]),
                    u_min=[-2, -2], u_max=[2, 2]) for n in names]
    game = Game(agents, pairwise_min_distance(names, 0.5), dt=0.1, horizon=10)
    x0 = {"a": np.zeros(2), "b": np.array([3.0, 0.0])}
    # 1 s at box norm 2 sqrt 2 each: 5.66 m > 3 - 0.5; at 0.5 sqrt 2 each: 1.41 m
    assert interaction_graph(game, x0).pruned == ()
    slow = (np.array([-0.5, -0.5]), np.array([0.5, 0.5]))
    assert interaction_graph(game, x0, input_bounds={"a": slow}).pruned == ()
    assert interaction_graph(game, x0, input_bounds={"a": slow, "b": slow}).pruned == (0,)


# ------------------------------------------------ drones with people
def _drones_and_people(offset):
    drone_q = QuadraticCost([1] * 6, [1] * 6, [100, 100, 100, 10, 10, 10])
    lim = dict(u_min=[-1.2] * 3 + [-1.0] * 3, u_max=[1.2] * 3 + [1.0] * 3)
    agents = [Agent("cf1", integrator(6), drone_q, **lim),
              Agent("cf2", integrator(6), drone_q, **lim)]
    person = QuadraticCost([0.1, 0.1, 0, 0], [1, 1], [1, 1, 0, 0])
    agents += [Agent(h, human(), person, u_min=[0.0, -2.0], u_max=[1.5, 2.0])
               for h in ("h1", "h2")]
    cons = [FixedDistance("cf1", "cf2", 0.5),
            MaxSpeed("cf1", 1.2), MaxSpeed("cf2", 1.2),
            MinDistance("h1", "h2", 0.3)]
    cons += [CylinderClearance(d, h, 0.63, 2.0) for d in ("cf1", "cf2") for h in ("h1", "h2")]
    game = Game(agents, cons, dt=0.1, horizon=5)
    x0 = {"cf1": np.array([-2.0, -0.25, 1, 0, 0, 0]), "cf2": np.array([-2.0, 0.25, 1, 0, 0, 0]),
          "h1": np.array([0.3 + offset, -2.2, 1.0, np.pi / 2]),
          "h2": np.array([-0.9 + offset, 2.4, 1.0, -np.pi / 2])}
    goals = {"cf1": np.array([2.0, -0.25, 1, 0, 0, 0]), "cf2": np.array([2.0, 0.25, 1, 0, 0, 0]),
             "h1": np.array([0.3 + offset, 2.5, 1.0, np.pi / 2]),
             "h2": np.array([-0.9 + offset, -2.5, 1.0, -np.pi / 2])}
    return game, x0, goals


def test_drones_with_people_far_away_decompose_and_certify():
    game, x0, goals = _drones_and_people(offset=6.0)
    settings = SolverSettings(backend="ipopt")
    dec_ocp = DecomposedOCP(game, settings)
    dec = dec_ocp.solve(x0, goals)
    comps = [c.agents for c in dec_ocp.last.graph.components]
    assert comps == [("cf1", "cf2"), ("h1",), ("h2",)]
    joint = PotentialOCP(game, settings).solve(x0, goals)
    assert joint.status == dec.status == "solved"
    _same(joint, dec, game.names, 1e-5)
    cert = EquilibriumCertifier(game, settings).certify(dec, x0, goals)
    assert cert.certified, cert.summary()
    # The joint Nash gap is the largest of the components' (best responses
    # of the sub-games see only their kept rows).
    comp_gaps = []
    for comp, ocp, sol in zip(dec_ocp.last.graph.components, dec_ocp.last.ocps,
                              dec_ocp.last.solutions):
        comp_gaps.append(EquilibriumCertifier(ocp.game, settings).certify(sol, x0, goals).nash_gap)
    assert cert.nash_gap == pytest.approx(max(comp_gaps), abs=1e-7)


def test_a_person_close_to_the_drones_joins_their_component():
    game, x0, goals = _drones_and_people(offset=0.0)
    x0 = dict(x0, h1=np.array([-1.5, -1.0, 1.0, np.pi / 2]))    # 0.9 m from cf1
    graph = interaction_graph(game, x0)
    assert [c.agents for c in graph.components] == [("cf1", "cf2", "h1"), ("h2",)]
    kept = {game.constraints[i].label() for i in graph.components[0].constraints}
    assert {c.label() for c in game.constraints if isinstance(c, CylinderClearance)
            and c.around == "h1"} <= kept


def test_swept_keepout_reaches_farther_than_the_cylinder(rod_two_humans):
    """The receding planner's LookaheadClearance: the sweep (4 s x 1.5 m/s)
    keeps a human 5 m away in the drones' component; without it they split."""
    spec = dataclasses.replace(rod_two_humans, agents=[
        dataclasses.replace(a, x0=[a.x0[0] + 5.0, *a.x0[1:]]) if a.name == "h1" else a
        for a in rod_two_humans.agents])
    x0 = {a.name: np.asarray(a.x0, float) for a in spec.agents}
    swept = build_problem(spec, PlannerConfig(human_lookahead_s=4.0)).game
    plain = build_problem(spec, PlannerConfig(human_lookahead_s=0.0)).game
    assert "h1" in interaction_graph(swept, x0).component_of("cf1").agents
    assert "h1" not in interaction_graph(plain, x0).component_of("cf1").agents


# ------------------------------------------------ conservative cases
def test_unknown_model_or_unbounded_input_interacts_with_its_partners():
    def fast_step(x, u, dt):
        return x + 2 * dt * u                  # called "integrator" but not the library's
    odd = Dynamics("integrator", 2, 2, (0, 1), None, ("x0", "x1"), ("dx0", "dx1"), fast_step)
    q = QuadraticCost([1, 1], [1, 1], [1, 1])
    agents = [Agent("a", odd, q, u_min=[-1, -1], u_max=[1, 1]),
              Agent("b", integrator(2), q, u_min=[-1, -1], u_max=[1, 1]),
              Agent("c", integrator(2), q),                    # no input bounds
              Agent("d", integrator(2), q, u_min=[-1, -1], u_max=[1, 1])]
    game = Game(agents, [MinDistance("a", "b", 0.5), MinDistance("c", "d", 0.5),
                         MinDistance("b", "d", 0.5)], dt=0.1, horizon=5)
    assert rate_bound(agents[0], game, (0, 1)) == np.inf
    assert rate_bound(agents[2], game, (0, 1)) == np.inf
    assert rate_bound(agents[1], game, (0, 1)) == pytest.approx(np.sqrt(2))
    far = {"a": np.array([0.0, 0]), "b": np.array([100.0, 0]), "c": np.array([0.0, 100]),
           "d": np.array([-100.0, 0])}
    graph = interaction_graph(game, far)
    assert graph.pruned == (2,)                              # only b-d can be ruled out
    assert [c.agents for c in graph.components] == [("a", "b"), ("c", "d")]


def test_max_speed_and_box_combine_into_the_smallest_bound():
    q = QuadraticCost([1] * 3, [1] * 3, [1] * 3)
    a = Agent("a", integrator(3), q, u_min=[-1, -1, -0.1], u_max=[1, 1, 0.1])
    cons = [MaxSpeed("a", 0.5, (0, 1))]
    assert input_norm_bound(a, cons, [0, 1]) == pytest.approx(0.5)
    assert input_norm_bound(a, cons, [0, 1, 2]) == pytest.approx(np.sqrt(0.25 + 0.01))
    assert input_norm_bound(a, [], [0, 1, 2]) == pytest.approx(np.sqrt(2.01))
    assert input_norm_bound(a, cons, [2]) == pytest.approx(0.1)


def test_equalities_are_never_pruned():
    game, x0, goals = _drones_and_people(offset=6.0)
    # An equality of a type that has a distance rule: always active too.
    game = Game(game.agents, game.constraints + (MinDistance("h1", "h2", 0.3, equality=True),),
                dt=game.dt, horizon=game.horizon)
    apart = dict(x0, cf2=np.array([50.0, 0, 1, 0, 0, 0]))     # rod drones far apart
    graph = interaction_graph(game, apart)
    assert 0 not in graph.pruned and len(game.constraints) - 1 not in graph.pruned
    assert [c.agents for c in graph.components] == [("cf1", "cf2"), ("h1", "h2")]


def test_a_cost_reading_another_goal_keeps_both_in_one_component():
    def chase(view):       # a's cost reads b's goal (a parameter, not b's variables)
        return ca.sumsqr(view.x_own - view.goal["b"]) + ca.sumsqr(view.u_own)
    q = QuadraticCost([1, 1], [1, 1], [10, 10])
    agents = [Agent("a", integrator(2), CustomCost(chase), u_min=[-1, -1], u_max=[1, 1]),
              Agent("b", integrator(2), q, u_min=[-1, -1], u_max=[1, 1])]
    game = Game(agents, [MinDistance("a", "b", 0.5)], dt=0.1, horizon=5)
    x0 = {"a": np.zeros(2), "b": np.array([100.0, 0])}
    goals = {"a": np.zeros(2), "b": np.array([100.0, 1.0])}
    dec = DecomposedOCP(game)
    sol = dec.solve(x0, goals)
    assert dec.last.graph.pruned == (0,)
    assert [c.agents for c in dec.last.graph.components] == [("a", "b")]
    joint = PotentialOCP(game).solve(x0, goals)
    assert sol.status == joint.status == "solved"
    _same(joint, sol, game.names, 1e-6)


# ------------------------------------------------ status and violations
def test_one_failed_component_fails_the_joint_solution():
    q = QuadraticCost([1] * 3, [1] * 3, [10] * 3)
    lim = dict(u_min=[-0.1] * 3, u_max=[0.1] * 3)
    agents = [Agent(n, integrator(3), q, **lim) for n in ("a", "b", "c")]
    # b and c: a 0.5 m rod that starts 2 m long; 0.1 m/s for 0.5 s cannot close it.
    game = Game(agents, [FixedDistance("b", "c", 0.5)], dt=0.1, horizon=5)
    x0 = {"a": np.zeros(3), "b": np.array([10.0, 0, 0]), "c": np.array([12.0, 0, 0])}
    goals = {n: v + 0.1 for n, v in x0.items()}
    dec = DecomposedOCP(game, SolverSettings(max_iter=50))
    sol = dec.solve(x0, goals)
    comp_status = [s.status for s in dec.last.solutions]
    assert comp_status[0] == "solved" and comp_status[1] != "solved"
    assert sol.status == comp_status[1]
    assert not sol.success


def test_pruned_row_violation_is_measured_on_the_trajectories():
    names = ["a", "b"]
    q = QuadraticCost([1, 1], [1, 1], [1, 1])
    agents = [Agent(n, integrator(2), q, u_min=[-1, -1], u_max=[1, 1]) for n in names]
    game = Game(agents, [MinDistance("a", "b", 0.5)], dt=0.1, horizon=2)
    apart = {"a": np.zeros((3, 2)), "b": np.tile([1.0, 0.0], (3, 1))}
    close = {"a": np.zeros((3, 2)), "b": np.array([[1.0, 0], [0.3, 0], [1.0, 0]])}
    inputs = {n: np.zeros((2, 2)) for n in names}
    assert _pruned_rows(game, [0], apart, inputs) == (0.0, {game.constraints[0].label(): 1.0})
    viol, dist = _pruned_rows(game, [0], close, inputs)
    assert viol == pytest.approx(0.2) and dist[game.constraints[0].label()] == pytest.approx(0.3)


# ------------------------------------------------ bad input
def test_bad_input_errors_name_the_field(two_circles):
    game, x0, goals = two_circles
    first = game.names[0]
    with pytest.raises(ValueError, match=r"^x0: missing initial state of agent 'g0u0'$"):
        interaction_graph(game, {n: v for n, v in x0.items() if n != first})
    with pytest.raises(ValueError, match=r"^x0\['g0u0'\] must be 3 finite numbers$"):
        interaction_graph(game, dict(x0, g0u0=np.array([0.0, np.nan, 0.0])))
    with pytest.raises(ValueError, match=r"^x0\['g0u0'\] must be 3"):
        interaction_graph(game, dict(x0, g0u0=np.zeros(2)))
    with pytest.raises(ValueError, match=r"^margin_m must be a non-negative"):
        interaction_graph(game, x0, margin_m=-1.0)
    with pytest.raises(ValueError, match=r"^input_bounds: 'nobody' is not an agent"):
        interaction_graph(game, x0, input_bounds={"nobody": (np.zeros(2), np.ones(2))})
    with pytest.raises(ValueError, match=r"^coupled_goals: 'nobody' is not an agent"):
        InteractionModel(game, [("g0u0", "nobody")])
    with pytest.raises(ValueError, match=r"^workers must be a positive integer, got 0$"):
        DecomposedOCP(game, workers=0)
    with pytest.raises(ValueError, match=r"^goals: missing goal of agent 'g0u0'$"):
        solve_decomposed(game, x0, {n: v for n, v in goals.items() if n != first})


def test_a_game_that_is_not_a_potential_game_is_refused():
    def nosy(view):
        return ca.sumsqr(view.u_own) + ca.sumsqr(view.x["b"])
    q = QuadraticCost([1, 1], [1, 1], [1, 1])
    agents = [Agent("a", integrator(2), CustomCost(nosy)), Agent("b", integrator(2), q)]
    with pytest.raises(NotAPotentialGameError, match="agent 'a'"):
        DecomposedOCP(Game(agents, [], dt=0.1, horizon=3))


def test_the_measurement_runs_and_agrees_with_the_joint_solve(capsys):
    from potgame_planner.decomposition_bench import main
    main(["--groups", "2", "--per-group", "3", "--horizon", "10", "--repeats", "1",
          "--backends", "ipopt"])
    lines = capsys.readouterr().out.splitlines()
    rows = [ln.split() for ln in lines if ln.startswith("ipopt")]
    assert len(rows) == 3 and all("solved" in r for r in rows), lines
    assert all(float(r[-1]) <= 1e-5 for r in rows)            # max |dx| vs joint (m)
    assert lines[0].startswith("2 groups x 3 unicycles, T = 10; before: load")
