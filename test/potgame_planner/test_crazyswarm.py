"""``command_interface: crazyswarm2``: crazyflie_interfaces setpoints (ros.crazyswarm).

``crazyflie_interfaces`` is not on PyPI, so these tests inject a fake
package into ``sys.modules`` whose ``msg.FullState`` / ``msg.Position`` are
plain classes built from the real ``std_msgs``/``geometry_msgs`` types, with
the field names and nesting of the Crazyswarm2 definitions:

- FullState: ``std_msgs/Header header``, ``geometry_msgs/Pose pose``,
  ``geometry_msgs/Twist twist``, ``geometry_msgs/Vector3 acc``
- Position: ``std_msgs/Header header``, ``float32 x, y, z, yaw`` (degrees)

rclpy cannot publish such a class: ``create_publisher`` requires generated
type support (the class's metaclass must carry ``_TYPE_SUPPORT`` capsules
from a compiled rosidl package) and raises ``AttributeError`` otherwise.
So the node test stops at publisher creation: it checks the node asks rclpy
for a ``FullState`` publisher on ``/cf1/cmd_full_state`` (and that rclpy's
refusal does not leave the solver worker behind).  These tests run against
the stand-in only; the reporter of issue 11 checked the same path outside
this repository with a real ``crazyflie_interfaces`` build (Crazyswarm2 main,
1.0.5; upstream ``ros2`` CLI and ``ros2 launch``): real ``FullState`` /
``Position`` messages at 20.0 Hz with finite, plausible values, yaw in
degrees, and this stand-in matching the real definitions field by field
(the real ``Position`` fields are float32).
"""
import importlib.util
import math
import multiprocessing as mp
import os
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import rclpy
from geometry_msgs.msg import Pose, PoseStamped, Twist, Vector3
from rclpy.parameter import Parameter
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory

from potgame_planner.receding import PlannerConfig, PlannerConfigError
from potgame_planner.ros import crazyswarm
from potgame_planner.ros.crazyswarm import command_stream
from potgame_planner.ros.planner_node import PlannerNode
from potgame_planner.setpoints import Setpoint

# 110..149: not the node tests' 60..79, the closed loop's 80..99, the sim's 150..199
DOMAIN_ID = 110 + os.getpid() % 40
SRC = Path(__file__).resolve().parents[2] / "src"
NOT_FOUND = ("command_interface: crazyflie_interfaces not found: source your Crazyswarm2 "
             "workspace (install/setup.bash) or use command_interface: standard")


class _Fields:
    """Generated-message-like: fixed fields (__slots__), equality by value."""

    __slots__ = ()

    def __eq__(self, other):
        return type(self) is type(other) and all(
            getattr(self, s) == getattr(other, s) for s in self.__slots__)


class FakeFullState(_Fields):
    __slots__ = ("header", "pose", "twist", "acc")

    def __init__(self):
        self.header, self.pose, self.twist, self.acc = Header(), Pose(), Twist(), Vector3()


class FakePosition(_Fields):
    __slots__ = ("header", "x", "y", "z", "yaw")

    def __init__(self):
        self.header = Header()
        self.x = self.y = self.z = self.yaw = 0.0


def _forget_crazyflie_interfaces():
    for name in [m for m in sys.modules if m.split(".")[0] == "crazyflie_interfaces"]:
        del sys.modules[name]


@pytest.fixture
def fake_cfi(monkeypatch):
    """A fake ``crazyflie_interfaces`` package in ``sys.modules``; removed afterwards."""
    pkg = types.ModuleType("crazyflie_interfaces")
    msg = types.ModuleType("crazyflie_interfaces.msg")
    msg.FullState, msg.Position = FakeFullState, FakePosition
    pkg.msg = msg
    monkeypatch.setitem(sys.modules, "crazyflie_interfaces", pkg)
    monkeypatch.setitem(sys.modules, "crazyflie_interfaces.msg", msg)
    yield msg
    monkeypatch.undo()
    _forget_crazyflie_interfaces()


