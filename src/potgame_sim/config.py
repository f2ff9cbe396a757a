"""Plain-Python configuration of a simulated world.

The dataclass defaults are the one source of truth; the ROS node fills a
:class:`WorldConfig` from the scenario file (see
:mod:`potgame_sim.scenario_adapter`) and its own parameters, then calls
:meth:`WorldConfig.validate`. Bad values raise :class:`ConfigError`, whose
message starts with the dotted name of the offending field.

All positions are in the world frame (ENU, m), angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial

from potgame_shared import fields as F

MAX_HUMAN_SPEED = 1.5
"""Upper bound on a scripted human's walking speed in m/s (the paper's)."""

MIN_PHYSICS_RATE = 240.0
"""Lowest accepted physics rate in Hz (rod constraints get soft below it)."""

MAX_ROD_MASS = 0.03
"""Heaviest rod in kg the two carrying Crazyflies can lift (their payload budget)."""


class ConfigError(F.FieldError):
    """Invalid simulator configuration (a :class:`potgame_shared.fields.FieldError`).

    Attributes
    ----------
    field : str
        Dotted path of the offending field, e.g. ``humans[1].speed_mps``.
    detail : str
        What is wrong with it.
    """


# The shared field checks, raising the simulator's own error.
_number = partial(F.number, error=ConfigError)
_vector = partial(F.vector, error=ConfigError)


def _name(field_name: str, value) -> None:
    if not isinstance(value, str) or not value.isidentifier():
        raise ConfigError(field_name, f"must be an identifier, got {value!r}")


@dataclass
class DroneConfig:
    """One Crazyflie.

    Attributes
    ----------
    name : str
        Namespace, e.g. ``cf1``.
    start : tuple of float, shape (3,)
        Spawn (and initial hover) position in m; with
        ``WorldConfig.start_on_ground`` the drone rests on the floor below it
        and ``start[2]`` is only the scenario's flight height.
    yaw : float
        Initial yaw in rad.
    goal : tuple of float, shape (3,), optional
        Goal position in m used by the arrival monitor; ``None`` = no goal.
    goal_yaw : float
        Goal yaw in rad (informational).
    """

    name: str
    start: tuple = (0.0, 0.0, 1.0)
    yaw: float = 0.0
    goal: tuple | None = None
    goal_yaw: float = 0.0

    def validate(self, prefix: str) -> None:
        """Raise :class:`ConfigError` on a bad field (``prefix`` names self)."""
        _name(f"{prefix}.name", self.name)
        if _vector(f"{prefix}.start", self.start, 3)[2] <= 0.05:
            raise ConfigError(f"{prefix}.start", "drones start hovering: z must be > 0.05 m")
        _number(f"{prefix}.yaw", self.yaw)
        if self.goal is not None:
            _vector(f"{prefix}.goal", self.goal, 3)
        _number(f"{prefix}.goal_yaw", self.goal_yaw)


def check_knots(field_name: str, knots, error=ConfigError) -> tuple:
    """Knots ``(t, x, y)`` of a timed human path, checked; as a tuple of float triples.

    Rules: at least one knot; every knot three finite numbers (s, m, m);
    times strictly increasing; no leg faster than :data:`MAX_HUMAN_SPEED`.

    Raises
    ------
    ConfigError
        (or ``error(field, message)``) naming ``field_name[k]`` of the bad knot.
    """
    if isinstance(knots, (str, bytes, dict)) or not isinstance(knots, (list, tuple)):
        raise error(field_name, f"expected a list of [t, x, y] knots, got {knots!r}")
    if not knots:
        raise error(field_name, "needs at least one [t, x, y] knot")
    out = tuple(tuple(F.vector(f"{field_name}[{k}]", knot, 3, error=error))
                for k, knot in enumerate(knots))
    for k in range(1, len(out)):
        (t0, x0, y0), (t1, x1, y1) = out[k - 1], out[k]
        if not t1 > t0:
            raise error(f"{field_name}[{k}]", f"time {t1:g} s must be after the previous "
                                              f"knot's {t0:g} s (times increase strictly)")
        speed = math.hypot(x1 - x0, y1 - y0) / (t1 - t0)
        if speed > MAX_HUMAN_SPEED * (1.0 + 1e-9):
            raise error(f"{field_name}[{k}]", f"reaching it walks at {speed:.3g} m/s, "
                                              f"above the {MAX_HUMAN_SPEED:g} m/s limit")
    return out


@dataclass
class HumanConfig:
    """A scripted, kinematic human: a vertical cylinder standing on the ground.

    The human walks at constant ``speed_mps`` from ``start`` through the
    ``waypoints`` to ``goal`` and then stands still -- or, with
    ``timed_path``, follows those time-stamped knots (pauses included; then
    ``start``, ``goal``, ``waypoints``, ``speed_mps`` and ``start_delay_s``
    are not used). It does not react to the drones.

    Attributes
    ----------
    name : str
        Namespace, e.g. ``h1``.
    start, goal : tuple of float, shape (2,)
        Horizontal positions in m.
    waypoints : tuple of tuple, each shape (2,)
        Intermediate horizontal positions in m, visited in order.
    speed_mps : float
        Walking speed in m/s, in ``(0, 1.5]``.
    radius : float
        Cylinder radius in m (also the keep-out radius of the monitor).
    height : float
        Cylinder height in m; the body centre is at ``height / 2``.
    start_delay_s : float
        Sim time in s the human waits at ``start`` before walking.
    timed_path : tuple of tuple, each ``(t, x, y)``, optional
        Knots of a piecewise-linear walk (:class:`potgame_sim.humans.TimedPath`):
        sim time in s (finite, strictly increasing, at least one knot) and
        horizontal position in m; the human stands at the first knot until
        its time and at the last one after it, and walks no faster than
        :data:`MAX_HUMAN_SPEED` between knots (:func:`check_knots`).
    """

    name: str
    start: tuple = (0.0, 0.0)
    goal: tuple = (0.0, 0.0)
    waypoints: tuple = ()
    speed_mps: float = 1.0
    radius: float = math.sqrt(0.4)
    height: float = 2.0
    start_delay_s: float = 0.0
    timed_path: tuple | None = None

    def validate(self, prefix: str) -> None:
        """Raise :class:`ConfigError` on a bad field (``prefix`` names self)."""
        _name(f"{prefix}.name", self.name)
        if self.timed_path is not None:
            self.timed_path = check_knots(f"{prefix}.timed_path", self.timed_path)
        _vector(f"{prefix}.start", self.start, 2)
        _vector(f"{prefix}.goal", self.goal, 2)
        if not isinstance(self.waypoints, (list, tuple)):
            raise ConfigError(f"{prefix}.waypoints",
                              f"expected a list of [x, y] points, got {self.waypoints!r}")
        for k, wp in enumerate(self.waypoints):
            _vector(f"{prefix}.waypoints[{k}]", wp, 2)
        _number(f"{prefix}.speed_mps", self.speed_mps, above=0, maximum=MAX_HUMAN_SPEED)
        _number(f"{prefix}.radius", self.radius, above=0)
        _number(f"{prefix}.height", self.height, above=0)
        _number(f"{prefix}.start_delay_s", self.start_delay_s, minimum=0)


def rod_name(drones) -> str:
    """Name of the rod carried by ``drones`` (two names), e.g. ``rod:cf1-cf2``."""
    return f"rod:{drones[0]}-{drones[1]}"


@dataclass
class RodConfig:
    """A rigid rod carried by two drones, joined by ball joints.

    Attributes
    ----------
    drones : tuple of str, shape (2,)
        Names of the two carrying drones.
    length : float
        Distance between the two attachment points in m.
    mass : float
        Rod mass in kg (split equally between the drones' feed-forward).
    radius : float
        Capsule radius in m.
    attach_offset_z : float
        Attachment point below each drone's centre in m (0 = at the centre,
        so the rod exerts no torque on the drones).
    max_force : float
        ``maxForce`` of each point-to-point constraint in N.
    """

    drones: tuple = ("cf1", "cf2")
    length: float = 0.5
    mass: float = 0.010
    radius: float = 0.005
    attach_offset_z: float = 0.0
    max_force: float = 1000.0

    @property
    def name(self) -> str:
        """The rod's name in the monitor and in contacts, e.g. ``rod:cf1-cf2``."""
        return rod_name(self.drones)

    def validate(self, prefix: str) -> None:
        """Raise :class:`ConfigError` on a bad field (``prefix`` names self)."""
        if (not isinstance(self.drones, (list, tuple)) or len(self.drones) != 2
                or self.drones[0] == self.drones[1]):
            raise ConfigError(f"{prefix}.drones", f"need two distinct drones, got {self.drones!r}")
        _number(f"{prefix}.length", self.length, above=0)
        if _number(f"{prefix}.mass", self.mass, above=0) > MAX_ROD_MASS:
            raise ConfigError(f"{prefix}.mass", f"{self.mass} kg exceeds the two drones' "
                                                f"payload budget ({MAX_ROD_MASS} kg)")
        _number(f"{prefix}.radius", self.radius, above=0)
        _number(f"{prefix}.attach_offset_z", self.attach_offset_z, minimum=0)
        _number(f"{prefix}.max_force", self.max_force, above=0)


