"""``sim_node``: the PyBullet world on ROS 2, standing in for a Crazyflie swarm.

Reads the world (drones, humans, rods, keep-out cylinders, arena boxes) from
the scenario file the planner plans with (``potgame_planner.scenario.load_scenario``),
then steps the simulation on a wall-clock timer and

- publishes ``/<cf>/pose`` and ``/<human>/pose`` (``geometry_msgs/PoseStamped``,
  frame ``world``, sensor-data QoS, stamped with sim time) at
  ``pose_rate_hz`` of sim time, ``/clock`` at ``clock_rate_hz`` (default 100 Hz
  of sim time: every subscriber, e.g. each node with ``use_sim_time``, wakes
  for each one; 0 = every control step), and
  ``/sim/monitor`` (``std_msgs/String`` JSON,
  :meth:`potgame_sim.monitor.SafetyMonitor.snapshot`:
  per rod in ``rods``, the rod load ``rod_force_n`` / ``max_rod_force_n``
  over all rods, ``min_drone_distance_m``, ``contacts``, ``left_arena`` /
  ``arena_exits``) at ``monitor_rate_hz``; the drone
  poses are the *measured* ones (with the ``disturbance.*`` pose noise; the
  onboard controllers use the true state);
- subscribes ``/<cf>/cmd_full_state`` (``trajectory_msgs/MultiDOFJointTrajectory``)
  and ``/<cf>/cmd_position`` (``geometry_msgs/PoseStamped``), reliable,
  depth 1; the newest valid setpoint of either wins; invalid ones (NaN/Inf,
  frame other than ``world``) are rejected with a throttled warning.  They
  are taken before every control step (not only when the executor gets to
  them, after the stepping tick): measured in the standing-person flight of
  ``test_campaign_ros_replay.py`` on the loaded 2-core machine (load 4-11,
  the simulator at 0.6-0.9x real time), a setpoint took effect 8-21 ms (p50;
  p95 40-55 ms) of sim time after its stamp and 20-65 % of them were
  replaced unseen; the drones then fell 0.16-0.25 m behind the in-process
  lockstep run of the same episode within 2.7 s (each plan starts from the
  lagging measured position).  Taken every step: p50 0, p95 4-8 ms, at most
  1 cm behind after 2.5 s.

- offers, per drone and for ``/all``, Crazyswarm2's high-level services
  ``/<cf>/takeoff``, ``land``, ``go_to``, ``notify_setpoints_stop``
  (:func:`potgame_shared.ros.highlevel.serve`; types by
  ``command_interface``: ``standard`` = ``rcl_interfaces/SetParameters``
  stand-ins, ``crazyswarm2`` = the real ``crazyflie_interfaces`` types, exit 2
  when that package is not importable).  A streamed setpoint preempts any
  high-level command, as on a Crazyflie.  Every call is recorded (sim time,
  steady wall time ``wall_t``, the drone's mode and stream silence, outcome)
  and listed in the summary's ``commands``.

Onboard behaviour (:mod:`potgame_sim.commander`, the firmware's): the newest
streamed setpoint is tracked; ``watchdog_stabilize_s`` (0.5 s of sim time)
after the last one the attitude is levelled with only the altitude kept (the
drone drifts), ``watchdog_shutdown_s`` (2 s) after it the motors stop and
the drone falls (a crash: the monitor's reason says the watchdog cut the
motors).  A streaming client must call ``notify_setpoints_stop`` (then the
high-level commander holds the position) before it goes silent.

Start: the drones spawn at their scenario start poses already hovering
(holding the start position until the first setpoint), or with
``start_on_ground`` resting on the floor below them, motors off, until
``takeoff`` or a streamed setpoint.  ``/sim/monitor`` reports each drone's
phase (``phases``: on_ground, taking_off, streaming, watchdog_level,
motors_off, hold, going, landing, landed, hold_start) and when it began
(``phase_since``); the summary has every phase with its start time
(``phase_log``).
With ``start_when_connected`` (default true) the simulation is held at t = 0
-- poses and ``/clock`` are published at t = 0 (at ``pose_rate_hz`` of wall
time) so the planner sees the world, but physics is not stepped and the
humans do not start walking -- until every drone's setpoint topic
(``/<cf>/cmd_full_state`` or ``/<cf>/cmd_position``) has at least one
publisher.  DDS discovery between two freshly started processes can take a
few seconds (2.6-2.9 s seen on a loaded machine); without the hold the sim
clock would run and the humans walk while the planner is not yet connected.
With ``start_subscribers`` N > 0 it also holds until every pose topic and
``/clock`` has N matched subscriptions: an orchestrator that starts the
observers first (the demo runner: planner + recorder) then starts the clock
only when all of them are connected (a reader matched later can block a
writer for a while; docs/scaling.md).  With ``start_service_clients`` M > 0
it holds until every drone's high-level services have M clients (the demo
runner: planner + guardian), so that their hand-over path is connected
before anything moves (a client matched in flight stalled the guardian's
setpoint delivery, :class:`~potgame_sim.node_config.SimNodeConfig`).  If the
publishers (or subscribers, or clients) are not all there within
``connect_timeout_s`` of wall time, the node exits 1.
One line is logged when the run starts.

Parameters: one per field of :class:`potgame_sim.node_config.SimNodeConfig`
(the one source of their defaults and descriptions; ``config/sim.yaml`` lists
them), plus ``humans.<name>.speed_mps`` per human of the scenario.  A
parameter the node does not declare (a typo) is refused.  ``human_paths_file``
gives people of the scenario a scripted, time-stamped walk (knots ``[t, x,
y]``, e.g. a campaign episode's; :func:`potgame_sim.node_config.load_human_paths`):
a name that is not a person of the scenario or a bad knot exits 2 with one
line naming it.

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
behind, its setpoints arrive late or not at all (the watchdog then levels
and finally drops the drones), so run the closed-loop demo at 1.0. ``rtf = 0`` is for tests and
open-loop runs.

End: exit code 0 when all drones are within ``goal_tolerance_m`` of their
goals for ``arrival_dwell_s`` (with ``exit_when_landed``: when they have
arrived and then all landed); 1 on crash, when ``timeout_s`` of sim time
pass without arrival, or when no setpoint publisher showed up within
``connect_timeout_s``; 2 on a bad scenario or parameter; 130 on Ctrl-C (SIGINT;
a second SIGINT during shutdown, as ``ros2 launch`` sends, is ignored).
:func:`main` returns the code (the ``sim_node`` console script exits with it).
A one-line summary is
printed and, if ``summary_path`` is set, written as JSON: ``{arrived,
arrival_time_s, min_clearance_m, min_human_distance_m, min_drone_distance_m,
drone_distances_m, contacts, left_arena, arena_exits, rods, max_rod_error_m,
rod_broke, max_rod_force_n, crashed, crash_reason, sim_time_s, connect_wait_s,
phases, phase_log, commands, watchdog_trips, watchdog_shutdowns, ...}``
(:class:`potgame_sim.monitor.MonitorSummary`: per rod in ``rods``, the
single-rod keys are the aggregate over the rods).
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy, qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory

from potgame_planner.scenario import ScenarioError, load_scenario
from potgame_shared import fields as F
from potgame_shared.ros import highlevel as hl
from potgame_shared.ros.interrupt import InterruptOnce
from potgame_shared.ros.parameters import unknown_parameter_error
from potgame_shared.ros.share import default_scenario_path
from potgame_shared.ros.stamps import time_msg

from ..config import MAX_HUMAN_SPEED, ConfigError, MonitorConfig, RatesConfig, RodConfig
from ..node_config import SimNodeConfig, load_human_paths
from ..pacing import Pacer
from ..scenario_adapter import world_config_from_scenario
from ..simulation import Simulation
from .conversions import pose_msg, setpoint_from_full_state, setpoint_from_pose

EXIT_ARRIVED, EXIT_FAILED, EXIT_CONFIG, EXIT_INTERRUPTED = 0, 1, 2, 130

def _next_due(due: float, period: float, t: float) -> float:
    """The first ``due + k * period`` (k >= 1) after ``t``; ``t`` itself for period 0."""
    if period <= 0.0:
        return t
    return due + period * max(1, math.floor((t - due) / period) + 1)


_TICK_S = 0.005            # wall period of the stepping timer when paced
_CATCH_UP_S = 0.05         # paced: a late tick may catch up this much wall time
_FAST_CHUNK_S = 0.05       # sim time per tick with real_time_factor = 0
_SETPOINT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                           history=HistoryPolicy.KEEP_LAST, depth=1)


class SimNode(Node):
    """The simulator node (see the module docstring).

    Attributes
    ----------
    done : rclpy.task.Future
        Completed with the exit code when the run ends.
    """

    def __init__(self, **kwargs) -> None:
        super().__init__("sim_node", **kwargs)
        for name, (default, text) in SimNodeConfig.parameters().items():
            self._declare(name, default, text)
        self.config = cfg = SimNodeConfig.from_parameters(
            lambda name: self.get_parameter(name).value)
        self.done = Future()
        self.exit_code: int | None = None
        self.summary_line = ""
        scenario_path = cfg.scenario or str(default_scenario_path())
        spec = load_scenario(scenario_path)
        for person in spec.people:
            self._declare(f"humans.{person.name}.speed_mps", cfg.human_speed_mps,
                          f"walking speed of {person.name} (m/s)")
        unknown = unknown_parameter_error(self)    # before any world is built
        if unknown:
            raise ConfigError(*unknown)
        self.sim = Simulation(self._world_config(spec),
                              stabilize_timeout_s=cfg.watchdog_stabilize_s,
                              shutdown_timeout_s=cfg.watchdog_shutdown_s)
        self.commands: list = []        # the sim's records plus the wall time of each call
        self.timeout_s = cfg.timeout_s
        rtf = cfg.real_time_factor
        self.get_logger().info(
            f"scenario {spec.name!r} ({scenario_path}): drones {self.sim.drone_names}, "
            f"humans {self.sim.human_names}, rods "
            f"{[r.name for r in self.sim.rods.values()] or 'none'}; "
            f"real_time_factor {rtf}, timeout {self.timeout_s} s")
        dist = self.sim.config.disturbance
        if dist.forces_enabled or dist.noise_enabled:
            self.get_logger().info(f"disturbances on: {dist}")

        self._pose_period = 1.0 / cfg.pose_rate_hz
        self._monitor_period = 1.0 / cfg.monitor_rate_hz
        # 0: every control step; else at most one per control step
        self._clock_period = 1.0 / cfg.clock_rate_hz if cfg.clock_rate_hz > 0 else 0.0
        self._next_clock = 0.0
        self._next_pose = 0.0
        self._next_monitor = 0.0
        self._exit_on_arrival = cfg.exit_on_arrival and not cfg.exit_when_landed
        self._exit_when_landed = cfg.exit_when_landed
        self._start_when_connected = cfg.start_when_connected
        self._connect_timeout_s = cfg.connect_timeout_s
        self._start_subscribers = cfg.start_subscribers
        self._start_service_clients = cfg.start_service_clients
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
            subscribers = (f" and every pose topic and /clock has {self._start_subscribers} "
                           f"matched subscriptions" if self._start_subscribers else "")
            if self._start_service_clients:
                subscribers += (f" and every drone's high-level services have "
                                f"{self._start_service_clients} clients")
            self.get_logger().info(
                f"holding sim time at 0 until every drone's setpoint topic "
                f"(/<cf>/cmd_full_state or /<cf>/cmd_position) has a publisher"
                f"{subscribers} (connect_timeout_s {self._connect_timeout_s:g} s wall)")
            self._timer = self.create_timer(self._pose_period, self._wait_tick,
                                            clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            self._start_run("start_when_connected is false: not waiting for setpoint "
                            "publishers")

    # ---------------------------------------------------------------- setup
    def _declare(self, name: str, default, text: str) -> None:
        # any type is accepted here and checked by SimNodeConfig / the world config, so a
        # wrong type gives the one-line error naming the parameter, not rclpy's traceback
        value = list(default) if isinstance(default, tuple) else default
        self.declare_parameter(name, value, ParameterDescriptor(
            description=text, read_only=True, dynamic_typing=True))

    def _world_config(self, spec):
        """The world of the scenario with this node's parameters (validated)."""
        cfg = self.config
        speeds = {p.name: F.number(f"humans.{p.name}.speed_mps",
                                   self.get_parameter(f"humans.{p.name}.speed_mps").value,
                                   above=0, maximum=MAX_HUMAN_SPEED, error=ConfigError)
                  for p in spec.people}
        world = world_config_from_scenario(
            spec, human_speed_mps=speeds, rod=RodConfig(mass=cfg.rod_mass_kg),
            rates=RatesConfig(cfg.physics_rate_hz, cfg.control_rate_hz),
            monitor=MonitorConfig(goal_tolerance_m=cfg.goal_tolerance_m,
                                  arrival_dwell_s=cfg.arrival_dwell_s),
            gui=cfg.gui, disturbance=cfg.disturbance)
        world.start_on_ground = cfg.start_on_ground
        timed = (load_human_paths(cfg.human_paths_file, [p.name for p in spec.people])
                 if cfg.human_paths_file else {})
        for h in world.humans:
            h.start_delay_s = cfg.human_start_delay_s
            h.timed_path = timed.get(h.name)
        return world.validate()

    def _make_interfaces(self) -> None:
        self._pose_pubs = {}
        for name in self.sim.drone_names + self.sim.human_names:
            self._pose_pubs[name] = self.create_publisher(PoseStamped, f"/{name}/pose",
                                                          qos_profile_sensor_data)
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", 10)
        self._monitor_pub = self.create_publisher(String, "/sim/monitor", 10)
        self._subs = []
        self._setpoint_subs = []       # (subscription, drone, converter): taken every step
        # one logger per drone: the warning throttle is kept per logger object
        self._drone_loggers = {n: self.get_logger().get_child(n) for n in self.sim.drone_names}
        for name in self.sim.drone_names:
            for msg_type, topic, convert in (
                    (MultiDOFJointTrajectory, "cmd_full_state", setpoint_from_full_state),
                    (PoseStamped, "cmd_position", setpoint_from_pose)):
                sub = self.create_subscription(
                    msg_type, f"/{name}/{topic}",
                    lambda msg, n=name, c=convert: self._on_setpoint(n, msg, c), _SETPOINT_QOS)
                self._subs.append(sub)
                self._setpoint_subs.append((sub, name, convert))
        self._services = []
        for name in self.sim.drone_names + [hl.ALL]:
            for kind in hl.SERVICES:
                try:
                    self._services.append(hl.serve(self, name, kind,
                                                   self.config.command_interface,
                                                   self._on_high_level))
                except ImportError as err:
                    raise ConfigError("command_interface", f"crazyswarm2 needs "
                                      f"crazyflie_interfaces (source your Crazyswarm2 "
                                      f"workspace): {err}") from None

    def _on_high_level(self, drone: str, req: hl.HighLevelRequest) -> tuple:
        """A high-level service call for ``drone`` (or every drone for ``all``)."""
        if self.exit_code is not None:
            return False, "the run has ended"
        names = self.sim.drone_names if drone == hl.ALL else [drone]
        results = []
        for name in names:
            if req.kind == "takeoff":
                ok, why = self.sim.takeoff(name, req.height, req.duration_s)
            elif req.kind == "land":
                ok, why = self.sim.land(name, req.height, req.duration_s)
            elif req.kind == "go_to":
                ok, why = self.sim.go_to(name, req.goal, req.yaw, req.duration_s,
                                         req.relative)
            else:
                ok, why = self.sim.notify_setpoints_stop(name, req.remain_valid_ms)
            record = dict(self.sim.commands[-1], wall_t=round(time.monotonic(), 4),
                          service=hl.service_name(drone, req.kind))
            self.commands.append(record)
            line = f"{record['service']} -> {name}: {why} (was {record['mode']})"
            if ok:          # rclpy: one severity per call site
                self.get_logger().info(line)
            else:
                self.get_logger().warning(f"refused: {line}")
            results.append((ok, f"{name}: {why}"))
        return all(ok for ok, _ in results), "; ".join(why for _, why in results)

    # ------------------------------------------------------------- callbacks
    def _on_setpoint(self, name: str, msg, convert) -> None:
        if self.exit_code is not None:
            return
        setpoint, error = convert(msg)
        if setpoint is None or not self.sim.set_setpoint(name, setpoint):
            self._drone_loggers[name].warning(
                f"{name}: rejected setpoint ({error or 'invalid'}); keeping the previous one",
                throttle_duration_sec=1.0)

    def _take_setpoints(self) -> None:
        """Apply the setpoints that arrived meanwhile, before the next control step.

        The executor runs the stepping timer before it looks at the
        subscriptions, so without this a setpoint that arrived while the
        process waited for the CPU would take effect only after the whole
        catch-up burst of that tick (up to ``_CATCH_UP_S``), and a newer one
        arriving meanwhile would replace it unseen (depth 1).  Taken here,
        each control step flies the newest setpoint there is, as a
        Crazyflie's would.
        """
        for sub, name, convert in self._setpoint_subs:
            with sub.handle:                  # what the executor does (rclpy 7)
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is not None:
                self._on_setpoint(name, taken[0], convert)

    def _missing_setpoint_publishers(self) -> list:
        """Drones whose ``cmd_full_state`` and ``cmd_position`` both have no publisher."""
        return [n for n in self.sim.drone_names
                if self.count_publishers(f"/{n}/cmd_full_state") == 0
                and self.count_publishers(f"/{n}/cmd_position") == 0]

    def _unobserved_topics(self) -> list:
        """Pose topics and ``/clock`` with fewer than ``start_subscribers`` matched readers."""
        if not self._start_subscribers:
            return []
        pubs = [(f"/{n}/pose", p) for n, p in self._pose_pubs.items()]
        pubs.append(("/clock", self._clock_pub))
        return [t for t, p in pubs if p.get_subscription_count() < self._start_subscribers]

    def _unserved_services(self) -> list:
        """High-level services of the drones with fewer than ``start_service_clients``
        clients."""
        if not self._start_service_clients:
            return []
        names = [hl.service_name(n, k) for n in self.sim.drone_names for k in hl.SERVICES]
        return [s for s in names if self.count_clients(s) < self._start_service_clients]

    def _wait_tick(self) -> None:
        """``start_when_connected``: hold t = 0 until every drone has a setpoint publisher
        (and, with ``start_subscribers``, every pose topic and ``/clock`` its readers;
        with ``start_service_clients``, every drone's high-level service its clients)."""
        if self.exit_code is not None:
            return
        waited = time.monotonic() - self._wall_start
        missing = self._missing_setpoint_publishers()
        unobserved = self._unobserved_topics()
        unserved = [] if missing or unobserved else self._unserved_services()
        if not missing and not unobserved and not unserved:
            self._connect_wait_s = round(waited, 3)
            self._timer.cancel()
            self.destroy_timer(self._timer)
            self._start_run(f"every drone's setpoint topic has a publisher"
                            f"{' and every pose topic its subscribers' if self._start_subscribers else ''}"
                            f"{' and every high-level service its clients' if self._start_service_clients else ''}"
                            f" after {waited:.2f} s wall")
            return
        if waited >= self._connect_timeout_s:
            if missing:
                reason = (f"no setpoint publisher for {', '.join(missing)} within "
                          f"connect_timeout_s {self._connect_timeout_s:g} s")
                detail = (": nobody publishes " + ", ".join(
                    f"/{n}/cmd_full_state or /{n}/cmd_position" for n in missing))
            elif unobserved:
                reason = (f"fewer than start_subscribers {self._start_subscribers} matched "
                          f"subscriptions on {', '.join(unobserved)} within connect_timeout_s "
                          f"{self._connect_timeout_s:g} s")
                detail = ""
            else:
                reason = (f"fewer than start_service_clients {self._start_service_clients} "
                          f"clients of {', '.join(unserved)} within connect_timeout_s "
                          f"{self._connect_timeout_s:g} s")
                detail = ""
            self.get_logger().error(
                f"{reason}{detail} (is planner_node running on ROS_DOMAIN_ID "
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
            self._take_setpoints()
            self.sim.step()
            t = self.sim.time
            pose_due = t >= self._next_pose - 1e-9
            # with the poses always: no pose is stamped later than the last /clock
            if pose_due or t >= self._next_clock - 1e-9:
                self._publish_clock()
                self._next_clock = _next_due(self._next_clock, self._clock_period, t)
            if pose_due:
                self._publish_poses()
                self._next_pose = _next_due(self._next_pose, self._pose_period, t)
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
        elif self._exit_when_landed and mon.all_landed_after_arrival():
            self.finish(EXIT_ARRIVED, "arrived and landed")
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
            watchdog_trips={n: c.watchdog_levels for n, c in self.sim.commanders.items()},
            watchdog_shutdowns={n: c.watchdog_shutdowns
                                for n, c in self.sim.commanders.items()},
            commands=list(self.commands),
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
            f"min_drone_distance={fmt(s['min_drone_distance_m'])} m "
            f"contacts={len(s['contacts'])} left_arena={s['left_arena']} "
            f"crashed={s['crashed']} speed={s['speed_x_real_time']}x")
        if self.config.summary_path:
            Path(self.config.summary_path).write_text(json.dumps(summary, indent=2) + "\n")
        if not self.done.done():
            self.done.set_result(code)

    def destroy_node(self) -> None:
        """Close PyBullet, then destroy the ROS node."""
        self.sim.close()
        super().destroy_node()


def main(args=None) -> int:
    """Run the simulator until arrival, crash, timeout or Ctrl-C.

    Returns
    -------
    int
        The exit code (see the module docstring): 0 arrived, 1 failed, 2 bad
        scenario or parameter, 130 interrupted.
    """
    interrupt = InterruptOnce().install()
    # rclpy keeps SIGTERM (shutdown -> the spin returns); SIGINT is InterruptOnce's
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.SIGTERM)
    code = EXIT_FAILED
    node = None
    try:
        try:
            node = SimNode()
            rclpy.spin_until_future_complete(node, node.done)
            code = node.exit_code if node.exit_code is not None else EXIT_FAILED
        finally:
            interrupt.disarm()          # from here on SIGINT cannot break the clean-up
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
    return code


if __name__ == "__main__":
    sys.exit(main())
