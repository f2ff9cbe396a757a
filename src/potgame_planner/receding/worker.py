"""The potential-OCP solver in a separate worker process (used by ``planner_node``; no ROS).

Why a process: CasADi 3.8 releases the GIL while IPOPT runs but re-acquires
it many times per solve (interrupt checks, printing).  In a process whose
other threads are busy with Python (an rclpy executor receiving poses and
``/clock`` at hundreds of messages per second), every re-acquisition waits
up to the interpreter's switch interval (5 ms).  Measured here with the
scenario's OCP: 2.7 ms per IPOPT iteration alone, 7-24 ms per iteration with
one busy Python thread in the same process, 3.9 ms with a busy *other
process* (``test/potgame_planner/test_receding_gil.py`` repeats the
measurement on a longer horizon and reports it).  So
``planner_node`` keeps its ROS callbacks in its own process and solves in a
child process that has nothing else to do.

Protocol: the child (started with the ``spawn`` method: never ``fork`` a
process that runs DDS threads) builds its own
:class:`potgame_planner.receding.LocalSolver` from the pickled scenario and
config -- with ``altro_codegen: auto`` turned into ``background``
(:func:`real_time_settings`: a structure whose compiled altro code is not
cached yet is planned with IPOPT while the code compiles in a separate
process, so the first plan does not wait for the compiler) -- reports
``("ready", build_time_s)``, then answers each pickled
:class:`~potgame_planner.receding.SolveRequest` with a
:class:`~potgame_planner.receding.SolveOutcome`.  A message
``("certify", token)`` (sent by the parent after the planner adopted that
solve's plan; never answered directly) queues the plan's certificate: the
child's certification thread computes it while the child waits for the next
request (:class:`~potgame_planner.receding.solver.Certification`: never
during a solve) and sends a
:class:`~potgame_planner.receding.solver.CertificateOutcome` whenever it is
done, so it arrives before or with the next solve's outcome.  It ignores SIGINT (the
parent decides when to stop) and exits when the parent sends ``None`` or
the pipe closes.  A request not answered within ``timeout_s`` (or a child
that died) yields a failed outcome (``worker_timeout`` / ``worker_died``)
and the child is restarted; every certificate still owed by the old child
comes back without a verdict, saying why.
"""
from __future__ import annotations

import dataclasses
import logging
import multiprocessing as mp
import signal
import sys
import threading
import time
from typing import List

from .config import PlannerConfig
from .problem import PlanningProblem, build_problem
from .solver import CertificateOutcome, LocalSolver, SolveOutcome, SolveRequest


def real_time_settings(problem: PlanningProblem) -> PlanningProblem:
    """``problem`` with ``altro_codegen: auto`` compiling in the background (module docstring)."""
    def bg(s):
        return s if s is None or s.altro_codegen != "auto" else \
            dataclasses.replace(s, altro_codegen="background")
    return dataclasses.replace(problem, settings=bg(problem.settings),
                               fallback_settings=bg(problem.fallback_settings))


def _worker_main(conn, spec, config) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # the library's log lines (e.g. altro's switch to its compiled code) on stderr
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("[potgame-solver] %(levelname)s %(message)s"))
    logging.getLogger("potgame").addHandler(handler)
    logging.getLogger("potgame").setLevel(logging.INFO)
    lock = threading.Lock()          # the certification thread sends too

    def send(msg) -> None:
        with lock:
            try:
                conn.send(msg)
            except (BrokenPipeError, OSError):
                pass                   # the parent is gone; recv() ends the loop

    try:
        solver = LocalSolver(real_time_settings(build_problem(spec, config)), config,
                             on_certificate=send)
    except Exception as e:          # reported to the parent, which raises it
        conn.send(("error", f"{type(e).__name__}: {e}"))
        return
    send(("ready", solver.build_time_s))
    try:
        while True:
            try:
                req = conn.recv()
            except (EOFError, OSError):
                return
            if req is None:
                return
            if isinstance(req, tuple):           # ("certify", token)
                solver.certify(req[1])
                continue
            try:
                out = solver.solve(req)
            except Exception as e:       # a bug must not kill the worker silently
                out = SolveOutcome("error", solver_status=f"{type(e).__name__}: {e}")
            send(out)
    finally:
        solver.close()


