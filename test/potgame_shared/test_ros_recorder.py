"""TopicRecorder over a real (private, localhost) ROS graph: every topic lands in the file."""
import os
import threading
import time

import rclpy
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import String

from potgame_shared.recording import McapRecorder
from potgame_shared.ros.recorder import TopicRecorder

DOMAIN_ID = 40 + os.getpid() % 20


def _spin(ctx, *nodes):
    """A SingleThreadedExecutor over ``nodes``, spinning in a daemon thread."""
    ex = SingleThreadedExecutor(context=ctx)
    for n in nodes:
        ex.add_node(n)
    threading.Thread(target=ex.spin, daemon=True).start()
    return ex


def _stop(recorder, ex, rec):
    """Stop discovering, stop spinning, close the file (in that order)."""
    recorder.stop()
    ex.shutdown(timeout_sec=2.0)
    rec.close()


def _decoded(path):
    """Every message of an MCAP file, decoded: topic -> [(log_time ns, message), ...]."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        got = {}
        for _, channel, message, msg in reader.iter_decoded_messages():
            got.setdefault(channel.topic, []).append((message.log_time, msg))
    return got


def test_records_every_topic_with_a_compatible_qos(tmp_path):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    try:
        talker = rclpy.create_node("talker", context=ctx)
        listener = rclpy.create_node("bag_recorder", context=ctx)
        pose_pub = talker.create_publisher(PoseStamped, "/cf1/pose", qos_profile_sensor_data)
        status_pub = talker.create_publisher(String, "/planner/status", 10)
        rec = McapRecorder(tmp_path / "graph.mcap")
        recorder = TopicRecorder(listener, rec, discover_period_s=0.1)
        ex = _spin(ctx, talker, listener)
        deadline = time.monotonic() + 10.0
        while len(recorder.topics) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert {"/cf1/pose", "/planner/status"} <= set(recorder.topics), recorder.skipped
        time.sleep(0.3)                     # let the subscriptions match
        sent = 50
        for k in range(sent):
            msg = PoseStamped()
            msg.header.frame_id = "world"
            msg.pose.position.x = float(k)
            msg.pose.orientation.w = 1.0
            pose_pub.publish(msg)
            status_pub.publish(String(data=f"{k}"))
            time.sleep(0.01)
        time.sleep(0.5)
        _stop(recorder, ex, rec)
    finally:
        rclpy.try_shutdown(context=ctx)
    got = _decoded(tmp_path / "graph.mcap")
    # reliable: every message; best effort on loopback: nearly all
    assert [m.data for _, m in got["/planner/status"]] == [str(k) for k in range(sent)]
    xs = [m.pose.position.x for _, m in got["/cf1/pose"]]
    assert len(xs) >= 0.8 * sent and xs == sorted(xs)
    times = [t for t, _ in got["/planner/status"]]
    assert times == sorted(times) and 0.3e9 < times[-1] - times[0] < 5e9


def test_topic_seen_only_through_a_subscriber_waits_for_its_publisher(tmp_path):
    """The demo's recorder node subscribes the poses itself before the simulator starts:
    the topic is in the graph then, without a publisher to take the QoS from.  The
    recorder must wait for the best-effort publisher, not subscribe reliably (which
    matches no sensor-data publisher and records nothing)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    try:
        listener = rclpy.create_node("bag_recorder_early", context=ctx)
        listener.create_subscription(PoseStamped, "/h1/pose", lambda m: None,
                                     qos_profile_sensor_data)
        rec = McapRecorder(tmp_path / "early.mcap")
        recorder = TopicRecorder(listener, rec, discover_period_s=0.1)
        ex = _spin(ctx, listener)
        time.sleep(0.5)                           # several discovery rounds, no publisher
        assert "/h1/pose" not in recorder.topics
        talker = rclpy.create_node("late_talker", context=ctx)
        ex.add_node(talker)
        pub = talker.create_publisher(PoseStamped, "/h1/pose", qos_profile_sensor_data)
        deadline = time.monotonic() + 10.0
        while "/h1/pose" not in recorder.topics and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)                           # let the subscription match
        for k in range(30):
            msg = PoseStamped()
            msg.pose.position.x = float(k)
            pub.publish(msg)
            time.sleep(0.01)
        time.sleep(0.5)
        _stop(recorder, ex, rec)
    finally:
        rclpy.try_shutdown(context=ctx)
    assert rec.counts.get("/h1/pose", 0) >= 20, rec.counts