AXES = "xyz"
"""World axis names, for the arena's faces (``x_min`` ... ``z_max``)."""


@dataclass
class ArenaConfig:
    """A box the drones must stay in (a lab's walls, floor and ceiling), watched by the monitor.

    The simulator builds no walls: leaving the box is recorded (first time
    and face, per drone), it does not end the run.

    Attributes
    ----------
    drones : tuple of str
        The drones that must stay inside.
    lower, upper : tuple of float, shape (3,)
        Opposite corners of the box in m, world frame (``lower < upper``
        per axis).
    """

    drones: tuple = ()
    lower: tuple = (-1.0, -1.0, 0.0)
    upper: tuple = (1.0, 1.0, 2.0)

    def validate(self, prefix: str) -> None:
        """Raise :class:`ConfigError` on a bad field (``prefix`` names self)."""
        if not isinstance(self.drones, (list, tuple)) or not self.drones:
            raise ConfigError(f"{prefix}.drones", f"need a list of drones, got {self.drones!r}")
        lower = _vector(f"{prefix}.lower", self.lower, 3)
        upper = _vector(f"{prefix}.upper", self.upper, 3)
        for i, (lo, hi) in enumerate(zip(lower, upper)):
            if not lo < hi:
                raise ConfigError(f"{prefix}.upper[{i}]", f"{hi} is not above lower[{i}] = {lo}")


