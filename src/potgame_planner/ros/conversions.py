"""ROS messages <-> planner library types (validation included).

Incoming ``geometry_msgs/PoseStamped`` (poses and goals) must have
``header.frame_id == "world"``, finite numbers and a unit-ish quaternion
(:func:`potgame_planner.estimation.pose_problem`); anything else is rejected
with a reason naming the field.

Outgoing setpoints follow Crazyswarm2's streaming interfaces, world frame:

- ``cmd_full_state`` as ``trajectory_msgs/MultiDOFJointTrajectory`` with one
  point: ``transforms[0]`` = position (m) + yaw quaternion,
  ``velocities[0].linear`` (m/s), ``accelerations[0].linear`` (m/s^2),
  ``joint_names = [cf]``.
- ``cmd_position`` as ``geometry_msgs/PoseStamped``: position (m) and the yaw
  as a quaternion (radians).  NOTE: the real Crazyswarm2 ``cmd_position``
  message (``crazyflie_interfaces/Position``: x, y, z, yaw) takes the yaw in
  DEGREES; ``command_interface: crazyswarm2`` publishes that type (and
  ``crazyflie_interfaces/FullState``), see :mod:`potgame_planner.ros.crazyswarm`.
"""
from __future__ import annotations

import math
from typing import Optional, Tuple

from builtin_interfaces.msg import Duration as DurationMsg
from geometry_msgs.msg import PoseStamped, Transform, Twist
from nav_msgs.msg import Path
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from potgame_shared.ros.stamps import (WORLD_FRAME, stamp_seconds,  # noqa: F401 (re-exported)
                                       stamp_world, time_msg)

from ..estimation import PoseSample, pose_problem, yaw_to_quaternion
from ..setpoints import Plan, Setpoint

def pose_from_msg(msg: PoseStamped, received: float) -> Tuple[Optional[PoseSample], str]:
    """Validate a ``PoseStamped`` and turn it into a :class:`PoseSample`.

    Parameters
    ----------
    msg : PoseStamped
    received : float
        Node-clock time (s) of reception; used as the stamp when the header
        stamp is zero.

    Returns
    -------
    (sample, "") or (None, reason)
        ``reason`` names the offending field, e.g. ``"header.frame_id 'map'
        is not 'world'"`` or ``"pose.position is not finite"``.
    """
    if msg.header.frame_id != WORLD_FRAME:
        return None, f"header.frame_id {msg.header.frame_id!r} is not {WORLD_FRAME!r}"
    p, q = msg.pose.position, msg.pose.orientation
    position = (p.x, p.y, p.z)
    orientation = (q.x, q.y, q.z, q.w)
    stamp = stamp_seconds(msg.header.stamp)
    problem = pose_problem(position, orientation, stamp)
    if problem is not None:
        return None, f"pose.{problem}"
    if stamp == 0.0:
        stamp = received
    return PoseSample(stamp, position, orientation), ""


def full_state_msg(name: str, sp: Setpoint, t: float) -> MultiDOFJointTrajectory:
    """``cmd_full_state`` for drone ``name`` (see the module docstring)."""
    msg = MultiDOFJointTrajectory()
    stamp_world(msg.header, t)
    msg.joint_names = [name]
    pt = MultiDOFJointTrajectoryPoint()
    tf = Transform()
    tf.translation.x, tf.translation.y, tf.translation.z = (float(v) for v in sp.position)
    qx, qy, qz, qw = yaw_to_quaternion(sp.yaw)
    tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = qx, qy, qz, qw
    vel, acc = Twist(), Twist()
    vel.linear.x, vel.linear.y, vel.linear.z = (float(v) for v in sp.velocity)
    acc.linear.x, acc.linear.y, acc.linear.z = (float(v) for v in sp.acceleration)
    pt.transforms = [tf]
    pt.velocities = [vel]
    pt.accelerations = [acc]
    pt.time_from_start = DurationMsg(sec=0, nanosec=0)
    msg.points = [pt]
    return msg


def position_msg(sp: Setpoint, t: float) -> PoseStamped:
    """``cmd_position`` as PoseStamped: position + yaw quaternion (radians)."""
    msg = PoseStamped()
    stamp_world(msg.header, t)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = \
        (float(v) for v in sp.position)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = yaw_to_quaternion(sp.yaw)
    return msg


def path_msg(plan: Optional[Plan], name: str, t: float,
             hold: Optional[Setpoint] = None) -> Path:
    """The planned horizon of drone ``name`` as ``nav_msgs/Path``.

    Each pose is stamped with its plan time ``t0 + k dt``.  Without a plan,
    a one-pose path at the hover point ``hold`` (or an empty path).
    """
    msg = Path()
    stamp_world(msg.header, t)
    poses = []
    if plan is not None:
        X = plan.states[name]
        for k, tk in enumerate(plan.times()):
            poses.append(_pose(X[k, :3], X[k, 5], tk))
    elif hold is not None:
        poses.append(_pose(hold.position, hold.yaw, t))
    msg.poses = poses
    return msg


def _pose(position, yaw: float, t: float) -> PoseStamped:
    ps = PoseStamped()
    stamp_world(ps.header, t)
    ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in position)
    o = ps.pose.orientation
    o.x, o.y, o.z, o.w = yaw_to_quaternion(float(yaw) if math.isfinite(yaw) else 0.0)
    return ps
