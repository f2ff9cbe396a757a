"""Cold start (issue #10): with an empty code cache, planning does not wait for the compiler.

``altro_codegen: background`` (what the planner's worker process uses)
solves with IPOPT while the structure's altro library compiles in a child
process, then switches to the compiled code.  Properties checked: the first
solve's path is the no-compile one, a later one (after the build finished)
the compiled one, and plans from both paths satisfy the constraints.  No
timing is asserted; waits for the compiler are bounded only generously.
"""
import logging
import math
import time

import numpy as np
import pytest

from potgame_planner import Agent, Game, MinDistance, PotentialOCP, QuadraticCost, SolverSettings
from potgame_planner import integrator
from potgame_planner.altro import build, codegen
from potgame_planner.estimation import PoseSample
from potgame_planner.receding import PlannerConfig, RecedingPlanner
from potgame_planner.receding.worker import WorkerSolver

pytestmark = pytest.mark.skipif(codegen.find_compiler() is None,
                                reason="a cold start only differs with a C compiler")

#: Generous bound on one build of a small structure (s), for a loaded CI machine.
COMPILE_WAIT_S = 900.0


def _crossing():
    agents = [Agent(n, integrator(2), QuadraticCost([1, 1], [1, 1], [50, 50]),
                    u_min=[-2, -2], u_max=[2, 2]) for n in ("p", "q")]
    game = Game(agents, [MinDistance("p", "q", 0.5)], dt=0.1, horizon=10)
    return game, {"p": [0.0, -0.1], "q": [1.0, 0.1]}, {"p": [1.0, -0.1], "q": [0.0, 0.1]}


def _check_crossing(sol, path):
    assert sol.status == "solved", sol.summary()
    assert sol.altro_stats["path"] == path
    assert sol.max_violation <= 1e-5
    assert min(sol.min_distances.values()) >= 0.5 - 1e-4


def test_first_solve_uses_ipopt_while_compiling_then_the_compiled_code(tmp_path, caplog):
    game, x0, goals = _crossing()
    settings = SolverSettings(backend="altro", altro_codegen="background",
                              altro_cache_dir=str(tmp_path))
    with caplog.at_level(logging.INFO, logger="potgame.altro"):
        ocp = PotentialOCP(game, settings)
        altro = ocp.backend
        assert altro.path == "ipopt-while-compiling" and altro.compiling
        first = ocp.solve(x0, goals)
        _check_crossing(first, "ipopt-while-compiling")
        assert first.backend == "ipopt"
        assert altro.wait_for_compile(COMPILE_WAIT_S) == "altro-compiled"
        later = ocp.solve(x0, goals)
    _check_crossing(later, "altro-compiled")
    assert later.backend == "altro" and altro.codegen["compiled"] and not altro.codegen["cached"]
    # both paths solve the same OCP: the same optimum to solver tolerance
    assert later.objective == pytest.approx(first.objective, rel=1e-3)
    assert sum("switching from IPOPT to altro" in r.getMessage() for r in caplog.records) == 1
    # the next start of this structure loads the library without building anything
    again = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="background",
                                              altro_cache_dir=str(tmp_path)))
    assert again.backend.path == "altro-compiled" and again.backend.codegen["cached"]
    _check_crossing(again.solve(x0, goals), "altro-compiled")


def test_failed_background_build_keeps_planning_with_ipopt(tmp_path, monkeypatch, caplog):
    for name in ("CFLAGS", "PORTABLE_CFLAGS"):
        monkeypatch.setattr(codegen, name, ("-march=no-such-cpu", "-fPIC", "-shared"))
    game, x0, goals = _crossing()
    ocp = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="background",
                                            altro_cache_dir=str(tmp_path)))
    with caplog.at_level(logging.WARNING, logger="potgame.altro"):
        assert ocp.backend.wait_for_compile(COMPILE_WAIT_S) == "ipopt-compile-failed"
    assert "background compilation failed" in caplog.text
    assert "no-such-cpu" in ocp.backend.codegen["reason"]
    _check_crossing(ocp.solve(x0, goals), "ipopt-compile-failed")
    assert not list(tmp_path.glob("*.so"))


