"""In-flight certificates: after adoption, never delaying the cycle, every plan accounted for.

In-process (:class:`LocalSolver`, its certification thread) and through the
worker process (:class:`WorkerSolver`).  ``certify_delay_s`` (a TEST HOOK)
makes the certifier slow.
"""
import math
import os
import signal
import time

import numpy as np
import pytest

from potgame_planner.estimation import PoseSample, yaw_to_quaternion
from potgame_planner.receding import (CertificateOutcome, PlannerConfig, RecedingPlanner,
                                      SolveOutcome, WorkerSolver)

COUNTERS = ("plans_certified", "plans_not_certified", "certification_skipped",
            "certification_pending")


def _poses(spec, t):
    """Drones hovering at their starts; humans walking along their scenario lines at 1 m/s."""
    drones, humans = {}, {}
    for a in spec.agents:
        if a.dynamics == "integrator":
            drones[a.name] = PoseSample(t, np.array(a.x0[:3], float), yaw_to_quaternion(a.x0[5]))
        else:
            th = a.x0[3]
            humans[a.name] = PoseSample(t, [a.x0[0] + t * math.cos(th),
                                            a.x0[1] + t * math.sin(th), a.x0[2]],
                                        yaw_to_quaternion(th))
    return drones, humans


def _wait_until(planner, condition, timeout_s=30.0):
    """Collect certificates until ``condition(status)`` holds (bounded in time)."""
    t_end = time.monotonic() + timeout_s
    while True:
        planner.collect_certificates()
        status = planner.status()
        if condition(status) or time.monotonic() > t_end:
            return status
        time.sleep(0.01)


def _add_up(status):
    assert status["plans_adopted"] == sum(status[k] for k in COUNTERS), status


# the escape check's turn / speed-up hypotheses may refuse a solved plan near
# the scene's walkers (the drones then evade): these tests count adopted plans
NO_HYPOTHESES = dict(escape_turn_deg=0.0, escape_speed_mps=0.0)


def _planner(spec, worker=False, **kw):
    cfg = PlannerConfig(**{**NO_HYPOTHESES, **kw})
    if worker:
        return RecedingPlanner(spec, cfg, solver_factory=lambda: WorkerSolver(spec, cfg,
                                                                              timeout_s=10.0))
    return RecedingPlanner(spec, cfg)


def _spy_on_best_responses(solver, log):
    """Record what every per-agent certifier call certified, and when it ran."""
    for name, part in solver.certification._parts.items():
        def certify(solution, x0, goals, ocp=None, _inner=part.certify, _name=name):
            t0 = time.monotonic()
            try:
                return _inner(solution, x0, goals, ocp)
            finally:
                log.append(("br", _name, t0, time.monotonic(),
                            {n: np.array(x) for n, x in solution.states.items()}))
        part.certify = certify


# ------------------------------------------------------------- in-process
def test_certificates_name_their_plan_and_certified_gaps_are_small(rod_two_humans):
    pl = _planner(rod_two_humans)
    log = []
    _spy_on_best_responses(pl.solver, log)
    adopted = {}
    seen = []
    try:
        for k in range(6):
            t = 0.1 * k
            r = pl.update(t, *_poses(rod_two_humans, t))
            assert r.solved, r.reason
            adopted[t] = {n: np.array(x) for n, x in r.plan.states.items()}
            if r.certificate is not None:
                seen.append(r.certificate)
            time.sleep(0.1)
        status = _wait_until(pl, lambda s: s["certification_pending"] == 0)
    finally:
        pl.close()
    _add_up(status)
    assert status["plans_adopted"] == 6 and status["plans_certified"] >= 1
    tol = pl.config.certify_tol
    seen.append(status["certificate"])
    for cert in seen:
        assert cert["plan_stamp"] in adopted
        if cert["certified"]:
            assert cert["nash_gap"] is not None and cert["nash_gap"] <= tol
            assert cert["latency_s"] is not None and cert["latency_s"] > 0
            assert cert["reason"] == ""
    # every best response certified a plan that was adopted, and the newest
    # certificate is that of the newest plan it names
    for _, _, _, _, states in log:
        assert any(all(np.array_equal(states[n], plan[n]) for n in plan)
                   for plan in adopted.values())
    last = status["certificate"]["plan_stamp"]
    assert last == max(adopted)
    newest = [states for *_, states in log if
              all(np.array_equal(states[n], adopted[last][n]) for n in adopted[last])]
    assert len(newest) == len(pl.solver.certification._parts)     # one per drone


def test_slow_certifier_does_not_delay_the_adopting_cycle(rod_two_humans):
    delay = 1.0                     # per drone: 2 s for the plan's certificate
    pl = _planner(rod_two_humans, certify_delay_s=delay)
    try:
        t0 = time.perf_counter()
        r = pl.update(0.0, *_poses(rod_two_humans, 0.0))
        wall = time.perf_counter() - t0          # the whole call, adoption included
        assert r.solved
        # generous bound: far below one slow best response
        assert r.cycle_time_s <= wall < 0.5 * delay, wall
        status = pl.status()
        assert status["certification_pending"] == 1 and status["certificate"] is None
        status = _wait_until(pl, lambda s: s["certification_pending"] == 0)
    finally:
        pl.close()
    cert = status["certificate"]
    assert cert["plan_stamp"] == 0.0 and cert["certified"] is not None
    assert cert["latency_s"] >= 2 * delay
    _add_up(status)


