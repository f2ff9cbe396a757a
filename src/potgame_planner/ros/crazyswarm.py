"""Setpoint message types per ``command_interface``: standard or Crazyswarm2.

``planner_node`` streams one setpoint topic per drone, ``/<cf>/cmd_full_state``
or ``/<cf>/cmd_position`` (parameter ``command``).  The topic names are
Crazyswarm2's; the message types depend on ``command_interface``:

- ``standard`` (default): ``full_state`` ->
  ``trajectory_msgs/MultiDOFJointTrajectory``, ``position`` ->
  ``geometry_msgs/PoseStamped`` (yaw as a quaternion).
- ``crazyswarm2``: ``full_state`` -> ``crazyflie_interfaces/FullState``,
  ``position`` -> ``crazyflie_interfaces/Position`` (yaw in degrees).

``standard`` is what this project's simulator subscribes (see
:mod:`potgame_planner.ros.conversions`).  ``crazyswarm2`` is what the
Crazyswarm2 server (``crazyflie_server``) subscribes; a subscriber and a
publisher of different types on one topic never connect, silently, so real
Crazyflies need ``crazyswarm2``.  ``crazyflie_interfaces`` ships with a
Crazyswarm2 workspace (not on PyPI); it is imported only when
``crazyswarm2`` is selected.

Message definitions (``crazyflie_interfaces``, world frame):

- ``FullState``: ``std_msgs/Header header``, ``geometry_msgs/Pose pose``,
  ``geometry_msgs/Twist twist``, ``geometry_msgs/Vector3 acc``.
- ``Position``: ``std_msgs/Header header``, ``float32 x, y, z, yaw``; the
  firmware reads this ``yaw`` in DEGREES.

Checked against the real package outside this repository, by the reporter
of issue 11 (not by this repository's tests, which use a stand-in): with the
upstream ``ros2`` CLI, ``ros2 launch`` and a ``crazyflie_interfaces`` build
of Crazyswarm2 main (1.0.5), ``command_interface:=crazyswarm2`` published
real ``FullState`` / ``Position`` messages at 20.0 Hz with finite, plausible
values and yaw in degrees, and the stand-in of
``test/potgame_planner/test_crazyswarm.py`` matches the real definitions
field by field (the real ``Position`` fields are float32).  Not yet flown
on hardware.

Every float field is assigned through ``float()``: with the PyPI rclpy
wheels used here, a Python ``int`` stored in a float64 field has been
published as NaN.
"""
from __future__ import annotations

import importlib
import math
from typing import Any, Callable, NamedTuple

from ..estimation import yaw_to_quaternion
from ..receding import COMMAND_INTERFACES, PlannerConfigError
from ..setpoints import Setpoint
from .conversions import full_state_msg, position_msg, stamp_world

FIELD = "command_interface"
NOT_FOUND = ("crazyflie_interfaces not found: source your Crazyswarm2 workspace "
             "(install/setup.bash) or use command_interface: standard")
TOPICS = {"full_state": "cmd_full_state", "position": "cmd_position"}


class CommandStream(NamedTuple):
    """What ``planner_node`` publishes for one ``(command, command_interface)``.

    Attributes
    ----------
    topic : str
        Topic name under the drone's namespace (``cmd_full_state`` or
        ``cmd_position``): the node publishes on ``/<cf>/<topic>``.
    msg_type : type
        ROS message class of the topic.
    convert : callable
        ``convert(name, setpoint, t) -> msg``: drone name, its
        :class:`~potgame_planner.setpoints.Setpoint` (world frame) and the
        stamp ``t`` (s, node clock).
    """

    topic: str
    msg_type: type
    convert: Callable[[str, Setpoint, float], Any]


def crazyflie_msgs():
    """Import and return ``crazyflie_interfaces.msg``.

    Raises
    ------
    PlannerConfigError
        Naming ``command_interface`` when the package cannot be imported
        (e.g. the Crazyswarm2 workspace is not sourced).
    """
    try:
        return importlib.import_module("crazyflie_interfaces.msg")
    except ImportError as e:
        raise PlannerConfigError(FIELD, NOT_FOUND) from e


