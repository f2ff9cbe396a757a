"""One solve of the potential OCP: :class:`SolveRequest` in, :class:`SolveOutcome` out.

Both are picklable (``planner_node`` may send them to a worker process,
:mod:`potgame_planner.receding.worker`); :class:`LocalSolver` solves in
this process.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np

from ..ocp import PotentialOCP
from ..scenario import ScenarioSpec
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
    """

    x0: Dict[str, np.ndarray]
    goals: Dict[str, np.ndarray]
    initial: tuple
    input_bounds: Optional[Dict[str, tuple]] = None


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
    nash_gap : float or None
        Relative best-response gap (``certify`` only).
    certified : bool or None
    backend : str
        The backend whose result this is.
    attempts : int
        1, or 2 when the fallback backend solved again.
    first_status : str or None
        With 2 attempts: the first backend's status (e.g.
        ``projection_failed``), else ``None``.
    """

    status: str
    solver_status: str = ""
    iterations: int = -1
    solve_time_s: float = 0.0
    max_violation: float = math.inf
    states: Optional[Dict[str, np.ndarray]] = None
    inputs: Optional[Dict[str, np.ndarray]] = None
    nash_gap: Optional[float] = None
    certified: Optional[bool] = None
    backend: str = ""
    attempts: int = 1
    first_status: Optional[str] = None


class LocalSolver:
    """Builds the potential OCP (and the certifier) once; solves in this process.

    Parameters
    ----------
    problem : PlanningProblem
    config : PlannerConfig
        For ``certify``, ``certify_tol``, ``human_model`` and ``solve_delay_s``.
    """

    def __init__(self, problem: PlanningProblem, config: PlannerConfig):
        self.config = config
        t0 = time.perf_counter()
        self.ocp = PotentialOCP(problem.game, problem.settings)
        self.fallback_ocp = (PotentialOCP(problem.game, problem.fallback_settings)
                             if problem.fallback_settings is not None else None)
        self.second_attempts = 0
        self.certifier = None
        if config.certify:
            from ..certificate import EquilibriumCertifier
            # Best responses with IPOPT (robust at the certificate's tight
            # tolerance), whatever backend the joint solve uses.
            br_settings = dataclasses.replace(problem.settings, backend="ipopt")
            self.certifier = EquilibriumCertifier(problem.game, br_settings,
                                                  tol=config.certify_tol)
            if config.human_model != "game":
                # The humans' per-solve boxes are not part of their scenario
                # problems, so only the drones' best responses are meaningful.
                self.certifier.best_response = {n: br for n, br in
                                                self.certifier.best_response.items()
                                                if n in problem.drones}
        self.build_time_s = time.perf_counter() - t0

    @classmethod
    def from_spec(cls, spec: ScenarioSpec, config: PlannerConfig) -> "LocalSolver":
        """Build from the scenario (what a worker process does)."""
        return cls(build_problem(spec, config), config)

    def solve(self, req: SolveRequest) -> SolveOutcome:
        t0 = time.perf_counter()
        if self.config.solve_delay_s > 0:
            time.sleep(self.config.solve_delay_s)
        first = None
        try:
            sol = self.ocp.solve(req.x0, req.goals, initial=req.initial,
                                 input_bounds=req.input_bounds)
            first = sol
            if not sol.success and self.fallback_ocp is not None:
                self.second_attempts += 1
                sol = self.fallback_ocp.solve(req.x0, req.goals, initial=req.initial,
                                              input_bounds=req.input_bounds)
        except (ValueError, RuntimeError) as e:     # e.g. non-finite parameters
            return SolveOutcome("error", solver_status=str(e),
                                solve_time_s=time.perf_counter() - t0,
                                attempts=1 if first is None else 2,
                                first_status=None if first is None else first.status)
        solver_status = sol.solver_status
        iterations = sol.iterations
        if sol is not first:
            solver_status = (f"{first.backend} {first.status} ({first.solver_status}, "
                             f"{first.iterations} it.), then {sol.backend}: {sol.solver_status}")
            iterations = first.iterations + sol.iterations
        out = SolveOutcome(sol.status, solver_status, iterations,
                           time.perf_counter() - t0, sol.max_violation, sol.states, sol.inputs,
                           backend=sol.backend, attempts=1 if sol is first else 2,
                           first_status=None if sol is first else first.status)
        if sol.success and self.certifier is not None:
            cert = self.certifier.certify(sol, req.x0, req.goals, self.ocp)
            out.nash_gap = cert.nash_gap if math.isfinite(cert.nash_gap) else None
            out.certified = cert.certified
        return out

    def close(self) -> None:
        """Nothing to release in-process."""