def test_best_responses_never_run_during_a_solve(rod_two_humans):
    pl = _planner(rod_two_humans, certify_delay_s=0.05)
    log = []
    _spy_on_best_responses(pl.solver, log)
    inner = pl.solver._solve

    def solve(req):
        t0 = time.monotonic()
        try:
            return inner(req)
        finally:
            log.append(("solve", None, t0, time.monotonic(), None))
    pl.solver._solve = solve
    try:
        for k in range(6):
            t = 0.1 * k
            pl.update(t, *_poses(rod_two_humans, t))
            time.sleep(0.03)       # the next cycle arrives while best responses run
        _wait_until(pl, lambda s: s["certification_pending"] == 0)
    finally:
        pl.close()
    solves = [(a, b) for kind, _, a, b, _ in log if kind == "solve"]
    brs = [(a, b) for kind, _, a, b, _ in log if kind == "br"]
    assert len(solves) == 6 and brs
    for s0, s1 in solves:
        for b0, b1 in brs:
            assert s1 <= b0 or b1 <= s0, "a best response overlapped a solve"


def test_no_best_response_starts_that_would_delay_a_solve_on_schedule(rod_two_humans):
    delay = 0.4                   # a best response 4 periods long
    pl = _planner(rod_two_humans, certify_delay_s=delay)
    walls = []
    try:
        for k in range(8):        # cycles on the planner's schedule (period 0.1 s)
            t0 = time.perf_counter()
            assert pl.update(0.1 * k, *_poses(rod_two_humans, 0.1 * k)).solved
            walls.append(time.perf_counter() - t0)
            time.sleep(max(0.0, pl.config.period_s - walls[-1]))
        status = _wait_until(pl, lambda s: s["certification_pending"] == 0)
    finally:
        pl.close()
    # the first best response (no duration known yet) delays the second solve;
    # after that none starts while solves come on schedule ...
    assert max(walls[2:]) < 0.6 * delay, walls
    # ... and once they stop, the newest plan is certified, the others skipped
    assert status["certificate"]["plan_stamp"] == pytest.approx(0.7)
    assert status["certificate"]["certified"] is not None
    assert status["certification_skipped"] == 7
    _add_up(status)


def test_superseded_plan_is_skipped_counted_and_the_newest_certified(rod_two_humans):
    # each next solve waits for the one slow best response running (0.15 s <
    # the 0.5 s horizon: still adopted), then supersedes the unfinished plan
    pl = _planner(rod_two_humans, certify_delay_s=0.15)
    try:
        for k in range(3):                 # three plans within one slow certificate
            t = 0.1 * k
            assert pl.update(t, *_poses(rod_two_humans, t)).solved
        status = _wait_until(pl, lambda s: s["certification_pending"] == 0)
    finally:
        pl.close()
    _add_up(status)
    assert status["plans_adopted"] == 3 and status["certification_skipped"] == 2
    assert status["certificate"]["plan_stamp"] == pytest.approx(0.2)
    assert status["certificate"]["certified"] is not None


def test_failing_certifier_is_not_certified_with_its_reason(rod_two_humans):
    pl = _planner(rod_two_humans)

    def broken(solution, x0, goals, ocp=None):
        raise RuntimeError("best response blew up")
    part = next(iter(pl.solver.certification._parts.values()))
    part.certify = broken
    try:
        assert pl.update(0.0, *_poses(rod_two_humans, 0.0)).solved
        status = _wait_until(pl, lambda s: s["certification_pending"] == 0)
    finally:
        pl.close()
    cert = status["certificate"]
    assert cert["certified"] is None and cert["nash_gap"] is None
    assert "best response blew up" in cert["reason"]
    assert status["plans_not_certified"] == 1 and status["plans_certified"] == 0
    _add_up(status)


def test_a_gap_above_the_tolerance_is_not_certified_with_a_reason(rod_two_humans):
    # a tolerance below every solver's precision: the verdict must be "no"
    pl = _planner(rod_two_humans, certify_tol=1e-300)
    try:
        assert pl.update(0.0, *_poses(rod_two_humans, 0.0)).solved
        status = _wait_until(pl, lambda s: s["certification_pending"] == 0)
    finally:
        pl.close()
    cert = status["certificate"]
    assert cert["certified"] is False and cert["reason"]
    assert status["plans_not_certified"] == 1
    _add_up(status)


