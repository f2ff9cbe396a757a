"""The Crazyflie firmware's commander for one simulated drone: streaming, watchdog, high level.

What the onboard controller tracks at each control step, decided as the
firmware decides it (crazyflie-firmware ``commander`` and the high-level
commander, as summarised in reference.md):

Streaming (``cmd_full_state`` / ``cmd_position``)
    The newest valid streamed setpoint has priority over everything else.
Commander watchdog
    ``stabilize_timeout_s`` (0.5 s) after the last streamed setpoint, x/y
    control is disabled and the attitude levelled (roll = pitch = 0, yaw
    held) while the altitude setpoint is kept: the drone drifts with its
    momentum and the wind (mode ``WATCHDOG_LEVEL``).  ``shutdown_timeout_s``
    (2 s) after it, the setpoint is null: the motors stop and the drone
    falls (``MOTORS_OFF``).
``notify_setpoints_stop(remain_valid_ms)``
    The streaming client says it stops: the last streamed setpoint stays
    valid ``remain_valid_ms``, then the high-level commander takes over and
    holds the position the drone has at that moment (``HIGH_LEVEL``); no
    watchdog stage follows.
High-level commands (``takeoff``, ``land``, ``go_to``)
    A smooth trajectory (quintic in time: zero velocity and acceleration at
    both ends) from the current position to the target over ``duration``;
    afterwards the target is held.  A finished ``land`` turns the motors
    off (``LANDED``).  A streamed setpoint preempts any of them at once.
On the floor
    A drone that starts on the ground has its motors off (``ON_GROUND``)
    until ``takeoff`` -- or until a streamed setpoint arrives, which the
    firmware obeys on the floor too (the drone jumps to it).

All times are sim time in s, positions world frame (m), yaw rad.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from .setpoint import Setpoint

STABILIZE_TIMEOUT_S = 0.5
"""Firmware ``COMMANDER_WDT_TIMEOUT_STABILIZE``: level attitude, keep altitude."""
SHUTDOWN_TIMEOUT_S = 2.0
"""Firmware ``COMMANDER_WDT_TIMEOUT_SHUTDOWN``: motors off."""


class CommanderMode(enum.Enum):
    """Where the tracked setpoint comes from."""

    ON_GROUND = "on_ground"          # motors off before take-off
    HOLD_START = "hold_start"        # spawned hovering, holding the start pose
    STREAMING = "streaming"
    WATCHDOG_LEVEL = "watchdog_level"
    MOTORS_OFF = "motors_off"        # watchdog shutdown: falling
    HIGH_LEVEL = "high_level"        # takeoff / go_to / hold after notify_setpoints_stop
    LANDED = "landed"                # a land command finished: motors off


@dataclass
class CommanderOutput:
    """What the controller is asked to do this step.

    Attributes
    ----------
    setpoint : Setpoint or None
        Reference to track; ``None`` with ``motors_off``.
    level : bool
        x/y control off: level attitude, only the altitude of ``setpoint`` is held.
    motors_off : bool
        Zero thrust on every rotor.
    """

    setpoint: Setpoint | None
    level: bool = False
    motors_off: bool = False


def _quintic(s: float) -> tuple[float, float, float]:
    """Position, velocity and acceleration of ``10 s^3 - 15 s^4 + 6 s^5`` per unit s."""
    s = min(max(s, 0.0), 1.0)
    return (10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4,
            60 * s - 180 * s**2 + 120 * s**3)


@dataclass
class _Trajectory:
    start: np.ndarray
    goal: np.ndarray
    yaw0: float
    yaw1: float
    t0: float
    duration: float
    kind: str              # "takeoff", "go_to", "land" or "hold" (after a hand-over)

    def at(self, now: float) -> Setpoint:
        tau = (now - self.t0) / self.duration
        p, v, a = _quintic(tau)
        d = self.goal - self.start
        return Setpoint(position=self.start + p * d, velocity=v * d / self.duration,
                        acceleration=a * d / self.duration**2,
                        yaw=self.yaw0 + p * (self.yaw1 - self.yaw0), stamp=now)

    def done(self, now: float) -> bool:
        return now >= self.t0 + self.duration


class Commander:
    """The commander of one drone (see the module docstring).

    Parameters
    ----------
    start : Setpoint
        The spawn pose (held before anything else arrives).
    on_ground : bool
        The drone starts on the floor with its motors off.
    stabilize_timeout_s, shutdown_timeout_s : float
        The watchdog's two stages (s after the last streamed setpoint).

    Attributes
    ----------
    mode : CommanderMode
    watchdog_levels, watchdog_shutdowns : int
        How often each watchdog stage was entered.
    rejected : int
        Streamed setpoints refused (non-finite).
    """

    def __init__(self, start: Setpoint, on_ground: bool = False,
                 stabilize_timeout_s: float = STABILIZE_TIMEOUT_S,
                 shutdown_timeout_s: float = SHUTDOWN_TIMEOUT_S) -> None:
        if not 0 < stabilize_timeout_s < shutdown_timeout_s:
            raise ValueError("need 0 < stabilize_timeout_s < shutdown_timeout_s")
        self.stabilize_timeout_s = float(stabilize_timeout_s)
        self.shutdown_timeout_s = float(shutdown_timeout_s)
        self.mode = CommanderMode.ON_GROUND if on_ground else CommanderMode.HOLD_START
        self._hold = start
        self._stream: Setpoint | None = None
        self._stream_time: float | None = None
        self._stream_valid_until: float | None = None    # after notify_setpoints_stop
        self._level_z: float | None = None
        self._trajectory: _Trajectory | None = None
        self.watchdog_levels = 0
        self.watchdog_shutdowns = 0
        self.rejected = 0

    # ------------------------------------------------------------ streaming
    def feed_stream(self, setpoint: Setpoint, now: float) -> bool:
        """A streamed setpoint arrived at ``now``; False if refused (kept the old one)."""
        if setpoint.problem() is not None:
            self.rejected += 1
            return False
        self._stream, self._stream_time = setpoint, float(now)
        self._stream_valid_until = None
        self._trajectory = None
        self.mode = CommanderMode.STREAMING
        return True

    def notify_setpoints_stop(self, now: float, remain_valid_ms: int = 0) -> bool:
        """Streaming ends: the last setpoint stays valid ``remain_valid_ms``, then hold.

        Returns False when nothing is streaming (nothing to hand over).
        """
        if self.mode not in (CommanderMode.STREAMING, CommanderMode.WATCHDOG_LEVEL):
            return False
        self._stream_valid_until = float(now) + max(0, int(remain_valid_ms)) / 1000.0
        return True

    # ----------------------------------------------------------- high level
    def takeoff(self, now: float, position, yaw: float, height: float,
                duration_s: float) -> tuple[bool, str]:
        """Climb from ``position`` to ``height`` (m) above the floor in ``duration_s``."""
        if self.mode in (CommanderMode.MOTORS_OFF,):
            return False, "motors are off after a watchdog shutdown"
        p = np.asarray(position, float)
        goal = np.array([p[0], p[1], float(height)])
        self._start_trajectory(now, p, goal, yaw, yaw, duration_s, "takeoff")
        return True, "taking off"

    def land(self, now: float, position, yaw: float, height: float,
             duration_s: float) -> tuple[bool, str]:
        """Descend to ``height`` (m) in ``duration_s``, then motors off."""
        if self.mode in (CommanderMode.ON_GROUND, CommanderMode.LANDED,
                         CommanderMode.MOTORS_OFF):
            return False, f"cannot land: {self.mode.value}"
        p = np.asarray(position, float)
        self._start_trajectory(now, p, np.array([p[0], p[1], float(height)]), yaw, yaw,
                               duration_s, "land")
        return True, "landing"

    def go_to(self, now: float, position, yaw: float, goal, goal_yaw: float,
              duration_s: float, relative: bool = False) -> tuple[bool, str]:
        """Fly to ``goal`` (m; an offset if ``relative``) and ``goal_yaw`` in ``duration_s``."""
        if self.mode in (CommanderMode.ON_GROUND, CommanderMode.LANDED,
                         CommanderMode.MOTORS_OFF):
            return False, f"cannot go_to: {self.mode.value}"
        p = np.asarray(position, float)
        g = np.asarray(goal, float) + (p if relative else 0.0)
        self._start_trajectory(now, p, g, yaw, (yaw + goal_yaw) if relative else goal_yaw,
                               duration_s, "go_to")
        return True, "going"

    def _start_trajectory(self, now, start, goal, yaw0, yaw1, duration, kind) -> None:
        self._trajectory = _Trajectory(start, goal, float(yaw0), float(yaw1), float(now),
                                       float(duration), kind)
        self._stream = None
        self._stream_valid_until = None
        self.mode = CommanderMode.HIGH_LEVEL

    # -------------------------------------------------------------- output
    def output(self, now: float, position, yaw: float) -> CommanderOutput:
        """The controller's task at ``now`` given the drone's ``position`` (m) and ``yaw``."""
        if self.mode in (CommanderMode.ON_GROUND, CommanderMode.LANDED,
                         CommanderMode.MOTORS_OFF):
            return CommanderOutput(None, motors_off=True)
        if self.mode is CommanderMode.HOLD_START:
            return CommanderOutput(self._hold)
        if self.mode is CommanderMode.HIGH_LEVEL:
            return self._high_level(now)
        # streaming or its watchdog stages
        if self._stream_valid_until is not None and now >= self._stream_valid_until - 1e-9:
            self._hold_here(now, position, yaw)
            return self._high_level(now)
        silent = now - self._stream_time
        if silent > self.shutdown_timeout_s + 1e-9:
            self.mode = CommanderMode.MOTORS_OFF
            self.watchdog_shutdowns += 1
            return CommanderOutput(None, motors_off=True)
        if silent > self.stabilize_timeout_s + 1e-9:
            if self.mode is not CommanderMode.WATCHDOG_LEVEL:
                self.mode = CommanderMode.WATCHDOG_LEVEL
                self.watchdog_levels += 1
                self._level_z = float(self._stream.position[2])
            p = np.asarray(position, float)
            return CommanderOutput(Setpoint(position=(p[0], p[1], self._level_z), yaw=yaw,
                                            stamp=now), level=True)
        return CommanderOutput(self._stream)

    def _hold_here(self, now, position, yaw) -> None:
        p = np.asarray(position, float)
        self._start_trajectory(now, p, p.copy(), yaw, yaw, 1e-3, "hold")

    def _high_level(self, now: float) -> CommanderOutput:
        traj = self._trajectory
        if traj.kind == "land" and traj.done(now):
            self.mode = CommanderMode.LANDED
            self._trajectory = None
            return CommanderOutput(None, motors_off=True)
        sp = traj.at(now) if not traj.done(now) else Setpoint(position=traj.goal,
                                                              yaw=traj.yaw1, stamp=now)
        return CommanderOutput(sp)

    def phase(self, now: float) -> str:
        """The flight phase at ``now``: the mode, with the high-level one told apart.

        One of ``on_ground``, ``hold_start``, ``streaming``, ``watchdog_level``,
        ``motors_off``, ``taking_off``, ``going``, ``landing``, ``hold`` (a
        finished take-off / go_to, or the hold after ``notify_setpoints_stop``)
        and ``landed``.
        """
        if self.mode is not CommanderMode.HIGH_LEVEL:
            return self.mode.value
        traj = self._trajectory
        if traj.done(now) and traj.kind != "land":
            return "hold"
        return {"takeoff": "taking_off", "go_to": "going", "land": "landing",
                "hold": "hold"}[traj.kind]

    @property
    def streaming_since(self) -> float | None:
        """Sim time of the last streamed setpoint (``None`` if none yet)."""
        return self._stream_time

    def hold_position(self) -> np.ndarray | None:
        """The position the high-level commander is heading to / holding, if any."""
        return None if self._trajectory is None else self._trajectory.goal.copy()

