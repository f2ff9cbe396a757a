"""The demo's recorder: one DDS reader per topic, its spinning thread niced (CPU, issue 10)."""
import os
import time

import pytest

import rclpy  # pinned dependencies: missing ones fail, never skip
from geometry_msgs.msg import PoseStamped
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from potgame_planner.ros import demo

DOMAIN_ID = 150 + os.getpid() % 40


@pytest.fixture
def publisher():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    node = rclpy.create_node("recorder_test_publisher", context=ctx)
    yield node
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def _wait(cond, what, limit_s=20.0):
    t0 = time.monotonic()
    while not cond():
        assert time.monotonic() - t0 < limit_s, f"no {what} in {limit_s:g} s"
        time.sleep(0.05)


@pytest.mark.parametrize("record", [True, False])
def test_recorder_reads_each_topic_once_and_fills_the_summary(publisher, tmp_path, record):
    rec = demo._Recorder(DOMAIN_ID, ["cf1", "h1"], tmp_path / "r.mcap" if record else None,
                         ["cf1"])
    try:
        per_topic = {}
        for sub in rec.node.subscriptions:
            per_topic[sub.topic_name] = per_topic.get(sub.topic_name, 0) + 1
        # with a recording the summary reads the recording's (raw) subscriptions
        assert per_topic["/clock"] == 1 and per_topic["/cf1/pose"] == 1, per_topic
        assert per_topic["/planner/status"] == 1, per_topic
        clock = publisher.create_publisher(Clock, "/clock", 10)
        pose = publisher.create_publisher(PoseStamped, "/cf1/pose", qos_profile_sensor_data)
        status = publisher.create_publisher(String, "/planner/status", 10)
        msg = PoseStamped()
        msg.header.frame_id = "world"
        msg.header.stamp.sec, msg.pose.position.x = 2, 1.5

        def sent():
            clock.publish(Clock())
            pose.publish(msg)
            status.publish(String(data='{"mode": "plan"}'))
            return rec.clock and rec.poses["cf1"] and rec.status
        _wait(sent, "clock, pose and status through the recorder")
        assert rec.poses["cf1"][2.0] == (1.5, 0.0, 0.0) and rec.status[0] == {"mode": "plan"}
        # the spinning thread yields to the nodes it records
        tid = rec._thread.native_id
        assert os.getpriority(os.PRIO_PROCESS, tid) >= os.getpriority(os.PRIO_PROCESS, 0) + \
            demo._RECORDER_NICE
    finally:
        out = rec.close()
    if record:
        assert out["counts"]["/clock"] >= 1 and out["counts"]["/cf1/pose"] >= 1
