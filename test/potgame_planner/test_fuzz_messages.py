"""Fuzzing pose/goal and setpoint messages (messages only, no ROS graph).

Property: random ``PoseStamped`` / ``MultiDOFJointTrajectory`` contents
(NaN, inf, huge, zero or unnormalised quaternions, wrong frames, missing
points) are either accepted as finite, valid values or rejected with a
one-line reason; never an exception.  Covers the planner's
:func:`~potgame_planner.estimation.pose_problem` and
:func:`~potgame_planner.ros.conversions.pose_from_msg`, and the simulator's
:func:`~potgame_sim.ros.conversions.setpoint_from_full_state` /
:func:`~potgame_sim.ros.conversions.setpoint_from_pose`.

Reproducible in CI: ``derandomize=True`` and no example database.
"""
import math

import numpy as np
import rclpy  # noqa: F401  (pinned; a missing rclpy must fail, not skip)
from geometry_msgs.msg import PoseStamped, Transform, Twist
from hypothesis import given, settings
from hypothesis import strategies as st
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from potgame_planner.estimation import QUATERNION_NORM_TOL, pose_problem
from potgame_planner.ros.conversions import pose_from_msg
from potgame_sim.ros.conversions import setpoint_from_full_state, setpoint_from_pose

FUZZ = settings(deadline=None, derandomize=True, database=None)

# float64 message fields take any double, NaN and inf included
FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, math.nan, math.inf, -math.inf,
                                    1e308, -1e308, 1e-300]),
                   st.floats(min_value=-10, max_value=10))
# unit quaternions (accepted; drawn often, so that the other fields get
# tested), near-unit, zero, huge, random
_UNIT = st.floats(-math.pi, math.pi).map(lambda y: (0.0, 0.0, math.sin(y / 2), math.cos(y / 2)))
QUATS = st.one_of(
    _UNIT, _UNIT, _UNIT,
    st.tuples(FLOATS, FLOATS, FLOATS, FLOATS),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    st.just((0.0, 0.0, 0.0, 0.0)), st.just((1e308, 1e308, 1e308, 1e308)))
FRAMES = st.one_of(st.just("world"), st.just("world"), st.just("world"),
                   st.sampled_from(["World", "", "map", "world ", "/world"]), st.text(max_size=6))
STAMPS = st.tuples(st.integers(-2 ** 31, 2 ** 31 - 1), st.integers(0, 2 ** 32 - 1))


FINITE = st.floats(min_value=-100, max_value=100)
_PARTS = ("frame", "position", "orientation", "stamp")


@st.composite
def pose_fields(draw):
    """(frame, stamp, position, quaternion): valid, with zero, one or all parts replaced.

    Drawing each part independently would almost never give a message that
    is valid except for one field, the case a missing check lets through.
    """
    bad = draw(st.sampled_from([(), ("frame",), ("position",), ("orientation",), ("stamp",),
                                _PARTS]))
    frame = draw(FRAMES) if "frame" in bad else "world"
    stamp = draw(STAMPS) if "stamp" in bad else draw(st.tuples(st.integers(0, 10 ** 6),
                                                             st.integers(0, 10 ** 9 - 1)))
    p = list(draw(st.tuples(FINITE, FINITE, FINITE)))
    if "position" in bad:
        p[draw(st.integers(0, 2))] = draw(FLOATS)
    q = draw(QUATS) if "orientation" in bad else draw(_UNIT)
    return frame, stamp, tuple(p), q


def _pose(frame, stamp, p, q) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = p
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = q
    return msg


def _reason_ok(reason):
    assert isinstance(reason, str) and reason.strip() and "\n" not in reason, reason


def _unit(q) -> bool:
    return abs(float(np.linalg.norm(np.asarray(q, float))) - 1.0) <= QUATERNION_NORM_TOL + 1e-12


# ------------------------------------------------------------------ planner
JUNK = st.one_of(st.none(), st.text(max_size=3), st.lists(FLOATS, max_size=5),
                 st.lists(st.lists(FLOATS, max_size=2), max_size=3), FLOATS,
                 st.dictionaries(st.text(max_size=2), FLOATS, max_size=2),
                 st.lists(st.one_of(FLOATS, st.text(max_size=2), st.none()), max_size=4))


