"""The ALTRO backend: the same properties as the other backends, plus its own parts.

Every test checks properties of the returned trajectories (constraints,
dynamics, equilibrium certificate), never stored numbers.  Compiled
functions go to a per-session temporary cache, so each run exercises code
generation from scratch.  The two tests that need a C compiler (the
compiled path itself and its fallback to portable flags) are skipped
without one: gcc/cc is optional, the
virtual-machine fallback is what runs then, and it is tested here with the
option ``altro_codegen: off`` and with the compiler lookup patched away.
"""
import copy
import logging
from pathlib import Path

import numpy as np
import pytest

from potgame_planner import Agent, Game, MinDistance, PotentialOCP, QuadraticCost, SolverSettings
from potgame_planner import integrator
from potgame_planner.altro import AltroSolver, shift_solution
from potgame_planner.altro import build, codegen
from potgame_planner.certificate import EquilibriumCertifier
from potgame_planner.constraints import CylinderObstacle, FixedDistance
from potgame_planner.ocp import TrajectoryOCP
from potgame_planner.scenario import ScenarioError, parse_scenario

HAVE_CC = codegen.find_compiler() is not None
# gcc/cc is optional: without one the VM fallback runs, and it is tested here
needs_compiler = pytest.mark.skipif(
    not HAVE_CC, reason="the compiled path needs a C compiler ($CC, gcc or cc); the VM "
                        "fallback is tested without one")


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("altro_cache"))


def _altro(spec_settings, cache_dir, **extra):
    s = copy.deepcopy(spec_settings)
    s.backend = "altro"
    s.altro_cache_dir = cache_dir
    for k, v in extra.items():
        setattr(s, k, v)
    s.validate()
    return s


@pytest.fixture(scope="module")
def unicycles(four_unicycles, cache_dir):
    game = four_unicycles.game()
    ocp = PotentialOCP(game, _altro(four_unicycles.solver, cache_dir))
    sol = ocp.solve(four_unicycles.x0, four_unicycles.goals)
    return game, ocp, sol


def test_backend_is_dispatched(unicycles):
    game, ocp, sol = unicycles
    assert isinstance(ocp.backend, AltroSolver)
    assert sol.backend == "altro"


def test_four_unicycles_solved_with_constraints_held(unicycles, check_four_unicycles):
    game, ocp, sol = unicycles
    check_four_unicycles(game, sol)


def test_trajectories_follow_the_dynamics(unicycles, check_dynamics):
    game, ocp, sol = unicycles
    check_dynamics(game, sol, atol=1e-8)


def test_same_local_solution_quality_as_ipopt(unicycles, four_unicycles):
    """The potential at the ALTRO point is as low as IPOPT's (same local problem)."""
    game, ocp, sol = unicycles
    ref = PotentialOCP(game, four_unicycles.solver).solve(four_unicycles.x0, four_unicycles.goals)
    assert ref.status == "solved"
    assert sol.objective == pytest.approx(ref.objective, rel=1e-5)


def test_certificate_holds_with_independent_best_responses(unicycles, four_unicycles):
    """Best responses solved by IPOPT (an independent judge) cannot improve."""
    game, ocp, sol = unicycles
    judge = EquilibriumCertifier(game, SolverSettings(backend="ipopt"), tol=1e-4)
    cert = judge.certify(sol, four_unicycles.x0, four_unicycles.goals, ocp)
    assert cert.certified, cert.summary()
    assert cert.nash_gap <= 1e-4
    # The multipliers come back in the NLP layout: each agent's own KKT
    # residual is small (AL multipliers, so not at IPOPT's 1e-9 level).
    for n in game.names:
        assert cert.kkt_residual_per_agent[n] < 0.5


