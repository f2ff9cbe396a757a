"""Pacing sim time against wall time (used by the ROS node; no ROS here).

With a real-time factor ``rtf > 0`` the sim clock follows
``sim = sim0 + rtf * (wall - wall0)``; each wall-clock tick runs the control
steps that are due, at most ``max_steps`` of them. When the simulation cannot
keep up (a tick would need more), the anchor is moved so the sim runs as fast
as it can instead of bursting to catch up later; :attr:`Pacer.slips` counts
those events. With ``rtf == 0`` every tick runs ``max_steps`` steps (as fast
as possible).
"""

from __future__ import annotations

import math


class Pacer:
    """Decide how many control steps a wall-clock tick should run.

    Parameters
    ----------
    control_dt : float
        Sim time per control step in s.
    real_time_factor : float
        Sim seconds per wall second; 0 = as fast as possible.
    max_steps : int
        Upper bound on the steps of one tick.
    """

    def __init__(self, control_dt: float, real_time_factor: float, max_steps: int) -> None:
        if real_time_factor < 0 or not math.isfinite(real_time_factor):
            raise ValueError(f"real_time_factor must be >= 0, got {real_time_factor}")
        if max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps}")
        self.dt = float(control_dt)
        self.rtf = float(real_time_factor)
        self.max_steps = int(max_steps)
        self._wall0: float | None = None
        self._sim0 = 0.0
        self.slips = 0

    def due(self, wall_now: float, sim_now: float) -> int:
        """Number of control steps to run now.

        Parameters
        ----------
        wall_now : float
            Monotonic wall time in s.
        sim_now : float
            Current sim time in s.
        """
        if self.rtf == 0.0:
            return self.max_steps
        if self._wall0 is None:
            self._wall0, self._sim0 = wall_now, sim_now
        target = self._sim0 + self.rtf * (wall_now - self._wall0)
        n = int(math.floor((target - sim_now) / self.dt + 1e-9))
        if n > self.max_steps:
            self.slips += 1
            n = self.max_steps
            # re-anchor: after these steps the sim is exactly on schedule
            self._wall0, self._sim0 = wall_now, sim_now + n * self.dt
        return max(n, 0)
