"""Scripted humans: a constant-speed walk along a polyline, and its body.

:class:`WalkPath` is pure kinematics (no PyBullet). :class:`HumanBody` is a
kinematic cylinder (mass 0, so drones cannot push it) moved with
``resetBasePositionAndOrientation``, which is fine for a kinematic body. The
humans do not react to the drones.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from .rotations import yaw_to_quat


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


class HumanBody:
    """A kinematic cylinder standing on the ground.

    Parameters
    ----------
    client : int
        PyBullet physics client id.
    path : WalkPath
        The scripted walk.
    radius, height : float
        Cylinder size in m; the centre is at ``height / 2``.
    """

    def __init__(self, client: int, path: WalkPath, radius: float, height: float) -> None:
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
