"""``planner_node``: the receding-horizon potential-game planner on ROS 2.

A thin layer over :class:`potgame_planner.receding.RecedingPlanner` (all
maths, fallbacks and bookkeeping are in the library).

Parameters
----------
One ROS parameter per field of :class:`potgame_planner.receding.PlannerConfig`
(same names, defaults and descriptions; ``config/planner.yaml`` lists them),
plus the standard ``use_sim_time`` (set it when the simulator publishes
``/clock``: the planning and streaming timers and all stamps then follow sim
time).  Invalid values stop the node with a one-line error naming the
parameter (exit status 2).  SIGINT (once, or again while it shuts down)
stops it cleanly with exit status 130, SIGTERM with 0 -- both after the
hand-over below.

Lifecycle (``/planner/status`` ``lifecycle``; Crazyswarm2's high-level
services ``/<cf>/takeoff``, ``land``, ``notify_setpoints_stop`` through
:mod:`potgame_shared.ros.highlevel`, types by ``command_interface``)
------------------------------------------------------------------------
``waiting``
    Until every drone's pose has arrived.  If one is below
    ``takeoff_below_m``, the drones are on the floor: each is sent
    ``takeoff`` to its scenario start height (``takeoff_duration_s``) ->
    ``taking_off``; otherwise (they hover already) -> ``flying`` at once.
``taking_off``
    No planning, no streaming (a streamed setpoint would preempt the
    take-off) until every drone is within ``takeoff_tolerance_m`` of its start
    position, ``takeoff_duration_s`` after the command -> ``flying``.
``flying``
    Plan every ``period_s`` and stream (today's behaviour).  Arrival (every
    drone within ``arrival_tolerance_m`` of its goal for
    ``arrival_dwell_s``): ``on_arrival: hold`` -> ``arrived`` (planning and
    streaming go on: the goal is held by the planner, which still keeps the
    drones out of the people's way); ``on_arrival: land`` -> ``landing``.
``landing`` -> ``landed``
    Streaming stops, then ``notify_setpoints_stop`` and, once it answered,
    ``land`` (``land_duration_s``) per drone; ``landed`` when the descent
    time has passed and every drone is below ``takeoff_below_m`` (or, with
    it 0, after the descent time).  The node then idles until stopped.
``stopping``
    SIGINT, SIGTERM, or an internal error escaping the executor: streaming
    stops first (nothing is published any more), then every drone that was
    streamed gets ``notify_setpoints_stop`` (``remain_valid_millisecs`` 0:
    the high-level commander holds it where it is, before the firmware's
    0.5 s watchdog levels it), and with ``on_shutdown: land`` a ``land``;
    the node waits up to 2 s for the answers, then exits.  Never does it
    just stop streaming (a Crazyflie drops after 2 s).  A ``kill -9``
    cannot be handled here: that is ``guardian_node``'s job.

People's poses on hardware
--------------------------
Crazyswarm2 republishes each Crazyflie's ``/<cf>/pose``; people (rigid
bodies of the motion-capture system, e.g. a helmet) only appear in
``motion_capture_tracking``'s one ``/poses`` topic
(``motion_capture_tracking_interfaces/NamedPoseArray``: name + pose per
body).  Give each person's topic with ``human_pose_topics``
(``["h1=/mocap/h1/pose"]``; default ``/<person>/pose``) and relay: a small
node subscribing ``/poses`` that, for every body whose ``name`` is a person,
publishes a ``geometry_msgs/PoseStamped`` (``header.stamp`` = the array's
stamp, ``header.frame_id = "world"``, ``pose`` = the body's pose) on that
person's topic with sensor-data QoS.  The checks below apply to the relayed
messages as to any pose.

Topics (Crazyswarm2 naming, frame ``world``)
--------------------------------------------
Subscribed:

- ``/<cf>/pose``, ``/<human>/pose`` or the person's ``human_pose_topics``
  entry (``geometry_msgs/PoseStamped``, sensor-data QoS).  A message is rejected (counted per body and reported in
  the status with its reason) unless ``header.frame_id == "world"``, every
  number is finite and the quaternion has norm 1 +- 0.05.  A body whose
  latest message was rejected counts as an invalid input until a valid one
  arrives: the planner falls back at once instead of planning on the
  previous value.  Header stamps are the measurement times (0 = use the
  reception time).
- ``/<cf>/goal`` (``geometry_msgs/PoseStamped``, reliable, depth 1): a new
  goal position and yaw for that drone (same validation).

Published:

- ``/<cf>/cmd_full_state`` (reliable, depth 1) or, with ``command:
  position``, ``/<cf>/cmd_position``.  Message types by ``command_interface``
  (:mod:`potgame_planner.ros.crazyswarm`): ``standard`` (default, this
  project's simulator) = ``trajectory_msgs/MultiDOFJointTrajectory`` (one
  point: ``transforms[0]`` position + yaw quaternion,
  ``velocities[0].linear``, ``accelerations[0].linear``; ``joint_names =
  [cf]``) or ``geometry_msgs/PoseStamped`` (position + yaw quaternion);
  ``crazyswarm2`` (the Crazyswarm2 server; needs ``crazyflie_interfaces``
  from a sourced Crazyswarm2 workspace, else the node exits with status 2)
  = ``crazyflie_interfaces/FullState`` or ``crazyflie_interfaces/Position``
  (yaw in DEGREES, as the firmware reads it).  Setpoints stream at
  ``setpoint_rate_hz`` (default 20 Hz, >= 10 Hz as Crazyflies require),
  also while a solve runs and in every fallback mode; nothing is sent before
  the first drone poses arrive (mode ``idle``).
- ``/<cf>/plan`` (``nav_msgs/Path``): the drone's part of the active plan,
  each pose stamped with its plan time.
- ``/planner/markers`` (``visualization_msgs/MarkerArray``): every drone
  (with its name) and every rod (each ``fixed_distance`` drone pair of the
  scenario), keep-out cylinders (physical and with margin), planned and
  predicted paths.
- ``/planner/status`` (``std_msgs/String``, JSON), once per planning cycle:
  ``lifecycle`` (the phase above) and ``lifecycle_since`` (node clock, s),
  ``lifecycle_calls`` (the high-level calls made, with their outcome),
  ``mode`` (idle/plan/tail/hover) and ``reason``, ``solver_status``,
  ``solve_time_s``, ``cycle_time_s``, ``iterations``, ``certificate`` (the
  latest plan certificate that came back: ``plan_stamp``, ``certified``,
  ``nash_gap``, ``latency_s``, ``reason``) with the counters
  ``plans_adopted``, ``plans_certified``, ``plans_not_certified``,
  ``certification_skipped``, ``certification_pending``, ``cycles``, ``deadline_misses``, ``fallbacks``, ``stale``,
  ``invalid``, ``rejected`` (per body), solve-time statistics, ...

DDS transport (measured)
------------------------
:func:`main` makes this process use Fast DDS's UDPv4 transport only
(``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` unless the variable is set).  With the
default shared-memory transport a planner killed with ``kill -9`` leaves its
shared-memory ports behind, and every other participant then stalls on
sending to them (Fast DDS's port health check, ~1 s per send): measured on
the 2-core test machine, the simulator and ``guardian_node`` both froze for
~3 s after the kill, and the guardian's hand-over reached the simulator
3.0 s after it (0.3 s with this setting) -- on hardware the Crazyswarm2
server would freeze the same way while the firmware's 2 s cut runs.  A
process without shared-memory ports cannot do that to the others.

Threads, executor and the solver process (measured, not assumed)
----------------------------------------------------------------
Two measurements decided the design:

1. CasADi 3.8's Python binding releases the GIL while IPOPT runs (a Python
   thread sleeping 1 ms at a time keeps ticking at ~890 Hz during an 11 s
   solve, max gap 9 ms) but re-acquires it many times per solve (interrupt
   checks, printing).  On this scenario's OCP: 2.7 ms per IPOPT iteration
   alone, 7-24 ms per iteration while another thread of the same process
   runs Python (as an executor receiving ~400 poses/s and a 240 Hz
   ``/clock`` does), 3.9 ms when the busy work is in another process
   (``test/potgame_planner/test_receding_gil.py`` repeats both measurements
   on a 200-step version of the OCP and attaches them to the test report:
   12.8 vs 32.5 ms per iteration on the development machine).  So the OCP
   is built and solved in a
   worker process (:mod:`potgame_planner.receding.worker`,
   ``solver_process: true``); the planning thread sends the request and
   waits on a pipe, holding no GIL.
2. rclpy 7.1's ``MultiThreadedExecutor`` (three mutually exclusive callback
   groups, a planning timer blocked in a solve) used 64-78 % of a core for
   400 poses/s and streamed setpoints at only 14.4 Hz with gaps up to
   0.9 s (cf. ros2/rclpy#1223); a ``SingleThreadedExecutor`` with the same
   traffic used 15 %.

Hence: ROS callbacks (goal subscriptions, the setpoint timer at
``setpoint_rate_hz``, the ``/clock`` subscription of ``use_sim_time``) run
in one ``SingleThreadedExecutor``; none of them blocks.

Poses: not executor callbacks.  Their subscriptions (sensor-data QoS,
depth 5) are on a second node of the same context that no executor spins
(``<name>_poses``, no parameter services); the planning thread takes every
queued message of each at the start of a cycle, in order, and keeps the
newest valid one as before (a rejected one is counted as it is taken; a
pose without stamp gets the time it was taken).  Measured in a
``swarm_eight`` flight (12 bodies at 100 Hz: 1200 poses/s): the executor
spent about 280 us of Python per message, a third of a core, competing for
the GIL with the planning thread (docs/scaling.md, "Swarms in real time").  Planning runs in a
dedicated thread paced by the node's clock (ROS time, i.e. ``/clock`` with
``use_sim_time``): one cycle every ``period_s``; a cycle that overruns is
followed immediately by the next one (missed periods are skipped, not
queued).  The latest poses are shared under a lock; the planner guards its
active plan.  Pose reception and setpoint streaming therefore never wait
for a solve.

Cycle time: the poses' measurement time (measured, not assumed)
---------------------------------------------------------------
A cycle plans at the newest stamp of its drone poses (:func:`cycle_time`),
not at the clock's ``now``: a plan is time-indexed from the states it starts
at, so a plan from poses measured ``a`` seconds ago but stamped ``now``
starts ``v a`` behind each drone; the drone is pulled back onto it, and the
next plan starts from there again.  Measured in the standing-person flight
of ``test_campaign_ros_replay.py`` (2 cores, load 4-5): pose age at the
cycle's start 8 ms median, 46 ms max; the drones fell behind the lockstep
run of the same episode (whose poses are the cycle's own) by 0.19-0.46 m
within 2.7 s, which put them in the person's predicted path: from there
every solve failed (re-solved offline without any time cap: IPOPT
infeasible or at its iteration limit), and 1 of 3 flights collided.
Planning at the poses' time: 0.04 m behind after 3 s, every cycle solved.
When a body's pose is missing or older than ``pose_timeout_s`` (or a drone
stamp lies ahead of the clock) the cycle runs at ``now``, so the planner's
stale-input fallback sees the real ages.  The plan's part between its
stamp and the moment it is adopted is skipped like any late plan's.

Deadlines
---------
A cycle taking longer than ``period_s`` (wall time) is a deadline miss,
counted in the status.  A late successful plan is still adopted (it is
newer than the active one, and plans are time-indexed from their
measurements, so the elapsed part is skipped); one later than the whole
horizon is discarded.  ``solve_delay_s`` is a TEST HOOK that sleeps inside
every solve to exercise this.
"""
from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
import traceback
from dataclasses import MISSING, fields

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.clock import JumpThreshold
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from potgame_shared.ros import highlevel as hl
from potgame_shared.ros.interrupt import InterruptOnce
from potgame_shared.ros.parameters import unknown_parameter_error
from potgame_shared.ros.share import default_scenario_path

