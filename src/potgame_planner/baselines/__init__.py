"""Game solvers that do *not* use the potential shortcut, for comparison.

* :class:`~potgame_planner.baselines.algames.AlgamesSolver` -- ALGAMES
  (Le Cleac'h, Schwager, Manchester): Newton's method on the stacked
  first-order conditions of every player's augmented Lagrangian.
* :class:`~potgame_planner.baselines.ibr.IterativeBestResponse` -- iterative
  best response (Gauss-Seidel over the players' own constrained OCPs).

Both return a :class:`potgame_planner.solution.Solution` so that
:class:`potgame_planner.certificate.EquilibriumCertifier` can check the result
exactly as it checks the potential OCP's.  :class:`JointResiduals` measures
feasibility of joint trajectories the same way for every method.
"""
from __future__ import annotations

from typing import Mapping

import casadi as ca
import numpy as np

from ..constraints import INPUT, STATE
from ..game import Game


def stack_trajectories(game: Game, states: Mapping[str, np.ndarray],
                       inputs: Mapping[str, np.ndarray]):
    """Per-agent trajectories -> joint arrays.

    Parameters
    ----------
    states : mapping name -> ndarray (T+1, n_i)
    inputs : mapping name -> ndarray (T, m_i)

    Returns
    -------
    X : ndarray (n, T+1)
        Joint states, one column per step.
    U : ndarray (m, T)
        Joint inputs.
    """
    T = game.horizon
    X = np.vstack([np.asarray(states[a.name], float).reshape(T + 1, -1).T for a in game.agents])
    U = np.vstack([np.asarray(inputs[a.name], float).reshape(T, -1).T for a in game.agents])
    return X, U


def split_trajectories(game: Game, X: np.ndarray, U: np.ndarray):
    """Joint arrays ``X`` (n, T+1), ``U`` (m, T) -> per-agent ``(T+1, n_i)``, ``(T, m_i)``."""
    xs, us = game.state_slices(), game.input_slices()
    return ({a: np.array(X[s].T) for a, s in xs.items()},
            {a: np.array(U[s].T) for a, s in us.items()})


class JointResiduals:
    """Dynamics defects, constraint values and bound violations of joint trajectories.

    One CasADi function, built once per game, shared by every benchmark
    method so that "violation" means the same for all of them: the largest
    of ``|X_0 - x0|``, ``|X_{k+1} - f(X_k, U_k)|``, ``max(g, 0)``, ``|h|`` and
    the box-bound excesses (metres for distance constraints, SI otherwise).
    """

    def __init__(self, game: Game):
        self.game = game
        T, n, m = game.horizon, game.state_dim, game.input_dim
        X = ca.SX.sym("X", n, T + 1)
        U = ca.SX.sym("U", m, T)
        x0 = ca.SX.sym("x0", n)
        F = game.joint_step().map(T)
        defects = [ca.vec(X[:, 0] - x0), ca.vec(X[:, 1:] - F(X[:, :T], U))]
        ineq, eq = [], []
        for c in game.constraints:
            rng = range(1, T + 1) if c.stage == STATE else range(T)
            for k in rng:
                e = c.expr(game.split_state(X[:, k]),
                           game.split_input(U[:, k]) if c.stage == INPUT else None)
                (eq if c.equality else ineq).append(ca.vec(e))
        self._f = ca.Function("joint_residuals", [X, U, x0],
                              [ca.vertcat(*defects), ca.vertcat(*ineq, ca.SX.zeros(0, 1)),
                               ca.vertcat(*eq, ca.SX.zeros(0, 1))])
        lo = [a.state_bounds()[0] for a in game.agents]
        hi = [a.state_bounds()[1] for a in game.agents]
        self._xlo, self._xhi = np.concatenate(lo)[:, None], np.concatenate(hi)[:, None]
        lo = [a.input_bounds()[0] for a in game.agents]
        hi = [a.input_bounds()[1] for a in game.agents]
        self._ulo, self._uhi = np.concatenate(lo)[:, None], np.concatenate(hi)[:, None]

    def violation(self, states: Mapping[str, np.ndarray], inputs: Mapping[str, np.ndarray],
                  x0: Mapping[str, np.ndarray]) -> float:
        """Largest violation (>= 0) of joint trajectories from initial state ``x0``.

        ``inf`` for non-finite trajectories (as :meth:`TrajectoryOCP.violation`).
        """
        X, U = stack_trajectories(self.game, states, inputs)
        d, g, h = (np.asarray(v).reshape(-1) for v in self._f(X, U, self.game.stack(x0)))
        parts = [np.abs(d), np.maximum(g, 0.0), np.abs(h),
                 np.maximum(self._xlo - X[:, 1:], 0.0).ravel(),
                 np.maximum(X[:, 1:] - self._xhi, 0.0).ravel(),
                 np.maximum(self._ulo - U, 0.0).ravel(), np.maximum(U - self._uhi, 0.0).ravel()]
        worst = np.max([np.max(p, initial=0.0) for p in parts])   # np.max keeps NaN
        return float(worst) if np.isfinite(worst) else float("inf")
