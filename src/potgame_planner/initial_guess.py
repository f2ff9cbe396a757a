"""Default initial guesses for the trajectory OCP.

A straight line from start to goal for every agent is the obvious guess, but
in symmetric scenes (the four-unicycle diagonal swap) it sends every agent
through the same point at the same time, where the gradients of all distance
constraints vanish or cancel.  We bow each agent's path to its right by
``bow x |goal - start|`` (a sine bump over the horizon), which breaks the
symmetry consistently ("keep right") without biasing the optimum.
"""
from __future__ import annotations

from typing import Dict, Mapping

import numpy as np

from .game import Game


def _wrap(angle):
    return (angle + np.pi) % (2 * np.pi) - np.pi


def straight_bowed_guess(game: Game, x0: Mapping[str, np.ndarray],
                         goals: Mapping[str, np.ndarray], bow: float = 0.1):
    """Initial states and inputs per agent.

    Parameters
    ----------
    x0, goals : mapping name -> ndarray (n_i,)
    bow : float
        Lateral offset at mid-horizon as a fraction of the start-goal distance.

    Returns
    -------
    states : dict name -> ndarray (T+1, n_i)
    inputs : dict name -> ndarray (T, m_i), clipped to the agent's input bounds
    """
    T, dt = game.horizon, game.dt
    s = np.linspace(0.0, 1.0, T + 1)[:, None]
    states: Dict[str, np.ndarray] = {}
    inputs: Dict[str, np.ndarray] = {}
    for agent in game.agents:
        dyn = agent.dynamics
        a = np.asarray(x0[agent.name], float)
        b = np.asarray(goals[agent.name], float)
        X = a + s * (b - a)
        pos = list(dyn.position_indices[:2])
        if len(pos) == 2:
            d = b[pos] - a[pos]
            length = float(np.linalg.norm(d))
            if length > 1e-9:
                right = np.array([d[1], -d[0]]) / length
                X[:, pos] += bow * length * np.sin(np.pi * s) * right
        h = dyn.heading_index
        if dyn.kind in ("unicycle", "human"):
            dp = np.diff(X[:, pos], axis=0)
            moving = np.linalg.norm(dp, axis=1) > 1e-9
            heading = np.where(moving, np.arctan2(dp[:, 1], dp[:, 0]), a[h])
            # theta_k drives step k; unwrap from the given initial heading so
            # that no step turns by more than pi.
            theta = np.empty(T + 1)
            theta[0] = a[h]
            for k in range(1, T):
                theta[k] = theta[k - 1] + _wrap(heading[k] - theta[k - 1])
            theta[T] = theta[T - 1]
            X[:, h] = theta
            U = np.zeros((T, dyn.input_dim))
            U[:, 0] = np.linalg.norm(dp, axis=1) / dt
            U[:, 1] = np.diff(theta) / dt
        else:
            U = np.diff(X, axis=0) / dt
        lo, hi = agent.input_bounds()
        states[agent.name] = X
        inputs[agent.name] = np.clip(U, lo, hi)
    return states, inputs


def hold_guess(game: Game, x0: Mapping[str, np.ndarray]):
    """Every agent stays at its start with zero input (for receding-horizon cold starts)."""
    T = game.horizon
    states = {a.name: np.tile(np.asarray(x0[a.name], float), (T + 1, 1)) for a in game.agents}
    inputs = {a.name: np.zeros((T, a.dynamics.input_dim)) for a in game.agents}
    return states, inputs