from ..potential import NotAPotentialGameError
from ..receding import PlannerConfig, PlannerConfigError, RecedingPlanner
from ..receding.config import pose_topic_overrides
from ..scenario import ScenarioError, load_scenario
from .conversions import path_msg, pose_from_msg
from .crazyswarm import command_stream
from .markers import planner_markers
from ..receding.worker import WorkerSolver

EXIT_OK, EXIT_CONFIG, EXIT_INTERRUPTED = 0, 2, 130
_RELIABLE_1 = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST, depth=1)
_RELIABLE_10 = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                          history=HistoryPolicy.KEEP_LAST, depth=10)


_HANDOVER_WAIT_S = 2.0      # shutdown: longest wait for the hand-over's answers (wall s)
_SIGNAL_POLL_S = 0.1        # longest executor wait: signals are handled this promptly
_STREAMING = ("flying", "arrived")


class _Terminated(KeyboardInterrupt):
    """SIGTERM during start-up: stop like Ctrl-C, exit 0."""


class _Sigterm:
    """SIGTERM handler: raises during start-up, only sets :attr:`seen` while spinning.

    While the executor spins, an exception raised inside rclpy (e.g. while it
    builds a Task) would leave half-made objects whose finaliser prints a
    traceback; the spin loop polls :attr:`seen` between bounded waits instead.
    """

    def __init__(self):
        self.seen = False
        self.deferred = False

    def __call__(self, signum, frame):
        self.seen = True
        if not self.deferred:
            signal.signal(signal.SIGTERM, signal.SIG_IGN)   # once; clean-up must not break
            raise _Terminated


