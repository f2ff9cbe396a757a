"""The potential of Theorem 2 and the structure check that licenses it.

If each agent's running and terminal costs depend only on its own states and
inputs, the game is a constrained dynamic potential game with
``P(x, u) = sum_i L_i(x^i, u^i)`` and ``R(x) = sum_i S_i(x^i)``, and a
minimiser of ``R(x_T) + sum_k P(x_k, u_k)`` under the dynamics and the shared
constraints is a generalized Nash equilibrium.  :func:`check_potential_structure`
verifies the premise symbolically from the Jacobian sparsity of each cost; it
never assumes it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict

import casadi as ca
import numpy as np

from .game import Game


class NotAPotentialGameError(ValueError):
    """A cost depends on another agent's variables, so Theorem 2 does not apply."""


@dataclass(frozen=True)
class Potential:
    """Symbolic per-agent costs and the potential, as CasADi functions.

    All functions take joint vectors: ``x`` (n,), ``u`` (m,), ``goal`` (n,).

    Attributes
    ----------
    running : Function ``(x, u, goal) -> P``
    terminal : Function ``(x, goal) -> R``
    agent_running : dict name -> Function ``(x, u, goal) -> L_i``
    agent_terminal : dict name -> Function ``(x, goal) -> S_i``
    """

    running: ca.Function
    terminal: ca.Function
    agent_running: Dict[str, ca.Function]
    agent_terminal: Dict[str, ca.Function]
    _trajectory_costs: Dict[int, ca.Function] = field(default_factory=dict, repr=False,
                                                      compare=False)

    def agent_costs(self, X, U, goal) -> np.ndarray:
        """Every agent's own cost ``J_i`` on joint trajectories, in one call.

        Parameters
        ----------
        X : array (n, T+1)
            Joint states, column k = step k.
        U : array (m, T)
            Joint inputs.
        goal : array (n,)
            Joint goal.

        Returns
        -------
        ndarray (number of agents,)
            ``sum_k L_i(x_k, u_k) + S_i(x_T)`` per agent, in the game's order.
            The CasADi function of each horizon ``T`` is built once and
            kept: ``swarm_eight``'s 12 agents, T = 5, 0.12 ms per call
            against 1.6 ms with a ``map`` built per agent and call.
        """
        U = np.asarray(U, float)
        T = U.shape[1]
        f = self._trajectory_costs.get(T)
        if f is None:
            f = self._trajectory_costs[T] = self._costs_function(T)
        return np.asarray(f(np.asarray(X, float), U, np.asarray(goal, float))).reshape(-1)

    def _costs_function(self, T: int) -> ca.Function:
        x = ca.MX.sym("X", self.running.size1_in(0), T + 1)
        u = ca.MX.sym("U", self.running.size1_in(1), T)
        g = ca.MX.sym("goal", self.running.size1_in(2))
        G = ca.repmat(g, 1, T)
        J = [ca.sum2(self.agent_running[n].map(T)(x[:, :T], u, G))
             + self.agent_terminal[n](x[:, T], g) for n in self.agent_running]
        return ca.Function(f"agent_costs_T{T}", [x, u, g], [ca.vertcat(*J)],
                           ["X", "U", "goal"], ["J"])


def build_potential(game: Game, check: bool = True) -> Potential:
    """Build ``P`` and ``R`` (sums of the agents' costs); check the structure first."""
    x = ca.SX.sym("x", game.state_dim)
    u = ca.SX.sym("u", game.input_dim)
    g = ca.SX.sym("goal", game.state_dim)
    run, term = {}, {}
    for a in game.agents:
        L = a.cost.running(game.stage_view(x, u, g, a.name))
        S = a.cost.terminal(game.stage_view(x, None, g, a.name))
        run[a.name] = ca.Function(f"L_{a.name}", [x, u, g], [L], ["x", "u", "goal"], ["L"])
        term[a.name] = ca.Function(f"S_{a.name}", [x, g], [S], ["x", "goal"], ["S"])
    if check:
        _check(game, x, u, run, term)
    P = sum((run[n](x, u, g) for n in game.names), ca.SX(0))
    R = sum((term[n](x, g) for n in game.names), ca.SX(0))
    return Potential(ca.Function("P", [x, u, g], [P], ["x", "u", "goal"], ["P"]),
                     ca.Function("R", [x, g], [R], ["x", "goal"], ["R"]), run, term)


def check_potential_structure(game: Game) -> None:
    """Raise :class:`NotAPotentialGameError` unless every cost is own-variable only."""
    build_potential(game, check=True)


def _check(game: Game, x, u, run, term) -> None:
    xs, us = game.state_slices(), game.input_slices()
    g = ca.SX.sym("goal", game.state_dim)
    for a in game.agents:
        L = run[a.name](x, u, g)
        S = term[a.name](x, g)
        for label, expr, variables in (("running", L, (("state", x, xs), ("input", u, us))),
                                       ("terminal", S, (("state", x, xs),))):
            for kind, sym, slices in variables:
                if expr.is_constant():
                    continue
                jac = ca.jacobian(expr, sym).sparsity()
                used = {c for c in range(sym.numel()) if jac.has_nz(0, c)}
                for other in game.agents:
                    if other.name == a.name:
                        continue
                    s = slices[other.name]
                    hit = sorted(i - s.start for i in used if s.start <= i < s.stop)
                    if hit:
                        names = (other.dynamics.state_names if kind == "state"
                                 else other.dynamics.input_names)
                        comp = ", ".join(f"{kind}[{i}] ({names[i]})" for i in hit)
                        raise NotAPotentialGameError(
                            f"agent {a.name!r}'s {label} cost depends on agent "
                            f"{other.name!r}'s {comp}; Theorem 2 needs each agent's cost to "
                            f"depend only on its own states and inputs (couple agents through "
                            f"shared constraints instead)")
