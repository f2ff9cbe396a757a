"""The potential OCP: constraints hold at the solution, for both backends."""
import copy

import numpy as np
import pytest

from potgame_planner import (Agent, FixedDistance, Game, MinDistance, PotentialOCP, QuadraticCost,
                             SolverSettings, integrator)

BACKENDS = ["ipopt", "fatrop"]


def _settings(spec, backend):
    s = copy.deepcopy(spec.solver)
    s.backend = backend
    return s


@pytest.fixture(scope="module", params=BACKENDS)
def unicycle_solution(request, four_unicycles):
    game = four_unicycles.game()
    ocp = PotentialOCP(game, _settings(four_unicycles, request.param))
    return game, ocp, ocp.solve(four_unicycles.x0, four_unicycles.goals)


def test_four_unicycles_solved_with_constraints_held(unicycle_solution, check_four_unicycles):
    game, ocp, sol = unicycle_solution
    check_four_unicycles(game, sol)


def test_trajectories_follow_the_dynamics(unicycle_solution, check_dynamics):
    game, ocp, sol = unicycle_solution
    check_dynamics(game, sol, atol=1e-6)


def test_warm_start_from_previous_solution_converges_faster(unicycle_solution, four_unicycles):
    game, ocp, sol = unicycle_solution
    again = ocp.solve(four_unicycles.x0, four_unicycles.goals, warm_start=sol)
    assert again.status == "solved"
    assert again.iterations < sol.iterations
    assert again.objective == pytest.approx(sol.objective, rel=1e-5)


def test_build_once_solve_many_with_new_initial_states(unicycle_solution, four_unicycles):
    game, ocp, sol = unicycle_solution
    x0 = {n: v + np.array([0.1, -0.1, 0.0]) for n, v in four_unicycles.x0.items()}
    other = ocp.solve(x0, four_unicycles.goals)
    assert other.status == "solved"
    for n in game.names:
        assert np.allclose(other.states[n][0], x0[n])


@pytest.mark.parametrize("backend", BACKENDS)
def test_rod_scenario_keeps_rod_length_and_clearance(rod_two_humans, backend, check_rod):
    game = rod_two_humans.game()
    sol = PotentialOCP(game, _settings(rod_two_humans, backend)).solve(rod_two_humans.x0,
                                                                       rod_two_humans.goals)
    check_rod(game, sol)


def _crossing_game(T=8):
    """Two planar integrators that would collide head-on without the constraint."""
    agents = [Agent(n, integrator(2), QuadraticCost([1, 1], [1, 1], [50, 50]),
                    u_min=[-2, -2], u_max=[2, 2]) for n in ("p", "q")]
    return Game(agents, [MinDistance("p", "q", 0.5)], dt=0.1, horizon=T)


def test_fatrop_stage_structure_and_ipopt_agree():
    game = _crossing_game()
    # Offsets make the passing side unambiguous, so both backends find the
    # same local solution.
    x0 = {"p": [0.0, -0.1], "q": [1.0, 0.1]}
    goals = {"p": [1.0, -0.1], "q": [0.0, 0.1]}
    fatrop = PotentialOCP(game, SolverSettings(backend="fatrop"))
    sols = {"fatrop": fatrop.solve(x0, goals),
            "ipopt": PotentialOCP(game, SolverSettings(backend="ipopt")).solve(x0, goals)}
    assert all(sol.status == "solved" for sol in sols.values())
    stats = fatrop.backend.stats()
    T, n, m = game.horizon, game.state_dim, game.input_dim
    # FATROP must see the OCP stage by stage: N stages, n states, m inputs.
    assert stats["N"] == T
    assert list(stats["nx"]) == [n] * (T + 1)
    assert list(stats["nu"]) == [m] * T + [0]
    # the same local solution: objective, trajectories and multipliers
    a, b = sols["fatrop"], sols["ipopt"]
    assert a.objective == pytest.approx(b.objective, rel=1e-6)
    for name in game.names:
        assert np.allclose(a.states[name], b.states[name], atol=1e-4)
        assert np.allclose(a.inputs[name], b.inputs[name], atol=1e-3)
    assert all(a.costs[k] == pytest.approx(b.costs[k], rel=1e-5) for k in game.names)


def test_stage_wise_variable_order():
    game = _crossing_game(T=3)
    ocp = PotentialOCP(game)
    states = {n: np.full((4, 2), 10.0 * i + 1) for i, n in enumerate(game.names)}
    inputs = {n: np.full((3, 2), 10.0 * i + 2) for i, n in enumerate(game.names)}
    w = ocp.pack(states, inputs)
    # w = [X0(p,q), U0(p,q), X1, U1, ...]
    assert list(w[:8]) == [1, 1, 11, 11, 2, 2, 12, 12]
    back_x, back_u = ocp.unpack(w)
    assert np.array_equal(back_x["q"], states["q"]) and np.array_equal(back_u["p"], inputs["p"])