def full_state(sp: Setpoint, t: float, msgs=None):
    """``crazyflie_interfaces/FullState`` for one setpoint.

    Parameters
    ----------
    sp : Setpoint
        Position (m), velocity (m/s), acceleration (m/s^2) and yaw (rad),
        world frame (ENU).
    t : float
        Stamp (s, node clock) of ``header.stamp``.
    msgs : module, optional
        ``crazyflie_interfaces.msg`` (default: imported here).

    Returns
    -------
    FullState
        ``header.frame_id = "world"``; ``pose.position`` = position,
        ``pose.orientation`` = the yaw quaternion (rotation about world z),
        ``twist.linear`` = velocity, ``twist.angular`` = 0 (a
        :class:`Setpoint` carries no body rates), ``acc`` = acceleration.
    """
    msgs = msgs or crazyflie_msgs()
    msg = msgs.FullState()
    stamp_world(msg.header, t)
    p, v, a = msg.pose.position, msg.twist.linear, msg.acc
    p.x, p.y, p.z = (float(x) for x in sp.position)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = (float(x) for x in yaw_to_quaternion(float(sp.yaw)))
    v.x, v.y, v.z = (float(x) for x in sp.velocity)
    w = msg.twist.angular
    w.x, w.y, w.z = 0.0, 0.0, 0.0
    a.x, a.y, a.z = (float(x) for x in sp.acceleration)
    return msg


def position(sp: Setpoint, t: float, msgs=None):
    """``crazyflie_interfaces/Position`` for one setpoint.

    Parameters
    ----------
    sp : Setpoint
        Position (m) and yaw (rad) are used; velocity and acceleration are
        not part of this message.
    t : float
        Stamp (s, node clock) of ``header.stamp``.
    msgs : module, optional
        ``crazyflie_interfaces.msg`` (default: imported here).

    Returns
    -------
    Position
        ``header.frame_id = "world"``, ``x, y, z`` (m) and ``yaw`` in DEGREES.
    """
    msgs = msgs or crazyflie_msgs()
    msg = msgs.Position()
    stamp_world(msg.header, t)
    msg.x, msg.y, msg.z = (float(x) for x in sp.position)
    # The Crazyflie firmware (position setpoint packet, via Crazyswarm2's
    # cmd_position) takes yaw in degrees; the planner's yaw is in radians.
    msg.yaw = float(math.degrees(float(sp.yaw)))
    return msg


def command_stream(command: str, interface: str) -> CommandStream:
    """Topic, message type and converter for ``command`` and ``command_interface``.

    Parameters
    ----------
    command : {"full_state", "position"}
    interface : {"standard", "crazyswarm2"}

    Returns
    -------
    CommandStream

    Raises
    ------
    PlannerConfigError
        ``command_interface`` is ``crazyswarm2`` and ``crazyflie_interfaces``
        cannot be imported, or an unknown value (naming the field).
    """
    if command not in TOPICS:
        raise PlannerConfigError("command", f"must be one of {', '.join(TOPICS)}, "
                                 f"got {command!r}")
    topic = TOPICS[command]
    if interface == "standard":
        if command == "full_state":
            from trajectory_msgs.msg import MultiDOFJointTrajectory
            return CommandStream(topic, MultiDOFJointTrajectory, full_state_msg)
        from geometry_msgs.msg import PoseStamped
        return CommandStream(topic, PoseStamped, lambda name, sp, t: position_msg(sp, t))
    if interface == "crazyswarm2":
        msgs = crazyflie_msgs()
        if command == "full_state":
            return CommandStream(topic, msgs.FullState,
                                 lambda name, sp, t: full_state(sp, t, msgs))
        return CommandStream(topic, msgs.Position, lambda name, sp, t: position(sp, t, msgs))
    raise PlannerConfigError(FIELD, f"must be one of {', '.join(COMMAND_INTERFACES)}, "
                             f"got {interface!r}")
