"""``sim_node``: the PyBullet world on ROS 2, standing in for a Crazyflie swarm.

Reads the world (drones, humans, rod, keep-out cylinders) from the scenario
file the planner plans with (``potgame_planner.scenario.load_scenario``),
then steps the simulation on a wall-clock timer and

- publishes ``/<cf>/pose`` and ``/<human>/pose`` (``geometry_msgs/PoseStamped``,
  frame ``world``, sensor-data QoS, stamped with sim time) at
  ``pose_rate_hz`` of sim time, ``/clock`` every control step, and
  ``/sim/monitor`` (``std_msgs/String`` JSON, including the rod load
  ``rod_force_n`` / ``max_rod_force_n``) at ``monitor_rate_hz``; the drone
  poses are the *measured* ones (with the ``disturbance.*`` pose noise; the
  onboard controllers use the true state);
- subscribes ``/<cf>/cmd_full_state`` (``trajectory_msgs/MultiDOFJointTrajectory``)
  and ``/<cf>/cmd_position`` (``geometry_msgs/PoseStamped``), reliable,
  depth 1; the newest valid setpoint of either wins; invalid ones (NaN/Inf,
  frame other than ``world``) are rejected with a throttled warning.

Start: the drones spawn at their scenario start poses already hovering (the
controllers hold the start position until the first setpoint; no take-off).
With ``start_when_connected`` (default true) the simulation is held at t = 0
-- poses and ``/clock`` are published at t = 0 (at ``pose_rate_hz`` of wall
time) so the planner sees the world, but physics is not stepped and the
humans do not start walking -- until every drone's setpoint topic
(``/<cf>/cmd_full_state`` or ``/<cf>/cmd_position``) has at least one
publisher.  DDS discovery between two freshly started processes can take a
few seconds (2.6-2.9 s seen on a loaded machine); without the hold the sim
clock would run and the humans walk while the planner is not yet connected.  If the publishers are not all there within
``connect_timeout_s`` of wall time, the node exits 1.  One line is logged
when the run starts.
The onboard watchdog makes a drone hover in place 0.5 s (sim) after its last
setpoint.

Disturbances (``disturbance.*`` parameters, all off by default; see
:mod:`potgame_sim.disturbances`): a steady wind force and Ornstein-Uhlenbeck
gusts on every drone, Gaussian noise on the published drone positions and
yaws, all from one ``disturbance.seed``.

Timing: the node's own loop runs on the steady wall clock; the sim clock is
published on ``/clock`` (run the planner with ``use_sim_time``).
``real_time_factor`` (sim s per wall s; 0 = as fast as possible) paces it.
The planner is another process needing ~10-50 ms of wall time per solve and
replans every 0.1 s of sim time, i.e. it can afford about
``0.1 / real_time_factor`` s of wall time per plan: above ~1-2 it falls
behind, its setpoints arrive late or not at all (the watchdog then holds the
drones), so run the closed-loop demo at 1.0. ``rtf = 0`` is for tests and
open-loop runs.

End: exit code 0 when all drones are within ``goal_tolerance_m`` of their
goals for ``arrival_dwell_s``; 1 on crash, when ``timeout_s`` of sim time
pass without arrival, or when no setpoint publisher showed up within
``connect_timeout_s``; 2 on a bad scenario or parameter. A one-line summary is
printed and, if ``summary_path`` is set, written as JSON: ``{arrived,
arrival_time_s, min_clearance_m, min_human_distance_m, max_rod_error_m,
rod_broke, max_rod_force_n, crashed, sim_time_s, connect_wait_s, ...}``.
"""

from __future__ import annotations

import array
import json
import math
import sys
import time
from pathlib import Path

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy, qos_profile_sensor_data
from rclpy.task import Future
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory

from potgame_planner.ros.parameters import unknown_parameter_error
from potgame_planner.scenario import ScenarioError, load_scenario

from ..config import ConfigError, DisturbanceConfig, MonitorConfig, RatesConfig, RodConfig
from ..pacing import Pacer
from ..scenario_adapter import world_config_from_scenario
from ..simulation import Simulation
from .conversions import pose_msg, setpoint_from_full_state, setpoint_from_pose, time_msg