@dataclass
class RatesConfig:
    """Loop rates.

    Attributes
    ----------
    physics_rate_hz : float
        PyBullet step rate in Hz, >= 240.
    control_rate_hz : float
        Onboard controller rate in Hz; ``physics_rate_hz`` must be an
        integer multiple of it.
    """

    physics_rate_hz: float = 480.0
    control_rate_hz: float = 240.0

    def validate(self, prefix: str) -> None:
        """Raise :class:`ConfigError` on a bad field (``prefix`` names self)."""
        _number(f"{prefix}.physics_rate_hz", self.physics_rate_hz, minimum=MIN_PHYSICS_RATE)
        _number(f"{prefix}.control_rate_hz", self.control_rate_hz, above=0)
        ratio = self.physics_rate_hz / self.control_rate_hz
        if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(f"{prefix}.physics_rate_hz",
                              f"{self.physics_rate_hz} Hz is not an integer multiple of "
                              f"control_rate_hz {self.control_rate_hz} Hz")

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return int(round(self.physics_rate_hz / self.control_rate_hz))

    @property
    def physics_dt(self) -> float:
        """Physics step in s."""
        return 1.0 / self.physics_rate_hz

    @property
    def control_dt(self) -> float:
        """Control period in s."""
        return 1.0 / self.control_rate_hz


