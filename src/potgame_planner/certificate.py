"""The equilibrium certificate: is a joint solution a generalized Nash equilibrium?

Two checks, reported separately (a KKT point of the potential OCP can be a
merely *local* equilibrium):

1. **Own KKT residual** of each agent: the Lagrangian gradient over agent
   ``i``'s variables with the shared multipliers of the joint solve.  Theorem 2
   guarantees it is ~0 at any KKT point of the potential OCP.
2. **Best-response gap**: with every other agent's trajectory fixed, solve
   agent ``i``'s own constrained OCP (its cost, its dynamics and bounds, every
   constraint that involves it, the others as constants) and report
   ``nash_gap_i = J_i(solution) - J_i(best response)``.  At a GNE no agent can
   improve, so the gap is ~0 up to solver tolerance (it can be slightly
   negative when the best-response solve stops at a worse local point).

Because ``P - J_i`` does not depend on agent ``i``'s variables, an improving
best response lowers the potential by exactly the gap; :func:`solve_certified`
uses that to restart the joint solve from the improved point.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Mapping

import numpy as np

from .game import Game
from .initial_guess import straight_bowed_guess
from .ocp import PotentialOCP, TrajectoryOCP
from .settings import SolverSettings
from .solution import Solution


@dataclass
class Certificate:
    """Result of :meth:`EquilibriumCertifier.certify`.

    Attributes
    ----------
    nash_gap_per_agent : dict name -> float or None
        ``J_i(solution) - J_i(best response)``; ``None`` if agent ``i``'s
        best-response solve failed.
    best_response_cost_per_agent : dict name -> float or None
    nash_gap : float
        ``max_i gap_i / max(1, |J_i|)`` (``inf`` if any best response failed).
    kkt_residual_per_agent : dict name -> float
        Own stationarity residual with the joint multipliers (inf-norm).
    tol : float
        Relative gap tolerance for ``certified``.
    certified : bool
        Every best response solved and ``nash_gap <= tol`` and the candidate
        is feasible.
    best_responses : dict name -> Solution
    """

    nash_gap_per_agent: Dict[str, float | None]
    best_response_cost_per_agent: Dict[str, float | None]
    nash_gap: float
    kkt_residual_per_agent: Dict[str, float]
    tol: float
    certified: bool
    best_responses: Dict[str, Solution]

    def to_dict(self) -> dict:
        return {"nash_gap_per_agent": self.nash_gap_per_agent,
                "best_response_cost_per_agent": self.best_response_cost_per_agent,
                "nash_gap": self.nash_gap if np.isfinite(self.nash_gap) else None,
                "kkt_residual_per_agent": self.kkt_residual_per_agent,
                "certified": self.certified, "certificate_tol": self.tol}

    def summary(self) -> str:
        parts = []
        for n, gap in self.nash_gap_per_agent.items():
            g = "failed" if gap is None else f"{gap:+.2e}"
            parts.append(f"{n} gap {g} kkt {self.kkt_residual_per_agent.get(n, float('nan')):.1e}")
        verdict = "certified GNE" if self.certified else "NOT certified"
        return f"{verdict}: nash_gap {self.nash_gap:.2e} (tol {self.tol:g}); " + "; ".join(parts)


class EquilibriumCertifier:
    """Builds every agent's best-response OCP once; certifies many solutions.

    Parameters
    ----------
    game : Game
    settings : SolverSettings, optional
        Settings of the best-response solves (default: the joint settings
        with a tighter tolerance).
    tol : float
        Relative gap tolerance.
    fresh_start : bool
        Also solve each best response from the default initial guess (not
        only warm-started at the candidate) and keep the better; catches
        improving deviations that are far from the candidate.
    """

    def __init__(self, game: Game, settings: SolverSettings | None = None, tol: float = 1e-4,
                 fresh_start: bool = True):
        self.game = game
        self.tol = float(tol)
        self.fresh_start = fresh_start
        s = settings if settings is not None else SolverSettings()
        br_settings = SolverSettings(**{**vars(s), "tol": min(s.tol, 1e-8)})
        self.best_response = {a.name: TrajectoryOCP(game, br_settings, free=[a.name])
                              for a in game.agents}

    def certify(self, solution: Solution, x0: Mapping[str, np.ndarray],
                goals: Mapping[str, np.ndarray], ocp: TrajectoryOCP | None = None) -> Certificate:
        """Certify ``solution`` (a joint solution from ``x0`` toward ``goals``)."""
        gaps, br_costs, brs = {}, {}, {}
        finite = all(np.all(np.isfinite(solution.states[n])) and
                     np.all(np.isfinite(solution.inputs[n])) for n in self.game.names)
        if not finite:
            # A non-finite candidate is no equilibrium; there is nothing to fix others to.
            none = {n: None for n in self.game.names}
            cert = Certificate(none, dict(none), float("inf"), {}, self.tol, False, {})
            solution.certificate = cert
            return cert
        rel = []
        guess_states, guess_inputs = straight_bowed_guess(self.game, x0, goals)
        for name, br in self.best_response.items():
            others = [n for n in self.game.names if n != name]
            fixed_x = {n: solution.states[n] for n in others}
            fixed_u = {n: solution.inputs[n] for n in others}
            starts = [({name: solution.states[name]}, {name: solution.inputs[name]})]
            if self.fresh_start:
                starts.append(({name: guess_states[name]}, {name: guess_inputs[name]}))
            best = None
            for initial in starts:
                r = br.solve(x0, goals, initial=initial, fixed_states=fixed_x,
                             fixed_inputs=fixed_u)
                if r.success and (best is None or r.costs[name] < best.costs[name]):
                    best = r
            if best is None:
                gaps[name] = br_costs[name] = None
                rel.append(np.inf)
                continue
            brs[name] = best
            J = solution.costs[name]
            br_costs[name] = best.costs[name]
            gaps[name] = J - best.costs[name]
            # A non-finite cost or gap can never certify (NaN is not <= tol).
            rel.append(gaps[name] / max(1.0, abs(J)) if np.isfinite(gaps[name]) else np.inf)
        kkt = {}
        if ocp is not None and solution.lam_g is not None and set(ocp.free) == set(self.game.names):
            p = ocp.params(x0, goals)
            kkt = ocp.kkt_residual(solution.w, p, solution.lam_g, solution.lam_x)
        nash_gap = float(np.max(rel))
        certified = bool(solution.success and np.isfinite(nash_gap) and nash_gap <= self.tol)
        cert = Certificate(gaps, br_costs, nash_gap, kkt, self.tol, certified, brs)
        solution.certificate = cert
        return cert


def solve_certified(ocp: PotentialOCP, certifier: EquilibriumCertifier,
                    x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
                    max_rounds: int = 3, initial=None, log=None) -> Solution:
    """Solve, certify, and if some agent can improve, descend and re-solve.

    An improving best response replaces that agent's trajectory (the result is
    feasible: the best response kept every constraint that involves the agent,
    and the others did not move), which lowers the potential by the gap; the
    joint solve restarted there ends at a better equilibrium.  Stops when the
    certificate holds or after ``max_rounds`` rounds (the last solution and its
    certificate are returned either way; ``solution.certificate.certified``
    tells which).
    """
    sol = ocp.solve(x0, goals, initial=initial)
    cert = certifier.certify(sol, x0, goals, ocp)
    rounds = 1
    while sol.success and not cert.certified and rounds < max_rounds:
        worst = max((n for n, g in cert.nash_gap_per_agent.items() if g is not None),
                    key=lambda n: cert.nash_gap_per_agent[n], default=None)
        if worst is None or worst not in cert.best_responses:
            break
        states, inputs = dict(sol.states), dict(sol.inputs)
        states[worst] = cert.best_responses[worst].states[worst]
        inputs[worst] = cert.best_responses[worst].inputs[worst]
        if log:
            log(f"certificate: agent {worst} improves by {cert.nash_gap_per_agent[worst]:.3e}; "
                f"re-solving from its best response")
        sol = ocp.solve(x0, goals, initial=(states, inputs))
        cert = certifier.certify(sol, x0, goals, ocp)
        rounds += 1
    sol.certificate_rounds = rounds
    return sol
