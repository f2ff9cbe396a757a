"""Message frame and time stamps, alike in both nodes.

Both nodes speak in the world frame ``world`` (ENU, m) and stamp messages
with the node clock (sim time under ``use_sim_time``), in seconds.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time as TimeMsg

WORLD_FRAME = "world"
"""``header.frame_id`` of every pose, setpoint and plan the nodes exchange."""


def time_msg(t: float) -> TimeMsg:
    """``builtin_interfaces/Time`` for ``t`` seconds (negative times clamp to 0)."""
    ns = max(0, int(round(t * 1e9)))
    return TimeMsg(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_seconds(stamp) -> float:
    """Seconds of a ``builtin_interfaces/Time``."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_world(header, t: float) -> None:
    """Fill a ``std_msgs/Header`` in place: stamp ``t`` (s) and frame ``world``."""
    header.stamp = time_msg(t)
    header.frame_id = WORLD_FRAME
