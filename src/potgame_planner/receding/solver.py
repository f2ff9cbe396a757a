"""One solve of the potential OCP: :class:`SolveRequest` in, :class:`SolveOutcome` out.

Both are picklable (``planner_node`` may send them to a worker process,
:mod:`potgame_planner.receding.worker`); :class:`LocalSolver` solves in
this process.

In-flight certificates: after the planner has adopted a plan it calls
``certify(token)`` (it returns at once); the best responses of that solve's
solution run later, in a thread of the solver's process, never at the same
time as a solve (see :class:`Certification`), and
``certificates()`` hands back the :class:`CertificateOutcome` of each.
"""
from __future__ import annotations

import copy
import dataclasses
import math
import threading
import time
from collections import deque
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

import numpy as np

from ..ocp import PotentialOCP
from ..scenario import ScenarioSpec
from .components import ComponentSolver
from .config import PlannerConfig
from .problem import PlanningProblem, build_problem


@dataclass
class SolveRequest:
    """One solve of the potential OCP (picklable: it may cross to a worker process).

    Attributes
    ----------
    x0, goals : dict name -> ndarray (n_i,)
        Every agent's initial state and goal.
    initial : (states, inputs)
        Initial guess, dicts name -> (T+1, n_i) and (T, m_i).
    input_bounds : dict name -> (lo, hi) or None
        Per-solve input boxes (the bounded human model).
    token : int
        Names this solve for a later ``certify(token)`` (the planner's, unique
        in its process).
    """

    x0: Dict[str, np.ndarray]
    goals: Dict[str, np.ndarray]
    initial: tuple
    input_bounds: Optional[Dict[str, tuple]] = None
    token: int = 0


@dataclass
class SolveOutcome:
    """What a solve returns (picklable).

    Attributes
    ----------
    status : str
        ``solved`` or a failure word (``infeasible``, ``timeout``,
        ``max_iter``, ``error``, ``worker_died``, ...).
    solver_status : str
    iterations : int
    solve_time_s : float
        Wall time of the solve (s): both attempts and the test delay.
    max_violation : float
    states, inputs : dict or None
        Trajectories (None without a solver result).
    backend : str
        The backend whose result this is.
    attempts : int
        1, or 2 when the fallback backend solved again.
    first_status : str or None
        With 2 attempts: the first backend's status (e.g.
        ``projection_failed``), else ``None``.
    components : list of ComponentReport or None
        ``decompose``: every interaction component of the solve, its agents
        and status (a failed one's trajectories in ``states``/``inputs``
        are its failed solver's); ``None`` for a joint solve.
    pruned_rows : int
        ``decompose``: shared rows pruned (pairs that cannot interact).
    ocps_built : int
        ``decompose``: component OCPs built so far (one per group of agents
        and backend; a new group's first solve includes its build).
    backend_path : str
        How the first attempt's backend ran (its ``path``: e.g. altro's
        ``ipopt-while-compiling`` / ``altro-compiled``; else the backend
        name); ``""`` without a solve.
    """

    status: str
    solver_status: str = ""
    iterations: int = -1
    solve_time_s: float = 0.0
    max_violation: float = math.inf
    states: Optional[Dict[str, np.ndarray]] = None
    inputs: Optional[Dict[str, np.ndarray]] = None
    backend: str = ""
    attempts: int = 1
    first_status: Optional[str] = None
    components: Optional[list] = None
    pruned_rows: int = 0
    ocps_built: int = 0
    backend_path: str = ""


@dataclass
class CertificateOutcome:
    """The in-flight certificate of one adopted plan (picklable).

    Attributes
    ----------
    token : int
        The solve's :attr:`SolveRequest.token`.
    certified : bool or None
        ``True``/``False``: the certifier's verdict; ``None``: no verdict
        (superseded, the certifier raised, the worker died, ...).
    nash_gap : float or None
        Relative best-response gap, max over the agents checked (``None``
        when not finite or not computed).
    reason : str
        Why it is not certified or has no verdict (``""`` when certified).
    skipped : bool
        A newer plan was adopted before this one's certificate finished.
    finished_at : float
        ``time.monotonic()`` when the outcome was made (s; CLOCK_MONOTONIC
        is system-wide on Linux, so comparable with the planner process).
    time_s : float
        Wall time of its best responses (s).
    """

    token: int
    certified: Optional[bool]
    nash_gap: Optional[float]
    reason: str
    skipped: bool = False
    finished_at: float = field(default_factory=time.monotonic)
    time_s: float = 0.0


