"""End-to-end test of ``sim_node`` as a subprocess, seen from a private rclpy context.

The node runs ``python -m potgame_sim.ros.sim_node`` with a tiny scenario (two
drones on a 0.5 m rod, one human) written to ``tmp_path``. DDS stays on
loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) on a domain of its own.
"""

import json
import math
import os
import signal
from pathlib import Path
import subprocess
import sys
import time

import numpy as np
import pytest

import rclpy  # pinned dependencies: missing ones fail, never skip
import potgame_planner.scenario  # noqa: F401

from geometry_msgs.msg import PoseStamped, Transform, Twist  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import (HistoryPolicy, QoSProfile, ReliabilityPolicy,  # noqa: E402
                       qos_profile_sensor_data)
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from trajectory_msgs.msg import (MultiDOFJointTrajectory,  # noqa: E402
                                 MultiDOFJointTrajectoryPoint)

SRC = Path(__file__).resolve().parents[2] / "src"
DOMAIN_ID = 150 + os.getpid() % 50          # 150..199, not the conftest default range
SCENARIO = """\
name: sim_node_test
dt: 0.1
horizon: 5
agents:
  - {name: cf1, dynamics: integrator, dim: 6,
     x0: [0.0, -0.25, 1.0, 0, 0, 0], goal: [0.3, -0.25, 1.0, 0, 0, 0]}
  - {name: cf2, dynamics: integrator, dim: 6,
     x0: [0.0, 0.25, 1.0, 0, 0, 0], goal: [0.3, 0.25, 1.0, 0, 0, 0]}
  - {name: h1, dynamics: human, height: 1.0,
     x0: [3.0, -2.0, 1.0, 1.57], goal: [3.0, 2.0, 1.0, 1.57]}
constraints:
  - {type: fixed_distance, agents: [cf1, cf2], distance: 0.5, dims: [0, 1, 2]}
  - {type: cylinder_clearance, agents: [cf1, cf2], around: [h1], radius: 0.6, height: 2.0}
  - {type: arena, agents: [cf1, cf2], min: [-2.0, -2.0, 0.3], max: [2.0, 2.0, 2.0]}
"""
GOALS = {"cf1": (0.3, -0.25, 1.0), "cf2": (0.3, 0.25, 1.0)}


def _start_node(tmp_path, *params):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(SCENARIO)
    summary = tmp_path / "summary.json"
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               ROS_DOMAIN_ID=str(DOMAIN_ID), PYTHONUNBUFFERED="1",
               PYTHONPATH=os.pathsep.join(filter(None, [str(SRC),
                                                        os.environ.get("PYTHONPATH")])))
    env.pop("ROS_STATIC_PEERS", None)
    cmd = [sys.executable, "-m", "potgame_sim.ros.sim_node", "--ros-args",
           "-p", f"scenario:={scenario}", "-p", f"summary_path:={summary}"]
    for p in params:
        cmd += ["-p", p]
    out = open(tmp_path / "node.log", "w")
    proc = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)
    return proc, summary, tmp_path / "node.log"


def _stop(proc):
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _spin_until_exit(executor, proc, limit_s: float = 60.0) -> None:
    """Spin until the node process exits (or ``limit_s``), then drain late messages."""
    t0 = time.monotonic()
    while proc.poll() is None and time.monotonic() - t0 < limit_s:
        executor.spin_once(timeout_sec=0.01)
    for _ in range(20):
        executor.spin_once(timeout_sec=0.01)


def _run_node(executor, tmp_path, *params):
    """Start the node with ``params``, spin until it exits, stop it (whatever happens).

    Returns ``(proc, summary_path, log_path)``, as :func:`_start_node`.
    """
    proc, summary_path, log = _start_node(tmp_path, *params)
    try:
        _spin_until_exit(executor, proc)
    finally:
        _stop(proc)
    return proc, summary_path, log


