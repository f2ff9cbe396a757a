"""Parameter checks shared by both nodes (``planner_node``, ``sim_node``)."""
from __future__ import annotations

from difflib import get_close_matches
from typing import List, Tuple

from rclpy.node import Node

# Read by rclpy itself from the overrides, never declared by the node.
# (use_sim_time needs no exemption: every rclpy Node declares it.)
_RCLPY_PREFIXES = ("qos_overrides.",)


def undeclared_overrides(node: Node) -> List[str]:
    """Names given to ``node`` (params file, ``-p``, constructor) that it never declared.

    ROS 2 silently ignores such overrides, so a typo (``backnd: altro``) would
    leave the default in force; the nodes call this after declaring their
    parameters and refuse to start instead.  rclpy keeps the overrides in a
    private attribute (no public accessor in Jazzy); without it nothing is
    reported.

    Returns
    -------
    list of str
        Sorted undeclared names; empty when all were declared.
    """
    overrides = getattr(node, "_parameter_overrides", None) or {}
    return sorted(name for name in overrides
                  if not node.has_parameter(name) and not name.startswith(_RCLPY_PREFIXES))


def unknown_parameter_error(node: Node) -> Tuple[str, str] | None:
    """``(name, message)`` for the first undeclared override, or ``None``.

    The message suggests the closest declared name and lists any further
    unknown names, e.g. ``not a parameter of planner_node (did you mean
    'backend'?); ROS 2 would ignore it``.
    """
    unknown = undeclared_overrides(node)
    if not unknown:
        return None
    known = list(node.list_parameters([], 0).names)      # depth 0: every declared name

    def described(name: str) -> str:
        close = get_close_matches(name, known, n=1)
        return f" (did you mean {close[0]!r}?)" if close else ""

    first, rest = unknown[0], unknown[1:]
    message = f"not a parameter of {node.get_name()}{described(first)}"
    if rest:
        message += "; also unknown: " + ", ".join(f"{n!r}{described(n)}" for n in rest)
    return first, message + "; ROS 2 would ignore it, so the node refuses to start"