def _reason(cert) -> str:
    """Why a certificate does not hold, from the certifier (or its gap)."""
    if cert.certified:
        return ""
    return getattr(cert, "reason", "") or \
        f"nash gap {cert.nash_gap:.3g} above the tolerance {cert.tol:g} or a best response failed"


#: Best-response durations older than this (s) no longer predict the next one.
ESTIMATE_WINDOW_S = 2.0


@dataclass
class _Job:
    token: int
    solution: object
    x0: dict
    goals: dict
    remaining: List[str]
    parts: list = field(default_factory=list)
    time_s: float = 0.0


class Certification:
    """Certifies adopted plans in a background thread, never during a solve.

    The best responses run one agent at a time; a solve (:meth:`exclusive`)
    waits for the one running, and no next one starts until the solve is
    over.  So a solve is delayed by at most one agent's best response, and
    solves and best responses never compete for the CPU or the GIL.  With
    ``period_s``, a best response starts only if it is expected to end
    before the next solve is due (one period after the last one began, or
    at once after one that overran; expected duration: the longest of the
    last 10 best responses, of those from the last :data:`ESTIMATE_WINDOW_S`
    seconds), or once that solve is a period overdue (the planner is not
    solving): a solve then waits only for a best response that overran its
    expectation.  Without a recent duration a best response starts anyway
    (a fresh sample: one slow outlier cannot stop certification for good).  Only the newest submitted plan is worked
    on: submitting a plan supersedes an unfinished older one, which is
    reported as skipped.

    Parameters
    ----------
    certifier : EquilibriumCertifier
        Its ``best_response`` dict names the agents to check (each checked by
        a shallow copy restricted to that agent).
    emit : callable
        Called with every :class:`CertificateOutcome` (from the thread).
    period_s : float, optional
        The planning period (s): solves are expected this often.
    delay_s : float
        TEST HOOK: sleep before every agent's best responses (s).
    """

    def __init__(self, certifier, emit: Callable[[CertificateOutcome], None],
                 period_s: Optional[float] = None, delay_s: float = 0.0):
        if not certifier.best_response:
            raise ValueError("certification: no agent's best response to check")
        self._parts = {}
        for name, br in certifier.best_response.items():
            part = copy.copy(certifier)
            part.best_response = {name: br}
            self._parts[name] = part
        self._emit = emit
        self.period_s = period_s
        self.delay_s = float(delay_s)
        self._next_solve_at: Optional[float] = None     # time.monotonic()
        self._durations = deque(maxlen=10)   # (time.monotonic() at end, duration s)
        self._cv = threading.Condition()
        self._job: Optional[_Job] = None
        self._solving = 0        # solves running or waiting to run
        self._busy = False       # a best response is running
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="potgame-certify", daemon=True)
        self._thread.start()

    @contextmanager
    def exclusive(self):
        """Hold while solving: waits for the running best response; none starts meanwhile."""
        with self._cv:
            self._solving += 1
            if self.period_s:
                self._next_solve_at = time.monotonic() + self.period_s
            while self._busy:
                self._cv.wait()
        try:
            yield
        finally:
            with self._cv:
                self._solving -= 1
                now = time.monotonic()
                if self._next_solve_at is not None and now > self._next_solve_at:
                    self._next_solve_at = now    # it overran: the next one follows at once
                self._cv.notify_all()

    def submit(self, token: int, solution, x0, goals) -> None:
        """Certify ``solution`` (returns at once); supersedes an unfinished older plan."""
        with self._cv:
            old = self._job
            self._job = _Job(token, solution, x0, goals, list(self._parts))
            self._cv.notify_all()
        if old is not None:
            done = len(old.parts)
            self._emit(CertificateOutcome(
                old.token, None, None, "superseded: a newer plan was adopted before its "
                f"certificate finished ({done} of {done + len(old.remaining)} best responses "
                "done)", skipped=True, time_s=old.time_s))

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._closed:
                    wait_s = None if self._job is None or self._solving else self._hold_off()
                    if wait_s is not None and wait_s <= 0:
                        break
                    self._cv.wait(wait_s)
                if self._closed:
                    return
                job = self._job
                name = job.remaining[0]
                self._busy = True
            t0 = time.perf_counter()
            if self.delay_s > 0:
                time.sleep(self.delay_s)
            try:
                # ocp=None: no KKT residual (not reported in flight)
                cert, error = self._parts[name].certify(job.solution, job.x0, job.goals), ""
            except Exception as e:         # reported, never a dead thread
                cert, error = None, f"{type(e).__name__}: {e}"
            elapsed = time.perf_counter() - t0
            with self._cv:
                self._durations.append((time.monotonic(), elapsed))
                self._busy = False
                self._cv.notify_all()
                if self._job is not job:       # superseded meanwhile: already reported
                    continue
                job.time_s += elapsed
                if cert is not None:
                    job.parts.append(cert)
                    job.remaining.pop(0)
                    if job.remaining:
                        continue
                self._job = None
            if cert is None:
                out = CertificateOutcome(job.token, None, None,
                                         f"certificate of {name} raised {error}",
                                         time_s=job.time_s)
            else:
                out = _combine(job)
            self._emit(out)

    def _hold_off(self) -> float:
        """How long to wait before the next best response (s; <= 0: start now)."""
        now = time.monotonic()
        while self._durations and self._durations[0][0] < now - ESTIMATE_WINDOW_S:
            self._durations.popleft()
        if self._next_solve_at is None or not self._durations:
            return 0.0
        if now + max(d for _, d in self._durations) <= self._next_solve_at:
            return 0.0                    # it fits before the next solve is due
        return self._next_solve_at + self.period_s - now   # unless that solve is overdue

    def close(self) -> None:
        """Stop the thread (after the best response running, if any)."""
        with self._cv:
            self._closed = True
            self._cv.notify_all()
        self._thread.join(5.0)


