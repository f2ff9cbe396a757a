"""What CasADi does with the GIL during a solve, and the worker-process solver.

The numbers behind planner_node's design (see its module docstring): a
Python thread keeps running while IPOPT solves in another thread (the GIL is
released), but the solve slows down when that other thread is busy with
Python (CasADi re-acquires the GIL during the solve).  The measured times are
attached to the test report (``record_property``); the assertions check only
what must hold on any machine.
"""
import sys
import threading
import time

import numpy as np
import pytest

from potgame_planner.initial_guess import hold_guess
from potgame_planner.receding import (LocalSolver, PlannerConfig, SolveRequest, build_problem)
from potgame_planner.receding.worker import WorkerSolver


def _request(problem, spec):
    x0 = {a.name: np.asarray(a.x0, float) for a in problem.spec.agents}
    goals = {a.name: np.asarray(a.goal, float) for a in problem.spec.agents}
    return SolveRequest(x0, goals, hold_guess(problem.game, x0), None)


@pytest.fixture(scope="module")
def long_solver(rod_two_humans):
    """A deliberately long solve: the scenario's game over 200 steps, fixed iteration count."""
    import dataclasses
    spec = dataclasses.replace(rod_two_humans, horizon=200)
    cfg = PlannerConfig(max_solve_time_s=0.0, max_iter=60, human_lookahead_s=0.0,
                        human_model="game")
    problem = build_problem(spec, cfg)
    return LocalSolver(problem, cfg), _request(problem, spec)


def _timed(solver, req):
    out = solver.solve(req)
    return out, out.solve_time_s / max(out.iterations, 1)


def test_gil_released_during_solve_but_reacquired(long_solver, record_property):
    solver, req = long_solver
    ref, per_iter_alone = _timed(solver, req)
    assert ref.iterations > 10

    # 1. A sleeping ticker thread keeps ticking while IPOPT runs in another thread.
    done = threading.Event()
    result = {}

    def solve():
        result["out"] = solver.solve(req)
        done.set()

    ticks, gaps = 0, []
    th = threading.Thread(target=solve)
    th.start()
    last = time.perf_counter()
    while not done.is_set():
        time.sleep(0.001)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
        ticks += 1
    th.join()
    duration = sum(gaps)
    record_property("ticker_rate_hz_during_solve", round(ticks / duration, 1))
    record_property("ticker_max_gap_s", round(max(gaps), 4))
    assert result["out"].iterations == ref.iterations
    # held for the whole solve, the ticker would have stalled for its full length
    assert max(gaps) < 0.5 * duration and ticks > 0.2 * duration / 0.002

    # 2. CasADi re-acquires the GIL during the solve: with a busy Python thread in
    # the same process, each re-acquisition waits until that thread yields, at
    # most the interpreter's switch interval.  The same busy thread with a long
    # and a short interval competes alike for the CPU; only the GIL waits differ.
    stop = threading.Event()

    def busy():
        x = 0
        while not stop.is_set():
            x += 1

    interval = sys.getswitchinterval()
    per_iter_busy = {}
    b = threading.Thread(target=busy)
    b.start()
    try:
        for switch_s in (0.001, 0.05):
            sys.setswitchinterval(switch_s)
            out, per_iter_busy[switch_s] = _timed(solver, req)
            assert out.iterations == ref.iterations
    finally:
        sys.setswitchinterval(interval)
        stop.set()
        b.join()
    record_property("ms_per_iteration_alone", round(1e3 * per_iter_alone, 3))
    for switch_s, v in per_iter_busy.items():
        record_property(f"ms_per_iteration_busy_thread_switch_{1e3 * switch_s:g}ms",
                        round(1e3 * v, 3))
    print(f"\nIPOPT ms/iteration: alone {1e3 * per_iter_alone:.2f}, with a busy Python thread "
          f"{1e3 * per_iter_busy[0.001]:.2f} (switch interval 1 ms) / "
          f"{1e3 * per_iter_busy[0.05]:.2f} (50 ms); ticker {ticks / duration:.0f} Hz, "
          f"max gap {1e3 * max(gaps):.1f} ms")
    assert per_iter_busy[0.05] > 2.0 * per_iter_busy[0.001]


def test_worker_solver_matches_local_and_restarts(rod_two_humans):
    cfg = PlannerConfig()
    problem = build_problem(rod_two_humans, cfg)
    local = LocalSolver(problem, cfg)
    req = _request(problem, rod_two_humans)
    ref = local.solve(req)
    assert ref.status == "solved"
    worker = WorkerSolver(rod_two_humans, cfg, timeout_s=10.0)
    try:
        out = worker.solve(req)
        assert out.status == "solved" and out.iterations == ref.iterations
        for name in ref.states:
            assert np.allclose(out.states[name], ref.states[name], atol=1e-9)
        # the child dies: reported as a failure, restarted, solving again
        old = worker.pid
        worker._proc.kill()
        worker._proc.join(5.0)
        died = worker.solve(req)
        assert died.status == "worker_died" and died.states is None
        assert worker.pid != old and worker.restarts == 1
        assert worker.solve(req).status == "solved"
    finally:
        worker.close()
    assert worker.pid is None


def test_worker_reports_build_errors(rod_two_humans):
    import dataclasses
    bad = dataclasses.replace(rod_two_humans, agents=[])     # no drones: the child fails
    with pytest.raises(RuntimeError, match="no drone"):
        WorkerSolver(bad, PlannerConfig(), start_timeout_s=60.0)