def _full_state(position, frame="world"):
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = frame
    tf = Transform()
    tf.translation.x, tf.translation.y, tf.translation.z = position
    tf.rotation.w = 1.0
    msg.points = [MultiDOFJointTrajectoryPoint(transforms=[tf], velocities=[Twist()],
                                               accelerations=[Twist()])]
    return msg


def _position(position):
    msg = PoseStamped()
    msg.header.frame_id = "world"
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = position
    msg.pose.orientation.w = 1.0
    return msg


@pytest.fixture
def ros():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    node = rclpy.create_node("sim_node_test_client", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    yield node, executor
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def test_streamed_setpoints_reach_the_goal(ros, tmp_path):
    node, executor = ros
    got = {"cf1": [], "cf2": [], "h1": [], "clock": [], "monitor": []}
    for name in ("cf1", "cf2", "h1"):
        node.create_subscription(PoseStamped, f"/{name}/pose",
                                 lambda m, n=name: got[n].append(m), qos_profile_sensor_data)
    node.create_subscription(Clock, "/clock", lambda m: got["clock"].append(m), 10)
    node.create_subscription(String, "/sim/monitor",
                             lambda m: got["monitor"].append(json.loads(m.data)), 10)
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=1)
    full = node.create_publisher(MultiDOFJointTrajectory, "/cf1/cmd_full_state", qos)
    pos = node.create_publisher(PoseStamped, "/cf2/cmd_position", qos)

    rejections = ("cf1: rejected setpoint (non-finite position)",
                  "cf2: rejected setpoint (frame_id 'map'")
    proc, summary_path, log = _start_node(tmp_path, "real_time_factor:=2.0", "timeout_s:=30.0")
    try:
        deadline = time.monotonic() + 60.0
        # Invalid setpoints first, until the node has logged rejecting both.  Our side
        # seeing the subscriptions does not mean the node's readers have matched our
        # writers yet (and depth 1 keeps only the newest sample), so a fixed number of
        # them can all be lost: wait for the log line itself, bounded by the deadline.
        rejected, next_look = False, 0.0
        while proc.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
            matched = full.get_subscription_count() and pos.get_subscription_count()
            if not (got["cf1"] and got["cf2"] and matched):
                continue
            if not rejected:
                full.publish(_full_state((math.nan, 0.0, 1.0)))
                pos.publish(_wrong_frame_pose())
                if time.monotonic() >= next_look:
                    next_look = time.monotonic() + 0.05
                    rejected = all(r in log.read_text() for r in rejections)
                continue
            full.publish(_full_state(GOALS["cf1"]))
            pos.publish(_position(GOALS["cf2"]))
        assert proc.poll() is not None, "sim_node did not finish in 60 s"
        for _ in range(20):
            executor.spin_once(timeout_sec=0.01)
    finally:
        _stop(proc)
    text = log.read_text()
    assert proc.returncode == 0, text
    summary = json.loads(summary_path.read_text())
    assert summary["arrived"] is True and summary["crashed"] is False
    assert summary["max_rod_error_m"] < 0.03 and not summary["rod_broke"]
    assert 0 < summary["arrival_time_s"] < summary["sim_time_s"] <= 30.0
    # the monitor's clearance agrees with the poses we received (it samples every control
    # step, we the 100 Hz poses: within a few cm of walking), and nobody was too close
    sampled = min(math.hypot(d.pose.position.x - h.pose.position.x,
                             d.pose.position.y - h.pose.position.y)
                  for d in got["cf1"] + got["cf2"] for h in got["h1"]
                  if d.header.stamp == h.header.stamp)
    assert sampled - 0.05 <= summary["min_clearance_m"] <= sampled + 1e-6
    assert not summary["clearance_violated"]
    assert rejected and all(r in text for r in rejections)
    assert "arrived" in text.splitlines()[-1] or "sim_node: arrived" in text
    # poses: frame world, sim-time stamps, drones hovering at 1 m, human at r = 1 m
    p = got["cf1"][0]
    assert p.header.frame_id == "world"
    assert abs(p.pose.position.z - 1.0) < 0.02
    assert abs(got["h1"][-1].pose.position.z - 1.0) < 1e-6
    clocks = [c.clock.sec + c.clock.nanosec * 1e-9 for c in got["clock"]]
    assert len(clocks) > 20 and all(b >= a for a, b in zip(clocks, clocks[1:]))
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in got["cf1"]]
    assert stamps[-1] > stamps[0] and stamps[-1] <= clocks[-1] + 1e-9
    assert got["monitor"] and "min_clearance_m" in got["monitor"][-1]
    final = got["cf1"][-1].pose.position
    assert math.dist((final.x, final.y, final.z), GOALS["cf1"]) < 0.1


