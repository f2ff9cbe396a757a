"""ROS message conversions and setpoint validation (messages only, no DDS)."""

import math

import pytest

import rclpy  # noqa: F401  (pinned; a missing rclpy must fail, not skip)

from geometry_msgs.msg import PoseStamped, Transform, Twist  # noqa: E402
from trajectory_msgs.msg import (MultiDOFJointTrajectory,  # noqa: E402
                                 MultiDOFJointTrajectoryPoint)

from potgame_shared.ros.stamps import stamp_seconds, time_msg  # noqa: E402
from potgame_sim.ros.conversions import (pose_msg, setpoint_from_full_state,  # noqa: E402
                                         setpoint_from_pose)
from potgame_sim.rotations import yaw_to_quat  # noqa: E402


def _full(pos=(1.0, 2.0, 3.0), vel=(0.1, 0.2, 0.3), acc=(0.0, 0.0, -1.0), yaw=0.5,
          frame="world"):
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = frame
    msg.header.stamp = time_msg(12.5)
    tf = Transform()
    tf.translation.x, tf.translation.y, tf.translation.z = pos
    q = yaw_to_quat(yaw)
    tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = q
    tw, ta = Twist(), Twist()
    tw.linear.x, tw.linear.y, tw.linear.z = vel
    ta.linear.x, ta.linear.y, ta.linear.z = acc
    msg.points = [MultiDOFJointTrajectoryPoint(transforms=[tf], velocities=[tw],
                                               accelerations=[ta])]
    return msg


def test_full_state_round_trip():
    sp, err = setpoint_from_full_state(_full())
    assert err is None
    assert sp.position.tolist() == [1, 2, 3] and sp.velocity.tolist() == [0.1, 0.2, 0.3]
    assert sp.acceleration.tolist() == [0, 0, -1]
    assert sp.yaw == pytest.approx(0.5) and sp.stamp == pytest.approx(12.5)


def test_full_state_without_derivatives_is_position_only():
    msg = _full()
    msg.points[0].velocities = []
    msg.points[0].accelerations = []
    sp, err = setpoint_from_full_state(msg)
    assert err is None and not sp.velocity.any() and not sp.acceleration.any()


@pytest.mark.parametrize("msg, reason", [
    (_full(pos=(math.nan, 0, 1)), "non-finite position"),
    (_full(vel=(0, math.inf, 0)), "non-finite velocity"),
    (_full(frame="map"), "frame_id"),
    (_full(frame=""), "frame_id"),
    (MultiDOFJointTrajectory(header=_full().header), "no trajectory point"),
])
def test_full_state_rejections(msg, reason):
    sp, err = setpoint_from_full_state(msg)
    assert sp is None and reason in err


def test_pose_setpoint_and_pose_msg():
    msg = pose_msg(3.25, (1.0, -2.0, 0.5), yaw_to_quat(-1.0))
    assert msg.header.frame_id == "world" and stamp_seconds(msg.header.stamp) == 3.25
    sp, err = setpoint_from_pose(msg)
    assert err is None and sp.position.tolist() == [1, -2, 0.5]
    assert sp.yaw == pytest.approx(-1.0) and not sp.velocity.any()
    bad = PoseStamped()
    bad.header.frame_id = "world"
    bad.pose.orientation.w = 0.0                      # all-zero quaternion
    assert setpoint_from_pose(bad)[0] is None
    msg.pose.position.z = math.nan
    assert "non-finite" in setpoint_from_pose(msg)[1]


def test_non_unit_quaternions_are_rejected_like_the_planner_does():
    msg = pose_msg(0.0, (0.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0))     # norm 1.41, yaw 90 deg
    sp, err = setpoint_from_pose(msg)
    assert sp is None and "norm 1.41" in err
    msg = pose_msg(0.0, (0.0, 0.0, 1.0), (0.0, 0.0, 0.7072, 0.7072))   # within 5 %
    sp, err = setpoint_from_pose(msg)
    assert err is None and sp.yaw == pytest.approx(math.pi / 2, abs=1e-6)


def test_quat_to_yaw_normalises():
    from potgame_sim.rotations import quat_to_yaw
    assert quat_to_yaw((0, 0, 1, 1)) == pytest.approx(math.pi / 2)
    assert quat_to_yaw((0, 0, 0.1, 0.1)) == pytest.approx(math.pi / 2)
    with pytest.raises(ValueError):
        quat_to_yaw((0, 0, 0, 0))