def test_expected_topic_is_recorded_from_its_first_message(tmp_path):
    """expect(): subscribed before the publisher exists, so the first message is kept
    (discovery here would take 100 s: only expect() can have subscribed)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    try:
        listener = rclpy.create_node("bag_recorder_expect", context=ctx)
        rec = McapRecorder(tmp_path / "expect.mcap")
        recorder = TopicRecorder(listener, rec, discover_period_s=100.0)
        recorder.expect("/planner/status", "std_msgs/msg/String", reliable=True, depth=10)
        recorder.expect("/h2/pose", "geometry_msgs/msg/PoseStamped", reliable=False, depth=5)
        assert {"/planner/status", "/h2/pose"} <= set(recorder.topics)
        ex = _spin(ctx, listener)
        talker = rclpy.create_node("late_status", context=ctx)
        pub = talker.create_publisher(String, "/planner/status", 10)
        pose_pub = talker.create_publisher(PoseStamped, "/h2/pose", qos_profile_sensor_data)
        deadline = time.monotonic() + 10.0
        while (pub.get_subscription_count() < 1 or pose_pub.get_subscription_count() < 1) \
                and time.monotonic() < deadline:
            time.sleep(0.02)
        pub.publish(String(data="first"))          # at once: no discovery round in between
        pose_pub.publish(PoseStamped())
        time.sleep(0.5)
        _stop(recorder, ex, rec)
    finally:
        rclpy.try_shutdown(context=ctx)
    with open(tmp_path / "expect.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        qos = {c.topic: c.metadata["offered_qos_profiles"] for c in summary.channels.values()}
        got = [m.data for _, c, _, m in reader.iter_decoded_messages()
               if c.topic == "/planner/status"]
    assert got == ["first"]
    assert "best_effort" in qos["/h2/pose"] and "reliable" in qos["/planner/status"]


def test_tapped_topics_reach_their_handler_decoded_and_are_recorded(tmp_path):
    """``taps``: a tapped topic's messages go to the file and, decoded, to its
    handler; a tap whose class does not match the topic's type is not called."""
    from geometry_msgs.msg import Point
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    tapped, wrong = [], []
    try:
        talker = rclpy.create_node("talker", context=ctx)
        listener = rclpy.create_node("bag_recorder", context=ctx)
        status_pub = talker.create_publisher(String, "/planner/status", 10)
        monitor_pub = talker.create_publisher(String, "/sim/monitor", 10)
        rec = McapRecorder(tmp_path / "tapped.mcap")
        recorder = TopicRecorder(listener, rec, discover_period_s=100.0,
                                 taps={"/planner/status": (String, tapped.append),
                                       "/sim/monitor": (Point, wrong.append)})
        recorder.expect("/planner/status", "std_msgs/msg/String", True, 10)
        recorder.expect("/sim/monitor", "std_msgs/msg/String", True, 10)
        ex = _spin(ctx, talker, listener)
        deadline = time.monotonic() + 10.0
        while (status_pub.get_subscription_count() < 1 or monitor_pub.get_subscription_count() < 1) \
                and time.monotonic() < deadline:
            time.sleep(0.05)
        for k in range(5):
            status_pub.publish(String(data=f"s{k}"))
            monitor_pub.publish(String(data=f"m{k}"))
            time.sleep(0.01)
        deadline = time.monotonic() + 5.0
        while len(tapped) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        _stop(recorder, ex, rec)
    finally:
        rclpy.try_shutdown(context=ctx)
    assert [m.data for m in tapped] == [f"s{k}" for k in range(5)]
    assert wrong == []
    got = _decoded(tmp_path / "tapped.mcap")
    assert len(got["/planner/status"]) == 5 and len(got["/sim/monitor"]) == 5
