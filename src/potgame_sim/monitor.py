"""Safety and progress monitor of a run (pure NumPy, no PyBullet).

Measures, at every update:

- drone-human clearance: horizontal distance from each drone centre to each
  human's vertical axis (compare with the human cylinder radius; a violation
  is a distance below the radius while the drone is below the cylinder top);
- human-human distance: horizontal distance between human axes;
- the rod, from the real rod body: the drone-centre distance and its error
  against the nominal rod length, and the separation between each drone's
  attachment point and the rod's end point (``rod_broke`` latches when a
  separation exceeds ``rod_break_m``: the soft constraint gave way);
- the rod's load: the larger of the two joints' reaction-force magnitudes
  (N), current and largest so far. At hover each joint carries half the
  rod's weight (0.049 N for the 10 g rod); tension or compression along the
  rod (drones pulling apart or pushing together) and the force accelerating
  the rod add to it;
- goal arrival: every drone that has a goal within ``goal_tolerance_m`` of
  it, continuously for ``arrival_dwell_s``; the arrival time is the start of
  that stretch;
- crashes: a drone centre below ``crash_height_m`` or tilted more than
  ``crash_tilt_rad`` (latched).  Being low is not a crash in the phases that
  belong on the floor (:data:`GROUND_PHASES`: on the ground, taking off,
  landing, landed); a drone whose motors the firmware watchdog stopped has
  that said in the crash reason;
- flight phases (when the simulation passes them): each drone's current
  phase (:meth:`potgame_sim.commander.Commander.phase`) and the sim time
  each phase began, so a run can be checked to have gone take-off ->
  streaming -> hold / landing -> landed.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .config import MonitorConfig
from .rotations import tilt_angle

GROUND_PHASES = frozenset({"on_ground", "taking_off", "landing", "landed"})
"""Phases in which a drone near the floor is where it should be (not a crash)."""
_WATCHDOG_CUT = "motors stopped by the firmware watchdog (2 s without a streamed setpoint)"


@dataclass
class MonitorSummary:
    """The outcome of a run so far.

    Attributes
    ----------
    arrived : bool
        All drones reached their goals (with dwell).
    arrival_time_s : float or None
        Sim time in s when the final stretch within tolerance began.
    min_clearance_m : float or None
        Smallest horizontal drone-centre to human-axis distance in m
        (``None`` without humans).
    min_clearance_margin_m : float or None
        Smallest ``distance - human radius`` in m (negative = inside).
    clearance_violated : bool
        A drone was inside a human cylinder (radius and height).
    min_human_distance_m : float or None
        Smallest horizontal human-human axis distance in m.
    rod_error_m : float or None
        Current ``|drone distance - rod length|`` in m.
    max_rod_error_m : float or None
        Largest rod error so far in m.
    max_pivot_separation_m : float or None
        Largest drone-to-rod attachment separation in m.
    rod_broke : bool
        A pivot separation exceeded the break threshold.
    rod_force_n : float or None
        Current rod load in N: the larger of the two joints' reaction-force
        magnitudes (``None`` without a rod).
    max_rod_force_n : float or None
        Largest rod load so far in N (sampled once per control step).
    max_rod_force_flight_n : float or None
        The same while every drone flies (no drone in a :data:`GROUND_PHASES`
        phase): the load the planner is responsible for, without the rod
        being lifted off or set down on the floor.
    crashed : bool
        A drone crashed.
    crash_reason : str or None
        Which drone and why.
    sim_time_s : float
        Sim time of the last update in s.
    phases : dict of str to str
        Each drone's current flight phase (empty when none were given).
    phase_log : dict of str to list of dict
        Per drone, every phase in order with the sim time ``t`` (s) it began.
    """

    arrived: bool
    arrival_time_s: float | None
    min_clearance_m: float | None
    min_clearance_margin_m: float | None
    clearance_violated: bool
    min_human_distance_m: float | None
    rod_error_m: float | None
    max_rod_error_m: float | None
    max_pivot_separation_m: float | None
    rod_broke: bool
    rod_force_n: float | None
    max_rod_force_n: float | None
    max_rod_force_flight_n: float | None
    crashed: bool
    crash_reason: str | None
    sim_time_s: float
    phases: dict
    phase_log: dict

    def to_dict(self) -> dict:
        """JSON-ready dict (plain Python types)."""
        return asdict(self)


def _rnd(value):
    return None if value is None else round(float(value), 5)


class SafetyMonitor:
    """Accumulates the safety and progress measures of one run.

    Parameters
    ----------
    config : MonitorConfig
        Thresholds.
    drone_names : sequence of str
        Drones in the order of the ``drone_positions`` rows passed to
        :meth:`update`.
    goals : mapping of str to array_like shape (3,) or None
        Goal position in m per drone (drones without one are ignored for
        arrival).
    human_names : sequence of str
        Humans in the order of the ``human_positions`` rows.
    human_radii, human_heights : sequence of float
        Cylinder radius and height in m per human.
    rod_length : float or None
        Nominal distance between the rod's attachment points in m.
    """

    def __init__(self, config: MonitorConfig, drone_names, goals, human_names=(),
                 human_radii=(), human_heights=(), rod_length: float | None = None) -> None:
        self.config = config
        self.drone_names = list(drone_names)
        self._goal_idx = [i for i, n in enumerate(self.drone_names) if goals.get(n) is not None]
        self._goals = np.array([goals[self.drone_names[i]] for i in self._goal_idx],
                               dtype=float).reshape(-1, 3)
        self.human_names = list(human_names)
        self._radii = np.asarray(human_radii, dtype=float)
        self._heights = np.asarray(human_heights, dtype=float)
        self.rod_length = rod_length
        self.time = 0.0
        self.min_clearance = math.inf
        self.min_margin = math.inf
        self.clearance_violated = False
        self.min_human_distance = math.inf
        self.rod_error: float | None = None
        self.max_rod_error: float | None = None
        self.pivot_separation: float | None = None
        self.max_pivot_separation: float | None = None
        self.rod_broke = False
        self.rod_force: float | None = None
        self.max_rod_force: float | None = None
        self.max_rod_force_flight: float | None = None
        self.crashed = False
        self.crash_reason: str | None = None
        self.goal_errors = np.full(len(self._goal_idx), math.inf)
        self._within_since: float | None = None
        self.arrived = False
        self.arrival_time: float | None = None
        self.phases: dict = {}
        self.phase_log: dict = {n: [] for n in self.drone_names}

    def update(self, t: float, drone_positions: np.ndarray, drone_rotations: np.ndarray,
               human_positions: np.ndarray | None = None, rod_pivots=None,
               rod_forces=None, phases=None) -> None:
        """Add one sample.

        Parameters
        ----------
        t : float
            Sim time in s.
        drone_positions : ndarray, shape (N, 3)
            Drone centres in m, world frame.
        drone_rotations : ndarray, shape (N, 3, 3)
            Body-to-world rotations.
        human_positions : ndarray, shape (M, 3), optional
            Human body centres in m (only x, y are used).
        rod_pivots : tuple of ndarray, optional
            ``(drone_points, rod_points)``, each shape (2, 3) in m: the
            attachment points on the two rod drones and the rod's end points
            (see :meth:`potgame_sim.rod.Rod.pivots`). The drone distance is
            taken between the two drone attachment points.
        rod_forces : array_like, shape (2, 3), optional
            Reaction force of each rod joint in N (see
            :meth:`potgame_sim.rod.Rod.constraint_forces`); only the
            magnitudes are used.
        phases : mapping of str to str, optional
            Each drone's flight phase now (see the module docstring).
        """
        self.time = float(t)
        if phases is not None:
            self._update_phases(phases)
        pos = np.asarray(drone_positions, dtype=float).reshape(-1, 3)
        self._update_crash(pos, np.asarray(drone_rotations, dtype=float).reshape(-1, 3, 3))
        if human_positions is not None and len(self.human_names):
            self._update_humans(pos, np.asarray(human_positions, dtype=float).reshape(-1, 3))
        if rod_pivots is not None and self.rod_length is not None:
            self._update_rod(*rod_pivots)
        if rod_forces is not None:
            self._update_rod_force(rod_forces)
        self._update_arrival(pos)

    def _update_phases(self, phases) -> None:
        for name, phase in phases.items():
            if self.phases.get(name) != phase:
                self.phases[name] = phase
                self.phase_log[name].append({"phase": phase, "t": round(self.time, 4)})

    def _update_crash(self, pos: np.ndarray, rots: np.ndarray) -> None:
        if self.crashed:
            return
        for name, p, r in zip(self.drone_names, pos, rots):
            tilt = tilt_angle(r)
            phase = self.phases.get(name)
            if p[2] < self.config.crash_height_m and phase not in GROUND_PHASES:
                self.crash_reason = f"{name} below {self.config.crash_height_m} m (z={p[2]:.3f})"
            elif tilt > self.config.crash_tilt_rad:
                self.crash_reason = f"{name} tilted {math.degrees(tilt):.0f} deg"
            else:
                continue
            if phase == "motors_off":
                self.crash_reason += f": {_WATCHDOG_CUT}"
            self.crashed = True
            return

    def all_landed_after_arrival(self) -> bool:
        """Every drone arrived at its goal and has landed since (phase ``landed``)."""
        return (self.arrived and bool(self.drone_names)
                and all(self.phases.get(n) == "landed" for n in self.drone_names))

    def _update_humans(self, pos: np.ndarray, humans: np.ndarray) -> None:
        # plain loops: faster than broadcasting for a handful of bodies
        hx = humans[:, 0].tolist()
        hy = humans[:, 1].tolist()
        radii = self._radii.tolist()
        heights = self._heights.tolist()
        for px, py, pz in pos.tolist():
            for x, y, r, h in zip(hx, hy, radii, heights):
                d = math.hypot(px - x, py - y)
                if d < self.min_clearance:
                    self.min_clearance = d
                if d - r < self.min_margin:
                    self.min_margin = d - r
                if d < r and pz < h:
                    self.clearance_violated = True
        for i in range(len(hx)):
            for j in range(i + 1, len(hx)):
                d = math.hypot(hx[i] - hx[j], hy[i] - hy[j])
                if d < self.min_human_distance:
                    self.min_human_distance = d

    def _update_rod(self, drone_points: np.ndarray, rod_points: np.ndarray) -> None:
        dp = np.asarray(drone_points, dtype=float)
        rp = np.asarray(rod_points, dtype=float)
        err = abs(float(np.linalg.norm(dp[0] - dp[1])) - self.rod_length)
        sep = float(np.linalg.norm(dp - rp, axis=1).max())
        self.rod_error = err
        self.pivot_separation = sep
        self.max_rod_error = err if self.max_rod_error is None else max(self.max_rod_error, err)
        self.max_pivot_separation = (sep if self.max_pivot_separation is None
                                     else max(self.max_pivot_separation, sep))
        if sep > self.config.rod_break_m:
            self.rod_broke = True

    def _update_rod_force(self, rod_forces) -> None:
        f = np.asarray(rod_forces, dtype=float).reshape(-1, 3)
        load = float(np.sqrt((f * f).sum(axis=1)).max())
        self.rod_force = load
        self.max_rod_force = load if self.max_rod_force is None else max(self.max_rod_force,
                                                                          load)
        if not any(self.phases.get(n) in GROUND_PHASES for n in self.drone_names):
            self.max_rod_force_flight = load if self.max_rod_force_flight is None \
                else max(self.max_rod_force_flight, load)

    def _update_arrival(self, pos: np.ndarray) -> None:
        if not self._goal_idx or self.arrived:
            if self._goal_idx:
                self.goal_errors = np.linalg.norm(pos[self._goal_idx] - self._goals, axis=1)
            return
        self.goal_errors = np.linalg.norm(pos[self._goal_idx] - self._goals, axis=1)
        if np.all(self.goal_errors <= self.config.goal_tolerance_m):
            if self._within_since is None:
                self._within_since = self.time
            if self.time - self._within_since >= self.config.arrival_dwell_s - 1e-9:
                self.arrived = True
                self.arrival_time = self._within_since
        else:
            self._within_since = None

    def summary(self) -> MonitorSummary:
        """The outcome so far."""
        def fin(v):
            return None if v is None or not math.isfinite(v) else v
        return MonitorSummary(
            arrived=self.arrived, arrival_time_s=self.arrival_time,
            min_clearance_m=fin(self.min_clearance),
            min_clearance_margin_m=fin(self.min_margin),
            clearance_violated=self.clearance_violated,
            min_human_distance_m=fin(self.min_human_distance),
            rod_error_m=self.rod_error, max_rod_error_m=self.max_rod_error,
            max_pivot_separation_m=self.max_pivot_separation, rod_broke=self.rod_broke,
            rod_force_n=self.rod_force, max_rod_force_n=self.max_rod_force,
            max_rod_force_flight_n=self.max_rod_force_flight,
            crashed=self.crashed, crash_reason=self.crash_reason, sim_time_s=self.time,
            phases=dict(self.phases),
            phase_log={n: [dict(e) for e in log] for n, log in self.phase_log.items()})

    def snapshot(self) -> dict:
        """Compact JSON-ready state for ``/sim/monitor``."""
        s = self.summary()
        return {
            "t": round(self.time, 4),
            "min_clearance_m": _rnd(s.min_clearance_m),
            "min_clearance_margin_m": _rnd(s.min_clearance_margin_m),
            "min_human_distance_m": _rnd(s.min_human_distance_m),
            "rod_error_m": _rnd(s.rod_error_m),
            "max_rod_error_m": _rnd(s.max_rod_error_m),
            "rod_broke": s.rod_broke,
            "rod_force_n": _rnd(s.rod_force_n),
            "max_rod_force_n": _rnd(s.max_rod_force_n),
            "max_rod_force_flight_n": _rnd(s.max_rod_force_flight_n),
            "goal_error_m": [round(float(e), 4) for e in self.goal_errors],
            "arrived": s.arrived,
            "crashed": s.crashed,
            "crash_reason": s.crash_reason,
            "phases": s.phases,
            "phase_since": {n: log[-1]["t"] for n, log in self.phase_log.items() if log},
        }
