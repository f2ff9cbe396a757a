"""planner_node in-process with a private rclpy context and a scripted pose publisher.

The planner solves in its worker process (the default) and plans on wall
time; a small "world" node publishes the poses (drones hovering at their
starts, humans standing away from them) and records what the planner sends.
"""
import json
import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import rclpy  # a pinned dependency: missing rclpy is a failure, not a skip
from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path as PathMsg  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import (HistoryPolicy, QoSProfile, ReliabilityPolicy,  # noqa: E402
                       qos_profile_sensor_data)
from std_msgs.msg import String  # noqa: E402
from trajectory_msgs.msg import MultiDOFJointTrajectory  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from potgame_planner.receding import PlannerConfigError  # noqa: E402
from potgame_planner.ros.planner_node import PlannerNode  # noqa: E402

DOMAIN_ID = 60 + os.getpid() % 20        # 60..79 (the closed-loop test uses 80..99)
SRC = Path(__file__).resolve().parents[2] / "src"
RELIABLE = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      depth=50)
START = {"cf1": (-2.0, -0.25, 1.0), "cf2": (-2.0, 0.25, 1.0),
         # standing people facing away from the drones (their swept keep-outs too)
         "h1": (0.3, -3.0, 1.0), "h2": (-0.9, 3.0, 1.0)}
YAW = {"cf1": 0.0, "cf2": 0.0, "h1": -math.pi / 2, "h2": math.pi / 2}


class World(Node):
    """Publishes poses at 50 Hz; records setpoints, plans, markers and statuses."""

    def __init__(self, context):
        super().__init__("test_world", context=context)
        self.lock = threading.Lock()
        self.positions = {k: list(v) for k, v in START.items()}
        self.silent = set()             # bodies not published
        self.nan = set()                # bodies published with a NaN position
        self.frame = {}                 # body -> frame_id override
        self.age = 0.0                  # s: stamps this much before the publishing time
        self.pubs = {b: self.create_publisher(PoseStamped, f"/{b}/pose", qos_profile_sensor_data)
                     for b in START}
        self.goal_pub = self.create_publisher(PoseStamped, "/cf1/goal", RELIABLE)
        self.setpoints = {"cf1": [], "cf2": []}      # (wall time, msg)
        self.positions_cmd = []
        self.status = []
        self.plans, self.markers = [], []
        for cf in ("cf1", "cf2"):
            self.create_subscription(MultiDOFJointTrajectory, f"/{cf}/cmd_full_state",
                                     lambda m, n=cf: self._rec(self.setpoints[n], m), RELIABLE)
        self.create_subscription(PoseStamped, "/cf1/cmd_position",
                                 lambda m: self._rec(self.positions_cmd, m), RELIABLE)
        self.create_subscription(String, "/planner/status",
                                 lambda m: self._rec(self.status, json.loads(m.data)), RELIABLE)
        self.create_subscription(PathMsg, "/cf1/plan", lambda m: self._rec(self.plans, m),
                                 RELIABLE)
        self.create_subscription(MarkerArray, "/planner/markers",
                                 lambda m: self._rec(self.markers, m), RELIABLE)
        self.create_timer(0.02, self._publish)

    def _rec(self, store, item):
        with self.lock:
            store.append((time.monotonic(), item))

    def _publish(self):
        stamp = (self.get_clock().now() - Duration(seconds=self.age)).to_msg()
        with self.lock:
            for b, p in self.positions.items():
                if b in self.silent:
                    continue
                m = PoseStamped()
                m.header.stamp = stamp
                m.header.frame_id = self.frame.get(b, "world")
                x, y, z = (float("nan") if b in self.nan else float(p[0])), float(p[1]), float(p[2])
                m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, z
                m.pose.orientation.z = math.sin(0.5 * YAW[b])
                m.pose.orientation.w = math.cos(0.5 * YAW[b])
                self.pubs[b].publish(m)

    def last_status(self):
        with self.lock:
            return self.status[-1][1] if self.status else None

    def wait_status(self, pred, timeout=20.0, what=""):
        """Wait for a status message (newer than the call) satisfying ``pred``."""
        t_end = time.monotonic() + timeout
        with self.lock:
            n0 = len(self.status)
        while time.monotonic() < t_end:
            with self.lock:
                new = [s for _, s in self.status[n0:]]
            for s in new:
                if pred(s):
                    return s
            time.sleep(0.02)
        raise AssertionError(f"no status with {what} within {timeout} s; last: "
                             f"{self.last_status()}")


