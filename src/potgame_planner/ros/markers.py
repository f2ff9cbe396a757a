"""RViz markers of the planner's view (``/planner/markers``), frame ``world``.

Namespaces (one ``visualization_msgs/MarkerArray`` per planning cycle, every
marker with a 1 s lifetime so stale ones disappear):

- ``drones``: a sphere per drone at its measured position;
- ``drone_labels``: each drone's name above it (a swarm is unreadable without);
- ``drone_plans``: the drones' planned horizon (line strips);
- ``rod``: every rod between its two drones (measured positions), one marker
  per rod (id = its index);
- ``keepout``: each human's physical keep-out cylinder (radius, height);
- ``keepout_margin``: the cylinder inflated by the planner's margin;
- ``human_predictions``: the humans' predicted paths over the horizon.
"""
from __future__ import annotations

from typing import Dict, Mapping, Optional, Sequence

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..estimation import PoseSample
from ..setpoints import Plan
from .conversions import WORLD_FRAME, time_msg

_LIFETIME = Duration(sec=1, nanosec=0)


def _marker(ns: str, mid: int, mtype: int, t: float) -> Marker:
    m = Marker()
    m.header.frame_id = WORLD_FRAME
    m.header.stamp = time_msg(t)
    m.ns, m.id, m.type, m.action = ns, mid, mtype, Marker.ADD
    m.pose.orientation.w = 1.0
    m.lifetime = _LIFETIME
    return m


def _color(r, g, b, a) -> ColorRGBA:
    return ColorRGBA(r=float(r), g=float(g), b=float(b), a=float(a))


def _pt(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def planner_markers(t: float, drones: Mapping[str, PoseSample], humans: Mapping[str, PoseSample],
                    plan: Optional[Plan], rods: Sequence[tuple], keepout: Dict[str, float],
                    margin: float, human_heights: Dict[str, float]) -> MarkerArray:
    """Build the marker array of one cycle.

    Parameters
    ----------
    t : float
        Stamp (s).
    drones, humans : mapping name -> PoseSample
        Latest measured poses (missing names are skipped).
    plan : Plan or None
        Active plan (drone horizons and human predictions).
    rods : sequence of (str, str)
        The two drones of every rod (empty: none).
    keepout : dict name -> float
        Physical keep-out radius per human (m).
    margin : float
        Planner margin (m).
    human_heights : dict name -> float
        Body-centre height r per human (m); the cylinder is ``2 r`` tall.
    """
    out = MarkerArray()
    ms = out.markers
    for i, (name, s) in enumerate(sorted(drones.items())):
        m = _marker("drones", i, Marker.SPHERE, t)
        m.pose.position = _pt(s.position)
        m.scale.x = m.scale.y = m.scale.z = 0.12
        m.color = _color(0.1, 0.3, 0.9, 0.9)
        ms.append(m)
        m = _marker("drone_labels", i, Marker.TEXT_VIEW_FACING, t)
        m.pose.position = _pt((s.position[0], s.position[1], s.position[2] + 0.15))
        m.scale.z = 0.1                    # text height (m)
        m.color = _color(1.0, 1.0, 1.0, 0.9)
        m.text = name
        ms.append(m)
        if plan is not None and name in plan.states:
            m = _marker("drone_plans", i, Marker.LINE_STRIP, t)
            m.points = [_pt(x[:3]) for x in plan.states[name]]
            m.scale.x = 0.02
            m.color = _color(0.1, 0.6, 1.0, 0.9)
            ms.append(m)
    for i, rod in enumerate(rods):
        if len(rod) != 2 or not all(n in drones for n in rod):
            continue
        m = _marker("rod", i, Marker.LINE_LIST, t)
        m.points = [_pt(drones[rod[0]].position), _pt(drones[rod[1]].position)]
        m.scale.x = 0.02
        m.color = _color(0.3, 0.3, 0.3, 1.0)
        ms.append(m)
    for i, (name, s) in enumerate(sorted(humans.items())):
        r = keepout.get(name)
        h = 2.0 * human_heights.get(name, 1.0)
        if r is not None:
            for ns, radius, color in (("keepout", r, _color(0.9, 0.2, 0.2, 0.35)),
                                      ("keepout_margin", r + margin, _color(0.9, 0.6, 0.2, 0.15))):
                m = _marker(ns, i, Marker.CYLINDER, t)
                m.pose.position = _pt((s.position[0], s.position[1], 0.5 * h))
                m.scale.x = m.scale.y = 2.0 * radius
                m.scale.z = h
                m.color = color
                ms.append(m)
        if plan is not None and name in plan.states:
            m = _marker("human_predictions", i, Marker.LINE_STRIP, t)
            m.points = [_pt((x[0], x[1], 0.05)) for x in plan.states[name]]
            m.scale.x = 0.04
            m.color = _color(0.9, 0.1, 0.1, 0.9)
            ms.append(m)
    return out
