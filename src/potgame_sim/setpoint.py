"""Setpoints for the onboard controller.

A :class:`Setpoint` is what a ``cmd_full_state`` (position, velocity,
acceleration feed-forward, yaw) or a ``cmd_position`` (position and yaw; the
velocity and acceleration are zero) message carries, in the world frame.

What the drone does with them -- streaming priority, the firmware's
watchdog, the high-level commander -- is :mod:`potgame_sim.commander`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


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
        Time stamp in s carried by the message (informational; the
        commander's watchdog uses the time of arrival).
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