@pytest.fixture
def ros():
    """A private context + executor spinning in a thread; yields a node factory."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    ex = SingleThreadedExecutor(context=ctx)
    nodes = []

    def make(**params):
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        planner = PlannerNode(context=ctx, parameter_overrides=overrides)
        world = World(ctx)
        for n in (planner, world):
            ex.add_node(n)
            nodes.append(n)
        return planner, world

    th = threading.Thread(target=ex.spin, daemon=True)
    started = []

    def start():
        th.start()
        started.append(True)

    def add(node):
        ex.add_node(node)
        nodes.append(node)

    make.start = start
    make.add = add
    make.context = ctx
    yield make
    ex.shutdown(timeout_sec=5.0)
    for n in nodes:
        n.destroy_node()
    rclpy.try_shutdown(context=ctx)
    if started:
        th.join(timeout=5.0)


def _hold_check(world, cf, position, since):
    with world.lock:
        msgs = [m for t, m in world.setpoints[cf] if t > since]
    assert msgs, "no setpoints"
    m = msgs[-1]
    tr = m.points[0].transforms[0].translation
    v = m.points[0].velocities[0].linear
    assert np.allclose([tr.x, tr.y, tr.z], position, atol=1e-6)
    assert np.allclose([v.x, v.y, v.z], 0.0)


def test_messages_stale_and_nan_fallback_and_recovery(ros):
    planner, world = ros()
    ros.start()
    s = world.wait_status(lambda s: s["mode"] == "plan", what="mode plan")
    assert s["solver_status"] == "solved"
    # wall clock (use_sim_time false): the cycle's stamp (its poses' time, at most
    # one 50 Hz period before the cycle) is exact, not 6 digits
    assert 0.0 <= s["time"] - s["stamp"] < 0.3 and abs(s["time"] - time.time()) < 5.0, s
    for key in ("solve_time_s", "iterations", "deadline_misses", "cycles", "fallbacks",
                "stale", "rejected", "mode", "reason"):
        assert key in s
    time.sleep(0.3)
    # cmd_full_state: one point, world frame, joint name, yaw quaternion, velocity
    with world.lock:
        t, m = world.setpoints["cf1"][-1]
        plan = world.plans[-1][1]
        markers = world.markers[-1][1]
    assert m.header.frame_id == "world" and m.joint_names == ["cf1"] and len(m.points) == 1
    pt = m.points[0]
    assert len(pt.transforms) == len(pt.velocities) == len(pt.accelerations) == 1
    q = pt.transforms[0].rotation
    assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-9)
    assert pt.velocities[0].linear.x > 0.1           # flying toward the goal (+x)
    assert plan.header.frame_id == "world" and len(plan.poses) == 6      # T + 1
    ns = {mk.ns for mk in markers.markers}
    assert {"drones", "rod", "keepout", "keepout_margin", "human_predictions"} <= ns

    # stale: h2 silent for 1 s -> fallback (tail, then hover), then back to planning
    with world.lock:
        world.silent.add("h2")
    s = world.wait_status(lambda s: "h2" in s.get("stale", []), what="h2 stale")
    assert s["mode"] in ("tail", "hover") and "h2" in s["reason"]
    world.wait_status(lambda s: s["mode"] == "hover", what="hover after the tail")
    with world.lock:
        world.silent.discard("h2")
    world.wait_status(lambda s: s["mode"] == "plan", what="planning again")

    # NaN: cf1's poses rejected (counted, reported) -> fallback at once, then back
    n_before = world.last_status()["rejected"]["cf1"]
    with world.lock:
        world.nan.add("cf1")
    s = world.wait_status(lambda s: "cf1" in s.get("invalid", {}), what="cf1 invalid")
    assert s["mode"] in ("tail", "hover")
    assert "not finite" in s["invalid"]["cf1"] and s["rejected"]["cf1"] > n_before
    assert "not finite" in s["rejected_reasons"]["cf1"]
    with world.lock:
        world.nan.discard("cf1")
    world.wait_status(lambda s: s["mode"] == "plan", what="planning after NaN")

    # wrong frame: rejected with the reason naming header.frame_id
    with world.lock:
        world.frame["h1"] = "map"
    s = world.wait_status(lambda s: "h1" in s.get("invalid", {}), what="h1 invalid frame")
    assert "header.frame_id 'map'" in s["invalid"]["h1"]
    with world.lock:
        world.frame.pop("h1")
    s = world.wait_status(lambda s: s["mode"] == "plan", what="planning after frame fix")
    assert s["internal_errors"] == 0


def _stamp(header) -> float:
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def test_plans_start_at_the_time_their_poses_were_measured(ros):
    # Poses 60 ms old when sent: a plan stamped with the cycle's clock would
    # start 60 ms late from where the drone was, and each next plan from the
    # drone pulled back onto it (planner_node docstring, "Cycle time").
    planner, world = ros()
    world.age = 0.06
    ros.start()
    s = world.wait_status(lambda s: s["mode"] == "plan" and s["cycles"] >= 3, what="plans")
    assert s["time"] - s["stamp"] >= 0.06, s
    time.sleep(0.3)
    with world.lock:
        plans = [m for _, m in world.plans[-3:]]
    for plan in plans:         # header: the cycle's clock; first pose: the plan's start
        assert _stamp(plan.header) - _stamp(plan.poses[0].header) >= 0.06 - 1e-6
        p0 = plan.poses[0].pose.position
        assert np.allclose([p0.x, p0.y, p0.z], START["cf1"], atol=1e-6)


def test_cycle_time_is_the_newest_drone_stamp_unless_a_pose_is_missing_or_old():
    from potgame_planner.estimation import PoseSample
    from potgame_planner.ros.planner_node import cycle_time

    def poses(**stamps):
        return {n: PoseSample(t, np.zeros(3)) for n, t in stamps.items()}
    drones, people = ("cf1", "cf2"), ("h1",)
    now = 10.0
    assert cycle_time(now, poses(cf1=9.99, cf2=9.98), poses(h1=9.95), drones, people, 0.3) \
        == 9.99
    # a missing or too old body, or a drone stamp ahead of the clock: the clock
    assert cycle_time(now, poses(cf1=9.99), poses(h1=9.95), drones, people, 0.3) == now
    assert cycle_time(now, poses(cf1=9.99, cf2=9.98), {}, drones, people, 0.3) == now
    assert cycle_time(now, poses(cf1=9.99, cf2=9.6), poses(h1=9.95), drones, people, 0.3) == now
    assert cycle_time(now, poses(cf1=9.99, cf2=9.98), poses(h1=9.6), drones, people, 0.3) == now
    assert cycle_time(now, poses(cf1=10.01, cf2=9.98), poses(h1=9.95), drones, people, 0.3) \
        == now


def test_infeasible_start_reports_failure_and_holds_position(ros):
    # the hold of the tail/hover fallback (the default evasive fallback would
    # fly away from h1 instead: tested in test_receding_safety.py)
    planner, world = ros(evasive_fallback=False)
    with world.lock:      # h1 stands 0.3 m from cf1, inside its sqrt(0.4) m cylinder
        world.positions["h1"] = [-1.7, -0.25, 1.0]
    ros.start()
    s = world.wait_status(lambda s: s["solver_status"] == "infeasible_start",
                          what="infeasible start")
    assert s["mode"] == "hover" and "cf1" in s["reason"] and "h1" in s["reason"]
    assert s["infeasible_starts"] >= 1 and s["fallbacks"] >= 1
    time.sleep(0.5)
    since = time.monotonic() - 0.2
    assert world.last_status()["mode"] == "hover"
    _hold_check(world, "cf1", START["cf1"], since)
    _hold_check(world, "cf2", START["cf2"], since)
    # the person steps away: planning resumes
    with world.lock:
        world.positions["h1"] = list(START["h1"])
    world.wait_status(lambda s: s["mode"] == "plan", what="planning after the person left")


def test_setpoints_stream_while_solves_are_slow(ros):
    delay = 0.3
    planner, world = ros(solve_delay_s=delay)
    ros.start()
    world.wait_status(lambda s: s["mode"] == "plan", what="mode plan")
    t0 = time.monotonic()
    time.sleep(3.0)
    t1 = time.monotonic()
    with world.lock:
        msgs = [m for t, m in world.setpoints["cf1"] if t0 <= t <= t1]
        statuses = [s for t, s in world.status if t0 <= t <= t1]
    # The node's own stamps (its clock when the stream timer fired): what the
    # drone's watchdog sees, without this test process's delivery delays.
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
    assert len(stamps) >= 10 * (t1 - t0) / 2, f"{len(stamps)} setpoints in {t1 - t0:.1f} s"
    gaps = np.diff(stamps)
    rate = len(stamps) / (stamps[-1] - stamps[0])
    print(f"\nsetpoint rate {rate:.1f} Hz, max gap {gaps.max():.3f} s (node stamps), "
          f"during {delay} s solves")
    assert np.all(gaps > 0)
    # A stream that waited for the solves would pause for a whole solve: every
    # gap must be shorter than one, and the rate at least the Crazyflie minimum.
    assert gaps.max() < delay and rate >= 10.0
    # every cycle overran its 0.1 s deadline, and the late plans were still used
    assert statuses and all(s["deadline_miss"] for s in statuses)
    assert sum(s["mode"] == "plan" for s in statuses) >= 0.75 * len(statuses)
    assert statuses[-1]["deadline_misses"] >= len(statuses)
    assert all(s["cycle_time_s"] >= delay for s in statuses)


def test_goal_topic_and_position_command(ros):
    planner, world = ros(command="position")
    ros.start()
    world.wait_status(lambda s: s["mode"] == "plan", what="mode plan")
    g = PoseStamped()
    g.header.frame_id = "world"
    g.pose.position.x, g.pose.position.y, g.pose.position.z = 1.0, -1.0, 1.5
    g.pose.orientation.z, g.pose.orientation.w = math.sin(0.25), math.cos(0.25)
    world.goal_pub.publish(g)
    t_end = time.monotonic() + 10.0
    while time.monotonic() < t_end and not np.allclose(planner.planner.goals["cf1"][:3],
                                                       [1.0, -1.0, 1.5]):
        time.sleep(0.05)
    assert np.allclose(planner.planner.goals["cf1"], [1.0, -1.0, 1.5, 0, 0, 0.5])
    bad = PoseStamped()
    bad.header.frame_id = "base_link"
    world.goal_pub.publish(bad)
    t_end = time.monotonic() + 10.0
    while time.monotonic() < t_end and planner.goals_rejected == 0:
        time.sleep(0.05)
    assert planner.goals_rejected == 1
    assert np.allclose(planner.planner.goals["cf1"][:3], [1.0, -1.0, 1.5])
    # command=position: PoseStamped setpoints, no full-state stream
    with world.lock:
        assert world.positions_cmd and not world.setpoints["cf1"]
        m = world.positions_cmd[-1][1]
    assert m.header.frame_id == "world"


START_FLOOR = 0.0125        # a Crazyflie's centre resting on the floor (m)


class HighLevelServer(Node):
    """Stand-in Crazyswarm2 server: records high-level calls; take-off lifts the world's drone."""

    def __init__(self, context, world):
        super().__init__("test_high_level", context=context)
        from potgame_shared.ros import highlevel as hl
        self.world = world
        self.calls = []                         # (wall time, drone, HighLevelRequest)
        self._services = [hl.serve(self, d, k, "standard", self._on)
                          for d in ("cf1", "cf2") for k in hl.SERVICES]

    def _on(self, drone, req):
        with self.world.lock:
            self.calls.append((time.monotonic(), drone, req))
            if req.kind == "takeoff":
                self.world.positions[drone][2] = req.height
        return True, "ok"


