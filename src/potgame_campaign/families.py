"""Families of human behaviour: scripted people who do not react to the drones.

Every family turns a random generator and its parameter ranges into one or
more people, each a :class:`~potgame_sim.humans.TimedPath` plus the
parameters drawn for it.  Ranges are ``[low, high]`` (uniform draws; equal
ends = a constant); angles in degrees, distances in m, speeds in m/s, times
in s.  Geometry is relative to the drones' **corridor**: from the centroid
``S`` of the drones' (perturbed) starts to the centroid ``G`` of their goals,
unit vector ``u`` along it, ``n`` to its left, length ``L``.  A person meets
the drones when they reach a corridor point at the time the drones pass it
at ``nominal_drone_speed_mps`` (preset) plus ``meet_offset_s``; the start
delay follows (never negative).

Families and their default ranges (``config/campaigns/people.yaml`` repeats
them; a preset may narrow or widen any of them):

``crossing``
    Walks straight across the corridor.  ``crossing_fraction`` [0.25, 0.75]
    (where along ``L`` the paths cross), ``angle_deg`` [45, 135] (heading
    relative to ``u``, from a random side), ``approach_m`` [3, 5] (walk
    before the crossing point; 3 m beyond it after), ``meet_offset_s``
    [-1.5, 1.5], ``speed_mps`` [0.3, 1.5].
``head_on``
    Walks along the corridor toward the drones.  ``distance_m`` [3.5, 6]
    (start ahead of ``S`` along ``u``), ``lateral_m`` [-0.5, 0.5],
    ``heading_deg`` [-10, 10] (deviation from ``-u``), ``start_delay_s``
    [0, 2], ``speed_mps`` [0.3, 1.5]; walks ``distance_m + 4`` m.
``overtaking``
    Walks along the corridor from behind the drones, faster than them.
    ``behind_m`` [3, 3.5], ``lateral_m`` [-0.4, 0.4], ``heading_deg`` [-5, 5],
    ``start_delay_s`` [0, 1], ``speed_mps`` [1.2, 1.5]; walks to 3 m past ``G``.
``standing``
    Walks to a point of the corridor and stands there to the end.
    ``stop_fraction`` [0.3, 0.7] (along ``L``), ``stop_lateral_m`` [-0.3, 0.3],
    ``approach_deg`` [0, 360] (direction it comes from, relative to ``u``),
    ``approach_m`` [3, 5], ``meet_offset_s`` [-1, 1], ``speed_mps`` [0.3, 1.5].
``stop_and_go``
    A crossing (same parameters) with ``pauses`` [1, 3] (integer) stops of
    ``pause_s`` [0.5, 2.5] each, at random points of the first 80 % of the walk.
``sudden_turn``
    A crossing that turns ``turn_before_m`` [0, 2] m before the crossing
    point by ``turn_deg`` [45, 135] (random sign) and walks ``after_m`` [4, 6].
``group``
    ``size`` [2, 3] (integer) people crossing side by side, ``spacing_m``
    [0.7, 1.0] apart (perpendicular to their heading), same speed and delay;
    the other parameters are ``crossing``'s.
``mixed``
    ``count`` [0, 4] (integer) people, each from a family of ``members``
    (default every single-person family, equally likely) with that family's
    ranges from the preset (or its defaults).

Every person starts (and stands until their delay ends) at least
``min_start_distance_m`` (preset, default 3 m) from every drone: a start
closer than that is moved back along the first leg of the walk, and the
delay shortened by the extra walking time.  Speeds are 0.3-1.5 m/s
(the simulator's limit is 1.5 m/s).  Every start from standing (the delay's
end, each pause's end) accelerates at ``START_ACCEL_MPS2`` (2 m/s^2,
:func:`accelerate`) instead of jumping to speed (changed in session 4 of
issue 9: an instant 0 -> 1.3 m/s start next to a passing drone is not
escapable within a planning cycle, and no person starts so).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Dict, List, Mapping, Sequence

import numpy as np

from potgame_sim.humans import TimedPath

from .paths import walk

SINGLE = ("crossing", "head_on", "overtaking", "standing", "stop_and_go", "sudden_turn")
"""Families of one person (the default ``members`` of ``mixed``)."""

_CROSSING = {"crossing_fraction": (0.25, 0.75), "angle_deg": (45.0, 135.0),
             "approach_m": (3.0, 5.0), "meet_offset_s": (-1.5, 1.5), "speed_mps": (0.3, 1.5)}

DEFAULTS: Dict[str, Dict[str, tuple]] = {
    "crossing": dict(_CROSSING),
    "head_on": {"distance_m": (3.5, 6.0), "lateral_m": (-0.5, 0.5), "heading_deg": (-10.0, 10.0),
                "start_delay_s": (0.0, 2.0), "speed_mps": (0.3, 1.5)},
    "overtaking": {"behind_m": (3.0, 3.5), "lateral_m": (-0.4, 0.4), "heading_deg": (-5.0, 5.0),
                   "start_delay_s": (0.0, 1.0), "speed_mps": (1.2, 1.5)},
    "standing": {"stop_fraction": (0.3, 0.7), "stop_lateral_m": (-0.3, 0.3),
                 "approach_deg": (0.0, 360.0), "approach_m": (3.0, 5.0),
                 "meet_offset_s": (-1.0, 1.0), "speed_mps": (0.3, 1.5)},
    "stop_and_go": {**_CROSSING, "pauses": (1, 3), "pause_s": (0.5, 2.5)},
    "sudden_turn": {**_CROSSING, "turn_before_m": (0.0, 2.0), "turn_deg": (45.0, 135.0),
                    "after_m": (4.0, 6.0)},
    "group": {**_CROSSING, "size": (2, 3), "spacing_m": (0.7, 1.0)},
    "mixed": {"count": (0, 4)},
}
"""Default ranges per family (see the module docstring)."""

INTEGER_PARAMS = {"pauses", "size", "count"}
"""Parameters drawn as integers (inclusive ranges)."""

MAX_SPEED_MPS = 1.5
"""The fastest scripted walk (the simulator's limit)."""

START_ACCEL_MPS2 = 2.0
"""How fast a standing person gets up to walking speed (m/s^2; see :func:`accelerate`)."""

_RAMP_KNOTS = 4
"""Linear pieces of each start-up (a TimedPath is piecewise linear)."""


@dataclass(frozen=True)
class Corridor:
    """The drones' corridor of one episode.

    Attributes
    ----------
    start, goal : ndarray (2,)
        Centroids of the drones' starts and goals (m).
    drone_starts : ndarray (N, 2)
        Every drone's start (m), for the start-distance rule.
    speed_mps : float
        Nominal drone speed along the corridor (m/s), for meeting times.
    min_start_distance_m : float
    """

    start: np.ndarray
    goal: np.ndarray
    drone_starts: np.ndarray
    speed_mps: float
    min_start_distance_m: float

    @property
    def length(self) -> float:
        return float(np.hypot(*(self.goal - self.start)))

    @property
    def u(self) -> np.ndarray:
        d = self.goal - self.start
        n = float(np.hypot(*d))
        return d / n if n > 1e-9 else np.array([1.0, 0.0])

    @property
    def n(self) -> np.ndarray:
        u = self.u
        return np.array([-u[1], u[0]])

    def point(self, along: float, lateral: float = 0.0) -> np.ndarray:
        """``S + along u + lateral n`` (m)."""
        return self.start + along * self.u + lateral * self.n

    def direction(self, deg: float) -> np.ndarray:
        """Unit vector at ``deg`` degrees from ``u`` (counter-clockwise)."""
        a = math.radians(deg)
        return math.cos(a) * self.u + math.sin(a) * self.n


@dataclass
class Person:
    """One scripted person: family, drawn parameters and path."""

    family: str
    params: dict
    path: TimedPath


def _draw(rng: np.random.Generator, ranges: Mapping[str, tuple], name: str):
    lo, hi = ranges[name]
    if name in INTEGER_PARAMS:
        return int(rng.integers(int(lo), int(hi) + 1))
    return float(rng.uniform(lo, hi)) if hi > lo else float(lo)


def _draw_all(rng, ranges, names) -> dict:
    return {k: _draw(rng, ranges, k) for k in names}


def _keep_away(points: np.ndarray, delay: float, speed: float, c: Corridor):
    """Move the start back along the first leg until every drone is far enough."""
    pts = np.array(points, float)
    lead = pts[1] - pts[0] if len(pts) > 1 else np.zeros(2)
    norm = float(np.hypot(*lead))
    back = -lead / norm if norm > 1e-9 else -c.u
    extra = 0.0
    while np.min(np.linalg.norm(c.drone_starts - (pts[0] + extra * back), axis=1)) \
            < c.min_start_distance_m:
        extra += 0.05
        if extra > 50.0:
            raise ValueError("cannot place a person far enough from the drones")
    if extra > 0:
        pts = np.vstack([pts[0] + extra * back, pts[1:]]) if norm > 1e-9 else \
            np.vstack([pts[0] + extra * back, pts])
        delay = max(0.0, delay - extra / speed)
    return pts, delay, extra


def accelerate(path: TimedPath, accel_mps2: float = START_ACCEL_MPS2) -> TimedPath:
    """``path`` with every start from standing (the first leg, each leg after a
    pause) at constant acceleration ``accel_mps2`` instead of a jump to speed.

    No person goes from standing to 1.5 m/s in an instant (the walks of the
    first campaigns did); 2 m/s^2 is brisk (0 -> 1.5 m/s in 0.75 s, over
    0.56 m).  The start-up is a parabola in ``_RAMP_KNOTS`` linear pieces
    beginning when the walk began (the delay's end, the pause's end); the
    rest of the walk comes later by the time it loses (``v / (2 a)``, at
    most 0.375 s per start).  Legs after a walking knot (turns) are
    unchanged.

    Parameters
    ----------
    path : TimedPath
    accel_mps2 : float
        Acceleration (> 0) of each start-up.

    Returns
    -------
    TimedPath
    """
    T, P = path.times, path.points
    times, knots = [float(T[0])], [P[0].copy()]
    lag = 0.0                   # by how much the knots after a start-up come later
    for k in range(1, len(T)):
        d = P[k] - P[k - 1]
        length = float(np.hypot(*d))
        standing_before = k == 1 or float(np.hypot(*(P[k - 1] - P[k - 2]))) == 0.0
        if length == 0.0 or not standing_before:
            times.append(float(T[k]) + lag)
            knots.append(P[k].copy())
            continue
        v = length / float(T[k] - T[k - 1])
        ramp = min(v * v / (2.0 * accel_mps2), length)        # m of start-up
        tau = math.sqrt(2.0 * ramp / accel_mps2)               # s of start-up
        start = times[-1]
        u = d / length
        for i in range(1, _RAMP_KNOTS + 1):
            ti = tau * i / _RAMP_KNOTS
            times.append(start + ti)
            knots.append(P[k - 1] + 0.5 * accel_mps2 * ti * ti * u)
        if length - ramp > 1e-9:
            times.append(start + tau + (length - ramp) / v)
            knots.append(P[k].copy())
        else:
            knots[-1] = P[k].copy()
        lag += tau + (length - ramp) / v - length / v
    return TimedPath(times, knots)


def _meeting_delay(c: Corridor, along: float, walk_m: float, speed: float,
                   offset: float) -> float:
    return max(0.0, along / c.speed_mps + offset - walk_m / speed)


def _crossing_line(rng, p: dict, c: Corridor):
    """Approach start, crossing point and heading of a crossing-like walk."""
    side = 1.0 if rng.uniform() < 0.5 else -1.0
    p["side"] = side
    cross = c.point(p["crossing_fraction"] * c.length)
    heading = c.direction(side * p["angle_deg"])
    return cross - p["approach_m"] * heading, cross, heading


def _finish(family: str, p: dict, pts, speed: float, delay: float, c: Corridor,
            pauses: Sequence[tuple] = ()) -> Person:
    # moving the start back keeps the knot indices of the pauses
    pts, delay, extra = _keep_away(np.asarray(pts, float), delay, speed, c)
    if extra > 0:
        p["moved_back_m"] = round(extra, 3)
    p["start_delay_s"] = round(delay, 6)
    return Person(family, {k: (round(v, 6) if isinstance(v, float) else v)
                           for k, v in p.items()}, accelerate(walk(pts, speed, delay, pauses)))


def crossing(rng, ranges, c: Corridor) -> List[Person]:
    p = _draw_all(rng, ranges, ("crossing_fraction", "angle_deg", "approach_m",
                                "meet_offset_s", "speed_mps"))
    start, cross, heading = _crossing_line(rng, p, c)
    v = p["speed_mps"]
    delay = _meeting_delay(c, p["crossing_fraction"] * c.length, p["approach_m"], v,
                           p["meet_offset_s"])
    return [_finish("crossing", p, [start, cross, cross + 3.0 * heading], v, delay, c)]


def head_on(rng, ranges, c: Corridor) -> List[Person]:
    p = _draw_all(rng, ranges, ("distance_m", "lateral_m", "heading_deg", "start_delay_s",
                                "speed_mps"))
    start = c.point(p["distance_m"], p["lateral_m"])
    heading = c.direction(180.0 + p["heading_deg"])
    end = start + (p["distance_m"] + 4.0) * heading
    return [_finish("head_on", p, [start, end], p["speed_mps"], p["start_delay_s"], c)]


def overtaking(rng, ranges, c: Corridor) -> List[Person]:
    p = _draw_all(rng, ranges, ("behind_m", "lateral_m", "heading_deg", "start_delay_s",
                                "speed_mps"))
    start = c.point(-p["behind_m"], p["lateral_m"])
    heading = c.direction(p["heading_deg"])
    end = start + (p["behind_m"] + c.length + 3.0) * heading
    return [_finish("overtaking", p, [start, end], p["speed_mps"], p["start_delay_s"], c)]


def standing(rng, ranges, c: Corridor) -> List[Person]:
    p = _draw_all(rng, ranges, ("stop_fraction", "stop_lateral_m", "approach_deg",
                                "approach_m", "meet_offset_s", "speed_mps"))
    stop = c.point(p["stop_fraction"] * c.length, p["stop_lateral_m"])
    start = stop + p["approach_m"] * c.direction(p["approach_deg"])
    v = p["speed_mps"]
    delay = _meeting_delay(c, p["stop_fraction"] * c.length, p["approach_m"], v,
                           p["meet_offset_s"])
    return [_finish("standing", p, [start, stop], v, delay, c)]


def stop_and_go(rng, ranges, c: Corridor) -> List[Person]:
    p = _draw_all(rng, ranges, ("crossing_fraction", "angle_deg", "approach_m",
                                "meet_offset_s", "speed_mps", "pauses"))
    start, cross, heading = _crossing_line(rng, p, c)
    total = p["approach_m"] + 3.0
    where = np.sort(rng.uniform(0.05, 0.8, size=p["pauses"])) * total
    waits = [float(rng.uniform(*ranges["pause_s"])) for _ in range(p["pauses"])]
    p["pause_at_m"] = [round(float(w), 6) for w in where]
    p["pause_s"] = [round(w, 6) for w in waits]
    v = p["speed_mps"]
    # a pause before the crossing point makes the person later: the delay ignores it
    delay = _meeting_delay(c, p["crossing_fraction"] * c.length, p["approach_m"], v,
                           p["meet_offset_s"])
    pts = [start] + [start + float(w) * heading for w in where] + [cross + 3.0 * heading]
    return [_finish("stop_and_go", p, pts, v, delay, c,
                    [(k + 1, s) for k, s in enumerate(waits)])]


def sudden_turn(rng, ranges, c: Corridor) -> List[Person]:
    p = _draw_all(rng, ranges, ("crossing_fraction", "angle_deg", "approach_m",
                                "meet_offset_s", "speed_mps", "turn_before_m", "turn_deg",
                                "after_m"))
    start, cross, heading = _crossing_line(rng, p, c)
    p["turn_sign"] = 1.0 if rng.uniform() < 0.5 else -1.0
    before = min(p["turn_before_m"], p["approach_m"] - 0.5)
    turn = cross - before * heading
    a = math.radians(p["turn_sign"] * p["turn_deg"])
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    end = turn + p["after_m"] * (rot @ heading)
    v = p["speed_mps"]
    delay = _meeting_delay(c, p["crossing_fraction"] * c.length, p["approach_m"], v,
                           p["meet_offset_s"])
    return [_finish("sudden_turn", p, [start, turn, end], v, delay, c)]


def group(rng, ranges, c: Corridor) -> List[Person]:
    p = _draw_all(rng, ranges, ("crossing_fraction", "angle_deg", "approach_m",
                                "meet_offset_s", "speed_mps", "size", "spacing_m"))
    start, cross, heading = _crossing_line(rng, p, c)
    side = np.array([-heading[1], heading[0]])
    v = p["speed_mps"]
    delay = _meeting_delay(c, p["crossing_fraction"] * c.length, p["approach_m"], v,
                           p["meet_offset_s"])
    offsets = (np.arange(p["size"]) - 0.5 * (p["size"] - 1)) * p["spacing_m"]
    # one shared move-back keeps the group side by side
    back = max(_keep_away(np.array([start + o * side, cross + o * side]), 0.0, v, c)[2]
               for o in offsets)
    if back > 0:
        p["moved_back_m"] = round(back, 3)
    start = start - back * heading
    delay = max(0.0, delay - back / v)
    p["start_delay_s"] = round(delay, 6)
    params = {k: (round(x, 6) if isinstance(x, float) else x) for k, x in p.items()}
    return [Person("group", dict(params, member=k),
                   accelerate(walk([start + o * side, cross + o * side,
                                    cross + 3.0 * heading + o * side], v, delay)))
            for k, o in enumerate(offsets)]


GENERATORS: Dict[str, Callable] = {
    "crossing": crossing, "head_on": head_on, "overtaking": overtaking, "standing": standing,
    "stop_and_go": stop_and_go, "sudden_turn": sudden_turn, "group": group,
}


def draw_people(rng: np.random.Generator, family: str, ranges: Mapping[str, Mapping],
                corridor: Corridor, members: Sequence[str] = SINGLE) -> List[Person]:
    """The people of one episode of ``family``.

    Parameters
    ----------
    rng : numpy.random.Generator
    family : str
        A key of :data:`DEFAULTS`.
    ranges : mapping family -> mapping param -> (low, high)
        Every family's ranges (the preset's, defaults filled in).
    corridor : Corridor
    members : sequence of str
        ``mixed`` only: the families its people come from.
    """
    if family == "mixed":
        count = _draw(rng, ranges["mixed"], "count")
        out: List[Person] = []
        for _ in range(count):
            member = members[int(rng.integers(len(members)))]
            out += GENERATORS[member](rng, ranges[member], corridor)
        return out
    return GENERATORS[family](rng, ranges[family], corridor)