def _wrong_frame_pose():
    msg = _position((0.0, 0.0, 1.0))
    msg.header.frame_id = "map"
    return msg


def test_without_setpoints_it_times_out_non_zero(tmp_path):
    # not waiting for a setpoint publisher: the sim-time limit ends the run
    proc, summary_path, log = _start_node(tmp_path, "real_time_factor:=0.0", "timeout_s:=1.0",
                                          "start_when_connected:=false")
    try:
        proc.wait(60)
    finally:
        _stop(proc)
    assert proc.returncode == 1, log.read_text()
    summary = json.loads(summary_path.read_text())
    assert summary["arrived"] is False and summary["sim_time_s"] == pytest.approx(1.0)
    assert summary["result"] == "timeout"
    assert "timeout (exit 1)" in log.read_text()


def test_without_setpoint_publishers_it_holds_t0_and_gives_up(ros, tmp_path):
    """start_when_connected (default): only cf1 has a publisher, so the run never starts."""
    node, executor = ros
    clocks, h1 = [], []
    node.create_subscription(Clock, "/clock",
                             lambda m: clocks.append(m.clock.sec + m.clock.nanosec * 1e-9), 10)
    node.create_subscription(PoseStamped, "/h1/pose", h1.append, qos_profile_sensor_data)
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=1)
    node.create_publisher(MultiDOFJointTrajectory, "/cf1/cmd_full_state", qos)
    proc, summary_path, log = _start_node(tmp_path, "real_time_factor:=0.0", "timeout_s:=1.0",
                                          "connect_timeout_s:=4.0")
    try:
        t0 = time.monotonic()
        while proc.poll() is None and time.monotonic() - t0 < 60.0:
            executor.spin_once(timeout_sec=0.01)
        elapsed = time.monotonic() - t0
    finally:
        _stop(proc)
    text = log.read_text()
    assert proc.returncode == 1, text
    assert elapsed >= 4.0, elapsed
    summary = json.loads(summary_path.read_text())
    assert summary["arrived"] is False and summary["sim_time_s"] == 0.0
    assert summary["connect_wait_s"] is None
    assert "no setpoint publisher for cf2 within connect_timeout_s 4 s" in summary["result"]
    assert "no setpoint publisher for cf2" in text and "(exit 1)" in text
    assert "run started" not in text
    # the world was visible at t = 0 the whole time, and the human did not walk
    assert len(clocks) > 10 and max(clocks) == 0.0
    assert h1 and all(m.header.stamp.sec == 0 and m.header.stamp.nanosec == 0 for m in h1)
    assert all(math.dist((m.pose.position.x, m.pose.position.y), (3.0, -2.0)) < 1e-9 for m in h1)


def _connect(node, clocks, pose_bodies, drones=("cf1", "cf2")):
    """On ``node``: a ``/clock`` reader appending sim seconds to ``clocks`` (None: none),
    a do-nothing reader of each of ``pose_bodies``' poses, and a setpoint publisher
    (``cmd_full_state``) per drone of ``drones``."""
    if clocks is not None:
        node.create_subscription(
            Clock, "/clock", lambda m: clocks.append(m.clock.sec + m.clock.nanosec * 1e-9), 10)
    for body in pose_bodies:
        node.create_subscription(PoseStamped, f"/{body}/pose", lambda _m: None,
                                 qos_profile_sensor_data)
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=1)
    for d in drones:
        node.create_publisher(MultiDOFJointTrajectory, f"/{d}/cmd_full_state", qos)