def test_lifecycle_takeoff_plan_arrive_land(ros):
    """From the floor: take off, then plan and stream; on arrival hand over and land."""
    planner, world = ros(takeoff_duration_s=1.0, on_arrival="land", arrival_dwell_s=0.3,
                         land_duration_s=0.5)
    server = HighLevelServer(ros.context, world)
    ros.add(server)
    with world.lock:
        for cf in ("cf1", "cf2"):
            world.positions[cf][2] = START_FLOOR
    ros.start()
    world.wait_status(lambda s: s["lifecycle"] == "taking_off", what="taking_off")
    world.wait_status(lambda s: s["lifecycle"] == "flying", what="flying")
    with world.lock:
        takeoffs = [(d, r) for _, d, r in server.calls]
    assert sorted(d for d, _ in takeoffs) == ["cf1", "cf2"]
    assert all(r.kind == "takeoff" and r.height == 1.0 and r.duration_s == 1.0
               for _, r in takeoffs)              # to the scenario's start height
    world.wait_status(lambda s: s["mode"] == "plan", what="mode plan")
    with world.lock:
        last_taking_off = max(t for t, s in world.status if s["lifecycle"] == "taking_off")
        first_setpoint = min(t for cf in ("cf1", "cf2") for t, _ in world.setpoints[cf])
    assert first_setpoint > last_taking_off       # nothing streamed during the take-off
    # at the goals: arrival -> stop streaming, notify_setpoints_stop, then land
    with world.lock:
        for cf in ("cf1", "cf2"):
            world.positions[cf] = list(planner.planner.goals[cf][:3])
    world.wait_status(lambda s: s["lifecycle"] == "landing", what="landing")
    t_end = time.monotonic() + 10.0
    while time.monotonic() < t_end:
        with world.lock:
            if sum(r.kind == "land" for _, _, r in server.calls) == 2:
                break
        time.sleep(0.05)
    with world.lock:
        for cf in ("cf1", "cf2"):
            world.positions[cf][2] = START_FLOOR
        calls = {cf: [(t, r.kind) for t, d, r in server.calls if d == cf]
                 for cf in ("cf1", "cf2")}
        last_setpoint = {cf: max(t for t, _ in world.setpoints[cf]) for cf in ("cf1", "cf2")}
    for cf in ("cf1", "cf2"):
        assert [k for _, k in calls[cf]] == ["takeoff", "notify_setpoints_stop", "land"], calls
        notify_t = calls[cf][1][0]
        assert last_setpoint[cf] < notify_t, (last_setpoint, calls)   # stream stopped first
    s = world.wait_status(lambda s: s["lifecycle"] == "landed", what="landed")
    assert [c["outcome"] for c in s["lifecycle_calls"]] == ["accepted"] * 6
    with world.lock:
        n_setpoints = sum(len(v) for v in world.setpoints.values())
    time.sleep(0.5)
    with world.lock:
        assert sum(len(v) for v in world.setpoints.values()) == n_setpoints   # silent