@dataclass
class MonitorConfig:
    """Thresholds of the safety monitor.

    Attributes
    ----------
    goal_tolerance_m : float
        A drone has arrived when its centre is within this distance of its goal.
    arrival_dwell_s : float
        All drones must stay within tolerance this long (sim time) to count
        as arrived.
    crash_height_m : float
        A drone centre below this height (m above the ground) is a crash.
    crash_tilt_rad : float
        A tilt above this angle is a crash (default 80 deg).
    rod_break_m : float
        The rod counts as broken when an attachment point on the rod and the
        matching point on the drone separate by more than this (m).
    """

    goal_tolerance_m: float = 0.1
    arrival_dwell_s: float = 0.5
    crash_height_m: float = 0.03
    crash_tilt_rad: float = math.radians(80.0)
    rod_break_m: float = 0.03

    def validate(self, prefix: str) -> None:
        """Raise :class:`ConfigError` on a bad field (``prefix`` names self)."""
        _number(f"{prefix}.goal_tolerance_m", self.goal_tolerance_m, above=0)
        _number(f"{prefix}.arrival_dwell_s", self.arrival_dwell_s, minimum=0)
        _number(f"{prefix}.crash_height_m", self.crash_height_m, above=0)
        if not 0 < _number(f"{prefix}.crash_tilt_rad", self.crash_tilt_rad) < math.pi:
            raise ConfigError(f"{prefix}.crash_tilt_rad", "must be in (0, pi)")
        _number(f"{prefix}.rod_break_m", self.rod_break_m, above=0)


@dataclass
class DisturbanceConfig:
    """Seeded disturbances: wind on the drones, noise on the measured poses.

    Every field defaults to "off"; with all of them off the simulation draws
    no random numbers and runs exactly as without this config. See
    :mod:`potgame_sim.disturbances` for the models.

    Attributes
    ----------
    wind_force_n : tuple of float, shape (3,)
        Steady wind force on each drone in N, world frame (ENU), applied at
        the centre of mass.
    gust_std_n : float
        Stationary standard deviation of the gust force in N, per world axis
        and drone (independent Ornstein-Uhlenbeck processes); 0 = no gusts.
    gust_tau_s : float
        Correlation time of the gusts in s (> 0).
    pose_noise_std_m : float
        Standard deviation of the Gaussian noise added to each axis of the
        *measured* drone position in m (what the node publishes); 0 = none.
    yaw_noise_std_rad : float
        Standard deviation of the Gaussian noise on the measured yaw in rad
        (rotation about world z); 0 = none.
    seed : int
        Seed (>= 0) of the one random generator: the same seed reproduces a run.
    """

    # "doc": the sim node's description of its ``disturbance.<field>`` parameter
    wind_force_n: tuple = field(default=(0.0, 0.0, 0.0), metadata={
        "doc": "steady wind force on every drone, N, world frame [x, y, z]"})
    gust_std_n: float = field(default=0.0, metadata={
        "doc": "gust force std per world axis and drone, N (Ornstein-Uhlenbeck); 0 = off"})
    gust_tau_s: float = field(default=0.5, metadata={
        "doc": "gust correlation time, s (> 0)"})
    pose_noise_std_m: float = field(default=0.0, metadata={
        "doc": "std of the noise on the published drone positions, m per axis; 0 = off"})
    yaw_noise_std_rad: float = field(default=0.0, metadata={
        "doc": "std of the noise on the published drone yaws, rad; 0 = off"})
    seed: int = field(default=0, metadata={
        "doc": "seed of the disturbances' random generator (>= 0): same seed, same run"})

    def validate(self, prefix: str) -> None:
        """Raise :class:`ConfigError` on a bad field (``prefix`` names self)."""
        _vector(f"{prefix}.wind_force_n", self.wind_force_n, 3)
        _number(f"{prefix}.gust_std_n", self.gust_std_n, minimum=0)
        _number(f"{prefix}.gust_tau_s", self.gust_tau_s, above=0)
        _number(f"{prefix}.pose_noise_std_m", self.pose_noise_std_m, minimum=0)
        _number(f"{prefix}.yaw_noise_std_rad", self.yaw_noise_std_rad, minimum=0)
        F.integer(f"{prefix}.seed", self.seed, minimum=0, error=ConfigError)

    @property
    def forces_enabled(self) -> bool:
        """Wind or gusts act on the drones."""
        return self.gust_std_n > 0 or any(float(f) != 0.0 for f in self.wind_force_n)

    @property
    def noise_enabled(self) -> bool:
        """The measured poses differ from the true ones."""
        return self.pose_noise_std_m > 0 or self.yaw_noise_std_rad > 0