def test_start_subscribers_holds_t0_until_every_pose_has_its_readers(ros, tmp_path):
    """``start_subscribers`` 2: setpoint publishers are there, but every topic has one
    reader (this test's) and h1's pose none: the run never starts, the error names them."""
    node, executor = ros
    clocks = []
    _connect(node, clocks, ("cf1", "cf2"))
    proc, summary_path, log = _run_node(executor, tmp_path, "real_time_factor:=0.0",
                                        "timeout_s:=1.0", "connect_timeout_s:=4.0",
                                        "start_subscribers:=2")
    text = log.read_text()
    assert proc.returncode == 1, text
    summary = json.loads(summary_path.read_text())
    assert summary["sim_time_s"] == 0.0 and "run started" not in text
    assert summary["result"].startswith("fewer than start_subscribers 2 matched subscriptions "
                                        "on /cf1/pose, /cf2/pose, /h1/pose, /clock"), summary
    assert clocks and max(clocks) == 0.0


def test_start_subscribers_met_starts_the_run(ros, tmp_path):
    """The same with a second reader of every pose and /clock (a second node): it runs."""
    node, executor = ros
    other = rclpy.create_node("second_reader", context=node.context)
    executor.add_node(other)
    clocks = []
    _connect(node, clocks, ("cf1", "cf2", "h1"))
    _connect(other, clocks, ("cf1", "cf2", "h1"), drones=())
    try:
        proc, summary_path, log = _run_node(executor, tmp_path, "real_time_factor:=0.0",
                                            "timeout_s:=1.0", "connect_timeout_s:=30.0",
                                            "start_subscribers:=2")
    finally:
        executor.remove_node(other)
        other.destroy_node()
    text = log.read_text()
    assert proc.returncode == 1, text          # no setpoints sent: the sim-time limit
    assert json.loads(summary_path.read_text())["result"] == "timeout"
    assert "every pose topic its subscribers" in text and max(clocks) > 0.5


def test_start_service_clients_holds_t0_until_every_service_has_its_clients(ros, tmp_path):
    """``start_service_clients`` 1: setpoint publishers are there, and this test's node
    is a client of cf1's high-level services but not of cf2's: the run never starts,
    the error names cf2's services."""
    from potgame_shared.ros import highlevel as hl
    node, executor = ros
    clocks = []
    _connect(node, clocks, ())
    hl.HighLevelClient(node, "cf1", "standard")         # the node keeps its clients
    proc, summary_path, log = _run_node(executor, tmp_path, "real_time_factor:=0.0",
                                        "timeout_s:=1.0", "connect_timeout_s:=4.0",
                                        "start_service_clients:=1")
    text = log.read_text()
    assert proc.returncode == 1, text
    summary = json.loads(summary_path.read_text())
    assert summary["sim_time_s"] == 0.0 and "run started" not in text
    unserved = ", ".join(hl.service_name("cf2", k) for k in hl.SERVICES)
    assert summary["result"] == (f"fewer than start_service_clients 1 clients of {unserved} "
                                 f"within connect_timeout_s 4 s"), summary
    assert clocks and max(clocks) == 0.0


def test_start_service_clients_met_starts_the_run(ros, tmp_path):
    """The same with clients of both drones' services: it runs."""
    from potgame_shared.ros import highlevel as hl
    node, executor = ros
    clocks = []
    _connect(node, clocks, ())
    for d in ("cf1", "cf2"):
        hl.HighLevelClient(node, d, "standard")
    proc, summary_path, log = _run_node(executor, tmp_path, "real_time_factor:=0.0",
                                        "timeout_s:=1.0", "connect_timeout_s:=30.0",
                                        "start_service_clients:=1")
    text = log.read_text()
    assert proc.returncode == 1, text          # no setpoints sent: the sim-time limit
    assert json.loads(summary_path.read_text())["result"] == "timeout"
    assert "every high-level service its clients" in text and max(clocks) > 0.5