def _field_default(f):
    return f.default if f.default is not MISSING else f.default_factory()


def cycle_time(now: float, drones, humans, drone_names, human_names,
               pose_timeout_s: float) -> float:
    """The time a planning cycle plans at (s, node clock; module docstring).

    Parameters
    ----------
    now : float
        The node clock at the cycle's start (s).
    drones, humans : mapping name -> PoseSample
        The cycle's latest poses (stamps in s, node clock).
    drone_names, human_names : sequence of str
        The planned bodies.
    pose_timeout_s : float
        Oldest pose age (s) the planner accepts.

    Returns
    -------
    float
        The newest drone pose stamp when every planned body has a pose no
        older than ``pose_timeout_s`` and no drone stamp is ahead of
        ``now``; else ``now`` (the planner then judges the ages itself).
    """
    try:
        stamps = [drones[n].stamp for n in drone_names]
        people = [humans[n].stamp for n in human_names]
    except KeyError:
        return now
    if not stamps:
        return now
    newest = max(stamps)
    if newest > now or min(stamps + people) < now - pose_timeout_s:
        return now
    return newest


def _pose_topics(cfg: PlannerConfig, spec) -> dict:
    """``{body: pose topic}`` of the drones and the planned people.

    Raises
    ------
    PlannerConfigError
        ``human_pose_topics`` names a body that is not a planned person, or
        two bodies end up on one topic.
    """
    overrides = pose_topic_overrides("human_pose_topics", cfg.human_pose_topics)
    drones = cfg.drones or [a.name for a in spec.drones]
    people = cfg.humans or [a.name for a in spec.people]
    unknown = sorted(set(overrides) - set(people))
    if unknown:
        raise PlannerConfigError("human_pose_topics", f"unknown person(s) "
                                 f"{', '.join(unknown)} (people: {', '.join(people)})")
    topics = {n: f"/{n}/pose" for n in drones}
    topics.update({n: overrides.get(n, f"/{n}/pose") for n in people})
    seen = {}
    for body, topic in topics.items():
        if topic in seen:
            raise PlannerConfigError("human_pose_topics", f"{seen[topic]} and {body} both "
                                     f"on {topic}")
        seen[topic] = body
    return topics


