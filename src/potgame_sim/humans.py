"""Scripted humans: their walks (constant-speed or time-stamped) and their body.

:class:`WalkPath` (a constant-speed walk along a polyline) and
:class:`TimedPath` (piecewise-linear in time, with pauses) are pure
kinematics; :func:`path_for` picks the one a :class:`~potgame_sim.config.HumanConfig`
asks for. :class:`HumanBody` is a kinematic cylinder (mass 0, so drones
cannot push it) moved with ``resetBasePositionAndOrientation``, which is fine
for a kinematic body; it only calls ``path.at(t)``. The humans do not react
to the drones.

World frame (ENU), metres, seconds of sim time.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pybullet as pb

from .config import HumanConfig, check_knots
from .rotations import yaw_to_quat

_EPS = 1e-12


class WalkPath:
    """Constant-speed walk from ``start`` through ``waypoints`` to ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        Horizontal positions in m, world frame.
    waypoints : sequence of array_like, each shape (2,)
        Intermediate points in m.
    speed : float
        Walking speed in m/s (> 0).
    start_delay : float
        Time in s spent standing at ``start`` before walking.
    """

    def __init__(self, start, goal, waypoints=(), speed: float = 1.0,
                 start_delay: float = 0.0) -> None:
        pts = [np.asarray(start, dtype=float)]
        pts += [np.asarray(w, dtype=float) for w in waypoints]
        pts.append(np.asarray(goal, dtype=float))
        self.points = np.array(pts)
        self.speed = float(speed)
        self.start_delay = float(start_delay)
        seg = np.diff(self.points, axis=0)
        self._seg_len = np.linalg.norm(seg, axis=1)
        self._cum = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self.length = float(self._cum[-1])
        self.duration = self.start_delay + self.length / self.speed
        nz = [s for s, n in zip(seg, self._seg_len) if n > 1e-12]
        self._first_heading = math.atan2(nz[0][1], nz[0][0]) if nz else 0.0

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Position, velocity and heading at time ``t``.

        Parameters
        ----------
        t : float
            Time in s since the start of the walk.

        Returns
        -------
        position : ndarray, shape (2,)
            m, world frame.
        velocity : ndarray, shape (2,)
            m/s (zero before the start delay ends and after arrival).
        heading : float
            rad, direction of travel (kept after arrival).
        """
        s = (t - self.start_delay) * self.speed
        if s <= 0.0 or self.length <= 0.0:
            return self.points[0].copy(), np.zeros(2), self._first_heading
        if s >= self.length:
            k = len(self._seg_len) - 1
            while k > 0 and self._seg_len[k] <= 1e-12:
                k -= 1
            d = self.points[k + 1] - self.points[k]
            heading = math.atan2(d[1], d[0]) if self._seg_len[k] > 1e-12 else self._first_heading
            return self.points[-1].copy(), np.zeros(2), heading
        k = int(np.searchsorted(self._cum, s, side="right") - 1)
        k = min(max(k, 0), len(self._seg_len) - 1)
        d = (self.points[k + 1] - self.points[k]) / self._seg_len[k]
        pos = self.points[k] + d * (s - self._cum[k])
        return pos, d * self.speed, math.atan2(d[1], d[0])

    def arrived(self, t: float) -> bool:
        """Whether the walk is over at time ``t`` (s)."""
        return t >= self.duration