def test_with_setpoint_publishers_the_run_starts_and_time_advances(ros, tmp_path):
    node, executor = ros
    clocks = []
    node.create_subscription(Clock, "/clock",
                             lambda m: clocks.append(m.clock.sec + m.clock.nanosec * 1e-9), 10)
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=1)
    proc, summary_path, log = _start_node(tmp_path, "real_time_factor:=0.0", "timeout_s:=1.0",
                                          "connect_timeout_s:=30.0")
    try:
        # The held world's t = 0 clock first: at real_time_factor 0 the whole run
        # takes a fraction of a second, and a /clock subscription matched only
        # after it would see nothing (a discovery race, not a sim_node fault).
        t0 = time.monotonic()
        while not clocks and proc.poll() is None and time.monotonic() - t0 < 30.0:
            executor.spin_once(timeout_sec=0.01)
        assert clocks and max(clocks) == 0.0, clocks
        # one drone on each setpoint topic; nothing is published, publishers suffice
        node.create_publisher(MultiDOFJointTrajectory, "/cf1/cmd_full_state", qos)
        node.create_publisher(PoseStamped, "/cf2/cmd_position", qos)
        _spin_until_exit(executor, proc)
    finally:
        _stop(proc)
    text = log.read_text()
    # no setpoints were sent: the run starts, then ends at the sim-time limit
    assert proc.returncode == 1, text
    summary = json.loads(summary_path.read_text())
    assert summary["result"] == "timeout" and summary["sim_time_s"] == pytest.approx(1.0)
    assert 0.0 <= summary["connect_wait_s"] < 30.0
    assert text.count("run started") == 1
    assert "every drone's setpoint topic has a publisher" in text
    assert clocks and max(clocks) > 0.5


def test_bad_parameter_exits_2(tmp_path):
    proc, _, log = _start_node(tmp_path, "physics_rate_hz:=500.0", "timeout_s:=1.0")
    try:
        proc.wait(60)
    finally:
        _stop(proc)
    assert proc.returncode == 2
    assert "rates.physics_rate_hz" in log.read_text()


def test_misspelt_parameter_exits_2_naming_it(tmp_path):
    proc, _, log = _start_node(tmp_path, "timeout_sec:=1.0")
    try:
        proc.wait(60)
    finally:
        _stop(proc)
    assert proc.returncode == 2
    text = log.read_text()
    assert "timeout_sec: not a parameter of sim_node (did you mean 'timeout_s'?)" in text
    assert "Traceback" not in text


@pytest.mark.parametrize("param, message", [
    ("disturbance.gust_std_n:=-1.0", "disturbance.gust_std_n: must be >= 0, got -1"),
    ("disturbance.wind_force_n:=[0.02,0.0]",
     "disturbance.wind_force_n: expected 3 numbers, got 2"),
    ("disturbance.gust_std:=0.02",
     "disturbance.gust_std: not a parameter of sim_node (did you mean "
     "'disturbance.gust_std_n'?)"),
])
def test_bad_disturbance_parameter_exits_2_naming_it(tmp_path, param, message):
    proc, _, log = _start_node(tmp_path, param, "timeout_s:=1.0")
    try:
        proc.wait(60)
    finally:
        _stop(proc)
    text = log.read_text()
    assert proc.returncode == 2, text
    assert message in text
    assert "Traceback" not in text


