"""Time-indexed plans and the setpoints sampled from them.

A :class:`Plan` is one solved horizon of the potential OCP stamped with the
time ``t0`` of its initial state: state ``k`` is where the plan puts an
agent at time ``t0 + k dt``.  :func:`sample` turns a drone's part of a plan
into a streaming :class:`Setpoint` at any time ``t`` (what Crazyswarm2's
``cmd_full_state`` carries): position and yaw interpolated linearly between
the plan's states, velocity from the plan's inputs (the drone model is a
single integrator, so the input over step ``k`` *is* the velocity), and an
acceleration feed-forward from finite differences of those velocities.
Velocity and acceleration are clipped to given norms.

The drone state layout is ``[px, py, pz, roll, pitch, yaw]`` (m, rad), world
frame (ENU); the input layout is the rates of those components (m/s, rad/s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Dict, Mapping, Tuple

import numpy as np


@dataclass(frozen=True)
class Setpoint:
    """A full-state setpoint of one drone, world frame.

    Attributes
    ----------
    position : ndarray (3,)
        m.
    velocity : ndarray (3,)
        m/s.
    acceleration : ndarray (3,)
        m/s^2 (feed-forward).
    yaw : float
        rad.
    """

    position: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw: float = 0.0

    @classmethod
    def hold(cls, position, yaw: float = 0.0) -> "Setpoint":
        """Hover at ``position`` (m) with zero velocity and acceleration."""
        return cls(np.asarray(position, float).reshape(3).copy(), np.zeros(3), np.zeros(3),
                   float(yaw))


@dataclass(frozen=True)
class Plan:
    """One solved horizon, time-indexed.

    Attributes
    ----------
    t0 : float
        Time (s) of state index 0: the start of the planning cycle whose
        latest measurements form state 0 (they are at most
        ``pose_timeout_s`` older than that).
    dt : float
        Step length (s).
    states : dict name -> ndarray (T+1, n_i)
        Every agent's planned (drones) or predicted (humans) states.
    inputs : dict name -> ndarray (T, m_i)
    """

    t0: float
    dt: float
    states: Dict[str, np.ndarray]
    inputs: Dict[str, np.ndarray]

    @property
    def horizon(self) -> int:
        """Number of steps T."""
        return next(iter(self.inputs.values())).shape[0]

    @property
    def end(self) -> float:
        """Time (s) of the last state, ``t0 + T dt``."""
        return self.t0 + self.horizon * self.dt

    def covers(self, t: float) -> bool:
        """Whether ``t`` (s) lies before the end of the plan."""
        return t < self.end

    def times(self) -> np.ndarray:
        """Time stamps (s) of the states, shape (T+1,)."""
        return self.t0 + self.dt * np.arange(self.horizon + 1)

    def shifted(self, steps: int, x0: Mapping[str, np.ndarray] | None = None,
                dynamics: Mapping[str, Callable] | None = None
                ) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
        """Initial guess for a later solve: drop ``steps`` steps, extend the tail.

        The last input is repeated for the ``steps`` new stages; with
        ``dynamics`` the new states are rolled out with it, so the tail is a
        trajectory of the model; without, the last state is repeated.

        Parameters
        ----------
        steps : int
            Whole steps elapsed since ``t0`` (clipped to ``0..T``).
        x0 : mapping name -> ndarray (n_i,), optional
            Overwrites state 0 of the guess (the new measured initial state).
        dynamics : mapping name -> callable, optional
            ``f(x, u) -> x_next`` per agent (e.g. ``Dynamics.discrete(dt)``);
            agents without an entry repeat their last state.

        Returns
        -------
        states : dict name -> ndarray (T+1, n_i)
        inputs : dict name -> ndarray (T, m_i)
        """
        T = self.horizon
        s = int(min(max(steps, 0), T))
        dynamics = dynamics or {}
        states, inputs = {}, {}
        for name, X in self.states.items():
            X = np.asarray(X, float)
            U = np.asarray(self.inputs[name], float)
            Us = np.vstack([U[s:], np.repeat(U[-1:], s, axis=0)])
            f = dynamics.get(name)
            tail = [X[-1]]
            for _ in range(s):
                tail.append(np.asarray(f(tail[-1], U[-1]), float).ravel() if f else X[-1])
            Xs = np.vstack([X[s:], np.array(tail[1:]).reshape(s, X.shape[1])])
            if x0 is not None and name in x0:
                Xs[0] = np.asarray(x0[name], float)
            states[name], inputs[name] = Xs, Us
        return states, inputs


def _clip_norm(v: np.ndarray, limit: float) -> np.ndarray:
    if limit <= 0 or not math.isfinite(limit):
        return v
    n = float(np.linalg.norm(v))
    return v * (limit / n) if n > limit else v


def sample(plan: Plan, name: str, t: float, max_speed: float = math.inf,
           max_accel: float = math.inf) -> Setpoint:
    """The setpoint of drone ``name`` at time ``t`` from ``plan``.

    Within ``[t0, end)``: with ``k = floor((t - t0) / dt)`` and fraction
    ``s``, position and yaw are ``X_k + s (X_{k+1} - X_k)``, the velocity is
    ``U_k[:3]`` (the integrator's input over step k), and the acceleration is
    the slope of the velocity profile through the step midpoints,
    ``(U_{j+1} - U_j) / dt`` with ``j = floor((t - t0)/dt - 1/2)`` clipped to
    ``0..T-2`` (zero for T = 1).  Before ``t0`` the plan's first state is
    used; from ``end`` on the plan's last state with zero velocity and
    acceleration (a hover at the plan's end).

    Parameters
    ----------
    t : float
        Time (s, same clock as ``plan.t0``).
    max_speed, max_accel : float
        Norm limits of the returned velocity (m/s) and acceleration (m/s^2).
    """
    X = np.asarray(plan.states[name], float)
    U = np.asarray(plan.inputs[name], float)
    T, dt = U.shape[0], plan.dt
    tau = (t - plan.t0) / dt
    if tau >= T:
        return Setpoint.hold(X[T, :3], X[T, 5])
    tau = max(tau, 0.0)
    k = min(int(math.floor(tau)), T - 1)
    s = tau - k
    pos = X[k, :3] + s * (X[k + 1, :3] - X[k, :3])
    yaw = float(X[k, 5] + s * (X[k + 1, 5] - X[k, 5]))
    vel = _clip_norm(U[k, :3].copy(), max_speed)
    if T >= 2:
        j = min(max(int(math.floor(tau - 0.5)), 0), T - 2)
        acc = (U[j + 1, :3] - U[j, :3]) / dt
    else:
        acc = np.zeros(3)
    return Setpoint(pos, vel, _clip_norm(acc, max_accel), yaw)