@settings(FUZZ, max_examples=300)
@given(JUNK | st.tuples(FLOATS, FLOATS, FLOATS), JUNK | QUATS, st.one_of(st.none(), FLOATS))
def test_pose_problem_returns_a_reason_or_none(position, orientation, stamp):
    reason = pose_problem(position, orientation, stamp)
    if reason is not None:
        _reason_ok(reason)
        return
    p = np.asarray(position, float).reshape(-1)
    assert p.size == 3 and np.all(np.isfinite(p))
    assert _unit(orientation) and (stamp is None or math.isfinite(stamp))


@settings(FUZZ, max_examples=300)
@given(pose_fields(), st.floats(0, 1e6))
def test_pose_and_goal_messages_are_valid_or_rejected(fields, received):
    frame, stamp, p, q = fields
    sample, reason = pose_from_msg(_pose(frame, stamp, p, q), received)
    if sample is None:
        _reason_ok(reason)
        return
    assert reason == "" and frame == "world"
    assert np.all(np.isfinite(sample.position)) and sample.position.tolist() == list(p)
    assert _unit(sample.orientation) and math.isfinite(sample.yaw)
    assert math.isfinite(sample.stamp)
    assert sample.stamp == (received if stamp == (0, 0) else stamp[0] + stamp[1] * 1e-9)


# ---------------------------------------------------------------- simulator
def _vec(v3):
    t = Twist()
    t.linear.x, t.linear.y, t.linear.z = v3
    return t


VEC3 = st.tuples(FLOATS, FLOATS, FLOATS)


@st.composite
def full_state_msgs(draw):
    """A valid ``cmd_full_state`` with zero, one or every part replaced (see pose_fields)."""
    parts = ("frame", "count", "translation", "rotation", "velocity", "acceleration")
    bad = draw(st.sampled_from([()] + [(p,) for p in parts] + [parts]))
    ok3 = st.tuples(FINITE, FINITE, FINITE)
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = draw(FRAMES) if "frame" in bad else "world"
    msg.header.stamp.sec, msg.header.stamp.nanosec = draw(STAMPS)
    points = []
    for _ in range(draw(st.integers(0, 2)) if "count" in bad else 1):
        transforms = []
        for _ in range(draw(st.integers(0, 2)) if "count" in bad else 1):
            tf = Transform()
            tf.translation.x, tf.translation.y, tf.translation.z = \
                draw(VEC3 if "translation" in bad else ok3)
            r = tf.rotation
            r.x, r.y, r.z, r.w = draw(QUATS if "rotation" in bad else _UNIT)
            transforms.append(tf)
        n = draw(st.integers(0, 2))
        points.append(MultiDOFJointTrajectoryPoint(
            transforms=transforms,
            velocities=[_vec(draw(VEC3 if "velocity" in bad else ok3)) for _ in range(n)],
            accelerations=[_vec(draw(VEC3 if "acceleration" in bad else ok3))
                           for _ in range(n)]))
    msg.points = points
    return msg


def _setpoint_ok(sp, err):
    if sp is None:
        _reason_ok(err)
        return False
    assert err is None and sp.problem() is None
    for v in (sp.position, sp.velocity, sp.acceleration):
        assert v.shape == (3,) and np.all(np.isfinite(v))
    assert math.isfinite(sp.yaw) and math.isfinite(sp.stamp)
    return True


@settings(FUZZ, max_examples=300)
@given(full_state_msgs())
def test_full_state_setpoints_are_valid_or_rejected(msg):
    sp, err = setpoint_from_full_state(msg)
    if _setpoint_ok(sp, err):
        assert msg.header.frame_id == "world"
        tf = msg.points[0].transforms[0]
        assert sp.position.tolist() == [tf.translation.x, tf.translation.y, tf.translation.z]
        assert _unit((tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w))
        if not msg.points[0].velocities:
            assert sp.velocity.tolist() == [0.0, 0.0, 0.0]


@settings(FUZZ, max_examples=200)
@given(pose_fields())
def test_position_setpoints_are_valid_or_rejected(fields):
    frame, stamp, p, q = fields
    msg = _pose(frame, stamp, p, q)
    sp, err = setpoint_from_pose(msg)
    if _setpoint_ok(sp, err):
        assert frame == "world" and sp.position.tolist() == list(p) and _unit(q)
        assert sp.velocity.tolist() == [0.0, 0.0, 0.0]