def test_best_response_problems_work_with_altro(unicycles, four_unicycles, cache_dir):
    """The certificate's per-agent OCPs (others fixed) also solve with ALTRO."""
    game, ocp, sol = unicycles
    name = "a2"
    others = [n for n in game.names if n != name]
    br = TrajectoryOCP(game, _altro(four_unicycles.solver, cache_dir, tol=1e-8), free=[name])
    r = br.solve(four_unicycles.x0, four_unicycles.goals,
                 initial=({name: sol.states[name]}, {name: sol.inputs[name]}),
                 fixed_states={n: sol.states[n] for n in others},
                 fixed_inputs={n: sol.inputs[n] for n in others})
    assert r.status == "solved", r.summary()
    for n in others:
        d = np.linalg.norm(r.states[name][1:, :2] - r.states[n][1:, :2], axis=1)
        assert d.min() >= 0.3 - 1e-4
    # At an equilibrium the agent cannot do better (up to solver accuracy).
    assert r.costs[name] >= sol.costs[name] * (1 - 1e-4)
    assert r.costs[name] == pytest.approx(sol.costs[name], rel=1e-4)


def test_warm_start_from_shifted_solution_converges_faster(unicycles, four_unicycles):
    game, ocp, sol = unicycles
    x1 = {n: sol.states[n][1] for n in game.names}          # after the first step
    cold = ocp.solve(x1, four_unicycles.goals)
    shifted = shift_solution(ocp, sol, 1)
    assert np.allclose(shifted.altro_warm.Lam[:, :-1], sol.altro_warm.Lam[:, 1:])
    warm = ocp.solve(x1, four_unicycles.goals, warm_start=shifted)
    assert cold.status == "solved" and warm.status == "solved"
    assert warm.iterations < cold.iterations
    assert warm.objective == pytest.approx(cold.objective, rel=1e-4)
    for n in game.names:
        assert np.allclose(warm.states[n][0], x1[n])


def test_warm_start_at_the_solution_reuses_its_duals(unicycles, four_unicycles):
    game, ocp, sol = unicycles
    again = ocp.solve(four_unicycles.x0, four_unicycles.goals, warm_start=sol)
    assert again.status == "solved"
    assert again.iterations < sol.iterations
    assert again.altro_stats["outer_iterations"] == 1       # multipliers already right
    # Same local solution; re-solving can only polish it further.
    assert again.objective == pytest.approx(sol.objective, rel=1e-4)
    assert again.objective <= sol.objective * (1 + 1e-9)


def test_warm_start_from_another_backend_uses_its_multipliers(unicycles, four_unicycles):
    game, ocp, sol = unicycles
    ref = PotentialOCP(game, four_unicycles.solver).solve(four_unicycles.x0, four_unicycles.goals)
    warm = ocp.solve(four_unicycles.x0, four_unicycles.goals, warm_start=ref)
    assert warm.status == "solved"
    assert warm.iterations < sol.iterations


def test_rod_scenario_keeps_rod_length_and_clearance(rod_two_humans, cache_dir, check_rod):
    game = rod_two_humans.game()
    ocp = PotentialOCP(game, _altro(rod_two_humans.solver, cache_dir))
    sol = ocp.solve(rod_two_humans.x0, rod_two_humans.goals)
    check_rod(game, sol)
    for c in game.constraints:
        if isinstance(c, FixedDistance):
            assert sol.min_distances[c.label()] == pytest.approx(0.5, abs=1e-4)
    for h in ("h1", "h2"):
        lo, hi = game.agent(h).input_bounds()
        assert np.all(sol.inputs[h] >= lo - 1e-6) and np.all(sol.inputs[h] <= hi + 1e-6)


def test_per_solve_input_bounds_are_held(rod_two_humans, cache_dir):
    game = rod_two_humans.game()
    ocp = PotentialOCP(game, _altro(rod_two_humans.solver, cache_dir))
    box = {"h1": (np.array([0.4, -0.1]), np.array([0.6, 0.1]))}
    sol = ocp.solve(rod_two_humans.x0, rod_two_humans.goals, input_bounds=box)
    assert sol.status == "solved", sol.summary()
    assert np.all(sol.inputs["h1"] >= box["h1"][0] - 1e-6)
    assert np.all(sol.inputs["h1"] <= box["h1"][1] + 1e-6)