@pytest.fixture
def no_cfi(monkeypatch):
    """Make sure ``import crazyflie_interfaces`` really fails (no fake, nothing cached)."""
    _forget_crazyflie_interfaces()
    if importlib.util.find_spec("crazyflie_interfaces") is not None:
        # a Crazyswarm2 workspace is sourced: block the real package for this test
        monkeypatch.setitem(sys.modules, "crazyflie_interfaces", None)
    with pytest.raises(ImportError):
        importlib.import_module("crazyflie_interfaces.msg")
    yield
    monkeypatch.undo()
    _forget_crazyflie_interfaces()


SP = Setpoint(np.array([1.5, -2.0, 0.75]), np.array([0.3, -0.2, 0.1]),
              np.array([-1.0, 0.5, 2.0]), math.pi / 2)


def _is_float(*values):
    return all(type(v) is float for v in values)


def test_full_state_fills_every_field(fake_cfi):
    m = crazyswarm.full_state(SP, 12.25)
    assert isinstance(m, FakeFullState)
    assert m.header.frame_id == "world"
    assert (m.header.stamp.sec, m.header.stamp.nanosec) == (12, 250_000_000)
    p, q, v, w, a = m.pose.position, m.pose.orientation, m.twist.linear, m.twist.angular, m.acc
    assert (p.x, p.y, p.z) == (1.5, -2.0, 0.75)
    # yaw 90 deg about world z
    assert np.allclose([q.x, q.y, q.z, q.w], [0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)])
    assert (v.x, v.y, v.z) == (0.3, -0.2, 0.1)
    assert (w.x, w.y, w.z) == (0.0, 0.0, 0.0)        # a Setpoint has no yaw rate
    assert (a.x, a.y, a.z) == (-1.0, 0.5, 2.0)
    assert _is_float(p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z,
                     a.x, a.y, a.z)


def test_full_state_casts_ints_and_numpy_to_float(fake_cfi):
    sp = Setpoint(np.array([1, 2, 3]), np.array([0, 0, 1]), np.array([0, 0, 0]), 0)
    m = crazyswarm.full_state(sp, 3)
    p, v, a, q = m.pose.position, m.twist.linear, m.acc, m.pose.orientation
    assert _is_float(p.x, p.y, p.z, v.x, v.y, v.z, a.x, a.y, a.z, q.x, q.y, q.z, q.w)
    assert (p.x, p.y, p.z, v.z, q.w) == (1.0, 2.0, 3.0, 1.0, 1.0)


@pytest.mark.parametrize("yaw, degrees", [(math.pi / 2, 90.0), (-math.pi / 4, -45.0),
                                          (0, 0.0), (math.pi, 180.0)])
def test_position_yaw_in_degrees(fake_cfi, yaw, degrees):
    sp = Setpoint.hold(np.array([1, -2, 0.5]), 0.0)
    sp = Setpoint(sp.position, sp.velocity, sp.acceleration, yaw)
    m = crazyswarm.position(sp, 7.5)
    assert isinstance(m, FakePosition)
    assert m.header.frame_id == "world"
    assert (m.header.stamp.sec, m.header.stamp.nanosec) == (7, 500_000_000)
    assert (m.x, m.y, m.z) == (1.0, -2.0, 0.5)
    assert m.yaw == pytest.approx(degrees, abs=1e-12)
    assert _is_float(m.x, m.y, m.z, m.yaw)