class PlannerNode(Node):
    """The planner node (see the module docstring).

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context``,
        ``parameter_overrides``, ...).

    Raises
    ------
    PlannerConfigError, ScenarioError, NotAPotentialGameError
        Bad parameters or scenario (the message names the field).
    """

    def __init__(self, **kwargs):
        super().__init__("planner_node", **kwargs)
        self.config = self._read_config()
        unknown = unknown_parameter_error(self)
        if unknown:
            raise PlannerConfigError(*unknown)
        # Before the OCP is built: a missing crazyflie_interfaces fails at once.
        self._command = command_stream(self.config.command, self.config.command_interface)
        scenario = self.config.scenario or str(default_scenario_path())
        spec = load_scenario(scenario)
        cfg = self.config
        self._topics = _pose_topics(cfg, spec)      # before the (slow) OCP build
        factory = None
        if cfg.solver_process:
            # certification runs after the outcome is sent: it never lengthens a solve
            timeout = 1.0 + 2.0 * (cfg.max_solve_time_s or 1.0) + cfg.solve_delay_s
            if cfg.decompose:
                # a new group of agents is built inside its first solve (seconds):
                # a worker killed for that would lose every component OCP built
                timeout += COMPONENT_BUILD_ALLOWANCE_S
            factory = lambda: WorkerSolver(spec, cfg, timeout_s=timeout)  # noqa: E731
        try:
            self.planner = RecedingPlanner(spec, cfg, solver_factory=factory)
            self._start(spec, scenario)
        except BaseException:        # also Ctrl-C while the worker builds the OCP
            self.destroy_node()      # stops any solver worker; main() never got the node
            raise

    def _start(self, spec, scenario: str) -> None:
        """Subscriptions, publishers, timers and the planning thread."""
        cfg = self.config
        p = self.planner
        self._lock = threading.Lock()
        self._drone_poses, self._human_poses = {}, {}
        self._latest_rejected = {}
        self.rejected = {n: 0 for n in p.drones + p.humans}
        self._rejected_reason = {}
        self.goals_rejected = 0
        self.setpoints_sent = 0
        self.internal_errors = 0
        # lifecycle (module docstring); phase changes under _lock
        agents = {a.name: a for a in spec.agents}
        self._start_pos = {n: np.asarray(agents[n].x0[:3], float) for n in p.drones}
        self.lifecycle = "waiting"
        self._lifecycle_since = self._now()
        self._phase_t0 = None            # node time of the take-off / land command
        self._within_since = None        # arrival dwell
        self._streamed = set()           # drones that got a setpoint
        self.lifecycle_calls = []
        self._pending_calls = 0

        self._subs = []
        # Poses are taken by the planning thread when a cycle starts
        # (_take_poses), not by executor callbacks: their subscriptions live on
        # a second node that no executor spins (module docstring, "Poses").
        self._pose_node = rclpy.create_node(
            f"{self.get_name()}_poses", context=self.context,
            start_parameter_services=False, enable_rosout=False)
        self._pose_subs = [(name, self._pose_node.create_subscription(
            PoseStamped, self._topics[name], lambda _m: None, qos_profile_sensor_data))
            for name in p.drones + p.humans]
        for name in p.drones:
            self._subs.append(self.create_subscription(
                PoseStamped, f"/{name}/goal", lambda m, n=name: self._on_goal(n, m),
                _RELIABLE_1))
        cmd = self._command
        self._cmd_pubs = {n: self.create_publisher(cmd.msg_type, f"/{n}/{cmd.topic}",
                                                   _RELIABLE_1) for n in p.drones}
        self._plan_pubs = {n: self.create_publisher(Path, f"/{n}/plan", _RELIABLE_1)
                           for n in p.drones}
        self._marker_pub = self.create_publisher(MarkerArray, "/planner/markers", _RELIABLE_1)
        self._status_pub = self.create_publisher(String, "/planner/status", _RELIABLE_10)
        self._status_lock, self._status_time = threading.Lock(), float("-inf")
        # the high-level commander's services (take-off, hand-over, landing)
        self._hl = {n: hl.HighLevelClient(self, n, cfg.command_interface) for n in p.drones}
        self._stream_timer = self.create_timer(1.0 / self.config.setpoint_rate_hz,
                                               self._on_stream_timer)
        # Planning thread, paced by this node's clock (sim time with use_sim_time).
        self._running = True
        self._due = threading.Event()
        self._due_ns = 0
        self._jump_handle = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=Duration(nanoseconds=1), min_backward=None,
                          on_clock_change=True), post_callback=self._on_clock_jump)
        self._plan_thread = threading.Thread(target=self._plan_loop, name="potgame-planning",
                                             daemon=True)
        self._plan_thread.start()
        sim = self.get_parameter("use_sim_time").value
        self.get_logger().info(
            f"scenario {spec.name!r} ({scenario}): drones {list(p.drones)}, humans "
            f"{list(p.humans)}, rods {', '.join('-'.join(d) for d, _ in p.rods) or 'none'}; "
            f"T = {p.horizon} x {p.dt:g} s, "
            f"backend {p.settings.backend}, period {self.config.period_s:g} s, setpoints "
            f"{self.config.setpoint_rate_hz:g} Hz on {self._command.topic} "
            f"({self._command.msg_type.__name__}), human model "
            f"{self.config.human_model}, keep-out margin {self.config.keepout_margin_m:g} m, "
            f"use_sim_time {sim}; OCP built in {p.solver.build_time_s:.2f} s "
            f"{'in worker process ' + str(p.solver.pid) if cfg.solver_process else 'in-process'}")

    def destroy_node(self):
        """Stop the planning thread and the solver worker, then destroy the ROS node."""
        self._running = False
        thread = getattr(self, "_plan_thread", None)
        if thread is not None:
            self._due.set()
            thread.join(timeout=10.0)
        planner = getattr(self, "planner", None)
        if planner is not None:
            planner.close()
        pose_node = getattr(self, "_pose_node", None)
        if pose_node is not None:
            pose_node.destroy_node()
        super().destroy_node()

    # ------------------------------------------------------------ params
    def _read_config(self) -> PlannerConfig:
        values = {}
        for f in fields(PlannerConfig):
            default = _field_default(f)
            self.declare_parameter(f.name, default, ParameterDescriptor(
                description=f.metadata["doc"], read_only=True, dynamic_typing=True))
            value = self.get_parameter(f.name).value
            # An empty list in a params file arrives as "not set".
            values[f.name] = default if value is None else value
        return PlannerConfig.from_dict(values)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # --------------------------------------------------------- callbacks
    def _on_pose(self, name: str, msg: PoseStamped) -> None:
        now = self._now()
        sample, reason = pose_from_msg(msg, now)
        with self._lock:
            if sample is None:
                self.rejected[name] += 1
                self._rejected_reason[name] = reason
                self._latest_rejected[name] = reason
            else:
                self._latest_rejected.pop(name, None)
                (self._drone_poses if name in self.planner.drones
                 else self._human_poses)[name] = sample
        if sample is None:
            self.get_logger().warning(f"{name}: rejected pose: {reason}",
                                      throttle_duration_sec=1.0)

    def _take_poses(self) -> None:
        """Take every pose message queued since the last cycle, in order (``_on_pose``).

        Called by the planning thread only (nobody else touches the pose node).
        """
        for name, sub in self._pose_subs:
            while True:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                self._on_pose(name, taken[0])

    def _on_goal(self, name: str, msg: PoseStamped) -> None:
        sample, reason = pose_from_msg(msg, self._now())
        if sample is not None:
            try:
                self.planner.set_goal(name, sample.position, sample.yaw)
                self.get_logger().info(f"{name}: new goal {sample.position.round(3).tolist()}, "
                                       f"yaw {sample.yaw:.3f} rad")
                return
            except ValueError as e:
                reason = str(e)
        self.goals_rejected += 1
        self.get_logger().warning(f"{name}: rejected goal: {reason}")

    # ----------------------------------------------------- planning thread
    def _on_clock_jump(self, jump) -> None:
        # Runs for every /clock update (ROS time): wake the planning thread when due.
        if self.get_clock().now().nanoseconds >= self._due_ns:
            self._due.set()

    def _wait_until(self, due_ns: int) -> bool:
        """Block until the node clock reaches ``due_ns``; False when stopping."""
        clock = self.get_clock()
        self._due_ns = due_ns
        period_ns = self.config.period_s * 1e9
        while self._running and self.context.ok():
            now = clock.now().nanoseconds
            if now >= due_ns or due_ns - now > 2 * period_ns:   # due, or the clock went back
                return True
            self._due.clear()
            # ROS time advances by /clock (the jump callback sets _due); system
            # time by itself.  The wall-time bound keeps shutdown prompt.
            remaining = 0.05 if clock.ros_time_is_active else min(0.05, (due_ns - now) * 1e-9)
            self._due.wait(timeout=max(remaining, 1e-4))
        return False

    def _plan_loop(self) -> None:
        period_ns = int(round(self.config.period_s * 1e9))
        due = self.get_clock().now().nanoseconds + period_ns
        while self._wait_until(due):
            start = self.get_clock().now().nanoseconds
            self._on_plan_tick()
            # Next tick one period after this one was due, or, if this cycle
            # began a period or more late (the clock jumped, e.g. at the first
            # /clock), one period after it began.  A cycle that overran its
            # period is followed at once (_wait_until returns immediately).
            due += period_ns
            if due <= start or due - start > 2 * period_ns:
                due = start + period_ns

    def _on_plan_tick(self) -> None:
        if not self.context.ok():
            return
        self._take_poses()
        now = self._now()
        with self._lock:
            drones, humans = dict(self._drone_poses), dict(self._human_poses)
            rejected = dict(self._latest_rejected)
        try:
            if not self._lifecycle_step(now, drones):
                # no planning in this phase; the status is still the heartbeat
                self._publish_status(now)
                return
            p = self.planner
            t_plan = cycle_time(now, drones, humans, p.drones, p.humans,
                                self.config.pose_timeout_s)
            p.update(t_plan, drones, humans, rejected)
            self._publish_cycle(now, drones, humans)
        except Exception as e:         # never let a bug stop the setpoint stream
            if not self.context.ok():  # shutting down: publishers are gone
                return
            with self._lock:           # also counted by the executor thread
                self.internal_errors += 1
            self.get_logger().error(f"planning cycle failed: {e!r}\n{traceback.format_exc()}",
                                    throttle_duration_sec=5.0)

    # ---------------------------------------------------------- lifecycle
    def _set_phase(self, phase: str, now: float, why: str) -> None:
        with self._lock:
            if self.lifecycle == phase:
                return
            self.lifecycle, self._lifecycle_since = phase, now
        self.get_logger().info(f"lifecycle: {phase} ({why})")

    def _lifecycle_step(self, now: float, drones) -> bool:
        """Advance the lifecycle on this cycle's poses; True = plan this cycle."""
        cfg, names = self.config, self.planner.drones
        phase = self.lifecycle
        have_all = all(n in drones for n in names)
        if phase == "waiting":
            if cfg.takeoff_below_m <= 0:
                self._set_phase("flying", now, "takeoff_below_m is 0: drones hover already")
                return True
            if not have_all:
                return False
            low = [n for n in names if drones[n].position[2] < cfg.takeoff_below_m]
            if not low:
                self._set_phase("flying", now, "every drone is in the air")
                return True
            missing = [n for n in names if not self._hl[n].ready("takeoff")]
            if missing:
                self.get_logger().warning(f"{', '.join(low)} on the floor; waiting for the "
                                          f"takeoff service of {', '.join(missing)}",
                                          throttle_duration_sec=2.0)
                return False
            for n in names:
                self._call(n, hl.HighLevelRequest("takeoff", height=float(self._start_pos[n][2]),
                                                  duration_s=cfg.takeoff_duration_s))
            self._phase_t0 = now
            self._set_phase("taking_off", now, f"{', '.join(low)} below "
                            f"{cfg.takeoff_below_m:g} m")
            return False
        if phase == "taking_off":
            up = have_all and all(
                np.linalg.norm(drones[n].position - self._start_pos[n]) < cfg.takeoff_tolerance_m
                for n in names)
            if up and now - self._phase_t0 >= cfg.takeoff_duration_s:
                self._set_phase("flying", now, "every drone hovers at its start")
                return True
            return False
        if phase in _STREAMING:
            if self._arrived(now, drones):
                if cfg.on_arrival == "land":
                    self._hand_over(now, "arrived", land=True)
                    return False
                self._set_phase("arrived", now, "every drone at its goal; holding it")
            return True
        if phase == "landing":
            down = cfg.takeoff_below_m <= 0 or (have_all and all(
                drones[n].position[2] < cfg.takeoff_below_m for n in names))
            if down and now - self._phase_t0 >= cfg.land_duration_s:
                self._set_phase("landed", now, "every drone on the floor")
        return False

    def _arrived(self, now: float, drones) -> bool:
        cfg, p = self.config, self.planner
        if not all(n in drones for n in p.drones):
            self._within_since = None
            return False
        near = all(np.linalg.norm(drones[n].position - p.goals[n][:3])
                   <= cfg.arrival_tolerance_m for n in p.drones)
        if not near:
            self._within_since = None
            return False
        if self._within_since is None:
            self._within_since = now
        return now - self._within_since >= cfg.arrival_dwell_s - 1e-9

    def _hand_over(self, now: float, why: str, land: bool) -> None:
        """Stop streaming, then notify_setpoints_stop (and land) every drone."""
        self._set_phase("landing" if land and why == "arrived" else "stopping", now, why)
        self._phase_t0 = now
        with self._lock:
            streamed = sorted(self._streamed)
        for n in self.planner.drones:
            land_req = hl.HighLevelRequest("land", height=0.0,
                                           duration_s=self.config.land_duration_s)
            if n in streamed:
                self._call(n, hl.HighLevelRequest("notify_setpoints_stop", remain_valid_ms=0),
                           then=land_req if land else None)
            elif land:
                self._call(n, land_req)

    def _call(self, drone: str, req, then=None) -> None:
        """Call a high-level service of ``drone``; ``then``: the next request once answered."""
        record = {"drone": drone, "service": req.kind, "t": round(self._now(), 4),
                  "outcome": "sent"}
        with self._lock:
            self.lifecycle_calls.append(record)
            self._pending_calls += 1
        if not self._hl[drone].ready(req.kind):
            self._answered(record, False, "no server", then=None, drone=drone)
            return
        fut = self._hl[drone].call(req)
        fut.add_done_callback(lambda f: self._on_answer(record, f, then, drone))

    def _on_answer(self, record, fut, then, drone) -> None:
        try:
            ok, reason = hl.read_response(fut.result())
        except Exception as e:           # the server went away mid-call
            ok, reason = False, str(e)
        self._answered(record, ok, reason, then, drone)

    def _answered(self, record, ok, reason, then, drone) -> None:
        with self._lock:
            record["outcome"] = "accepted" if ok else f"refused: {reason}"
            self._pending_calls -= 1
        if not ok:
            self.get_logger().error(f"{drone}: {record['service']} refused: {reason}")
        if then is not None:
            self._call(drone, then)
        # at once, not at the next cycle: guardian_node learns of the hand-over
        self._publish_status(self._now())

    def shut_down_flight(self, why: str) -> None:
        """Hand every streamed drone to its high-level commander, waiting for the answers.

        Call after leaving the executor (SIGINT, SIGTERM, internal error);
        spins this node in a fresh executor for at most ``_HANDOVER_WAIT_S``.
        """
        if not self.context.ok() or self.lifecycle in ("stopping", "landing", "landed"):
            return
        self._hand_over(self._now(), why, land=self.config.on_shutdown == "land")
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        deadline = time.monotonic() + _HANDOVER_WAIT_S
        try:
            while self._pending_calls > 0 and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.02)
        finally:
            executor.shutdown(timeout_sec=1.0)
        calls = ", ".join(f"{c['drone']} {c['service']}: {c['outcome']}"
                          for c in self.lifecycle_calls if c["t"] >= self._phase_t0 - 1e-9)
        self.get_logger().info(f"hand-over on {why}: {calls or 'nothing was streamed'}")

    def _on_stream_timer(self) -> None:
        if self.lifecycle not in _STREAMING:     # high-level commander's turn
            return
        now = self._now()
        try:
            setpoints = self.planner.setpoint(now)
        except Exception as e:
            with self._lock:
                self.internal_errors += 1
            self.get_logger().error(f"setpoint failed: {e!r}", throttle_duration_sec=5.0)
            return
        for name, sp in setpoints.items():
            if self.lifecycle not in _STREAMING:  # a hand-over began meanwhile
                return
            self._cmd_pubs[name].publish(self._command.convert(name, sp, now))
            self.setpoints_sent += 1
            self._streamed.add(name)

    # ------------------------------------------------------------ output
    def _publish_cycle(self, now: float, drones, humans) -> None:
        p = self.planner
        plan = p.active_plan
        hold = p.setpoint(now) if plan is None else {}
        for name in p.drones:
            self._plan_pubs[name].publish(path_msg(plan, name, now, hold.get(name)))
        self._marker_pub.publish(planner_markers(now, drones, humans, plan,
                                                 [d for d, _ in p.rods], p.keepout,
                                                 self.config.keepout_margin_m,
                                                 p.human_height))
        self._publish_status(now)

    def _publish_status(self, now: float) -> None:
        """Publish ``/planner/status`` stamped ``now``, never earlier than the last one.

        A service answer (another executor thread) publishes at once, with
        the clock of its arrival, while a cycle publishes at its end with the
        clock of its start: without the max, status times could go back.
        """
        with self._status_lock:
            now = max(now, self._status_time)
            self._status_time = now
            self._status_pub.publish(String(data=json.dumps(self.status(now))))

    def status(self, now: float) -> dict:
        """The ``/planner/status`` content (JSON-ready)."""
        out = self.planner.status()
        out["solver_restarts"] = getattr(self.planner.solver, "restarts", 0)
        with self._lock:
            out.update(time=now, rejected=dict(self.rejected),
                       rejected_reasons=dict(self._rejected_reason),
                       goals_rejected=self.goals_rejected,
                       setpoints_sent=self.setpoints_sent,
                       internal_errors=self.internal_errors,
                       lifecycle=self.lifecycle, lifecycle_since=self._lifecycle_since,
                       lifecycle_calls=[dict(c) for c in self.lifecycle_calls[-20:]])
        return out