def test_infeasible_problem_is_reported_not_solved():
    agents = [Agent(n, integrator(2), QuadraticCost([1, 1], [1, 1], [1, 1]),
                    u_min=[-0.1, -0.1], u_max=[0.1, 0.1]) for n in ("p", "q")]
    # A 1 m rod between agents that start 3 m apart and can move 1 cm per step.
    game = Game(agents, [FixedDistance("p", "q", 1.0, (0, 1))], dt=0.1, horizon=3)
    sol = PotentialOCP(game, SolverSettings(max_iter=100)).solve(
        {"p": [0, 0], "q": [3, 0]}, {"p": [0, 0], "q": [3, 0]})
    assert sol.status != "solved"
    assert not sol.success
    assert sol.max_violation > 0.1


@pytest.mark.parametrize("field, value", [("backend", "altro9"), ("tol", -1.0),
                                          ("max_iter", 0), ("feasibility_tol", 0.0),
                                          ("tol", float("inf")), ("feasibility_tol", float("inf")),
                                          ("max_wall_time_s", float("nan")),
                                          ("max_wall_time_s", True), ("max_wall_time_s", -1.0),
                                          ("print_level", True), ("init_bow", True),
                                          ("warm_start_duals", "no")])
def test_bad_solver_settings_rejected(field, value):
    with pytest.raises(ValueError, match=field):
        SolverSettings(**{field: value})


def test_missing_initial_state_is_a_clear_error(four_unicycles):
    ocp = PotentialOCP(four_unicycles.game())
    x0 = dict(four_unicycles.x0)
    del x0["a2"]
    with pytest.raises(ValueError, match="a2"):
        ocp.solve(x0, four_unicycles.goals)


def test_static_obstacles_from_a_scenario_are_avoided():
    from potgame_planner.scenario import parse_scenario
    spec = parse_scenario({
        "name": "obstacles", "dt": 0.1, "horizon": 30,
        "agents": [{"name": "d", "dynamics": "integrator", "dim": 3, "x0": [0, 0.05, 1],
                    "goal": [2, 0, 1], "u_min": [-2, -2, -2], "u_max": [2, 2, 2]},
                   {"name": "w", "dynamics": "unicycle", "x0": [0, 2.05, 0],
                    "goal": [2, 2, 0], "u_min": [-2, -2], "u_max": [2, 2]}],
        "constraints": [
            {"type": "sphere_obstacle", "agents": ["d"], "center": [1, 0, 1], "radius": 0.4},
            {"type": "cylinder_obstacle", "agents": ["w"], "center": [1, 2], "radius": 0.3,
             "height": 1.5}]})
    game = spec.game()
    sol = PotentialOCP(game).solve(spec.x0, spec.goals)
    assert sol.status == "solved"
    d = np.linalg.norm(sol.states["d"][1:] - [1, 0, 1], axis=1)
    w = np.linalg.norm(sol.states["w"][1:, :2] - [1, 2], axis=1)
    assert d.min() >= 0.4 - 1e-4 and w.min() >= 0.3 - 1e-4
    # Both obstacles are in the way: the agents really went around them.
    assert d.min() < 0.41 and w.min() < 0.31
    assert np.linalg.norm(sol.states["d"][-1] - [2, 0, 1]) < 0.1


@pytest.mark.parametrize("backend", ["ipopt", "altro"])
def test_wall_time_cap_reaches_the_backend(four_unicycles, backend, tmp_path):
    s = _settings(four_unicycles, backend)
    s.max_wall_time_s, s.altro_cache_dir = 1e-6, str(tmp_path)
    sol = PotentialOCP(four_unicycles.game(), s).solve(four_unicycles.x0, four_unicycles.goals)
    assert sol.status == "timeout", sol.solver_status


def test_fatrop_refuses_a_wall_time_cap_it_cannot_enforce():
    with pytest.raises(ValueError, match=r"^solver\.max_wall_time_s .*fatrop backend cannot "
                                         r"enforce a wall-time cap"):
        SolverSettings(backend="fatrop", max_wall_time_s=0.1)
    assert SolverSettings(backend="fatrop", max_wall_time_s=0.0).backend == "fatrop"


def test_renamed_max_cpu_time_is_a_one_line_error(four_unicycles):
    import yaml

    from potgame_planner.scenario import ScenarioError, parse_scenario
    data = yaml.safe_load(open(four_unicycles.source))
    data["solver"] = {"max_cpu_time": 0.5}
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    assert "max_cpu_time was renamed to solver.max_wall_time_s" in str(err.value)
    assert "\n" not in str(err.value)


def test_a_registered_backend_plugs_in_without_changes(four_unicycles):
    """A new solver: registered by name, validated, solved through the common path."""
    from potgame_planner.backends import (BackendSpec, IpoptBackend, backend_names, register,
                                          unregister)

    class Echo(IpoptBackend):              # IPOPT under another name and status word
        def status_of(self, stats):
            word, raw = super().status_of(stats)
            return word, f"echo {raw}"

    register(BackendSpec("echo", Echo, enforces_wall_time=True))
    try:
        assert "echo" in backend_names()
        game = four_unicycles.game()
        sol = PotentialOCP(game, SolverSettings(backend="echo")).solve(four_unicycles.x0,
                                                                      four_unicycles.goals)
        assert sol.backend == "echo" and sol.solver_status == "echo Solve_Succeeded"
        assert sol.success and sol.max_violation <= 1e-5
    finally:
        unregister("echo")
    with pytest.raises(ValueError, match="solver.backend must be one of"):
        SolverSettings(backend="echo")