def test_monitor_carries_the_rod_force_and_poses_are_measured(ros, tmp_path):
    """Pose noise 1 cm: /cf1/pose scatters around the (hovering) true pose.

    The status also carries the per-rod measures, the drone pair distance,
    the contacts and the arena watch (the drones hover inside the box).
    """
    node, executor = ros
    monitor, poses = [], []
    node.create_subscription(String, "/sim/monitor",
                             lambda m: monitor.append(json.loads(m.data)), 10)
    node.create_subscription(PoseStamped, "/cf1/pose", poses.append, qos_profile_sensor_data)
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=1)
    # publishers only: the run starts once they are discovered, the drones hold their start
    node.create_publisher(MultiDOFJointTrajectory, "/cf1/cmd_full_state", qos)
    node.create_publisher(MultiDOFJointTrajectory, "/cf2/cmd_full_state", qos)
    proc, summary_path, log = _run_node(
        executor, tmp_path, "real_time_factor:=0.0", "timeout_s:=4.0",
        "disturbance.pose_noise_std_m:=0.01", "disturbance.seed:=5",
        "disturbance.wind_force_n:=[0.0,0.0,0.0]")
    text = log.read_text()
    assert proc.returncode == 1, text           # no setpoints: ends at the sim-time limit
    assert "disturbances on" in text
    running = [m for m in monitor if m["t"] > 0]
    assert running, monitor
    for snap in running:
        assert snap["rod_force_n"] == pytest.approx(0.049, abs=0.002)   # half the 10 g rod
        assert snap["max_rod_force_n"] >= snap["rod_force_n"]
        assert snap["rods"]["rod:cf1-cf2"]["force_n"] == snap["rod_force_n"]
        assert snap["left_arena"] is False and snap["contacts"] == []
    summary = json.loads(summary_path.read_text())
    assert summary["max_rod_force_n"] == pytest.approx(0.049, abs=0.002)
    assert summary["rods"]["rod:cf1-cf2"]["max_force_n"] == summary["max_rod_force_n"]
    assert summary["min_drone_distance_m"] == pytest.approx(0.5, abs=0.005)
    assert summary["left_arena"] is False and summary["arena_exits"] == {}
    z = np.array([p.pose.position.z for p in poses
                  if p.header.stamp.sec or p.header.stamp.nanosec])
    assert len(z) > 50, len(z)
    assert z.std() == pytest.approx(0.01, rel=0.3)            # hover error itself ~1e-6 m
    assert abs(z.mean() - 1.0) < 0.005


AT_GOAL = SCENARIO.replace("goal: [0.3, -0.25, 1.0, 0, 0, 0]", "goal: [0.0, -0.25, 1.0, 0, 0, 0]") \
    .replace("goal: [0.3, 0.25, 1.0, 0, 0, 0]", "goal: [0.0, 0.25, 1.0, 0, 0, 0]")


@pytest.fixture
def sigint_restored():
    """``main()`` leaves SIGINT ignored (its process is exiting); give pytest Ctrl-C back."""
    previous = signal.getsignal(signal.SIGINT)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.parametrize("scenario, params, code", [
    (AT_GOAL, [], 0),                                        # starts at its goals: arrives
    (SCENARIO, [], 1),                                       # no setpoints: sim-time limit
    (SCENARIO, ["timeout_sec:=1.0"], 2),                     # misspelt parameter
    (SCENARIO, ["timeout_s:=-1.0"], 2),                      # bad value
])
def test_main_returns_the_exit_code(tmp_path, sigint_restored, scenario, params, code):
    from potgame_sim.ros import sim_node
    path = tmp_path / "scenario.yaml"
    path.write_text(scenario)
    args = ["sim_node", "--ros-args", "-p", f"scenario:={path}", "-p", "real_time_factor:=0.0",
            "-p", "start_when_connected:=false", "-p", "timeout_s:=2.0"]
    for p in params:
        args += ["-p", p]
    assert sim_node.main(args) == code


@pytest.mark.parametrize("gap_s", [None, 0.0, 0.05, 0.3])
def test_sigint_once_or_twice_exits_130_without_traceback(tmp_path, gap_s):
    """``ros2 launch`` signals the whole group: the second SIGINT lands in the clean-up."""
    proc, summary_path, log = _start_node(tmp_path, "real_time_factor:=1.0", "timeout_s:=30.0",
                                          "start_when_connected:=false")
    try:
        t0 = time.monotonic()
        while "run started" not in log.read_text() and time.monotonic() - t0 < 60.0:
            assert proc.poll() is None, log.read_text()
            time.sleep(0.05)
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        if gap_s is not None:
            time.sleep(gap_s)
            proc.send_signal(signal.SIGINT)
        proc.wait(60)
    finally:
        _stop(proc)
    text = log.read_text()
    assert proc.returncode == 130, text
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text
    assert "sim_node: interrupted (exit 130)" in text
    assert json.loads(summary_path.read_text())["result"] == "interrupted"


