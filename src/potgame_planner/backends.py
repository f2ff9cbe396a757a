"""Solver backends of the trajectory OCP: one protocol, one registry.

A backend turns one numeric instance of a :class:`~potgame_planner.ocp.TrajectoryOCP`
(parameters, variable bounds) and a starting point into a :class:`Solution`.
Everything every backend shares -- building the parameter vector and the
bounds, the default initial guess, the feasibility check that decides
``"solved"``, the costs and distances of the result -- happens once, in
:meth:`TrajectoryOCP.solve` and :meth:`Instance.solution`; a backend only runs
its algorithm and names its own outcome (its status words live with it).

A new solver plugs in with :func:`register`; the name becomes a valid
``solver.backend`` and ``TrajectoryOCP`` needs no change::

    register(BackendSpec("mysolver", MySolver, enforces_wall_time=True))

Shapes: ``nw`` decision variables (``TrajectoryOCP`` layout
``[X_0, U_0, ..., X_T]``), ``ng`` constraint rows, ``np`` parameters.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Dict, Mapping, Protocol, Tuple

import casadi as ca
import numpy as np

from .solution import Solution


@dataclass(frozen=True)
class Instance:
    """One solve's numeric data of a TrajectoryOCP.

    Attributes
    ----------
    ocp : TrajectoryOCP
        The OCP (symbolic layout, functions, settings).
    p : ndarray (np,)
        ``ocp.params(...)`` of this solve.
    lbx, ubx : ndarray (nw,)
        Variable bounds of this solve (``ocp.variable_bounds(...)``).
    fixed_states, fixed_inputs : mapping name -> ndarray (T+1, n_i) / (T, m_i)
        The fixed agents' trajectories (empty without fixed agents).
    """

    ocp: object
    p: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    fixed_states: Mapping[str, np.ndarray]
    fixed_inputs: Mapping[str, np.ndarray]

    def solution(self, goals: Mapping[str, np.ndarray], result: "Result") -> Solution:
        """The :class:`Solution` of ``result`` (shared by every backend)."""
        return self.ocp.make_solution(self, goals, result)


@dataclass(frozen=True)
class Guess:
    """Where a solve starts.

    Attributes
    ----------
    w : ndarray (nw,)
        Primal starting point (a warm start's ``w`` or the packed initial guess).
    warm : Solution or None
        The warm-start solution, if any: its multipliers (``lam_g`` (ng,),
        ``lam_x`` (nw,)) and backend state (``altro_warm``) may be reused.
    """

    w: np.ndarray
    warm: Solution | None = None


@dataclass
class Result:
    """What a backend found; :meth:`Instance.solution` turns it into a Solution.

    Attributes
    ----------
    w, lam_g, lam_x : ndarray (nw,), (ng,), (nw,)
        Primal point and multipliers in the TrajectoryOCP layout.
    objective : float
    status : str
        The backend's verdict in potgame's words: ``"solved"``, ``"acceptable"``
        (converged to a looser tolerance) or a failure word.  The feasibility
        check of :meth:`TrajectoryOCP.make_solution` may still turn a
        converged status into ``"infeasible"``.
    solver_status : str
        The backend's own return status, verbatim.
    iterations : int
        -1 when the backend does not report it.
    solve_time_s : float
        Wall time of the algorithm only (s).
    """

    w: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    objective: float
    status: str
    solver_status: str
    iterations: int
    solve_time_s: float


class Backend(Protocol):
    """A solver of TrajectoryOCP instances (built once per OCP)."""

    def solve(self, problem: Instance, x0: Mapping[str, np.ndarray],
              goals: Mapping[str, np.ndarray], guess: Guess) -> Solution:
        """Solve ``problem`` from ``guess``.

        ``x0``, ``goals``: mapping name -> ndarray (n_i,) for every agent of
        the game (also encoded in ``problem.p``).
        """

    def stats(self) -> dict:
        """Statistics of the last solve (backend specific)."""

    # Optional: ``path`` (str), how the next solve runs, for status reports
    # (e.g. ``"ipopt"``, or altro's ``"ipopt-while-compiling"`` /
    # ``"altro-compiled"``); without it a report names the backend.


@dataclass(frozen=True)
class BackendSpec:
    """A registered backend.

    Attributes
    ----------
    name : str
        The ``solver.backend`` value.
    factory : callable TrajectoryOCP -> Backend
        Called once when the OCP is built (its layout is complete by then).
    enforces_wall_time : bool
        Whether ``solver.max_wall_time_s`` reaches the algorithm; a backend
        that cannot stop on time refuses a cap instead of ignoring it.
    """

    name: str
    factory: Callable[[object], Backend]
    enforces_wall_time: bool


_REGISTRY: Dict[str, BackendSpec] = {}


def register(spec: BackendSpec) -> None:
    """Add (or replace) a backend under ``spec.name``."""
    _REGISTRY[spec.name] = spec


def unregister(name: str) -> None:
    """Remove backend ``name`` (a no-op if it is not registered)."""
    _REGISTRY.pop(name, None)


def backend_names() -> Tuple[str, ...]:
    """Every registered backend name, in registration order."""
    return tuple(_REGISTRY)


def backend_spec(name: str) -> BackendSpec:
    """The registered backend ``name`` (``KeyError`` if there is none)."""
    return _REGISTRY[name]


def make_backend(name: str, ocp) -> Backend:
    """Build backend ``name`` for ``ocp``."""
    return _REGISTRY[name].factory(ocp)


# ------------------------------------------------------- CasADi nlpsol backends
class _NlpsolBackend:
    """A CasADi ``nlpsol`` plugin on the stacked NLP of the OCP."""

    plugin = ""

    def __init__(self, ocp):
        self.settings = ocp.settings
        self.lbg, self.ubg = ocp.constraint_bounds()
        self.solver = ca.nlpsol(f"potgame_{self.plugin}", self.plugin, ocp.nlp(),
                                self.options(ocp))

    @property
    def path(self) -> str:
        """How a solve runs (the plugin name; see :class:`Backend`)."""
        return self.plugin

    def options(self, ocp) -> dict:
        raise NotImplementedError

    def status_of(self, stats: dict) -> Tuple[str, str]:
        """``(status word, solver_status)`` of the last call."""
        raise NotImplementedError

    def solve(self, problem: Instance, x0, goals, guess: Guess) -> Solution:
        args = {"p": problem.p, "lbx": problem.lbx, "ubx": problem.ubx, "lbg": self.lbg,
                "ubg": self.ubg, "x0": guess.w}
        warm = guess.warm
        if warm is not None and self.settings.warm_start_duals and warm.lam_g is not None:
            args["lam_g0"] = warm.lam_g
            args["lam_x0"] = warm.lam_x
        t0 = time.perf_counter()
        res = self.solver(**args)
        elapsed = time.perf_counter() - t0
        stats = self.solver.stats()
        status, raw = self.status_of(stats)
        iters = stats.get("iter_count")
        return problem.solution(goals, Result(
            w=np.asarray(res["x"]).reshape(-1), lam_g=np.asarray(res["lam_g"]).reshape(-1),
            lam_x=np.asarray(res["lam_x"]).reshape(-1), objective=float(res["f"]),
            status=status, solver_status=raw, iterations=-1 if iters is None else int(iters),
            solve_time_s=elapsed))

    def stats(self) -> dict:
        return dict(self.solver.stats())


class IpoptBackend(_NlpsolBackend):
    """IPOPT (interior point, MUMPS); ``max_wall_time_s`` -> IPOPT ``max_wall_time``."""

    plugin = "ipopt"
    STATUS = {
        "Solve_Succeeded": "solved",
        "Solved_To_Acceptable_Level": "acceptable",
        "Infeasible_Problem_Detected": "infeasible",
        "Maximum_Iterations_Exceeded": "max_iter",
        "Maximum_CpuTime_Exceeded": "timeout",
        "Maximum_WallTime_Exceeded": "timeout",
        "Restoration_Failed": "restoration_failed",
        "Search_Direction_Becomes_Too_Small": "tiny_step",
    }

    def options(self, ocp) -> dict:
        s = self.settings
        ipopt = {"tol": s.tol, "max_iter": s.max_iter, "print_level": s.print_level,
                 "sb": "yes", "constr_viol_tol": s.feasibility_tol / 10,
                 "mu_strategy": "adaptive"}
        if s.max_wall_time_s > 0:
            ipopt["max_wall_time"] = float(s.max_wall_time_s)
        if s.warm_start_duals:
            ipopt["warm_start_init_point"] = "yes"
        return {"ipopt": ipopt, "print_time": False, "error_on_fail": False}

    def status_of(self, stats):
        raw = str(stats.get("return_status", ""))
        return self.STATUS.get(raw, raw.lower() or "failed"), raw


class FatropBackend(_NlpsolBackend):
    """FATROP (structure-exploiting interior point; needs the stage-wise layout).

    CasADi's FATROP plugin has no time-limit option and does not call an
    ``iteration_callback``, so a wall-time cap cannot be enforced: the
    registry marks it, and :class:`SolverSettings` refuses a cap with it.
    """

    plugin = "fatrop"

    def options(self, ocp) -> dict:
        s = self.settings
        fatrop = {"tol": s.tol, "max_iter": s.max_iter, "print_level": s.print_level,
                  "constr_viol_tol": s.feasibility_tol / 10, "mu_init": 1e-1}
        opts = {"structure_detection": "auto", "equality": ocp.equality_rows(),
                "fatrop": fatrop, "print_time": False, "error_on_fail": False,
                "expand": True}
        if s.print_level == 0:
            opts["verbose"] = False
        return opts

    def status_of(self, stats):
        # FATROP reports a numeric return code (0 = converged).
        raw = f"fatrop return code {stats.get('return_status', '')}"
        return ("solved" if stats.get("success", False) else "failed"), raw


def _altro(ocp) -> Backend:
    from .altro import AltroSolver       # lazy: code generation is only needed when used
    return AltroSolver(ocp)


register(BackendSpec("ipopt", IpoptBackend, enforces_wall_time=True))
register(BackendSpec("fatrop", FatropBackend, enforces_wall_time=False))
register(BackendSpec("altro", _altro, enforces_wall_time=True))