class WorkerSolver:
    """``solve(SolveRequest) -> SolveOutcome`` answered by a child process.

    Parameters
    ----------
    spec : ScenarioSpec
        The scenario (pickled to the child).
    config : PlannerConfig
    timeout_s : float
        Longest wait for one answer (s) before the child is restarted.
    start_timeout_s : float
        Longest wait for the child to build its OCP (s).

    Raises
    ------
    RuntimeError
        The child could not build the solver (message from the child).
    """

    def __init__(self, spec, config: PlannerConfig, timeout_s: float = 2.0,
                 start_timeout_s: float = 120.0):
        self._spec, self._config = spec, config
        self.timeout_s = float(timeout_s)
        self.start_timeout_s = float(start_timeout_s)
        self._ctx = mp.get_context("spawn")
        self.restarts = 0
        self.build_time_s = 0.0
        self._proc = None
        self._conn = None
        self._owed = set()           # tokens sent to certify, outcome not yet received
        self._results: List[CertificateOutcome] = []
        self._start()

    def _start(self) -> None:
        parent, child = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(target=_worker_main, args=(child, self._spec, self._config),
                                 name="potgame-solver", daemon=True)
        proc.start()
        child.close()
        if not parent.poll(self.start_timeout_s):
            proc.kill()
            raise RuntimeError(f"solver worker did not start within {self.start_timeout_s:g} s")
        try:
            kind, value = parent.recv()
        except (EOFError, OSError):
            raise RuntimeError(f"solver worker exited during start "
                               f"(exit code {proc.exitcode})") from None
        if kind != "ready":
            proc.join(5.0)
            raise RuntimeError(f"solver worker failed to build the OCP: {value}")
        self.build_time_s = float(value)
        self._proc, self._conn = proc, parent

    def _restart(self, why: str) -> None:
        self.restarts += 1
        self._kill()
        # the old child's certificates are lost with it: say so for each
        for token in sorted(self._owed):
            self._results.append(CertificateOutcome(
                token, None, None, f"solver worker {why} before the certificate came back"))
        self._owed.clear()
        self._start()

    def _received(self, msg: CertificateOutcome) -> None:
        self._owed.discard(msg.token)
        self._results.append(msg)

    def _kill(self) -> None:
        if self._conn is not None:
            self._conn.close()
        if self._proc is not None and self._proc.is_alive():
            self._proc.kill()
            self._proc.join(2.0)

    def solve(self, req: SolveRequest) -> SolveOutcome:
        """Send one request and wait for its answer (the GIL is free meanwhile).

        Certificate outcomes arriving meanwhile are kept for :meth:`certificates`.
        """
        t0 = time.perf_counter()
        status = "worker_timeout"
        try:
            self._conn.send(req)
            while self._conn.poll(max(0.0, t0 + self.timeout_s - time.perf_counter())):
                msg = self._conn.recv()
                if isinstance(msg, CertificateOutcome):
                    self._received(msg)
                    continue
                return msg
        except (EOFError, BrokenPipeError, OSError):
            status = "worker_died"
        elapsed = time.perf_counter() - t0
        try:
            self._restart("died" if status == "worker_died" else "timed out and was restarted")
        except RuntimeError as e:
            return SolveOutcome(status, solver_status=f"restart failed: {e}",
                                solve_time_s=elapsed)
        return SolveOutcome(status, solver_status=f"worker restarted ({self.restarts})",
                            solve_time_s=elapsed)

    def certify(self, token: int) -> None:
        """Ask the child to certify solve ``token``'s plan (returns at once)."""
        try:
            self._conn.send(("certify", token))
            self._owed.add(token)
        except (BrokenPipeError, OSError):
            self._results.append(CertificateOutcome(
                token, None, None, "solver worker died before the certificate was asked for"))

    def certificates(self) -> List[CertificateOutcome]:
        """Certificate outcomes received since the last call (never blocks).

        Call from the thread that calls :meth:`solve` (one pipe).
        """
        try:
            while self._conn.poll(0):
                msg = self._conn.recv()
                if isinstance(msg, CertificateOutcome):
                    self._received(msg)
        except (EOFError, OSError):
            pass            # a dead child: the next solve restarts it and reports what it owed
        out, self._results = self._results, []
        return out

    @property
    def pid(self) -> int | None:
        """PID of the current child process."""
        return None if self._proc is None else self._proc.pid

    def close(self) -> None:
        """Ask the child to exit; kill it if it does not within 2 s."""
        if self._conn is not None:
            try:
                self._conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        if self._proc is not None:
            self._proc.join(2.0)
        self._kill()
        self._proc = self._conn = None