def _call(executor, client, req, limit_s=10.0):
    """Call a high-level service and spin until its response: ``(ok, reason)``."""
    from potgame_shared.ros import highlevel as hl
    t0 = time.monotonic()
    while not client.ready(req.kind):
        assert time.monotonic() - t0 < limit_s, f"no server for {req.kind}"
        executor.spin_once(timeout_sec=0.05)
    fut = client.call(req)
    while not fut.done():
        assert time.monotonic() - t0 < limit_s, f"{req.kind}: no response"
        executor.spin_once(timeout_sec=0.01)
    return hl.read_response(fut.result())


def test_high_level_services_take_off_go_and_land_from_the_floor(ros, tmp_path):
    from potgame_shared.ros import highlevel as hl
    node, executor = ros
    monitor = []
    node.create_subscription(String, "/sim/monitor",
                             lambda m: monitor.append(json.loads(m.data)), 10)
    clients = {n: hl.HighLevelClient(node, n, "standard") for n in ("cf1", "cf2", hl.ALL)}
    proc, summary_path, log = _start_node(
        tmp_path, "real_time_factor:=2.0", "timeout_s:=40.0", "start_on_ground:=true",
        "start_when_connected:=false", "exit_when_landed:=true")

    def wait_phase(phase, limit_s=30.0):
        t0 = time.monotonic()
        while time.monotonic() - t0 < limit_s and proc.poll() is None:
            executor.spin_once(timeout_sec=0.01)
            if monitor and set(monitor[-1]["phases"].values()) == {phase}:
                return monitor[-1]
        raise AssertionError(f"never all {phase}: {monitor[-1:]}\n{log.read_text()}")

    try:
        first = wait_phase("on_ground")
        assert first["crashed"] is False
        assert _call(executor, clients["cf1"], hl.HighLevelRequest("land", duration_s=1.0)) \
            == (False, "cf1: cannot land: on_ground")
        ok, why = _call(executor, clients[hl.ALL],
                        hl.HighLevelRequest("takeoff", height=1.0, duration_s=2.0))
        assert ok, why
        wait_phase("hold")
        for n in ("cf1", "cf2"):
            ok, why = _call(executor, clients[n], hl.HighLevelRequest(
                "go_to", goal=GOALS[n], duration_s=2.0))
            assert ok, why
        t0 = time.monotonic()
        while not (monitor and monitor[-1]["arrived"]):
            assert time.monotonic() - t0 < 30 and proc.poll() is None, log.read_text()
            executor.spin_once(timeout_sec=0.01)
        ok, why = _call(executor, clients[hl.ALL],
                        hl.HighLevelRequest("land", height=0.0, duration_s=2.0))
        assert ok, why
        _spin_until_exit(executor, proc, 30.0)
    finally:
        _stop(proc)
    assert proc.returncode == 0, log.read_text()
    summary = json.loads(summary_path.read_text())
    assert summary["result"] == "arrived and landed" and summary["crashed"] is False
    assert not summary["rod_broke"] and summary["max_rod_error_m"] < 0.03
    for n in ("cf1", "cf2"):
        log_n = summary["phase_log"][n]
        phases = [e["phase"] for e in log_n]      # land may come before go_to finished
        assert phases[:4] == ["on_ground", "taking_off", "hold", "going"], log_n
        assert phases[-2:] == ["landing", "landed"] and len(phases) <= 7, log_n
        assert all(a["t"] < b["t"] for a, b in zip(log_n, log_n[1:]))
    calls = [(c["service"], c["drone"], c["ok"]) for c in summary["commands"]]
    assert calls == [("/cf1/land", "cf1", False), ("/all/takeoff", "cf1", True),
                     ("/all/takeoff", "cf2", True), ("/cf1/go_to", "cf1", True),
                     ("/cf2/go_to", "cf2", True), ("/all/land", "cf1", True),
                     ("/all/land", "cf2", True)]