def test_input_bound_on_an_unbounded_input_is_a_clear_error(cache_dir):
    agents = [Agent(n, integrator(2), QuadraticCost([1, 1], [1, 1], [10, 10])) for n in "pq"]
    game = Game(agents, [MinDistance("p", "q", 0.3)], dt=0.1, horizon=5)
    ocp = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="off"))
    x0 = {"p": [0, 0], "q": [1, 1]}
    with pytest.raises(ValueError, match="input_bounds"):
        ocp.solve(x0, x0, input_bounds={"p": ([-1, -1], [1, 1])})


def test_state_bounds_and_static_obstacle_are_held():
    """State boxes (steps 1..T) and a static obstacle, both active at the solution."""
    agents = [Agent("p", integrator(2), QuadraticCost([1, 1], [0.1, 0.1], [50, 50]),
                    u_min=[-2, -2], u_max=[2, 2], x_min=[-5, -0.2], x_max=[5, 0.2])]
    game = Game(agents, [CylinderObstacle("p", (0.3, -0.2), 0.3)], dt=0.1, horizon=15)
    ocp = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="off"))
    sol = ocp.solve({"p": [0.0, -0.15]}, {"p": [1.0, 0.5]})    # goal outside the y box
    assert sol.status == "solved", sol.summary()
    X = sol.states["p"]
    assert np.all(np.abs(X[1:, 1]) <= 0.2 + 1e-6)
    assert np.max(X[1:, 1]) == pytest.approx(0.2, abs=1e-4)     # the box is active
    d = np.linalg.norm(X[1:] - np.array([0.3, -0.2]), axis=1)
    assert d.min() >= 0.3 - 1e-4 and d.min() == pytest.approx(0.3, abs=1e-3)


def test_infeasible_problem_is_reported_not_solved():
    agents = [Agent(n, integrator(2), QuadraticCost([1, 1], [1, 1], [1, 1]),
                    u_min=[-0.1, -0.1], u_max=[0.1, 0.1]) for n in ("p", "q")]
    game = Game(agents, [FixedDistance("p", "q", 1.0, (0, 1))], dt=0.1, horizon=3)
    sol = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="off",
                                            max_iter=100)).solve(
        {"p": [0, 0], "q": [3, 0]}, {"p": [0, 0], "q": [3, 0]})
    assert not sol.success
    assert sol.max_violation > 0.1


@pytest.mark.parametrize("field, value", [
    ("altro_penalty_init", 0.0), ("altro_penalty_scaling", 1.0), ("altro_penalty_max", 1e-3),
    ("altro_max_outer", 0), ("altro_constraint_tol", -1e-3), ("altro_inner_tol", 0.0),
    ("altro_codegen", "sometimes"), ("altro_cache_dir", 3), ("altro_riccati", "fast")])
def test_bad_altro_options_rejected(field, value):
    with pytest.raises(ValueError, match=field):
        SolverSettings(backend="altro", **{field: value})


def test_scenario_selects_altro_and_rejects_bad_options():
    base = {"name": "t", "dt": 0.1, "horizon": 5,
            "agents": [{"name": "a", "dynamics": "unicycle", "x0": [0, 0, 0], "goal": [1, 0, 0]}],
            "solver": {"backend": "altro", "altro_codegen": "off", "altro_max_outer": 5}}
    spec = parse_scenario(base)
    assert spec.solver.backend == "altro" and spec.solver.altro_max_outer == 5
    bad = copy.deepcopy(base)
    bad["solver"]["altro_codegen"] = "yes"
    with pytest.raises(ScenarioError, match="altro_codegen"):
        parse_scenario(bad)


def _crossing(T=10):
    agents = [Agent(n, integrator(2), QuadraticCost([1, 1], [1, 1], [50, 50]),
                    u_min=[-2, -2], u_max=[2, 2]) for n in ("p", "q")]
    game = Game(agents, [MinDistance("p", "q", 0.5)], dt=0.1, horizon=T)
    return game, {"p": [0.0, -0.1], "q": [1.0, 0.1]}, {"p": [1.0, -0.1], "q": [0.0, 0.1]}


def test_vm_fallback_when_switched_off():
    game, x0, goals = _crossing()
    ocp = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="off"))
    assert ocp.backend.codegen["compiled"] is False
    sol = ocp.solve(x0, goals)
    assert sol.status == "solved"
    assert min(sol.min_distances.values()) >= 0.5 - 1e-4


