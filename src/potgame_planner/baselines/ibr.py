"""Iterative best response (IBR): Gauss-Seidel over the players' own OCPs.

Each sweep visits the agents in order; agent ``i`` solves its own
constrained OCP (its cost, dynamics and bounds, every constraint that
involves it) with every other agent's latest trajectory fixed, warm-started
at its own current trajectory, and adopts the result.  The sweeps stop when
no agent's states moved by more than ``tol`` (max abs difference over steps
and components) in a sweep in which every best response solved; reaching
``max_sweeps`` is a failure.

A best response can be infeasible (e.g. another agent's fixed trajectory,
still colliding from the initial guess, passes through this agent's start):
the agent then keeps its previous trajectory, the failure is counted in
:attr:`IterativeBestResponse.last_stats`, and the sweep cannot count as
converged.

For a potential game each adopted best response lowers the potential, so the
sweeps descend it; they stop at a point where no agent's *local* solver
improves, which the certificate then checks.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Dict, Mapping, Tuple

import numpy as np

from ..game import Game
from ..initial_guess import straight_bowed_guess
from ..ocp import TrajectoryOCP
from ..potential import build_potential
from ..settings import SolverSettings
from ..solution import Solution, evaluate_costs, min_distances
from . import JointResiduals


@dataclass
class IBRSettings:
    """Options of :class:`IterativeBestResponse`.

    Attributes
    ----------
    max_sweeps : int
        Cap on sweeps (one best response per agent each); reaching it is a failure.
    tol : float
        Converged when no agent's states change by more than this in a sweep
        (m for positions, rad for headings).
    feasibility_tol : float
        ``"solved"`` also needs the joint violation (dynamics, constraints,
        bounds) to be at most this.
    max_time : float
        Wall-clock cap of one solve in seconds (0 = none).
    """

    max_sweeps: int = 30
    tol: float = 1e-4
    feasibility_tol: float = 1e-5
    max_time: float = 0.0

    def validate(self) -> None:
        if not isinstance(self.max_sweeps, int) or self.max_sweeps < 1:
            raise ValueError(f"ibr.max_sweeps must be a positive integer, got {self.max_sweeps!r}")
        for name in ("tol", "feasibility_tol"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ibr.{name} must be positive")
        if self.max_time < 0:
            raise ValueError("ibr.max_time must be >= 0")


class IterativeBestResponse:
    """IBR for a :class:`Game`; builds one best-response OCP per agent, once.

    Parameters
    ----------
    game : Game
    settings : SolverSettings, optional
        Settings of every best-response solve (backend, tolerances,
        ``init_bow`` of the default initial guess).
    ibr : IBRSettings, optional

    Attributes
    ----------
    best_response : dict name -> TrajectoryOCP
        Agent ``i``'s own OCP (``free=[i]``), the others as parameters.
    build_time_s : float
    last_stats : dict
        Of the last :meth:`solve`: ``sweeps``, ``best_responses``,
        ``best_response_failures`` (per agent), ``solver_iterations``,
        ``nlp_time_s`` (time inside the NLP solver calls; the rest of the
        solve time is per-best-response bookkeeping in Python),
        ``last_change`` (max state change of the last sweep), ``reason``.
    """

    def __init__(self, game: Game, settings: SolverSettings | None = None,
                 ibr: IBRSettings | None = None):
        self.game = game
        self.settings = settings if settings is not None else SolverSettings()
        self.ibr = ibr if ibr is not None else IBRSettings()
        self.ibr.validate()
        t0 = time.perf_counter()
        self.potential = build_potential(game, check=False)
        self.best_response = {a.name: TrajectoryOCP(game, self.settings, free=[a.name],
                                                    check_structure=False)
                              for a in game.agents}
        self.residuals = JointResiduals(game)
        self.build_time_s = time.perf_counter() - t0
        self.last_stats: Dict[str, object] = {}

    def solve(self, x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
              initial: Tuple[Mapping, Mapping] | None = None) -> Solution:
        """Run the sweeps from ``initial`` (default: the bowed straight-line guess).

        Parameters
        ----------
        x0, goals : mapping name -> ndarray (n_i,)
        initial : (states, inputs), optional
            Per agent, arrays (T+1, n_i) and (T, m_i).

        Returns
        -------
        Solution
            ``backend == "ibr"``; ``iterations`` counts sweeps; ``status`` is
            ``"solved"``, ``"max_sweeps"``, ``"timeout"`` or ``"infeasible"``.
        """
        game, opt = self.game, self.ibr
        if initial is None:
            initial = straight_bowed_guess(game, x0, goals, self.settings.init_bow)
        states = {n: np.array(initial[0][n], float) for n in game.names}
        inputs = {n: np.array(initial[1][n], float) for n in game.names}
        failures = {n: 0 for n in game.names}
        solves = iters = sweep = 0
        nlp_time = 0.0
        converged, reason, change = False, "max_sweeps", np.inf
        t0 = time.perf_counter()
        for sweep in range(1, opt.max_sweeps + 1):
            change, all_solved = 0.0, True
            for name, br in self.best_response.items():
                others = [n for n in game.names if n != name]
                r = br.solve(x0, goals, initial=({name: states[name]}, {name: inputs[name]}),
                             fixed_states={n: states[n] for n in others},
                             fixed_inputs={n: inputs[n] for n in others})
                solves += 1
                iters += max(r.iterations, 0)
                nlp_time += r.solve_time_s
                if not r.success:
                    failures[name] += 1
                    all_solved = False
                    continue
                change = max(change, float(np.max(np.abs(r.states[name] - states[name]))))
                states[name], inputs[name] = r.states[name], r.inputs[name]
            if all_solved and change <= opt.tol:
                converged, reason = True, "converged"
                break
            if opt.max_time and time.perf_counter() - t0 > opt.max_time:
                reason = "timeout"
                break
        elapsed = time.perf_counter() - t0
        self.last_stats = {"sweeps": sweep, "best_responses": solves,
                           "best_response_failures": failures, "solver_iterations": iters,
                           "nlp_time_s": nlp_time,
                           "last_change": change, "reason": reason}
        viol = self.residuals.violation(states, inputs, x0)
        if converged and viol > opt.feasibility_tol:
            status = "infeasible"
        else:
            status = "solved" if converged else reason
        costs = evaluate_costs(game, self.potential, states, inputs, goals)
        return Solution(status=status, solver_status=reason, iterations=sweep,
                        solve_time_s=elapsed, backend="ibr", states=states, inputs=inputs,
                        costs=costs, objective=float(sum(costs.values())), max_violation=viol,
                        min_distances=min_distances(game, states), w=np.zeros(0),
                        free=game.names)
