"""The result of one solve, and numeric evaluations on trajectories."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Mapping, Tuple

import numpy as np

from .constraints import CylinderClearance, FixedDistance, MinDistance
from .game import Game


@dataclass
class Solution:
    """Trajectories and diagnostics of one OCP solve.

    Attributes
    ----------
    status : str
        ``"solved"`` or a failure word (``infeasible``, ``max_iter``,
        ``timeout``, ``restoration_failed``, ...).  ``"solved"`` means the
        solver converged and ``max_violation <= feasibility_tol``.
    solver_status : str
        The backend's own return status.
    iterations : int
    solve_time_s : float
        Wall time of the solver call only (s).
    backend : str
    states : dict name -> ndarray (T+1, n_i)
    inputs : dict name -> ndarray (T, m_i)
    costs : dict name -> float
        Each agent's own cost ``J_i`` on these trajectories.
    objective : float
        The value the solver minimised (the potential for the joint OCP).
    max_violation : float
        Largest violation of dynamics, bounds and constraints.
    min_distances : dict label -> float
        For each distance-type constraint, the smallest (min-distance,
        clearance) or farthest-from-nominal (fixed distance: the distance
        with the largest error) value over steps 1..T, in metres.
    w, lam_g, lam_x : ndarray
        Raw primal/dual vectors, for warm starts.
    certificate : Certificate or None
        Filled in by :meth:`potgame_planner.certificate.EquilibriumCertifier.certify`.
    certificate_rounds : int
        Joint solves :func:`potgame_planner.certificate.solve_certified` used.
    altro_warm, altro_stats
        ``altro`` backend only: its warm-start state (inputs, multipliers,
        penalties; :class:`potgame_planner.altro.auglag.AltroWarmStart`) and
        iteration statistics.
    """

    status: str
    solver_status: str
    iterations: int
    solve_time_s: float
    backend: str
    states: Dict[str, np.ndarray]
    inputs: Dict[str, np.ndarray]
    costs: Dict[str, float]
    objective: float
    max_violation: float
    min_distances: Dict[str, float]
    w: np.ndarray
    lam_g: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    free: Tuple[str, ...] = ()
    certificate: object = field(default=None)
    certificate_rounds: int = 0
    altro_warm: object = None
    altro_stats: dict | None = None

    @property
    def success(self) -> bool:
        return self.status == "solved"

    def summary(self) -> str:
        lines = [f"status {self.status} ({self.backend}: {self.solver_status}), "
                 f"{self.iterations} iterations, {1e3 * self.solve_time_s:.1f} ms, "
                 f"max violation {self.max_violation:.2e}"]
        for label, d in self.min_distances.items():
            lines.append(f"  {label}: {d:.4f} m")
        lines.append("  costs: " + ", ".join(f"{n} {c:.4f}" for n, c in self.costs.items()))
        return "\n".join(lines)

    def to_dict(self) -> dict:
        out = {
            "status": self.status,
            "solver_status": self.solver_status,
            "backend": self.backend,
            "solve_time_s": self.solve_time_s,
            "iterations": self.iterations,
            "objective": self.objective,
            "max_violation": self.max_violation,
            "agents": {n: {"x": self.states[n].tolist(), "u": self.inputs[n].tolist(),
                           "cost": self.costs[n]} for n in self.states},
            "min_distance": dict(self.min_distances),
        }
        if self.certificate is not None:
            out.update(self.certificate.to_dict())
            out["certificate_rounds"] = self.certificate_rounds
        return out


def evaluate_costs(game: Game, potential, states: Mapping[str, np.ndarray],
                   inputs: Mapping[str, np.ndarray],
                   goals: Mapping[str, np.ndarray]) -> Dict[str, float]:
    """Each agent's own cost ``J_i`` on joint trajectories (numeric)."""
    T = game.horizon
    X = np.vstack([np.asarray(states[a.name], float).reshape(T + 1, -1).T for a in game.agents])
    U = np.vstack([np.asarray(inputs[a.name], float).reshape(T, -1).T for a in game.agents])
    costs = potential.agent_costs(X, U, game.stack(goals))
    return {a.name: float(c) for a, c in zip(game.agents, costs)}


def min_distances(game: Game, states: Mapping[str, np.ndarray]) -> Dict[str, float]:
    """Per distance-type constraint: the worst value over steps 1..T (m)."""
    out = {}
    for c in game.constraints:
        if not isinstance(c, (MinDistance, CylinderClearance, FixedDistance)):
            continue
        d = c.distance({n: np.asarray(states[n], float)[1:] for n in c.agents})
        if isinstance(c, FixedDistance):
            out[c.label()] = float(d[np.argmax(np.abs(d - c.length))])
        else:
            out[c.label()] = float(d.min())
    return out