def _combine(job: _Job) -> CertificateOutcome:
    """One outcome from the per-agent certificates: certified iff every agent's is."""
    gap = max(float(c.nash_gap) for c in job.parts)
    reasons = dict.fromkeys(_reason(c) for c in job.parts if not c.certified)
    return CertificateOutcome(job.token, all(bool(c.certified) for c in job.parts),
                              gap if math.isfinite(gap) else None, "; ".join(reasons),
                              time_s=job.time_s)


class LocalSolver:
    """Builds the potential OCP (and the certifier) once; solves in this process.

    Parameters
    ----------
    problem : PlanningProblem
    config : PlannerConfig
        For ``certify``, ``certify_tol``, ``certify_fresh_start``,
        ``human_model``, ``solve_delay_s`` and ``certify_delay_s``.
    on_certificate : callable, optional
        Called with each :class:`CertificateOutcome` as it is made (from the
        certification thread; the worker process sends it to the parent);
        default: kept for :meth:`certificates`.
    """

    def __init__(self, problem: PlanningProblem, config: PlannerConfig,
                 on_certificate: Optional[Callable[[CertificateOutcome], None]] = None):
        self.config = config
        t0 = time.perf_counter()
        # decompose: component OCPs are built on first use (per structure)
        self.components = ComponentSolver(problem) if config.decompose else None
        self.settings_backend = problem.settings.backend
        if self.components is not None:
            # the start's groups now, not inside the first (time-limited) solves
            self.components.prebuild(problem.spec.x0)
            if config.decompose_build_shapes:       # and every other group shape
                from .prebuild import build_shapes
                build_shapes(self.components, problem, with_fallback=True)
        self.ocp = None if config.decompose else PotentialOCP(problem.game, problem.settings)
        self.fallback_ocp = (PotentialOCP(problem.game, problem.fallback_settings)
                             if problem.fallback_settings is not None and not config.decompose
                             else None)
        self.second_attempts = 0
        self.certifier = None
        self._results: List[CertificateOutcome] = []
        self._results_lock = threading.Lock()
        self._emit = on_certificate or self._keep
        self._last = None        # (token, solution, x0, goals) of the last successful solve
        self.certification: Optional[Certification] = None
        if config.certify:
            from ..certificate import EquilibriumCertifier
            # Best responses with IPOPT (robust at the certificate's tight
            # tolerance), whatever backend the joint solve uses.
            br_settings = dataclasses.replace(problem.settings, backend="ipopt")
            self.certifier = EquilibriumCertifier(problem.game, br_settings,
                                                  tol=config.certify_tol,
                                                  fresh_start=config.certify_fresh_start)
            if config.human_model != "game":
                # The humans' per-solve boxes are not part of their scenario
                # problems, so only the drones' best responses are meaningful.
                self.certifier.best_response = {n: br for n, br in
                                                self.certifier.best_response.items()
                                                if n in problem.drones}
            self.certification = Certification(self.certifier, self._emit,
                                               config.period_s, config.certify_delay_s)
        self.build_time_s = time.perf_counter() - t0

    @classmethod
    def from_spec(cls, spec: ScenarioSpec, config: PlannerConfig,
                  on_certificate=None) -> "LocalSolver":
        """Build from the scenario (what a worker process does)."""
        return cls(build_problem(spec, config), config, on_certificate)

    def _keep(self, out: CertificateOutcome) -> None:
        with self._results_lock:
            self._results.append(out)

    def certify(self, token: int) -> None:
        """Certify the solution of solve ``token`` in the background (returns at once).

        Only the last successful solve is held; any other token gets an
        outcome without a verdict, saying so.
        """
        last = self._last
        if self.certification is None:
            self._emit(CertificateOutcome(token, None, None, "certify is off in this solver"))
        elif last is None or last[0] != token:
            self._emit(CertificateOutcome(token, None, None,
                                          "the solver no longer holds this plan's solution"))
        else:
            self.certification.submit(*last)

    def certificates(self) -> List[CertificateOutcome]:
        """The certificate outcomes made since the last call (never blocks)."""
        with self._results_lock:
            out, self._results = self._results, []
        return out

    def solve(self, req: SolveRequest) -> SolveOutcome:
        # No best response runs during a solve (and the running one ends first).
        with self.certification.exclusive() if self.certification else nullcontext():
            out, sol = self._solve(req)
        if sol is not None and sol.success:
            self._last = (req.token, sol, req.x0, req.goals)
        return out

    def _solve(self, req: SolveRequest):
        t0 = time.perf_counter()
        if self.config.solve_delay_s > 0:
            time.sleep(self.config.solve_delay_s)
        if self.components is not None:
            return self._solve_components(req, t0)
        first = None
        try:
            sol = self.ocp.solve(req.x0, req.goals, initial=req.initial,
                                 input_bounds=req.input_bounds)
            first = sol
            # no second attempt with the backend that just failed (altro's
            # IPOPT stand-in while its code compiles vs an IPOPT fallback: the
            # same solve again), as with fallback_backend == backend
            if not sol.success and self.fallback_ocp is not None and \
                    sol.backend != self.fallback_ocp.settings.backend:
                self.second_attempts += 1
                sol = self.fallback_ocp.solve(req.x0, req.goals, initial=req.initial,
                                              input_bounds=req.input_bounds)
        except (ValueError, RuntimeError) as e:     # e.g. non-finite parameters
            return SolveOutcome("error", solver_status=str(e),
                                solve_time_s=time.perf_counter() - t0,
                                attempts=1 if first is None else 2,
                                first_status=None if first is None else first.status), None
        solver_status = sol.solver_status
        iterations = sol.iterations
        if sol is not first:
            solver_status = (f"{first.backend} {first.status} ({first.solver_status}, "
                             f"{first.iterations} it.), then {sol.backend}: {sol.solver_status}")
            iterations = first.iterations + sol.iterations
        out = SolveOutcome(sol.status, solver_status, iterations,
                           time.perf_counter() - t0, sol.max_violation, sol.states, sol.inputs,
                           backend=sol.backend, attempts=1 if sol is first else 2,
                           first_status=None if sol is first else first.status,
                           backend_path=self._path(first))
        return out, sol

    def _solve_components(self, req: SolveRequest, t0: float):
        try:
            sol, states, inputs, reports, pruned = self.components.solve(
                req.x0, req.goals, req.initial, req.input_bounds,
                budget_s=self.config.max_solve_time_s)
        except (ValueError, RuntimeError) as e:     # e.g. non-finite parameters
            return SolveOutcome("error", solver_status=str(e),
                                solve_time_s=time.perf_counter() - t0), None
        bad = [r for r in reports if r.status != "solved"]
        attempts = max([r.attempts for r in reports] + [1])
        extra = dict(attempts=attempts, components=reports, pruned_rows=pruned,
                     ocps_built=self.components.built)
        if sol is not None:
            return SolveOutcome(sol.status, sol.solver_status, sol.iterations,
                                time.perf_counter() - t0, sol.max_violation, states, inputs,
                                backend=sol.backend, **extra), sol
        # some component skipped (cycle budget spent): no joint solution
        return SolveOutcome(bad[0].status, " | ".join(sorted({r.status for r in bad})),
                            max(r.iterations for r in reports), time.perf_counter() - t0,
                            math.inf, states, inputs, backend=self.settings_backend,
                            **extra), None

    def _path(self, first) -> str:
        """The primary backend's path in the solve that produced ``first``."""
        stats = getattr(first, "altro_stats", None) or {}
        return stats.get("path") or getattr(self.ocp.backend, "path", first.backend)

    def close(self) -> None:
        """Stop the certification thread (if any)."""
        if self.certification is not None:
            self.certification.close()