DEFAULT_SCENARIO = "rod_two_humans.yaml"
EXIT_ARRIVED, EXIT_FAILED, EXIT_CONFIG, EXIT_INTERRUPTED = 0, 1, 2, 130

_TICK_S = 0.005            # wall period of the stepping timer when paced
_CATCH_UP_S = 0.05         # paced: a late tick may catch up this much wall time
_FAST_CHUNK_S = 0.05       # sim time per tick with real_time_factor = 0
_SETPOINT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                           history=HistoryPolicy.KEEP_LAST, depth=1)


def default_scenario_path() -> str:
    """The installed ``share/potgame/config/scenarios/rod_two_humans.yaml``.

    Falls back to the source tree's ``config/scenarios/`` when the package is
    not installed (running from a checkout with ``PYTHONPATH=src``).
    """
    try:
        from ament_index_python.packages import (PackageNotFoundError,
                                                 get_package_share_directory)
        try:
            path = Path(get_package_share_directory("potgame"), "config", "scenarios",
                        DEFAULT_SCENARIO)
            if path.is_file():
                return str(path)
        except (PackageNotFoundError, OSError):    # not installed / no AMENT_PREFIX_PATH
            pass
    except ImportError:
        pass
    return str(Path(__file__).resolve().parents[3] / "config" / "scenarios" / DEFAULT_SCENARIO)


