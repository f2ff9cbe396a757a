"""ROS message <-> simulator conversions, with validation of incoming setpoints.

Accepted setpoints (Crazyswarm2 naming, world frame ``world``):

- ``cmd_full_state``: ``trajectory_msgs/MultiDOFJointTrajectory`` with one
  point; ``transforms[0].translation`` = position (m),
  ``transforms[0].rotation`` = yaw quaternion, ``velocities[0].linear``
  (m/s) and ``accelerations[0].linear`` (m/s^2) feed-forward (zero when the
  lists are empty). Only the first point is used.
- ``cmd_position``: ``geometry_msgs/PoseStamped``: position (m) and yaw from
  the orientation quaternion (radians, unlike the firmware's degrees).

A message is rejected (the previous setpoint stays) when its header frame is
not ``world``, it has no point, or any number is NaN/Inf or the quaternion is
degenerate.
"""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped

from potgame_shared.ros.stamps import WORLD_FRAME, stamp_seconds, stamp_world

from ..rotations import quat_to_yaw
from ..setpoint import Setpoint


def pose_msg(t: float, position, quaternion) -> PoseStamped:
    """``PoseStamped`` in frame ``world`` stamped with sim time ``t`` (s).

    Parameters
    ----------
    t : float
        Sim time in s.
    position : array_like, shape (3,)
        m, world frame.
    quaternion : array_like, shape (4,)
        ``(x, y, z, w)``.
    """
    msg = PoseStamped()
    stamp_world(msg.header, t)
    p, q = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = (float(v) for v in position)
    q.x, q.y, q.z, q.w = (float(v) for v in quaternion)
    return msg


QUATERNION_NORM_TOL = 0.05


def _yaw(q) -> tuple[float | None, str | None]:
    vals = (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in vals):
        return None, "non-finite orientation"
    norm = math.sqrt(sum(v * v for v in vals))
    # Same rule as the planner's pose validation: a unit quaternion +- 5 %.
    if abs(norm - 1.0) > QUATERNION_NORM_TOL:
        return None, f"orientation quaternion has norm {norm:.3g}, not 1"
    return quat_to_yaw(vals), None


def _check_frame(header) -> str | None:
    if header.frame_id != WORLD_FRAME:
        return f"frame_id {header.frame_id!r} is not {WORLD_FRAME!r}"
    return None


def setpoint_from_full_state(msg) -> tuple[Setpoint | None, str | None]:
    """Setpoint from a ``MultiDOFJointTrajectory`` (``cmd_full_state``).

    Returns
    -------
    setpoint : Setpoint or None
        ``None`` when rejected.
    error : str or None
        Why it was rejected.
    """
    err = _check_frame(msg.header)
    if err:
        return None, err
    if not msg.points or not msg.points[0].transforms:
        return None, "no trajectory point with a transform"
    point = msg.points[0]
    tf = point.transforms[0]
    yaw, err = _yaw(tf.rotation)
    if err:
        return None, err
    vel = point.velocities[0].linear if point.velocities else None
    acc = point.accelerations[0].linear if point.accelerations else None
    sp = Setpoint(
        position=(tf.translation.x, tf.translation.y, tf.translation.z),
        velocity=(vel.x, vel.y, vel.z) if vel is not None else (0.0, 0.0, 0.0),
        acceleration=(acc.x, acc.y, acc.z) if acc is not None else (0.0, 0.0, 0.0),
        yaw=yaw, stamp=stamp_seconds(msg.header.stamp))
    err = sp.problem()
    return (None, err) if err else (sp, None)


def setpoint_from_pose(msg: PoseStamped) -> tuple[Setpoint | None, str | None]:
    """Position-only setpoint from a ``PoseStamped`` (``cmd_position``).

    Returns
    -------
    setpoint : Setpoint or None
        ``None`` when rejected.
    error : str or None
        Why it was rejected.
    """
    err = _check_frame(msg.header)
    if err:
        return None, err
    yaw, err = _yaw(msg.pose.orientation)
    if err:
        return None, err
    p = msg.pose.position
    sp = Setpoint.position_only((p.x, p.y, p.z), yaw=yaw, stamp=stamp_seconds(msg.header.stamp))
    err = sp.problem()
    return (None, err) if err else (sp, None)