def test_human_pose_topics_are_per_person(ros):
    planner, world = ros(human_pose_topics=["h1=/mocap/h1/pose"])
    assert planner._topics["h1"] == "/mocap/h1/pose" and planner._topics["h2"] == "/h2/pose"
    subs = {sub.topic_name for _, sub in planner._pose_subs}
    assert "/mocap/h1/pose" in subs and "/h1/pose" not in subs and "/cf1/pose" in subs


def test_bad_parameter_is_a_clear_error():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    try:
        for name, value, fragment in (("human_model", "polite", "human_model"),
                                      ("period_s", -1.0, "period_s"),
                                      ("drones", ["cf7"], "drones[0]"),
                                      ("human_pose_topics", ["h9=/mocap/h9/pose"],
                                       "human_pose_topics: unknown person(s) h9 "
                                       "(people: h1, h2)"),
                                      ("human_pose_topics", ["h1=/h2/pose"],
                                       "human_pose_topics: h1 and h2 both on /h2/pose"),
                                      ("on_arrival", "hover", "on_arrival: must be one "
                                       "of hold, land"),
                                      # ROS 2 would drop a misspelt name silently
                                      ("backnd", "altro", "backnd: not a parameter of "
                                       "planner_node (did you mean 'backend'?)")):
            with pytest.raises(PlannerConfigError) as e:
                PlannerNode(context=ctx, parameter_overrides=[Parameter(name, value=value)])
            assert fragment in str(e.value)
    finally:
        rclpy.try_shutdown(context=ctx)
    env = dict(os.environ, PYTHONPATH=str(SRC), ROS_DOMAIN_ID=str(DOMAIN_ID),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    res = subprocess.run([sys.executable, "-m", "potgame_planner.ros.planner_node",
                          "--ros-args", "-p", "setpoint_rate_hz:=5.0"],
                         env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert "setpoint_rate_hz: must be >= 10" in res.stderr
    assert "Traceback" not in res.stderr + res.stdout


@pytest.mark.parametrize("sigints", [1, 2])
def test_sigint_exits_130_without_a_traceback(tmp_path, sigints):
    """SIGINT once, or twice (the second while destroy_node() runs): exit 130, no traceback."""
    import signal
    env = dict(os.environ, PYTHONPATH=str(SRC), ROS_DOMAIN_ID=str(DOMAIN_ID),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    log = tmp_path / "planner.log"
    with open(log, "w") as out:
        proc = subprocess.Popen([sys.executable, "-m", "potgame_planner.ros.planner_node"],
                                env=env, stdout=out, stderr=subprocess.STDOUT)
        try:
            t_end = time.monotonic() + 120.0
            while "OCP built" not in log.read_text() and time.monotonic() < t_end:
                assert proc.poll() is None, log.read_text()
                time.sleep(0.1)
            assert "OCP built" in log.read_text(), "planner_node did not start in 120 s"
            time.sleep(0.5)
            for _ in range(sigints):
                proc.send_signal(signal.SIGINT)
                time.sleep(0.02)
            code = proc.wait(timeout=30.0)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    text = log.read_text()
    assert code == 130, text
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text


def test_status_times_never_go_back(ros):
    # a service answer publishes at once with its arrival clock, a cycle at its
    # end with its start clock: the later publication must not carry the earlier time
    planner, world = ros()
    ros.start()
    world.wait_status(lambda s: True, what="any status")
    planner._publish_status(planner._now() + 5.0)     # e.g. an answer's clock
    planner._publish_status(planner._now())           # a cycle that began before it
    time.sleep(0.3)
    with world.lock:
        times = [s["time"] for _, s in world.status]
    assert np.all(np.diff(times) >= 0), times


def test_poses_are_taken_by_the_planning_thread_not_the_executor(ros):
    """The pose subscriptions are not the executor's (module docstring, "Poses"):
    the node it spins has none, a second one never spun has them, the planning
    thread takes every queued message at a cycle (each rejected one counted)."""
    planner, world = ros()
    topics = {sub.topic_name for sub in planner.subscriptions}
    assert not any(t.endswith("/pose") for t in topics), topics
    assert {s.topic_name for _, s in planner._pose_subs} == {
        "/cf1/pose", "/cf2/pose", "/h1/pose", "/h2/pose"}
    assert planner._pose_node.get_name() == "planner_node_poses"
    ros.start()
    s0 = world.wait_status(lambda s: s["mode"] == "plan", what="mode plan")
    with world.lock:
        world.nan.add("cf1")
    s = world.wait_status(lambda s: s["rejected"]["cf1"] - s0["rejected"]["cf1"] >= 10,
                          what="10 rejected cf1 poses")
    # World publishes 50 poses/s, the planner cycles at 10 Hz: several taken per cycle
    assert s["cycles"] - s0["cycles"] < s["rejected"]["cf1"] - s0["rejected"]["cf1"], s