def test_blocking_mode_still_waits_and_builds_in_a_child(tmp_path, monkeypatch):
    game, x0, goals = _crossing()
    started = []
    real = build.BuildJob

    def spy(*a, **k):
        started.append(1)
        return real(*a, **k)
    monkeypatch.setattr(build, "BuildJob", spy)
    ocp = PotentialOCP(game, SolverSettings(backend="altro", altro_cache_dir=str(tmp_path)))
    assert started and ocp.backend.path == "altro-compiled" and not ocp.backend.compiling
    _check_crossing(ocp.solve(x0, goals), "altro-compiled")


# ------------------------------------------------- the planner's worker process
def _rod_one_human():
    """The rod scenario's two drones and one walker (a small structure: a short compile)."""
    from potgame_planner.scenario import parse_scenario
    drone = {"dynamics": "integrator", "dim": 6, "Q": [1] * 6, "R": [1] * 6,
             "Qf": [100, 100, 100, 10, 10, 10],
             "u_min": [-1.2, -1.2, -1.2, -1, -1, -1], "u_max": [1.2, 1.2, 1.2, 1, 1, 1]}
    return parse_scenario({
        "name": "rod_one_human", "dt": 0.1, "horizon": 5,
        "agents": [
            {"name": "cf1", **drone, "x0": [-2, -0.25, 1, 0, 0, 0], "goal": [2, -0.25, 1, 0, 0, 0]},
            {"name": "cf2", **drone, "x0": [-2, 0.25, 1, 0, 0, 0], "goal": [2, 0.25, 1, 0, 0, 0]},
            {"name": "h1", "dynamics": "human", "height": 1.0,
             "x0": [0.3, -2.2, 1.0, math.pi / 2], "goal": [0.3, 2.5, 1.0, math.pi / 2],
             "Q": [0.1, 0.1, 0, 0], "R": [1, 1], "Qf": [1, 1, 0, 0],
             "u_min": [0.0, -2.0], "u_max": [1.5, 2.0]}],
        "constraints": [
            {"type": "fixed_distance", "agents": ["cf1", "cf2"], "distance": 0.5,
             "dims": [0, 1, 2]},
            {"type": "cylinder_clearance", "agents": ["cf1", "cf2"], "around": ["h1"],
             "radius": 0.6, "height": 2.0},
            {"type": "max_speed", "agents": ["cf1", "cf2"], "speed": 1.2, "dims": [0, 1, 2]}],
        "solver": {"backend": "ipopt", "tol": 1e-6, "max_iter": 200,
                   "altro_penalty_init": 1000.0}}, "rod_one_human")


def _poses(spec, now):
    drones, people = {}, {}
    for a in spec.agents:
        x = np.asarray(a.x0, float)
        if a.dynamics == "human":
            q = [0.0, 0.0, math.sin(x[3] / 2), math.cos(x[3] / 2)]
            people[a.name] = PoseSample(now, x[:3], q)
        else:
            drones[a.name] = PoseSample(now, x[:3])
    return drones, people


def _check_plan(res, margin_m):
    """The adopted plan keeps the rod's 0.5 m and the walker's keep-out (+ margin)."""
    assert res.solved, res.reason
    X = res.plan.states
    for k in range(1, X["cf1"].shape[0]):
        assert abs(np.linalg.norm(X["cf1"][k, :3] - X["cf2"][k, :3]) - 0.5) <= 1e-4
        for d in ("cf1", "cf2"):
            assert np.linalg.norm(X[d][k, :2] - X["h1"][k, :2]) >= 0.6 + margin_m - 1e-4