@dataclass
class WorldConfig:
    """Everything the simulator needs to build and run a world.

    Attributes
    ----------
    drones : list of DroneConfig
        At least one drone; names unique.
    humans : list of HumanConfig
        Scripted humans (may be empty).
    rods : list of RodConfig
        The carried rods (may be empty); each drone carries at most one.
    rates : RatesConfig
        Physics and control rates.
    monitor : MonitorConfig
        Safety-monitor thresholds.
    gui : bool
        Open the PyBullet GUI instead of DIRECT mode.
    rod_start_tolerance_m : float
        Each rod's drones' start distance may differ from the rod length by
        at most this much (m).
    disturbance : DisturbanceConfig
        Wind, gusts and pose-measurement noise (default: all off).
    start_on_ground : bool
        The drones spawn resting on the floor below their start positions,
        motors off, until a ``takeoff`` (or a streamed setpoint); default:
        spawned hovering at the start positions.
    arenas : list of ArenaConfig
        Boxes the monitor watches (may be empty).
    """

    drones: list = field(default_factory=list)
    humans: list = field(default_factory=list)
    rods: list = field(default_factory=list)
    rates: RatesConfig = field(default_factory=RatesConfig)
    monitor: MonitorConfig = field(default_factory=MonitorConfig)
    gui: bool = False
    rod_start_tolerance_m: float = 0.02
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    start_on_ground: bool = False
    arenas: list = field(default_factory=list)

    def validate(self) -> "WorldConfig":
        """Check every field; raise :class:`ConfigError` naming the bad one.

        Returns
        -------
        WorldConfig
            ``self``, for chaining.
        """
        if not self.drones:
            raise ConfigError("drones", "need at least one drone")
        names: set = set()
        for k, drone in enumerate(self.drones):
            drone.validate(f"drones[{k}]")
            if drone.name in names:
                raise ConfigError(f"drones[{k}].name", f"duplicate name {drone.name!r}")
            names.add(drone.name)
        for k, human in enumerate(self.humans):
            human.validate(f"humans[{k}]")
            if human.name in names:
                raise ConfigError(f"humans[{k}].name", f"duplicate name {human.name!r}")
            names.add(human.name)
        self.rates.validate("rates")
        self.monitor.validate("monitor")
        self.disturbance.validate("disturbance")
        F.boolean("start_on_ground", self.start_on_ground, error=ConfigError)
        F.boolean("gui", self.gui, error=ConfigError)
        _number("rod_start_tolerance_m", self.rod_start_tolerance_m, minimum=0)
        for key in ("rods", "arenas"):
            if not isinstance(getattr(self, key), (list, tuple)):
                raise ConfigError(key, f"expected a list, got {getattr(self, key)!r}")
        self._validate_rods()
        drones = {d.name for d in self.drones}
        for k, arena in enumerate(self.arenas):
            arena.validate(f"arenas[{k}]")
            for name in arena.drones:
                if name not in drones:
                    raise ConfigError(f"arenas[{k}].drones", f"unknown drone {name!r}")
        return self

    def _validate_rods(self) -> None:
        drones = {d.name: d for d in self.drones}
        people = {h.name for h in self.humans}
        carrier: dict = {}          # drone name -> index of the rod it carries
        for k, rod in enumerate(self.rods):
            where = f"rods[{k}]"
            rod.validate(where)
            for name in rod.drones:
                if name in people:
                    raise ConfigError(f"{where}.drones", f"{name!r} is a person, not a drone")
                if name not in drones:
                    raise ConfigError(f"{where}.drones", f"unknown drone {name!r}")
                if name in carrier:
                    # two ball joints on one drone are not supported (rods would collide)
                    raise ConfigError(f"{where}.drones", f"drone {name!r} already carries "
                                                         f"rods[{carrier[name]}]")
                carrier[name] = k
            gap = math.dist(*(drones[n].start for n in rod.drones))
            if abs(gap - rod.length) > self.rod_start_tolerance_m:
                raise ConfigError(f"{where}.length",
                                  f"rod length {rod.length} m but the drones start "
                                  f"{gap:.3f} m apart (tolerance {self.rod_start_tolerance_m} m)")

    def drone(self, name: str) -> DroneConfig:
        """The drone called ``name`` (``KeyError`` if absent)."""
        for d in self.drones:
            if d.name == name:
                return d
        raise KeyError(name)