COMPONENT_BUILD_ALLOWANCE_S = 30.0
"""``decompose``: extra time (s) the solver worker has for a solve before it
is declared hung and restarted.  A solve that meets a new group of agents
builds its OCP first (IPOPT: 0.1-4 s measured for 1-12 agents on the loaded
2-core machine; altro compiles C code: much longer); without the allowance
the worker was killed in every cycle of a swarm_eight flight and lost
every OCP it had built.  That cycle is late (a deadline miss, and its plan
is discarded when later than the horizon); the planner streams the last
plan's tail, hovers or evades meanwhile."""


def main(args=None) -> int:
    """Run the planner until Ctrl-C / SIGTERM / shutdown.

    Whatever ends the spin (SIGINT, SIGTERM, an internal error), the drones
    are handed over first (:meth:`PlannerNode.shut_down_flight`).

    Returns
    -------
    int
        0 after SIGTERM or an external shutdown, 130 after SIGINT (one or
        more), 2 on a bad configuration, 1 on any other failure to run.
    """
    # no shared-memory ports a kill -9 could leave behind (module docstring)
    os.environ.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    interrupt = InterruptOnce().install()
    sigterm = _Sigterm()
    signal.signal(signal.SIGTERM, sigterm)
    # no rclpy signal handlers: a SIGTERM must not shut the context down before the
    # hand-over's service calls (SIGINT is InterruptOnce's, SIGTERM _Sigterm's)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    code = EXIT_OK
    stop_reason = None
    try:
        try:
            node = PlannerNode()
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            # From here a signal only ends the loop below (no exception inside rclpy).
            interrupt.defer()
            sigterm.deferred = True
            try:
                # Bounded waits: Python runs the SIGINT/SIGTERM handlers only between
                # waits, and with use_sim_time a stopped /clock (the simulator gone)
                # leaves nothing else to wake an unbounded one.
                while node.context.ok() and not interrupt.interrupted and not sigterm.seen:
                    executor.spin_once(timeout_sec=_SIGNAL_POLL_S)
            finally:
                executor.shutdown(timeout_sec=5.0)
        finally:
            interrupt.disarm()          # from here on SIGINT cannot break the clean-up
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if interrupt.interrupted:
            stop_reason = "SIGINT"
        elif sigterm.seen:
            stop_reason = "SIGTERM"
    except _Terminated:
        stop_reason = "SIGTERM"
    except KeyboardInterrupt:
        stop_reason = "SIGINT"
    except ExternalShutdownException:
        pass
    except (PlannerConfigError, ScenarioError, NotAPotentialGameError) as e:
        print(f"planner_node: bad configuration: {e}", file=sys.stderr)
        code = EXIT_CONFIG
    except Exception as e:      # e.g. the solver worker could not build the OCP
        print(f"planner_node: cannot run: {type(e).__name__}: {e}", file=sys.stderr)
        code = EXIT_CONFIG if node is None else 1
        stop_reason = f"internal error {type(e).__name__}"
    finally:
        if node is not None:
            if stop_reason is not None:
                try:
                    node.shut_down_flight(stop_reason)
                except Exception as e:      # report, and still clean up
                    print(f"planner_node: hand-over failed: {e!r}", file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    if interrupt.interrupted and code == EXIT_OK:
        code = EXIT_INTERRUPTED
    return code


if __name__ == "__main__":
    sys.exit(main())