@pytest.mark.parametrize("command, interface, topic, expected", [
    ("full_state", "standard", "cmd_full_state", MultiDOFJointTrajectory),
    ("position", "standard", "cmd_position", PoseStamped),
    ("full_state", "crazyswarm2", "cmd_full_state", "FullState"),
    ("position", "crazyswarm2", "cmd_position", "Position"),
])
def test_command_stream_selects_types(fake_cfi, command, interface, topic, expected):
    if isinstance(expected, str):
        expected = getattr(fake_cfi, expected)
    stream = command_stream(command, interface)
    assert stream.topic == topic and stream.msg_type is expected
    msg = stream.convert("cf1", SP, 4.0)
    assert type(msg) is expected
    assert msg.header.frame_id == "world" and msg.header.stamp.sec == 4
    if expected is FakePosition:
        assert msg.yaw == pytest.approx(90.0)
    elif expected is PoseStamped:      # standard: yaw stays a quaternion (radians)
        assert msg.pose.orientation.z == pytest.approx(math.sqrt(0.5))
    elif expected is MultiDOFJointTrajectory:
        assert msg.joint_names == ["cf1"]


def test_standard_does_not_need_crazyflie_interfaces(no_cfi):
    assert command_stream("full_state", "standard").msg_type is MultiDOFJointTrajectory
    assert command_stream("position", "standard").msg_type is PoseStamped


@pytest.mark.parametrize("command", ["full_state", "position"])
def test_missing_package_is_a_config_error(no_cfi, command):
    with pytest.raises(PlannerConfigError) as e:
        command_stream(command, "crazyswarm2")
    assert e.value.field == "command_interface"
    assert str(e.value) == NOT_FOUND


def test_bad_command_interface_names_the_field():
    with pytest.raises(PlannerConfigError) as e:
        PlannerConfig.from_dict({"command_interface": "crazyswarm"})
    assert str(e.value).startswith("command_interface: must be one of standard, crazyswarm2")
    assert PlannerConfig().command_interface == "standard"
    with pytest.raises(PlannerConfigError, match="^command_interface: "):
        command_stream("full_state", "crazyswarm")


def test_node_without_the_package_exits_2_with_one_line():
    # The package is blocked in the child too (a sourced Crazyswarm2 workspace
    # would otherwise provide it); the node checks it before building the OCP.
    code = ("import sys; sys.modules['crazyflie_interfaces'] = None; "
            "from potgame_planner.ros.planner_node import main; sys.exit(main())")
    env = dict(os.environ, PYTHONPATH=str(SRC), ROS_DOMAIN_ID=str(DOMAIN_ID),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    res = subprocess.run([sys.executable, "-c", code, "--ros-args",
                          "-p", "command_interface:=crazyswarm2"],
                         env=env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip() == f"planner_node: bad configuration: {NOT_FOUND}"
    assert res.stdout == ""


@pytest.fixture
def ctx():
    """A private rclpy context on this file's domain (as test_planner_node.py does)."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN_ID)
    yield context
    rclpy.try_shutdown(context=context)


def test_node_without_the_package_is_a_config_error(no_cfi, ctx):
    with pytest.raises(PlannerConfigError) as e:
        PlannerNode(context=ctx, parameter_overrides=[
            Parameter("command_interface", value="crazyswarm2")])
    assert e.value.field == "command_interface" and str(e.value) == NOT_FOUND


def test_node_creates_full_state_publishers(fake_cfi, ctx, monkeypatch):
    """Up to publisher creation: rclpy refuses classes without generated type support."""
    created = []
    real = PlannerNode.create_publisher

    def spy(self, msg_type, topic, *args, **kwargs):
        created.append((msg_type, topic))
        return real(self, msg_type, topic, *args, **kwargs)

    monkeypatch.setattr(PlannerNode, "create_publisher", spy)
    children = set(mp.active_children())
    with pytest.raises(AttributeError, match="_TYPE_SUPPORT"):
        PlannerNode(context=ctx, parameter_overrides=[
            Parameter("command_interface", value="crazyswarm2")])
    # (Node itself creates /parameter_events first); rclpy refused the first drone's
    assert [c for c in created if c[1].startswith("/cf")] == [
        (FakeFullState, "/cf1/cmd_full_state")]
    # the solver worker started for this node was stopped
    assert set(mp.active_children()) <= children
