"""Per-agent costs ``J_i = S_i(x_T) + sum_k L_i(x_k, u_k)``.

A cost is evaluated on a :class:`StageView`: the symbolic states and inputs
of *every* agent at one stage, plus every agent's goal.  A well-formed cost of
agent ``i`` reads only ``view.x[i]``, ``view.u[i]`` and goals; whether it does
is not assumed but checked symbolically by
:func:`potgame_planner.potential.check_potential_structure` (Theorem 2 of the
paper needs it).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class StageView:
    """Symbolic variables of all agents at one stage.

    Attributes
    ----------
    x : mapping name -> SX (n_j, 1)
        Every agent's state at this stage.
    u : mapping name -> SX (m_j, 1) or None
        Every agent's input (``None`` at the terminal stage).
    goal : mapping name -> SX (n_j, 1)
        Every agent's goal state (a run-time parameter of the OCP).
    me : str
        The agent whose cost is being evaluated.
    """

    x: Mapping[str, ca.SX]
    u: Mapping[str, ca.SX] | None
    goal: Mapping[str, ca.SX]
    me: str

    @property
    def x_own(self) -> ca.SX:
        return self.x[self.me]

    @property
    def u_own(self) -> ca.SX:
        if self.u is None:
            raise ValueError("inputs are not defined at the terminal stage")
        return self.u[self.me]

    @property
    def goal_own(self) -> ca.SX:
        return self.goal[self.me]


class QuadraticCost:
    """The paper's goal-tracking cost.

    ``L_i = 1/2 (x - g)' Q (x - g) + 1/2 u' R u`` and
    ``S_i = 1/2 (x_T - g)' Qf (x_T - g)`` with diagonal ``Q``, ``R``, ``Qf``.

    Parameters
    ----------
    Q, Qf : array_like (n_i,)
        Diagonals of the running and terminal state weights (>= 0).
    R : array_like (m_i,)
        Diagonal of the input weight (>= 0).
    """

    def __init__(self, Q, R, Qf):
        self.Q = np.asarray(Q, dtype=float)
        self.R = np.asarray(R, dtype=float)
        self.Qf = np.asarray(Qf, dtype=float)
        for label, w in (("Q", self.Q), ("R", self.R), ("Qf", self.Qf)):
            if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w < 0):
                raise ValueError(f"{label} must be a vector of finite non-negative weights")

    def running(self, view: StageView) -> ca.SX:
        e = view.x_own - view.goal_own
        u = view.u_own
        return 0.5 * ca.dot(e, ca.DM(self.Q) * e) + 0.5 * ca.dot(u, ca.DM(self.R) * u)

    def terminal(self, view: StageView) -> ca.SX:
        e = view.x_own - view.goal_own
        return 0.5 * ca.dot(e, ca.DM(self.Qf) * e)


class CustomCost:
    """A cost given as two CasADi-expression callables.

    Parameters
    ----------
    running : callable ``(StageView) -> SX scalar``
        Running cost ``L_i`` at stages ``0..T-1``.
    terminal : callable ``(StageView) -> SX scalar``, optional
        Terminal cost ``S_i``; zero when omitted.

    The callables see every agent's variables so that games outside the
    potential class can be written down; the structure check then rejects
    them with the offending variable named.
    """

    def __init__(self, running: Callable[[StageView], ca.SX],
                 terminal: Callable[[StageView], ca.SX] | None = None):
        self._running = running
        self._terminal = terminal

    def running(self, view: StageView) -> ca.SX:
        return self._running(view)

    def terminal(self, view: StageView) -> ca.SX:
        return self._terminal(view) if self._terminal is not None else ca.SX(0)
