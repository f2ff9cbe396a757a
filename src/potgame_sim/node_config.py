"""Parameters of ``sim_node``: :class:`SimNodeConfig`, the one source of their defaults.

Plain Python (no ROS).  ``sim_node`` declares one read-only ROS parameter per
entry of :meth:`SimNodeConfig.parameters` (same name, default and
description), ``config/sim.yaml`` lists exactly those, and
:meth:`SimNodeConfig.from_parameters` builds and checks the values given.
The world-level fields (rates, arrival thresholds, rod mass, disturbances)
take their defaults from the :mod:`potgame_sim.config` dataclasses, which
check them again as part of the world (e.g. ``rates.physics_rate_hz``).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Dict, Sequence, Tuple

import yaml

from potgame_shared import fields as F

from .config import (MAX_HUMAN_SPEED, ConfigError, DisturbanceConfig, HumanConfig,
                     MonitorConfig, RatesConfig, RodConfig, check_knots)
from .commander import SHUTDOWN_TIMEOUT_S, STABILIZE_TIMEOUT_S

COMMAND_INTERFACES = ("standard", "crazyswarm2")


def _param(default, doc: str, **limits) -> Any:
    """A field with its parameter description and its bounds (``potgame_shared.fields``)."""
    return field(default=default, metadata={"doc": doc, "limits": limits})


@dataclass
class SimNodeConfig:
    """What ``sim_node`` runs with (its ROS parameters, same names).

    Attributes
    ----------
    scenario : str
        Scenario YAML; empty = the package's default scenario
        (:func:`potgame_shared.ros.share.default_scenario_path`).
    gui : bool
        Open the PyBullet GUI.
    real_time_factor : float
        Sim s per wall s, >= 0; 0 = as fast as possible (above ~1-2 the
        planner cannot keep up).
    physics_rate_hz, control_rate_hz : float
        PyBullet step rate and onboard controller rate, Hz
        (:class:`~potgame_sim.config.RatesConfig`).
    clock_rate_hz : float
        ``/clock`` rate, Hz of sim time (at most once per control step, and
        with every pose message); 0 = every control step.
    pose_rate_hz : float
        ``/<name>/pose`` rate, Hz of sim time.
    monitor_rate_hz : float
        ``/sim/monitor`` rate, Hz of sim time.
    timeout_s : float
        Sim-time limit, s: reaching it without arrival exits 1.
    goal_tolerance_m, arrival_dwell_s : float
        Arrival: every drone centre within ``goal_tolerance_m`` (m) of its
        goal for ``arrival_dwell_s`` (s of sim time, >= 0)
        (:class:`~potgame_sim.config.MonitorConfig`).
    exit_on_arrival : bool
        End the run (exit 0) on arrival; false = run until ``timeout_s``.
    exit_when_landed : bool
        Instead of ending on arrival: end the run (exit 0) once every drone
        has arrived and then landed (phase ``landed``); overrides
        ``exit_on_arrival``.
    start_when_connected : bool
        Hold sim time at 0 until every drone's setpoint topic has a publisher.
    start_subscribers : int
        ``start_when_connected``: also hold until every pose topic and
        ``/clock`` has at least this many matched subscriptions (e.g. 2: the
        planner and a recorder); 0 = do not wait for subscribers.  A run
        orchestrator sets it so that every observer is connected before the
        clock starts: a DDS reader that matches later can block a publisher
        for a moment (measured in the planner: one ``publish`` of 0.33 s,
        docs/scaling.md).
    start_service_clients : int
        ``start_when_connected``: also hold until every high-level service of
        every drone has at least this many clients (e.g. 2: the planner and
        the guardian); 0 = do not wait.  A client that matches a service in
        flight can stall: measured in ``guardian_node``, the delivery of
        setpoints stopped for 0.3 s while the simulator's service endpoints
        matched its clients (it handed streaming drones over), and before
        that match it could not hand a drone over at all.
    connect_timeout_s : float
        ``start_when_connected``: wall seconds to wait for them; then exit 1.
    human_speed_mps : float
        Walking speed of every human, m/s, in ``(0, 1.5]``
        (``humans.<name>.speed_mps`` overrides it per human).
    human_start_delay_s : float
        Sim time (s, >= 0) the humans stand at their start before walking.
    human_paths_file : str
        YAML or JSON file mapping person names of the scenario to the knots
        ``[[t, x, y], ...]`` of a timed walk (``HumanConfig.timed_path``; read
        by :func:`load_human_paths`); those people follow it (no start delay,
        no speed: the knots hold both), the others walk start -> goal.
        Empty = nobody follows a timed walk.
    rod_mass_kg : float
        Mass of the carried rod, kg (:class:`~potgame_sim.config.RodConfig`).
    watchdog_stabilize_s, watchdog_shutdown_s : float
        The firmware commander watchdog (s of sim time after the last streamed
        setpoint): level attitude with the altitude kept, then motors off
        (:data:`~potgame_sim.commander.STABILIZE_TIMEOUT_S`,
        :data:`~potgame_sim.commander.SHUTDOWN_TIMEOUT_S`);
        ``0 < watchdog_stabilize_s < watchdog_shutdown_s``.
    start_on_ground : bool
        The drones spawn resting on the floor, motors off, until ``takeoff``
        or a streamed setpoint (``WorldConfig.start_on_ground``).
    command_interface : str
        Types of the high-level services (``takeoff``, ``land``, ``go_to``,
        ``notify_setpoints_stop`` per drone and ``/all``):
        ``standard`` (stand-ins, :mod:`potgame_shared.ros.highlevel`) or
        ``crazyswarm2`` (``crazyflie_interfaces``, when importable).
    summary_path : str
        Write the run summary as JSON here at exit; empty = don't.
    disturbance : DisturbanceConfig
        Wind, gusts and pose noise: parameters ``disturbance.<field>``.
    """

    scenario: str = _param("", "scenario YAML; empty = share/potgame/config/scenarios/"
                               "rod_two_humans.yaml")
    gui: bool = _param(False, "open the PyBullet GUI")
    real_time_factor: float = _param(
        1.0, "sim s per wall s; 0 = as fast as possible (> ~1-2 starves the planner)",
        minimum=0)
    physics_rate_hz: float = _param(
        RatesConfig.physics_rate_hz,
        "PyBullet step rate, >= 240 Hz, a multiple of control_rate_hz", above=0)
    control_rate_hz: float = _param(
        RatesConfig.control_rate_hz, "onboard controller rate", above=0)
    clock_rate_hz: float = _param(
        100.0, "/clock publishing rate (sim time; at most one per control step, 0 = every "
               "control step)", minimum=0)
    pose_rate_hz: float = _param(100.0, "pose publishing rate (sim time)", above=0)
    monitor_rate_hz: float = _param(5.0, "/sim/monitor rate (sim time)", above=0)
    timeout_s: float = _param(60.0, "sim-time limit; reaching it without arrival exits 1",
                              above=0)
    goal_tolerance_m: float = _param(
        MonitorConfig.goal_tolerance_m, "arrival: every drone centre within this of its goal",
        above=0)
    arrival_dwell_s: float = _param(
        MonitorConfig.arrival_dwell_s, "arrival: ... continuously for this long (sim time)",
        minimum=0)
    exit_on_arrival: bool = _param(
        True, "end the run (exit 0) on arrival; false = keep running until timeout")
    exit_when_landed: bool = _param(
        False, "instead: end the run (exit 0) when every drone has arrived and then landed")
    start_when_connected: bool = _param(
        True, "hold sim time at 0 (poses and /clock published, no physics, humans standing) "
              "until every drone's cmd_full_state or cmd_position topic has a publisher")
    start_subscribers: int = _param(
        0, "start_when_connected: also hold until every pose topic and /clock has at least "
           "this many matched subscriptions (0 = do not wait for subscribers)", minimum=0)
    start_service_clients: int = _param(
        0, "start_when_connected: also hold until every drone's high-level services have "
           "at least this many clients (0 = do not wait for clients)", minimum=0)
    connect_timeout_s: float = _param(
        30.0, "start_when_connected: wall seconds to wait for the setpoint publishers "
              "(and start_subscribers, start_service_clients); then exit 1", above=0)
    human_speed_mps: float = _param(
        HumanConfig.speed_mps,
        "walking speed of every human (<= 1.5); humans.<name>.speed_mps overrides",
        above=0, maximum=MAX_HUMAN_SPEED)
    human_start_delay_s: float = _param(
        HumanConfig.start_delay_s, "sim time the humans stand at their start before walking",
        minimum=0)
    human_paths_file: str = _param(
        "", "YAML/JSON: person name -> [[t, x, y], ...] knots of a timed walk, "
            "followed instead of start -> goal (empty = none)")
    rod_mass_kg: float = _param(RodConfig.mass, "mass of the carried rod", above=0)
    watchdog_stabilize_s: float = _param(
        STABILIZE_TIMEOUT_S, "firmware watchdog: no streamed setpoint for this long (sim "
                             "time) -> level attitude, altitude kept, x/y drift", above=0)
    watchdog_shutdown_s: float = _param(
        SHUTDOWN_TIMEOUT_S, "firmware watchdog: ... for this long -> motors off, the drone "
                            "falls", above=0)
    start_on_ground: bool = _param(
        False, "drones spawn on the floor, motors off, until takeoff or a streamed setpoint")
    command_interface: str = _param(
        "standard", "high-level service types: standard (stand-ins) | crazyswarm2 "
                    "(crazyflie_interfaces)")
    summary_path: str = _param("", "write the run summary as JSON here at exit (empty = don't)")
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)

    @classmethod
    def parameters(cls) -> Dict[str, Tuple[Any, str]]:
        """Every ROS parameter: ``{name: (default, description)}``, in declaration order.

        ``disturbance`` becomes ``disturbance.<field>`` (one per
        :class:`DisturbanceConfig` field); the per-human
        ``humans.<name>.speed_mps`` depend on the scenario and are not listed.
        """
        out = {}
        for f in fields(cls):
            if f.name == "disturbance":
                for d in fields(DisturbanceConfig):
                    out[f"disturbance.{d.name}"] = (d.default, d.metadata["doc"])
            else:
                out[f.name] = (f.default, f.metadata["doc"])
        return out

    @classmethod
    def from_parameters(cls, value: Callable[[str], Any]) -> "SimNodeConfig":
        """Build from ``value(name)`` for every name of :meth:`parameters`, and check.

        Raises
        ------
        ConfigError
            Naming the parameter, e.g. ``timeout_s: must be > 0, got -1``.
        """
        dist = {d.name: value(f"disturbance.{d.name}") for d in fields(DisturbanceConfig)}
        if not isinstance(dist["wind_force_n"], (str, bytes)):
            try:                                # rclpy gives a list or an array.array
                dist["wind_force_n"] = tuple(dist["wind_force_n"])
            except TypeError:
                pass                            # validate() names it
        cfg = cls(disturbance=DisturbanceConfig(**dist),
                  **{f.name: value(f.name) for f in fields(cls) if f.name != "disturbance"})
        return cfg.validate()

    def validate(self) -> "SimNodeConfig":
        """Check every field (types, bounds); numbers become ``float``.  Returns ``self``."""
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "disturbance":
                v.validate("disturbance")
            elif isinstance(f.default, bool):
                F.boolean(f.name, v, error=ConfigError)
            elif isinstance(f.default, str):
                F.text(f.name, v, error=ConfigError)
            elif isinstance(f.default, int):
                setattr(self, f.name, F.integer(f.name, v, error=ConfigError,
                                                **f.metadata["limits"]))
            else:
                setattr(self, f.name, F.number(f.name, v, error=ConfigError,
                                               **f.metadata["limits"]))
        F.choice("command_interface", self.command_interface, COMMAND_INTERFACES,
                 error=ConfigError)
        if self.watchdog_shutdown_s <= self.watchdog_stabilize_s:
            raise ConfigError("watchdog_shutdown_s", f"must be > watchdog_stabilize_s "
                              f"({self.watchdog_stabilize_s:g}), got "
                              f"{self.watchdog_shutdown_s:g}")
        return self


def load_human_paths(path: str, people: Sequence[str]) -> Dict[str, tuple]:
    """The timed walks of ``human_paths_file``: ``{name: ((t, x, y), ...)}``.

    Parameters
    ----------
    path : str
        A YAML (or JSON) mapping of person name to a list of ``[t, x, y]``
        knots (s, m, m; :func:`~potgame_sim.config.check_knots`).
    people : sequence of str
        The scenario's people: every name of the file must be one of them.

    Raises
    ------
    ConfigError
        One line naming ``human_paths_file`` (and the person and knot, e.g.
        ``human_paths_file[h1][2]``), the file's path in the message.
    """
    def error(field_name, message):
        return ConfigError(field_name, f"{message} (in {path})")

    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as e:
        raise error("human_paths_file", f"cannot read: {e.strerror or e}") from None
    except (yaml.YAMLError, UnicodeDecodeError):
        raise error("human_paths_file", "not valid YAML or JSON") from None
    if not isinstance(data, dict):
        raise error("human_paths_file", "expected a mapping of person name -> "
                                        "[[t, x, y], ...]")
    out = {}
    for name, knots in data.items():
        if name not in people:
            raise error(f"human_paths_file[{name}]", f"no such person in the scenario "
                        f"(people: {', '.join(people) or 'none'})")
        out[name] = check_knots(f"human_paths_file[{name}]", knots, error=error)
    return out