def test_planner_worker_plans_before_the_compile_finishes(tmp_path, monkeypatch):
    monkeypatch.setenv("POTGAME_CACHE_DIR", str(tmp_path))     # empty: a cold start
    spec = _rod_one_human()
    # the fields this test relies on, set explicitly (not the node's changing defaults);
    # no wall-time cap: a loaded machine must not turn the first solve into a timeout
    cfg = PlannerConfig(backend="altro", fallback_backend="ipopt", max_solve_time_s=0.0,
                        certify=False, keepout_margin_m=0.15, human_lookahead_s=0.0,
                        warm_start=True).validate()
    planner = RecedingPlanner(spec, cfg, solver_factory=lambda: WorkerSolver(
        spec, cfg, timeout_s=120.0, start_timeout_s=COMPILE_WAIT_S))
    try:
        t0 = time.monotonic()
        now = lambda: time.monotonic() - t0        # noqa: E731  (the poses' clock)
        t = now()
        first = planner.update(t, *_poses(spec, t))
        assert planner.status()["backend_path"] == "ipopt-while-compiling"
        _check_plan(first, cfg.keepout_margin_m)
        paths = []
        while time.monotonic() - t0 < COMPILE_WAIT_S:
            t = now()
            res = planner.update(t, *_poses(spec, t))
            paths.append(planner.status()["backend_path"])
            if paths[-1] == "altro-compiled":
                break
            time.sleep(0.2)
        assert paths[-1] == "altro-compiled", f"never switched: {sorted(set(paths))}"
        assert set(paths) <= {"ipopt-while-compiling", "altro-compiled"}
        _check_plan(res, cfg.keepout_margin_m)
        assert list(tmp_path.glob("altro_*.so"))         # the library went into the cache
    finally:
        planner.close()


def test_two_builders_of_one_structure_take_turns(tmp_path):
    # e.g. a solver worker restarted while its predecessor's build still runs
    game, _, _ = _crossing()
    prob = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="off")).backend.prob
    stage = codegen.stage_functions(prob)
    candidates = [(codegen.PORTABLE_CFLAGS,
                   codegen.structure_key(stage, prob.T, codegen.PORTABLE_CFLAGS))]
    cc = codegen.find_compiler()
    jobs = [build.BuildJob(stage, prob.T, tmp_path, cc, candidates) for _ in range(2)]
    results = [j.wait(COMPILE_WAIT_S) for j in jobs]
    assert all(r["ok"] for r in results) and results[0]["path"] == results[1]["path"]
    # one of them compiled, the other found the library when its turn came
    assert sorted(r["compile_time_s"] == 0.0 for r in results) == [False, True]
    assert len(list(tmp_path.glob("altro_*.so"))) == 1


def test_no_second_ipopt_attempt_while_ipopt_stands_in(tmp_path):
    from potgame_planner.initial_guess import hold_guess
    from potgame_planner.receding import LocalSolver, PlanningProblem, SolveRequest
    game, x0, goals = _crossing()
    # one iteration: every attempt fails, so each one's fallback decision shows
    primary = SolverSettings(backend="altro", altro_codegen="background", max_iter=1,
                             altro_cache_dir=str(tmp_path))
    fallback = SolverSettings(backend="ipopt", max_iter=1)
    solver = LocalSolver(PlanningProblem((), (), None, game, primary, fallback),
                         PlannerConfig(certify=False).validate())
    x0 = {n: np.asarray(v, float) for n, v in x0.items()}
    goals = {n: np.asarray(v, float) for n, v in goals.items()}
    req = SolveRequest(x0, goals, hold_guess(game, x0))
    try:
        out = solver.solve(req)
        assert out.backend_path == "ipopt-while-compiling" and out.status != "solved"
        assert out.attempts == 1            # IPOPT again would be the same solve
        assert solver.ocp.backend.wait_for_compile(COMPILE_WAIT_S) == "altro-compiled"
        out = solver.solve(req)
        assert out.backend_path == "altro-compiled" and out.status != "solved"
        assert out.attempts == 2 and out.backend == "ipopt"      # altro failed: IPOPT tried
    finally:
        solver.close()