# ------------------------------------------------------------- bookkeeping
class _ScriptedCertifyingSolver:
    """Solves always; certificates come back as scripted, late.

    Each outcome comes back with the third ``certificates()`` call after
    ``certify``: at the end of the next cycle, when a newer plan is active
    (as from the worker, during the next solve).
    """

    build_time_s = 0.0

    def __init__(self, script):
        self.script = list(script)       # per adopted plan: verdict or "skip"/"hold"
        self.queue = []                  # [outcome, calls until it comes back]

    def solve(self, req):
        T = req.initial[1][next(iter(req.initial[1]))].shape[0]
        states = {n: np.tile(x, (T + 1, 1)) for n, x in req.x0.items()}
        inputs = {n: np.zeros((T, u.shape[1])) for n, u in req.initial[1].items()}
        return SolveOutcome("solved", "scripted", 1, 0.001, 0.0, states, inputs)

    def certify(self, token):
        what = self.script.pop(0)
        if what == "skip":
            out = CertificateOutcome(token, None, None, "superseded", skipped=True)
        elif what in (True, False):
            out = CertificateOutcome(token, what, 0.0 if what else 0.5,
                                     "" if what else "cf1 improves")
        elif what == "error":
            out = CertificateOutcome(token, None, None, "worker died")
        else:                            # "hold": never comes back (pending)
            return
        self.queue.append([out, 3])

    def certificates(self):
        for item in self.queue:
            item[1] -= 1
        out = [o for o, n in self.queue if n <= 0]
        self.queue = [item for item in self.queue if item[1] > 0]
        return out

    def close(self):
        pass


def test_counters_add_up_and_stay_with_their_plans(rod_two_humans):
    script = [True, False, "skip", "error", True, "hold"]
    solver = _ScriptedCertifyingSolver(script)
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(), solver=solver)
    for k in range(len(script)):
        t = 0.1 * k
        r = pl.update(t, *_poses(rod_two_humans, t))
        assert r.solved
        _add_up(pl.status())
    # a certificate of a token this planner never adopted (a shared solver) is ignored
    solver.queue.append([CertificateOutcome(10 ** 9, True, 0.0, ""), 1])
    pl.collect_certificates()
    st = pl.status()
    assert (st["plans_adopted"], st["plans_certified"], st["plans_not_certified"],
            st["certification_skipped"], st["certification_pending"]) == (6, 2, 2, 1, 1)
    # the newest plan that came back is the one at 0.4 s (certified, back during the
    # cycle that adopted 0.5 s); 0.5 s is pending
    assert st["certificate"]["plan_stamp"] == pytest.approx(0.4)
    assert st["certificate"]["certified"] is True
    assert st["certification_latency_p50_s"] is not None


def test_a_solver_without_certify_reports_every_plan_not_certified(rod_two_humans):
    class NoCertify:
        build_time_s = 0.0
        solve = _ScriptedCertifyingSolver.solve

        def close(self):
            pass
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(), solver=NoCertify())
    pl.update(0.0, *_poses(rod_two_humans, 0.0))
    st = pl.status()
    assert st["plans_not_certified"] == 1 and "cannot certify" in st["certificate"]["reason"]
    _add_up(st)


# ------------------------------------------------------------- worker process
def test_worker_certifies_after_adoption_without_delaying_the_cycle(rod_two_humans):
    delay = 1.0
    pl = _planner(rod_two_humans, worker=True, certify_delay_s=delay)
    try:
        t0 = time.perf_counter()
        r = pl.update(0.0, *_poses(rod_two_humans, 0.0))
        wall = time.perf_counter() - t0          # the whole call, adoption included
        assert r.solved and wall < 0.5 * delay, wall
        assert pl.status()["certification_pending"] == 1
        status = _wait_until(pl, lambda s: s["certification_pending"] == 0)
        cert = status["certificate"]
        assert cert["plan_stamp"] == 0.0 and cert["certified"] is True, cert
        assert cert["nash_gap"] <= pl.config.certify_tol and cert["latency_s"] >= 2 * delay
        _add_up(status)
    finally:
        pl.close()


def test_worker_reports_a_verdict_of_no_with_its_reason(rod_two_humans):
    pl = _planner(rod_two_humans, worker=True, certify_tol=1e-300)
    try:
        assert pl.update(0.0, *_poses(rod_two_humans, 0.0)).solved
        status = _wait_until(pl, lambda s: s["certification_pending"] == 0)
    finally:
        pl.close()
    assert status["certificate"]["certified"] is False and status["certificate"]["reason"]
    _add_up(status)


def test_worker_death_during_certification_is_reported(rod_two_humans):
    pl = _planner(rod_two_humans, worker=True, certify_delay_s=5.0)
    try:
        assert pl.update(0.0, *_poses(rod_two_humans, 0.0)).solved
        time.sleep(0.2)                       # the child is in its slow best response
        os.kill(pl.solver.pid, signal.SIGKILL)
        r = pl.update(0.1, *_poses(rod_two_humans, 0.1))
        assert r.status == "worker_died"
        status = pl.status()
    finally:
        pl.close()
    cert = status["certificate"]
    assert cert["plan_stamp"] == 0.0 and cert["certified"] is None
    assert "died" in cert["reason"]
    assert status["plans_not_certified"] == 1
    _add_up(status)
