"""Pose samples, their validation, and the humans' velocity/heading estimator.

No ROS here: the planner node turns ``geometry_msgs/PoseStamped`` messages
into :class:`PoseSample` records and asks :func:`pose_problem` whether they
are usable; the receding-horizon planner
(:mod:`potgame_planner.receding`) feeds one sample per human and planning
cycle to a :class:`HumanEstimator`.

Frames and units: positions in the world frame (ENU, m); quaternions
``(x, y, z, w)``; times in seconds of the caller's clock (ROS time, which is
sim time when ``use_sim_time`` is set).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

QUATERNION_NORM_TOL = 0.05
"""A quaternion counts as "unit-ish" when ``| |q| - 1 | <= QUATERNION_NORM_TOL``."""


def wrap_angle(angle: float) -> float:
    """Map an angle (rad) to ``[-pi, pi)``."""
    return (float(angle) + math.pi) % (2.0 * math.pi) - math.pi


def quaternion_to_euler(q) -> tuple:
    """Roll, pitch, yaw (rad, ZYX convention) of a quaternion ``(x, y, z, w)``.

    The quaternion is normalised first.  Pitch is clipped to ``[-pi/2, pi/2]``.
    """
    x, y, z, w = (float(c) for c in np.asarray(q, float) / np.linalg.norm(q))
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def yaw_to_quaternion(yaw: float) -> tuple:
    """Quaternion ``(x, y, z, w)`` of a pure rotation by ``yaw`` (rad) about world z."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


@dataclass(frozen=True)
class PoseSample:
    """One measured pose of a drone or human.

    Attributes
    ----------
    stamp : float
        Measurement time (s, the planner's clock).
    position : ndarray (3,)
        Position in the world frame (m).  For a human: the body centre.
    orientation : ndarray (4,)
        Quaternion ``(x, y, z, w)``, body to world.
    """

    stamp: float
    position: np.ndarray
    orientation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))

    def __post_init__(self):
        object.__setattr__(self, "position", np.asarray(self.position, float).reshape(-1))
        object.__setattr__(self, "orientation", np.asarray(self.orientation, float).reshape(-1))

    @property
    def yaw(self) -> float:
        """Heading (rad) of the orientation."""
        return quaternion_to_euler(self.orientation)[2]


def pose_problem(position, orientation, stamp: float | None = None) -> Optional[str]:
    """Why a pose is unusable, or ``None`` if it is fine.

    Parameters
    ----------
    position : array_like (3,)
        m, world frame.
    orientation : array_like (4,)
        Quaternion ``(x, y, z, w)``; must have norm within
        :data:`QUATERNION_NORM_TOL` of 1.
    stamp : float, optional
        Must be finite when given.

    Returns
    -------
    str or None
        A short reason naming the field (``"position is not finite"``,
        ``"orientation norm 0.000 is not ~1"``, ...).
    """
    try:
        p = np.asarray(position, float).reshape(-1)
        q = np.asarray(orientation, float).reshape(-1)
    except (TypeError, ValueError):
        return "position/orientation are not numbers"
    if p.size != 3:
        return f"position has {p.size} components, expected 3"
    if q.size != 4:
        return f"orientation has {q.size} components, expected 4"
    if not np.all(np.isfinite(p)):
        return "position is not finite"
    if not np.all(np.isfinite(q)):
        return "orientation is not finite"
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > QUATERNION_NORM_TOL:
        return f"orientation norm {norm:.3f} is not ~1"
    if stamp is not None and not math.isfinite(stamp):
        return "stamp is not finite"
    return None


class HumanEstimator:
    """Planar velocity and walking heading of one human from successive poses.

    Filter: on each new sample (stamp strictly newer than the previous one by
    at least ``min_dt_s``) the finite-difference velocity
    ``v_raw = (p_k - p_{k-1}) / (t_k - t_{k-1})`` (x, y only) is blended into
    a first-order low-pass filter,

    ``v <- v + alpha (v_raw - v)``,  ``alpha = 1 - exp(-(t_k - t_{k-1}) / tau_s)``,

    i.e. an exponential moving average with time constant ``tau_s`` that is
    correct for irregular sample spacing.  The first difference initialises
    ``v`` directly.  The heading is ``atan2(v_y, v_x)`` while the filtered
    speed is at least ``min_speed_mps``; below it (standing still) the last
    heading is held.  Before the human has ever moved, the heading is the yaw
    of the first pose's orientation (or ``initial_heading`` if given).

    A gap longer than ``reset_after_s`` between samples restarts the filter
    (the old velocity says nothing about the new motion).

    Parameters
    ----------
    tau_s : float
        Filter time constant (s).
    min_speed_mps : float
        Speed below which the human counts as standing (m/s).
    min_dt_s : float
        Samples closer than this to the previous one are ignored (s).
    reset_after_s : float
        Sample gap that restarts the filter (s).
    initial_heading : float, optional
        Heading (rad) to assume before any motion is seen.
    """

    def __init__(self, tau_s: float = 0.15, min_speed_mps: float = 0.15,
                 min_dt_s: float = 0.02, reset_after_s: float = 1.0,
                 initial_heading: float | None = None):
        self.tau_s = float(tau_s)
        self.min_speed_mps = float(min_speed_mps)
        self.min_dt_s = float(min_dt_s)
        self.reset_after_s = float(reset_after_s)
        self._initial_heading = initial_heading
        self.heading: float | None = initial_heading
        self.velocity = np.zeros(2)
        self._last: PoseSample | None = None
        self._initialised = False

    @property
    def speed(self) -> float:
        """Filtered planar speed (m/s)."""
        return float(np.hypot(*self.velocity))

    @property
    def last(self) -> PoseSample | None:
        """The last sample used."""
        return self._last

    def update(self, sample: PoseSample) -> bool:
        """Add a sample; returns True if it changed the estimate."""
        prev = self._last
        if prev is None:
            self._last = sample
            if self.heading is None:
                self.heading = sample.yaw
            return True
        dt = float(sample.stamp - prev.stamp)
        if dt < 0.0:
            # Time went backwards (a restarted simulator, a replayed log):
            # start again from this sample rather than keep a pose from the
            # "future" forever.
            self._last = sample
            self.velocity = np.zeros(2)
            self._initialised = False
            return True
        if dt < self.min_dt_s:
            return False
        self._last = sample
        v_raw = (sample.position[:2] - prev.position[:2]) / dt
        if dt > self.reset_after_s or not self._initialised:
            self.velocity = v_raw
            self._initialised = True
        else:
            alpha = 1.0 - math.exp(-dt / self.tau_s)
            self.velocity = self.velocity + alpha * (v_raw - self.velocity)
        if self.speed >= self.min_speed_mps:
            self.heading = math.atan2(self.velocity[1], self.velocity[0])
        return True

    def state(self, height: float) -> np.ndarray:
        """The human's game state ``[px, py, r, theta]`` (m, m, m, rad).

        Parameters
        ----------
        height : float
            The model's constant body-centre height ``r`` (m); the measured
            z is not used.
        """
        if self._last is None:
            raise ValueError("no pose received yet")
        p = self._last.position
        return np.array([p[0], p[1], float(height), float(self.heading)])
