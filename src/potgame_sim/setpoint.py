"""Setpoints for the onboard controller and the firmware-like watchdog.

A :class:`Setpoint` is what a ``cmd_full_state`` (position, velocity,
acceleration feed-forward, yaw) or a ``cmd_position`` (position and yaw; the
velocity and acceleration are zero) message carries, in the world frame.

Watchdog (like the Crazyflie firmware's commander): when no new setpoint has
arrived for more than ``timeout_s`` (:data:`WATCHDOG_TIMEOUT_S`, 0.5 s) of sim
time, the controller switches to holding the position the drone had at that
moment, level, with zero velocity
and the current yaw, and reports it (:attr:`SetpointWatchdog.mode` is
``WATCHDOG_HOLD`` and :attr:`SetpointWatchdog.trips` counts the events). The
next valid setpoint resumes tracking. The firmware's second stage (motors off
after 2 s) is not modelled: a simulated drone keeps hovering.

Before the first setpoint the drone holds its start pose (mode
``HOLD_START``); this is not a watchdog event.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

WATCHDOG_TIMEOUT_S = 0.5
"""Default setpoint silence in s (sim time) before the watchdog holds a drone (firmware's)."""


def _vec3(value) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(3)
    return arr.copy()


@dataclass
class Setpoint:
    """A full-state setpoint in the world frame.

    Attributes
    ----------
    position : ndarray, shape (3,)
        Desired position in m.
    velocity : ndarray, shape (3,)
        Velocity feed-forward in m/s (zero for position-only setpoints).
    acceleration : ndarray, shape (3,)
        Acceleration feed-forward in m/s^2 (zero for position-only setpoints).
    yaw : float
        Desired yaw in rad.
    stamp : float
        Time stamp in s carried by the message (informational; the watchdog
        uses the time of arrival).
    """

    position: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw: float = 0.0
    stamp: float = 0.0

    def __post_init__(self) -> None:
        self.position = _vec3(self.position)
        self.velocity = _vec3(self.velocity)
        self.acceleration = _vec3(self.acceleration)
        self.yaw = float(self.yaw)
        self.stamp = float(self.stamp)

    @classmethod
    def position_only(cls, position, yaw: float = 0.0, stamp: float = 0.0) -> "Setpoint":
        """A ``cmd_position``-style setpoint: zero velocity and acceleration."""
        return cls(position=position, yaw=yaw, stamp=stamp)

    def problem(self) -> str | None:
        """Describe why this setpoint is unusable, or ``None`` if it is fine."""
        for name in ("position", "velocity", "acceleration"):
            if not np.all(np.isfinite(getattr(self, name))):
                return f"non-finite {name}"
        if not math.isfinite(self.yaw):
            return "non-finite yaw"
        return None


class ControlMode(enum.Enum):
    """What the controller of one drone is tracking."""

    HOLD_START = "hold_start"
    TRACKING = "tracking"
    WATCHDOG_HOLD = "watchdog_hold"


class SetpointWatchdog:
    """Keep the newest setpoint; fall back to hovering when they stop.

    Parameters
    ----------
    hold : Setpoint
        Setpoint used before the first one arrives (the start pose).
    timeout_s : float
        Sim-time silence in s after which the watchdog trips (more than
        ``timeout_s`` since the last accepted setpoint; exactly ``timeout_s``
        still tracks).
    """

    def __init__(self, hold: Setpoint, timeout_s: float = WATCHDOG_TIMEOUT_S) -> None:
        self.timeout_s = float(timeout_s)
        self._setpoint = hold
        self._last_time: float | None = None
        self.mode = ControlMode.HOLD_START
        self.trips = 0
        self.rejected = 0

    def feed(self, setpoint: Setpoint, now: float) -> bool:
        """Accept a new setpoint received at sim time ``now`` (s).

        Returns
        -------
        bool
            False (and the previous setpoint kept) if the setpoint has
            non-finite fields.
        """
        if setpoint.problem() is not None:
            self.rejected += 1
            return False
        self._setpoint = setpoint
        self._last_time = float(now)
        self.mode = ControlMode.TRACKING
        return True

    def current(self, now: float, position, yaw: float) -> Setpoint:
        """The setpoint to track at sim time ``now``.

        Parameters
        ----------
        now : float
            Sim time in s.
        position : array_like, shape (3,)
            The drone's current position in m (used when the watchdog trips).
        yaw : float
            The drone's current yaw in rad (used when the watchdog trips).
        """
        if (self.mode is ControlMode.TRACKING
                and now - self._last_time > self.timeout_s + 1e-9):
            self.mode = ControlMode.WATCHDOG_HOLD
            self.trips += 1
            self._setpoint = Setpoint(position=position, yaw=yaw, stamp=now)
        return self._setpoint
