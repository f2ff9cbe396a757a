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
config, reports ``("ready", build_time_s)``, then answers each pickled
:class:`~potgame_planner.receding.SolveRequest` with a
:class:`~potgame_planner.receding.SolveOutcome`.  It ignores SIGINT (the
parent decides when to stop) and exits when the parent sends ``None`` or
the pipe closes.  A request not answered within ``timeout_s`` (or a child
that died) yields a failed outcome (``worker_timeout`` / ``worker_died``)
and the child is restarted.
"""
from __future__ import annotations

import multiprocessing as mp
import signal
import time

from .config import PlannerConfig
from .solver import LocalSolver, SolveOutcome, SolveRequest


def _worker_main(conn, spec, config) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        solver = LocalSolver.from_spec(spec, config)
    except Exception as e:          # reported to the parent, which raises it
        conn.send(("error", f"{type(e).__name__}: {e}"))
        return
    conn.send(("ready", solver.build_time_s))
    while True:
        try:
            req = conn.recv()
        except (EOFError, OSError):
            return
        if req is None:
            return
        try:
            out = solver.solve(req)
        except Exception as e:       # a bug must not kill the worker silently
            out = SolveOutcome("error", solver_status=f"{type(e).__name__}: {e}")
        try:
            conn.send(out)
        except (BrokenPipeError, OSError):
            return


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

    def _restart(self) -> None:
        self.restarts += 1
        self._kill()
        self._start()

    def _kill(self) -> None:
        if self._conn is not None:
            self._conn.close()
        if self._proc is not None and self._proc.is_alive():
            self._proc.kill()
            self._proc.join(2.0)

    def solve(self, req: SolveRequest) -> SolveOutcome:
        """Send one request and wait for its answer (the GIL is free meanwhile)."""
        t0 = time.perf_counter()
        try:
            self._conn.send(req)
            if self._conn.poll(self.timeout_s):
                return self._conn.recv()
            status = "worker_timeout"
        except (EOFError, BrokenPipeError, OSError):
            status = "worker_died"
        elapsed = time.perf_counter() - t0
        try:
            self._restart()
        except RuntimeError as e:
            return SolveOutcome(status, solver_status=f"restart failed: {e}",
                                solve_time_s=elapsed)
        return SolveOutcome(status, solver_status=f"worker restarted ({self.restarts})",
                            solve_time_s=elapsed)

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