def test_vm_fallback_without_compiler_logs_once(monkeypatch, caplog, tmp_path):
    monkeypatch.setattr(codegen, "find_compiler", lambda: None)
    monkeypatch.setitem(codegen._warned, "no_compiler", False)
    game, x0, goals = _crossing()
    settings = SolverSettings(backend="altro", altro_cache_dir=str(tmp_path))
    with caplog.at_level(logging.WARNING, logger="potgame.altro"):
        a = PotentialOCP(game, settings)
        b = PotentialOCP(game, settings)
    assert not a.backend.codegen["compiled"] and "compiler" in a.backend.codegen["reason"]
    assert sum("no C compiler" in r.getMessage() for r in caplog.records) == 1
    assert not list(tmp_path.iterdir())                     # nothing compiled
    assert b.solve(x0, goals).status == "solved"


@needs_compiler
def test_compiled_path_caches_and_matches_vm(tmp_path):
    game, x0, goals = _crossing()
    settings = SolverSettings(backend="altro", altro_cache_dir=str(tmp_path))
    first = PotentialOCP(game, settings)
    info = first.backend.codegen
    assert info["compiled"] and not info["cached"] and Path(info["path"]).exists()
    second = PotentialOCP(game, settings)                 # same structure: loaded, not built
    assert second.backend.codegen["cached"] and second.backend.codegen["path"] == info["path"]
    vm = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="off"))
    s1, s2, s3 = (o.solve(x0, goals) for o in (first, second, vm))
    assert s1.status == s2.status == s3.status == "solved"
    assert np.allclose(s1.w, s2.w) and np.allclose(s1.w, s3.w, atol=1e-7)
    # A different structure gets a different library.
    other, _, _ = _crossing(T=12)
    third = PotentialOCP(other, settings)
    assert third.backend.codegen["path"] != info["path"]


@needs_compiler
def test_rejected_native_flags_fall_back_to_portable_ones(tmp_path, monkeypatch):
    monkeypatch.setattr(codegen, "CFLAGS", ("-march=no-such-cpu", "-fPIC", "-shared"))
    game, x0, goals = _crossing()
    ocp = PotentialOCP(game, SolverSettings(backend="altro", altro_cache_dir=str(tmp_path)))
    info = ocp.backend.codegen
    assert info["compiled"] and info["flags"] == " ".join(codegen.PORTABLE_CFLAGS)
    assert ocp.solve(x0, goals).status == "solved"
    # the next start loads the portable library without trying the native flags again
    monkeypatch.setattr(build, "BuildJob", lambda *a, **k: pytest.fail("rebuilt"))
    again = PotentialOCP(game, SolverSettings(backend="altro", altro_cache_dir=str(tmp_path)))
    assert again.backend.codegen["cached"] and again.backend.codegen["path"] == info["path"]


def test_native_libraries_are_keyed_by_the_host_cpu(monkeypatch):
    game, _, _ = _crossing()
    prob = AltroSolver(PotentialOCP(game, SolverSettings(backend="altro",
                                                         altro_codegen="off"))).prob
    stage = codegen.stage_functions(prob)
    here = codegen.structure_key(stage, prob.T, codegen.CFLAGS)
    portable = codegen.structure_key(stage, prob.T, codegen.PORTABLE_CFLAGS)
    monkeypatch.setattr(codegen, "host_cpu", lambda: "another CPU | flags: sse2")
    assert codegen.structure_key(stage, prob.T, codegen.CFLAGS) != here   # a library per CPU
    assert codegen.structure_key(stage, prob.T, codegen.PORTABLE_CFLAGS) == portable
    assert here != portable


def test_unusable_cache_dir_falls_back_to_vm(tmp_path, caplog):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    game, x0, goals = _crossing()
    with caplog.at_level(logging.WARNING, logger="potgame.altro"):
        ocp = PotentialOCP(game, SolverSettings(backend="altro",
                                                altro_cache_dir=str(blocker / "cache")))
    if HAVE_CC:
        assert not ocp.backend.codegen["compiled"]
        assert "virtual machine" in caplog.text
    assert ocp.solve(x0, goals).status == "solved"