class TimedPath:
    """A piecewise-linear, time-stamped horizontal path.

    Given by knots ``(t_k, x_k, y_k)``: the person stands at the first knot
    until ``t_0``, walks straight between consecutive knots at the speed they
    imply, and stands at the last knot after ``t_K``.  Two knots at the same
    place are a pause (stop-and-go).  Same :meth:`at` as :class:`WalkPath`.

    Parameters
    ----------
    times : array_like, shape (K,)
        Knot times in s, strictly increasing.
    points : array_like, shape (K, 2)
        Knot positions in m.

    Raises
    ------
    ConfigError
        (a ``ValueError``) no knot, mismatched shapes, times not strictly
        increasing, a non-finite value, or a leg faster than
        :data:`~potgame_sim.config.MAX_HUMAN_SPEED` (:func:`check_knots`).
    """

    def __init__(self, times, points) -> None:
        t = np.asarray(times, float).reshape(-1)
        p = np.asarray(points, float).reshape(-1, 2)
        if p.shape[0] != t.size:
            raise ValueError(f"timed_path: {t.size} times but {p.shape[0]} points")
        check_knots("timed_path", np.column_stack([t, p]).tolist())
        self.times, self.points = t, p
        # heading of every segment; standing segments inherit the last walking one
        headings, last = [], None
        for k in range(t.size - 1):
            d = p[k + 1] - p[k]
            if float(np.hypot(*d)) > _EPS:
                last = math.atan2(d[1], d[0])
            headings.append(last)
        first = next((h for h in headings if h is not None), 0.0)
        self._headings = [first if h is None else h for h in headings] or [first]
        self._first_heading = first

    @property
    def start(self) -> np.ndarray:
        """Position at t = 0 (m), shape (2,)."""
        return self.points[0].copy()

    @property
    def end(self) -> np.ndarray:
        """Final position (m), shape (2,)."""
        return self.points[-1].copy()

    @property
    def duration(self) -> float:
        """Time of the last knot (s)."""
        return float(self.times[-1])

    def max_speed(self) -> float:
        """Largest speed over any segment (m/s)."""
        if self.times.size < 2:
            return 0.0
        dp = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        return float(np.max(dp / np.diff(self.times)))

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Position (m, (2,)), velocity (m/s, (2,)) and heading (rad) at time ``t`` (s)."""
        ts, ps = self.times, self.points
        if t <= ts[0] or ts.size == 1:
            return ps[0].copy(), np.zeros(2), self._first_heading
        if t >= ts[-1]:
            return ps[-1].copy(), np.zeros(2), self._headings[-1]
        k = int(np.searchsorted(ts, t, side="right") - 1)
        k = min(max(k, 0), ts.size - 2)
        vel = (ps[k + 1] - ps[k]) / (ts[k + 1] - ts[k])
        return ps[k] + vel * (t - ts[k]), vel, self._headings[k]

    def arrived(self, t: float) -> bool:
        """Whether the walk is over at time ``t`` (s)."""
        return t >= self.duration

    def to_list(self) -> list:
        """``[[t, x, y], ...]`` (JSON-ready; :attr:`HumanConfig.timed_path`'s form)."""
        return [[float(t), float(x), float(y)] for t, (x, y) in zip(self.times, self.points)]

    @classmethod
    def from_list(cls, knots: Sequence[Sequence[float]]) -> "TimedPath":
        """Inverse of :meth:`to_list` (knots checked by :func:`check_knots`)."""
        k = np.asarray(check_knots("timed_path", knots), float)
        return cls(k[:, 0], k[:, 1:])


def path_for(config: HumanConfig) -> "WalkPath | TimedPath":
    """The walk of a (validated) human: its ``timed_path`` if given, else a :class:`WalkPath`."""
    if config.timed_path is not None:
        return TimedPath.from_list(config.timed_path)
    return WalkPath(config.start, config.goal, config.waypoints, config.speed_mps,
                    config.start_delay_s)


class HumanBody:
    """A kinematic cylinder standing on the ground.

    Parameters
    ----------
    client : int
        PyBullet physics client id.
    path : WalkPath or TimedPath
        The scripted walk (anything with ``at(t) -> (position, velocity, heading)``).
    radius, height : float
        Cylinder size in m; the centre is at ``height / 2``.
    """

    def __init__(self, client: int, path, radius: float, height: float) -> None:
        self.client = client
        self.path = path
        self.radius = float(radius)
        self.height = float(height)
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=self.radius, height=self.height,
                                      physicsClientId=client)
        vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=self.radius, length=self.height,
                                   rgbaColor=[0.9, 0.2, 0.2, 0.5], physicsClientId=client)
        pos, _, heading = path.at(0.0)
        self.body = pb.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col,
                                       baseVisualShapeIndex=vis,
                                       basePosition=[pos[0], pos[1], 0.5 * self.height],
                                       baseOrientation=yaw_to_quat(heading),
                                       physicsClientId=client)
        self.position = np.array([pos[0], pos[1], 0.5 * self.height])
        self.velocity = np.zeros(3)
        self.heading = heading

    def update(self, t: float) -> None:
        """Move the body to its scripted pose at sim time ``t`` (s)."""
        pos, vel, heading = self.path.at(t)
        self.position = np.array([pos[0], pos[1], 0.5 * self.height])
        self.velocity = np.array([vel[0], vel[1], 0.0])
        self.heading = heading
        pb.resetBasePositionAndOrientation(self.body, self.position.tolist(),
                                           yaw_to_quat(heading), physicsClientId=self.client)

    @property
    def quaternion(self) -> tuple:
        """Orientation ``(x, y, z, w)`` (yaw = heading)."""
        return yaw_to_quat(self.heading)
