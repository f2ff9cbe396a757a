"""Safety and progress monitor of a run (pure NumPy, no PyBullet).

Measures, at every update:

- drone-human clearance: horizontal distance from each drone centre to each
  human's vertical axis (compare with the human cylinder radius; a violation
  is a distance below the radius while the drone is below the cylinder top);
- human-human distance: horizontal distance between human axes;
- drone-drone distance: centre to centre, the smallest so far per pair
  (``"cf1-cf2"``, in drone order) and overall;
- every rod (named ``rod:<a>-<b>``, see :func:`potgame_sim.config.rod_name`),
  from the real rod body: the distance between the drones' attachment
  points and its error against the nominal rod length, and the separation
  between each drone's attachment point and the rod's end point (the rod
  ``broke`` when a separation exceeds ``rod_break_m``: the soft constraint
  gave way; latched);
- each rod's load: the larger of its two joints' reaction-force magnitudes
  (N), current, largest so far and largest while both its drones fly. At
  hover each joint carries half the rod's weight (0.049 N for the 10 g
  rod); tension or compression along the rod (drones pulling apart or
  pushing together) and the force accelerating the rod add to it.  The
  single-rod keys of the summary (``rod_error_m``, ``max_rod_error_m``,
  ``max_pivot_separation_m``, ``rod_broke``, ``rod_force_n``,
  ``max_rod_force_n``, ``max_rod_force_flight_n``) are the aggregate over
  all rods (largest value; broken if any is);
- physical contacts (passed in by the simulation: pairs of drone, rod and
  person names whose PyBullet contact distance was <= 0): the first time of
  each pair;
- the arena: per drone, the first time its body (centre +- the drone's
  half extents: collision radius horizontally, half the collision height
  vertically; the tilt is ignored) reaches beyond a face of an arena box it
  must stay in, and which face (``x_min`` ... ``z_max``, the most crossed
  one).  Leaving only counts, it does not end the run; it is not counted in
  the phases that belong on the floor (:data:`GROUND_PHASES`), where a drone
  below the arena's floor is where it should be;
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

from .config import AXES, MonitorConfig
from .crazyflie import CrazyflieParams
from .rotations import tilt_angle

GROUND_PHASES = frozenset({"on_ground", "taking_off", "landing", "landed"})
"""Phases in which a drone near the floor is where it should be (not a crash)."""
_WATCHDOG_CUT = "motors stopped by the firmware watchdog (2 s without a streamed setpoint)"
_FACES = [f"{a}_{side}" for side in ("min", "max") for a in AXES]   # x_min .. z_max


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
    min_drone_distance_m : float or None
        Smallest drone-drone centre distance in m (``None`` with one drone).
    drone_distances_m : dict of str to float
        The same per pair, keyed ``"<a>-<b>"`` in drone order.
    contacts : list of [str, str, float]
        Every pair of bodies (drone, rod or person names) that touched, with
        the sim time (s) of the control step it was first seen in; ordered
        by that time.
    left_arena : bool or None
        A drone's body left an arena box (``None``: no arena is watched).
    arena_exits : dict of str to dict
        Per drone that left: ``t`` (sim s, first time) and ``face``
        (``x_min`` ... ``z_max``).
    rods : dict of str to dict
        Per rod name (``rod:<a>-<b>``): ``drones``, ``length_m``,
        ``error_m``, ``max_error_m``, ``pivot_separation_m``,
        ``max_pivot_separation_m``, ``broke``,
        ``force_n``, ``max_force_n``, ``max_force_flight_n`` (as the
        aggregate keys below, for this rod; in flight = both its drones
        fly).
    rod_error_m : float or None
        Current ``|drone distance - rod length|`` in m (largest over the
        rods; ``None`` without a rod or before the first sample).
    max_rod_error_m : float or None
        Largest rod error so far in m.
    max_pivot_separation_m : float or None
        Largest drone-to-rod attachment separation in m.
    rod_broke : bool
        A pivot separation exceeded the break threshold (any rod).
    rod_force_n : float or None
        Current rod load in N: the larger of the two joints' reaction-force
        magnitudes (largest over the rods; ``None`` without a rod).
    max_rod_force_n : float or None
        Largest rod load so far in N (sampled once per control step).
    max_rod_force_flight_n : float or None
        The same while the rod's drones fly (neither in a
        :data:`GROUND_PHASES` phase): the load the planner is responsible
        for, without the rod being lifted off or set down on the floor.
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
    min_drone_distance_m: float | None
    drone_distances_m: dict
    contacts: list
    left_arena: bool | None
    arena_exits: dict
    rods: dict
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


def _largest(values):
    """Largest of the values that are not ``None`` (``None`` if there are none)."""
    present = [v for v in values if v is not None]
    return max(present) if present else None


def _keep_max(old, new):
    return new if old is None else max(old, new)


class _RodWatch:
    """What the monitor keeps of one rod."""

    def __init__(self, name: str, drones, length: float) -> None:
        self.name = name
        self.drones = tuple(drones)
        self.length = float(length)
        self.error = self.separation = self.max_error = self.max_separation = None
        self.force = self.max_force = self.max_force_flight = None
        self.broke = False

    def update_pivots(self, drone_points, rod_points, break_m: float) -> None:
        dp = np.asarray(drone_points, dtype=float)
        rp = np.asarray(rod_points, dtype=float)
        self.error = abs(float(np.linalg.norm(dp[0] - dp[1])) - self.length)
        self.separation = float(np.linalg.norm(dp - rp, axis=1).max())
        self.max_error = _keep_max(self.max_error, self.error)
        self.max_separation = _keep_max(self.max_separation, self.separation)
        if self.separation > break_m:
            self.broke = True

    def update_force(self, forces, flying: bool) -> None:
        f = np.asarray(forces, dtype=float).reshape(-1, 3)
        self.force = float(np.sqrt((f * f).sum(axis=1)).max())
        self.max_force = _keep_max(self.max_force, self.force)
        if flying:
            self.max_force_flight = _keep_max(self.max_force_flight, self.force)

    def to_dict(self, rnd=lambda v: v) -> dict:
        return {"drones": list(self.drones), "length_m": self.length,
                "error_m": rnd(self.error), "max_error_m": rnd(self.max_error),
                "pivot_separation_m": rnd(self.separation),
                "max_pivot_separation_m": rnd(self.max_separation), "broke": self.broke,
                "force_n": rnd(self.force), "max_force_n": rnd(self.max_force),
                "max_force_flight_n": rnd(self.max_force_flight)}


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
    rods : sequence of RodConfig
        The rods (``name``, ``drones``, ``length``), in the order of the
        ``rod_pivots`` / ``rod_forces`` entries passed to :meth:`update`.
    arenas : sequence of ArenaConfig
        Boxes (``drones``, ``lower``, ``upper``, m) the drones must stay in.
    drone_half_extents : tuple of float, shape (2,)
        Half size of a drone's body in m: horizontal (collision radius) and
        vertical (half the collision height), for the arena.
    """

    def __init__(self, config: MonitorConfig, drone_names, goals, human_names=(),
                 human_radii=(), human_heights=(), rods=(), arenas=(),
                 drone_half_extents=None) -> None:
        self.config = config
        self.drone_names = list(drone_names)
        self._goal_idx = [i for i, n in enumerate(self.drone_names) if goals.get(n) is not None]
        self._goals = np.array([goals[self.drone_names[i]] for i in self._goal_idx],
                               dtype=float).reshape(-1, 3)
        self.human_names = list(human_names)
        self._radii = np.asarray(human_radii, dtype=float)
        self._heights = np.asarray(human_heights, dtype=float)
        self.rods = [_RodWatch(r.name, r.drones, r.length) for r in rods]
        self._rod_drones = [[self.drone_names.index(n) for n in r.drones] for r in rods]
        if drone_half_extents is None:
            p = CrazyflieParams()
            drone_half_extents = (p.collision_radius, 0.5 * p.collision_height)
        hx, hz = (float(v) for v in drone_half_extents)
        self._half = np.array([hx, hx, hz])
        index = {n: i for i, n in enumerate(self.drone_names)}
        self._arenas = [(np.array([index[n] for n in a.drones]),
                         np.asarray(a.lower, dtype=float), np.asarray(a.upper, dtype=float))
                        for a in arenas]
        self.arena_exits: dict = {}
        self._pairs = np.triu_indices(len(self.drone_names), k=1)
        self._pair_names = [f"{self.drone_names[i]}-{self.drone_names[j]}"
                            for i, j in zip(*self._pairs)]
        self._pair_min = np.full(len(self._pair_names), math.inf)
        self.contacts: dict = {}
        self.time = 0.0
        self.min_clearance = math.inf
        self.min_margin = math.inf
        self.clearance_violated = False
        self.min_human_distance = math.inf
        self.crashed = False
        self.crash_reason: str | None = None
        self.goal_errors = np.full(len(self._goal_idx), math.inf)
        self._within_since: float | None = None
        self.arrived = False
        self.arrival_time: float | None = None
        self.phases: dict = {}
        self.phase_log: dict = {n: [] for n in self.drone_names}

    # --- the rods' aggregate (the single-rod measures of earlier versions)
    @property
    def rod_error(self) -> float | None:
        """Current rod error in m, largest over the rods."""
        return _largest(r.error for r in self.rods)

    @property
    def max_rod_error(self) -> float | None:
        """Largest rod error so far in m, over the rods."""
        return _largest(r.max_error for r in self.rods)

    @property
    def rod_broke(self) -> bool:
        """Some rod broke."""
        return any(r.broke for r in self.rods)

    @property
    def rod_force(self) -> float | None:
        """Current rod load in N, largest over the rods."""
        return _largest(r.force for r in self.rods)

    @property
    def min_drone_distance(self) -> float | None:
        """Smallest drone-drone centre distance so far in m (``None``: < 2 drones / no sample)."""
        d = float(self._pair_min.min()) if len(self._pair_min) else math.inf
        return d if math.isfinite(d) else None

    def update(self, t: float, drone_positions: np.ndarray, drone_rotations: np.ndarray,
               human_positions: np.ndarray | None = None, rod_pivots=None,
               rod_forces=None, phases=None, contacts=None) -> None:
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
        rod_pivots : sequence of tuple of ndarray, optional
            One ``(drone_points, rod_points)`` per rod, each shape (2, 3) in
            m: the attachment points on the two rod drones and the rod's end
            points (see :meth:`potgame_sim.rod.Rod.pivots`). The drone
            distance is taken between the two drone attachment points.
        rod_forces : sequence of array_like, each shape (2, 3), optional
            Reaction force of each rod's two joints in N (see
            :meth:`potgame_sim.rod.Rod.constraint_forces`); only the
            magnitudes are used.
        phases : mapping of str to str, optional
            Each drone's flight phase now (see the module docstring).
        contacts : iterable of (str, str), optional
            Pairs of bodies in physical contact since the last update.
        """
        self.time = float(t)
        if phases is not None:
            self._update_phases(phases)
        pos = np.asarray(drone_positions, dtype=float).reshape(-1, 3)
        self._update_crash(pos, np.asarray(drone_rotations, dtype=float).reshape(-1, 3, 3))
        if human_positions is not None and len(self.human_names):
            self._update_humans(pos, np.asarray(human_positions, dtype=float).reshape(-1, 3))
        if len(self._pair_min):
            d = np.linalg.norm(pos[self._pairs[0]] - pos[self._pairs[1]], axis=1)
            np.minimum(self._pair_min, d, out=self._pair_min)
        if rod_pivots is not None:
            for rod, (dp, rp) in zip(self.rods, rod_pivots):
                rod.update_pivots(dp, rp, self.config.rod_break_m)
        if rod_forces is not None:
            names = self.drone_names
            for rod, idx, f in zip(self.rods, self._rod_drones, rod_forces):
                flying = not any(self.phases.get(names[i]) in GROUND_PHASES for i in idx)
                rod.update_force(f, flying)
        for pair in contacts or ():
            self.contacts.setdefault(tuple(pair), self.time)
        if self._arenas:
            self._update_arena(pos)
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

    def _update_arena(self, pos: np.ndarray) -> None:
        for idx, lower, upper in self._arenas:
            p = pos[idx]
            # how far the body reaches beyond each face (> 0 = outside), (k, 6)
            beyond = np.hstack([lower - (p - self._half), (p + self._half) - upper])
            for k in np.flatnonzero(beyond.max(axis=1) > 0.0):
                name = self.drone_names[idx[k]]
                if name in self.arena_exits or self.phases.get(name) in GROUND_PHASES:
                    continue
                self.arena_exits[name] = {"t": round(self.time, 4),
                                          "face": _FACES[int(np.argmax(beyond[k]))]}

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

    def _contact_list(self) -> list:
        return [[a, b, round(t, 4)] for (a, b), t in
                sorted(self.contacts.items(), key=lambda kv: (kv[1], kv[0]))]

    def _drone_distances(self, rnd=lambda v: v) -> dict:
        return {n: rnd(d) for n, d in zip(self._pair_names, self._pair_min.tolist())
                if math.isfinite(d)}

    def summary(self) -> MonitorSummary:
        """The outcome so far."""
        def fin(v):
            return None if v is None or not math.isfinite(v) else v
        rods = self.rods
        return MonitorSummary(
            arrived=self.arrived, arrival_time_s=self.arrival_time,
            min_clearance_m=fin(self.min_clearance),
            min_clearance_margin_m=fin(self.min_margin),
            clearance_violated=self.clearance_violated,
            min_human_distance_m=fin(self.min_human_distance),
            min_drone_distance_m=self.min_drone_distance,
            drone_distances_m=self._drone_distances(),
            contacts=self._contact_list(),
            left_arena=bool(self.arena_exits) if self._arenas else None,
            arena_exits={n: dict(e) for n, e in self.arena_exits.items()},
            rods={r.name: r.to_dict() for r in rods},
            rod_error_m=self.rod_error, max_rod_error_m=self.max_rod_error,
            max_pivot_separation_m=_largest(r.max_separation for r in rods),
            rod_broke=self.rod_broke, rod_force_n=self.rod_force,
            max_rod_force_n=_largest(r.max_force for r in rods),
            max_rod_force_flight_n=_largest(r.max_force_flight for r in rods),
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
            "min_drone_distance_m": _rnd(s.min_drone_distance_m),
            "drone_distances_m": self._drone_distances(_rnd),
            "contacts": s.contacts,
            "left_arena": s.left_arena,
            "arena_exits": s.arena_exits,
            "rods": {r.name: r.to_dict(_rnd) for r in self.rods},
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