class SimNode(Node):
    """The simulator node (see the module docstring).

    Attributes
    ----------
    done : rclpy.task.Future
        Completed with the exit code when the run ends.
    """

    def __init__(self) -> None:
        super().__init__("sim_node")
        self._declare_parameters()
        self.done = Future()
        self.exit_code: int | None = None
        self.summary_line = ""
        scenario_path = self.get_parameter("scenario").value or default_scenario_path()
        spec = load_scenario(scenario_path)
        self._declare_human_parameters(spec)
        unknown = unknown_parameter_error(self)    # before any world is built
        if unknown:
            raise ConfigError(*unknown)
        self.sim = Simulation(self._world_config(spec),
                              watchdog_timeout_s=self._param("watchdog_timeout_s"))
        self.timeout_s = self._param("timeout_s")
        rtf = self._param("real_time_factor", allow_zero=True)
        self.get_logger().info(
            f"scenario {spec.name!r} ({scenario_path}): drones {self.sim.drone_names}, "
            f"humans {self.sim.human_names}, rod "
            f"{'none' if self.sim.rod is None else self.sim.config.rod.drones}; "
            f"real_time_factor {rtf}, timeout {self.timeout_s} s")
        dist = self.sim.config.disturbance
        if dist.forces_enabled or dist.noise_enabled:
            self.get_logger().info(f"disturbances on: {dist}")

        self._pose_period = 1.0 / self._param("pose_rate_hz")
        self._monitor_period = 1.0 / self._param("monitor_rate_hz")
        self._next_pose = 0.0
        self._next_monitor = 0.0
        self._exit_on_arrival = self.get_parameter("exit_on_arrival").value
        self._start_when_connected = bool(self.get_parameter("start_when_connected").value)
        self._connect_timeout_s = self._param("connect_timeout_s")
        self._make_interfaces()

        dt = self.sim.control_dt
        if rtf > 0:
            max_steps = max(1, math.ceil(_CATCH_UP_S * rtf / dt))
            self._step_period = _TICK_S
        else:
            max_steps = max(1, round(_FAST_CHUNK_S / dt))
            self._step_period = 1e-4
        self.pacer = Pacer(dt, rtf, max_steps)
        self._wall_start = time.monotonic()
        self._connect_wait_s: float | None = None
        self._publish_clock()
        self._publish_poses()
        if self._start_when_connected:
            self.get_logger().info(
                f"holding sim time at 0 until every drone's setpoint topic "
                f"(/<cf>/cmd_full_state or /<cf>/cmd_position) has a publisher "
                f"(connect_timeout_s {self._connect_timeout_s:g} s wall)")
            self._timer = self.create_timer(self._pose_period, self._wait_tick,
                                            clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            self._start_run("start_when_connected is false: not waiting for setpoint "
                            "publishers")

    # ---------------------------------------------------------------- setup
    def _declare_parameters(self) -> None:
        rates, mon = RatesConfig(), MonitorConfig()
        d = ParameterType
        spec = [
            ("scenario", "", d.PARAMETER_STRING,
             "scenario YAML; empty = share/potgame/config/scenarios/rod_two_humans.yaml"),
            ("gui", False, d.PARAMETER_BOOL, "open the PyBullet GUI"),
            ("real_time_factor", 1.0, d.PARAMETER_DOUBLE,
             "sim s per wall s; 0 = as fast as possible (> ~1-2 starves the planner)"),
            ("physics_rate_hz", rates.physics_rate_hz, d.PARAMETER_DOUBLE,
             "PyBullet step rate, >= 240 Hz, a multiple of control_rate_hz"),
            ("control_rate_hz", rates.control_rate_hz, d.PARAMETER_DOUBLE,
             "onboard controller rate; /clock is published at this rate"),
            ("pose_rate_hz", 100.0, d.PARAMETER_DOUBLE, "pose publishing rate (sim time)"),
            ("monitor_rate_hz", 5.0, d.PARAMETER_DOUBLE, "/sim/monitor rate (sim time)"),
            ("timeout_s", 60.0, d.PARAMETER_DOUBLE,
             "sim-time limit; reaching it without arrival exits 1"),
            ("goal_tolerance_m", mon.goal_tolerance_m, d.PARAMETER_DOUBLE,
             "arrival: every drone centre within this of its goal"),
            ("arrival_dwell_s", mon.arrival_dwell_s, d.PARAMETER_DOUBLE,
             "arrival: ... continuously for this long (sim time)"),
            ("exit_on_arrival", True, d.PARAMETER_BOOL,
             "end the run (exit 0) on arrival; false = keep running until timeout"),
            ("start_when_connected", True, d.PARAMETER_BOOL,
             "hold sim time at 0 (poses and /clock published, no physics, humans "
             "standing) until every drone's cmd_full_state or cmd_position topic has "
             "a publisher"),
            ("connect_timeout_s", 30.0, d.PARAMETER_DOUBLE,
             "start_when_connected: wall seconds to wait for the setpoint publishers; "
             "then exit 1"),
            ("human_speed_mps", 1.0, d.PARAMETER_DOUBLE,
             "walking speed of every human (<= 1.5); humans.<name>.speed_mps overrides"),
            ("human_start_delay_s", 0.0, d.PARAMETER_DOUBLE,
             "sim time the humans stand at their start before walking"),
            ("rod_mass_kg", RodConfig().mass, d.PARAMETER_DOUBLE, "mass of the carried rod"),
            ("watchdog_timeout_s", 0.5, d.PARAMETER_DOUBLE,
             "no setpoint for this long (sim time) -> hover in place"),
            ("summary_path", "", d.PARAMETER_STRING,
             "write the run summary as JSON here at exit (empty = don't)"),
        ]
        dist = DisturbanceConfig()
        spec += [
            ("disturbance.wind_force_n", [float(v) for v in dist.wind_force_n],
             d.PARAMETER_DOUBLE_ARRAY,
             "steady wind force on every drone, N, world frame [x, y, z]"),
            ("disturbance.gust_std_n", dist.gust_std_n, d.PARAMETER_DOUBLE,
             "gust force std per world axis and drone, N (Ornstein-Uhlenbeck); 0 = off"),
            ("disturbance.gust_tau_s", dist.gust_tau_s, d.PARAMETER_DOUBLE,
             "gust correlation time, s (> 0)"),
            ("disturbance.pose_noise_std_m", dist.pose_noise_std_m, d.PARAMETER_DOUBLE,
             "std of the noise on the published drone positions, m per axis; 0 = off"),
            ("disturbance.yaw_noise_std_rad", dist.yaw_noise_std_rad, d.PARAMETER_DOUBLE,
             "std of the noise on the published drone yaws, rad; 0 = off"),
            ("disturbance.seed", dist.seed, d.PARAMETER_INTEGER,
             "seed of the disturbances' random generator (>= 0): same seed, same run"),
        ]
        for name, default, ptype, text in spec:
            self._declare(name, default, ptype, text)

    def _declare(self, name: str, default, ptype: int, text: str) -> None:
        # numbers accept integers too (``timeout_s:=5``); _param / validate() check them
        numeric = ptype in (ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_DOUBLE_ARRAY,
                            ParameterType.PARAMETER_INTEGER)
        self.declare_parameter(name, default, ParameterDescriptor(
            type=ptype, description=text, read_only=True, dynamic_typing=numeric))

    def _param(self, name: str, allow_zero: bool = False) -> float:
        value = self.get_parameter(name).value
        if (isinstance(value, bool) or not isinstance(value, (int, float))
                or not math.isfinite(value)):
            raise ConfigError(name, f"expected a finite number, got {value!r}")
        if allow_zero:
            if value < 0:
                raise ConfigError(name, f"must be >= 0, got {value}")
        elif value <= 0:
            raise ConfigError(name, f"must be > 0, got {value}")
        return float(value)

    def _declare_human_parameters(self, spec) -> None:
        """``humans.<name>.speed_mps`` for every human of the scenario."""
        default_speed = self._param("human_speed_mps")
        for agent in spec.agents:
            if agent.dynamics == "human":
                self._declare(f"humans.{agent.name}.speed_mps", default_speed,
                              ParameterType.PARAMETER_DOUBLE,
                              f"walking speed of {agent.name} (m/s)")

    def _world_config(self, spec):
        speeds = {a.name: self._param(f"humans.{a.name}.speed_mps")
                  for a in spec.agents if a.dynamics == "human"}
        rates = RatesConfig(self._param("physics_rate_hz"), self._param("control_rate_hz"))
        monitor = MonitorConfig(goal_tolerance_m=self._param("goal_tolerance_m"),
                                arrival_dwell_s=self._param("arrival_dwell_s", allow_zero=True))
        cfg = world_config_from_scenario(spec, human_speed_mps=speeds,
                                         rod=RodConfig(mass=self._param("rod_mass_kg")),
                                         rates=rates, monitor=monitor,
                                         gui=bool(self.get_parameter("gui").value),
                                         disturbance=self._disturbance_config())
        delay = self._param("human_start_delay_s", allow_zero=True)
        for h in cfg.humans:
            h.start_delay_s = delay
        return cfg.validate()

    def _disturbance_config(self) -> DisturbanceConfig:
        """The ``disturbance.*`` parameters as given; ``validate()`` checks them."""
        def value(field: str):
            v = self.get_parameter(f"disturbance.{field}").value
            number = isinstance(v, (int, float)) and not isinstance(v, bool)
            return float(v) if number and field != "seed" else v
        wind = value("wind_force_n")
        if isinstance(wind, (list, tuple, array.array)):     # rclpy: list or array.array
            wind = tuple(wind)
        return DisturbanceConfig(
            wind_force_n=wind, gust_std_n=value("gust_std_n"), gust_tau_s=value("gust_tau_s"),
            pose_noise_std_m=value("pose_noise_std_m"),
            yaw_noise_std_rad=value("yaw_noise_std_rad"), seed=value("seed"))

    def _make_interfaces(self) -> None:
        self._pose_pubs = {}
        for name in self.sim.drone_names + self.sim.human_names:
            self._pose_pubs[name] = self.create_publisher(PoseStamped, f"/{name}/pose",
                                                          qos_profile_sensor_data)
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", 10)
        self._monitor_pub = self.create_publisher(String, "/sim/monitor", 10)
        self._subs = []
        # one logger per drone: the warning throttle is kept per logger object
        self._drone_loggers = {n: self.get_logger().get_child(n) for n in self.sim.drone_names}
        for name in self.sim.drone_names:
            self._subs.append(self.create_subscription(
                MultiDOFJointTrajectory, f"/{name}/cmd_full_state",
                lambda msg, n=name: self._on_setpoint(n, msg, setpoint_from_full_state),
                _SETPOINT_QOS))
            self._subs.append(self.create_subscription(
                PoseStamped, f"/{name}/cmd_position",
                lambda msg, n=name: self._on_setpoint(n, msg, setpoint_from_pose),
                _SETPOINT_QOS))

    # ------------------------------------------------------------- callbacks
    def _on_setpoint(self, name: str, msg, convert) -> None:
        if self.exit_code is not None:
            return
        setpoint, error = convert(msg)
        if setpoint is None or not self.sim.set_setpoint(name, setpoint):
            self._drone_loggers[name].warning(
                f"{name}: rejected setpoint ({error or 'invalid'}); keeping the previous one",
                throttle_duration_sec=1.0)

    def _missing_setpoint_publishers(self) -> list:
        """Drones whose ``cmd_full_state`` and ``cmd_position`` both have no publisher."""
        return [n for n in self.sim.drone_names
                if self.count_publishers(f"/{n}/cmd_full_state") == 0
                and self.count_publishers(f"/{n}/cmd_position") == 0]

    def _wait_tick(self) -> None:
        """``start_when_connected``: hold t = 0 until every drone has a setpoint publisher."""
        if self.exit_code is not None:
            return
        waited = time.monotonic() - self._wall_start
        missing = self._missing_setpoint_publishers()
        if not missing:
            self._connect_wait_s = round(waited, 3)
            self._timer.cancel()
            self.destroy_timer(self._timer)
            self._start_run(f"every drone's setpoint topic has a publisher after "
                            f"{waited:.2f} s wall")
            return
        if waited >= self._connect_timeout_s:
            reason = (f"no setpoint publisher for {', '.join(missing)} within "
                      f"connect_timeout_s {self._connect_timeout_s:g} s")
            self.get_logger().error(
                f"{reason}: nobody publishes "
                + ", ".join(f"/{n}/cmd_full_state or /{n}/cmd_position" for n in missing)
                + f" (is planner_node running on ROS_DOMAIN_ID "
                f"{self._domain_id()}?); giving up, exit {EXIT_FAILED}")
            self.finish(EXIT_FAILED, reason)
            return
        self._publish_clock()
        self._publish_poses()

    def _domain_id(self) -> str:
        """The ROS domain id of this node's context (for messages)."""
        try:
            return str(self.context.get_domain_id())
        except Exception:           # older rclpy without Context.get_domain_id
            return "?"

    def _start_run(self, why: str) -> None:
        """Start stepping physics (and the sim clock, and the humans' walks)."""
        self.get_logger().info(
            f"run started at sim t=0 ({why}); real_time_factor "
            f"{self.pacer.rtf:g}, timeout {self.timeout_s:g} s sim")
        self._wall_start = time.monotonic()
        self._timer = self.create_timer(self._step_period, self._tick,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _tick(self) -> None:
        if self.exit_code is not None:
            return
        n = self.pacer.due(time.monotonic(), self.sim.time)
        for _ in range(n):
            self.sim.step()
            t = self.sim.time
            self._publish_clock()
            if t >= self._next_pose - 1e-9:
                self._publish_poses()
                self._next_pose += self._pose_period * max(
                    1, math.floor((t - self._next_pose) / self._pose_period) + 1)
            if t >= self._next_monitor - 1e-9:
                self._publish_monitor()
                self._next_monitor += self._monitor_period
            if self._check_end():
                return

    # ------------------------------------------------------------ publishing
    def _publish_clock(self) -> None:
        self._clock_pub.publish(ClockMsg(clock=time_msg(self.sim.time)))

    def _publish_poses(self) -> None:
        t = self.sim.time
        for name in self.sim.drone_names:
            position, quaternion = self.sim.measured_pose(name)     # noisy, like mocap
            self._pose_pubs[name].publish(pose_msg(t, position, quaternion))
        for name in self.sim.human_names:
            pos, quat = self.sim.human_pose(name)
            self._pose_pubs[name].publish(pose_msg(t, pos, quat))

    def _publish_monitor(self) -> None:
        snap = self.sim.monitor.snapshot()
        snap["modes"] = {n: self.sim.mode(n).value for n in self.sim.drone_names}
        text = json.dumps(snap)
        self._monitor_pub.publish(String(data=text))
        self.get_logger().info(f"monitor {text}", throttle_duration_sec=2.0)

    # ------------------------------------------------------------------- end
    def _check_end(self) -> bool:
        mon = self.sim.monitor
        if mon.crashed:
            self.finish(EXIT_FAILED, f"crash: {mon.crash_reason}")
        elif mon.arrived and self._exit_on_arrival:
            self.finish(EXIT_ARRIVED, "arrived")
        elif self.sim.time >= self.timeout_s - 1e-9:
            self.finish(EXIT_ARRIVED if mon.arrived else EXIT_FAILED,
                        "arrived (timeout reached)" if mon.arrived else "timeout")
        return self.exit_code is not None

    def summary(self) -> dict:
        """The monitor summary plus run facts (JSON-ready)."""
        out = self.sim.monitor.summary().to_dict()
        wall = time.monotonic() - self._wall_start
        out.update(
            wall_time_s=round(wall, 3),
            speed_x_real_time=round(self.sim.time / wall, 2) if wall > 0 else None,
            watchdog_trips={n: self.sim.watchdogs[n].trips for n in self.sim.drone_names},
            pacing_slips=self.pacer.slips,
            connect_wait_s=self._connect_wait_s)
        return out

    def finish(self, code: int, reason: str) -> None:
        """End the run: publish the last monitor state, report, complete ``done``."""
        if self.exit_code is not None:
            return
        self.exit_code = code
        try:
            self._timer.cancel()
            self._publish_monitor()
        except Exception:           # context already shut down (Ctrl-C): report anyway
            pass
        summary = self.summary()
        summary["result"] = reason
        s = summary
        fmt = (lambda v: "n/a" if v is None else f"{v:.3f}")
        self.summary_line = (
            f"sim_node: {reason} (exit {code}) at t={s['sim_time_s']:.2f} s: "
            f"arrived={s['arrived']} arrival_time={fmt(s['arrival_time_s'])} s "
            f"min_clearance={fmt(s['min_clearance_m'])} m "
            f"min_human_distance={fmt(s['min_human_distance_m'])} m "
            f"max_rod_error={fmt(s['max_rod_error_m'])} m rod_broke={s['rod_broke']} "
            f"max_rod_force={fmt(s['max_rod_force_n'])} N "
            f"crashed={s['crashed']} speed={s['speed_x_real_time']}x")
        path = self.get_parameter("summary_path").value
        if path:
            Path(path).write_text(json.dumps(summary, indent=2) + "\n")
        if not self.done.done():
            self.done.set_result(code)

    def destroy_node(self) -> None:
        """Close PyBullet, then destroy the ROS node."""
        self.sim.close()
        super().destroy_node()


def main(args=None) -> None:
    """Run the simulator until arrival, crash, timeout or Ctrl-C; exit with its code."""
    rclpy.init(args=args)
    code = EXIT_FAILED
    node = None
    try:
        node = SimNode()
        rclpy.spin_until_future_complete(node, node.done)
        code = node.exit_code if node.exit_code is not None else EXIT_FAILED
    except (KeyboardInterrupt, ExternalShutdownException):
        if node is not None:
            node.finish(EXIT_INTERRUPTED, "interrupted")
        code = EXIT_INTERRUPTED
    except ConfigError as err:
        print(f"sim_node: bad parameter: {err}", file=sys.stderr)
        code = EXIT_CONFIG
    except ScenarioError as err:
        print(f"sim_node: bad scenario: {err}", file=sys.stderr)
        code = EXIT_CONFIG
    finally:
        if node is not None:
            if node.summary_line:
                print(node.summary_line, flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)


if __name__ == "__main__":
    main()