def test_each_control_step_takes_the_setpoint_that_arrived_before_it(tmp_path):
    # A setpoint waiting in the subscription is flown from the next control
    # step of the stepping tick, not after the tick's whole catch-up burst
    # (SimNode._take_setpoints).  The simulator's executor is never spun here:
    # only _tick can take the message.
    from potgame_sim.commander import CommanderMode
    from potgame_sim.ros.sim_node import SimNode
    from rclpy.parameter import Parameter

    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(SCENARIO)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    sim = client = None
    try:
        sim = SimNode(context=ctx, parameter_overrides=[
            Parameter("scenario", value=str(scenario)),
            Parameter("summary_path", value=str(tmp_path / "summary.json")),
            Parameter("real_time_factor", value=0.0),
            Parameter("start_when_connected", value=False)])
        client = rclpy.create_node("sim_node_test_publisher", context=ctx)
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST, depth=1)
        pub = client.create_publisher(MultiDOFJointTrajectory, "/cf1/cmd_full_state", qos)
        assert sim.sim.mode("cf1") == CommanderMode.HOLD_START
        t_end = time.monotonic() + 20.0
        while sim.sim.mode("cf1") != CommanderMode.STREAMING and time.monotonic() < t_end:
            pub.publish(_full_state((0.1, -0.25, 1.0)))
            sim._tick()                       # one tick: several control steps
            assert sim.exit_code is None
            time.sleep(0.01)
        assert sim.sim.mode("cf1") == CommanderMode.STREAMING
        assert sim.sim.mode("cf2") == CommanderMode.HOLD_START
    finally:
        for n in (client, sim):
            if n is not None:
                n.destroy_node()
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize("rate, gap_s", [("100.0", 0.01), ("0.0", 1.0 / 240.0)])
def test_clock_rate_and_every_pose_stamp_is_a_clock(ros, tmp_path, rate, gap_s):
    """``/clock`` at ``clock_rate_hz`` of sim time (0: every control step), and also
    with every pose message: the planner never holds a pose stamped after its clock."""
    node, executor = ros
    clocks, stamps = [], []
    reliable = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                          history=HistoryPolicy.KEEP_LAST, depth=1000)
    node.create_subscription(Clock, "/clock",
                             lambda m: clocks.append(round(m.clock.sec + m.clock.nanosec
                                                           * 1e-9, 6)), reliable)
    node.create_subscription(
        PoseStamped, "/cf1/pose",
        lambda m: stamps.append(round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 6)),
        qos_profile_sensor_data)
    _connect(node, None, ("cf2", "h1"))       # its own /clock and cf1 readers are above
    # the clock starts once these subscriptions are matched (start_subscribers): a
    # run started before (start_when_connected false) was over before a fresh-clone
    # CI's discovery had matched them, and nothing was heard
    proc, summary_path, log = _run_node(executor, tmp_path, "real_time_factor:=1.0",
                                        "timeout_s:=1.5", "start_subscribers:=1",
                                        "connect_timeout_s:=30.0", f"clock_rate_hz:={rate}")
    running = [c for c in clocks if c > 0.2]          # the run (held t = 0 excluded)
    assert len(running) > 20, log.read_text()
    gaps = np.diff(running)
    dt = 1.0 / 240.0
    assert gaps.min() > dt - 1e-6 if rate == "0.0" else gaps.min() > gap_s - dt - 1e-6
    assert np.median(gaps) == pytest.approx(gap_s, abs=dt / 2 + 1e-6)
    assert set(s for s in stamps if s > 0.2) <= set(running)
