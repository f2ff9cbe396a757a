"""Time-stamped walking paths of scripted people (pure NumPy, no PyBullet).

A :class:`TimedPath` is a piecewise-linear map from time to a horizontal
position, given by knots ``(t_k, x_k, y_k)``: the person stands at the first
knot until ``t_0``, walks straight between consecutive knots at the speed
they imply, and stands at the last knot after ``t_K``.  Two knots at the same
place with different times are a pause (stop-and-go).  Its :meth:`at` has the
signature of :class:`potgame_sim.humans.WalkPath.at`, so a simulated human
body can follow it (see :mod:`potgame_campaign.adapter`).

World frame (ENU), metres, seconds of sim time.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

_EPS = 1e-12


class TimedPath:
    """A piecewise-linear, time-stamped horizontal path.

    Parameters
    ----------
    times : array_like, shape (K,)
        Knot times in s, non-decreasing.
    points : array_like, shape (K, 2)
        Knot positions in m.

    Raises
    ------
    ValueError
        Fewer than one knot, mismatched shapes, decreasing times, or a
        non-finite value.
    """

    def __init__(self, times, points) -> None:
        t = np.asarray(times, float).reshape(-1)
        p = np.asarray(points, float).reshape(-1, 2)
        if t.size < 1 or p.shape[0] != t.size:
            raise ValueError(f"TimedPath: {t.size} times but {p.shape[0]} points")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
            raise ValueError("TimedPath: non-finite knot")
        if np.any(np.diff(t) < 0):
            raise ValueError("TimedPath: knot times must not decrease")
        self.times, self.points = t, p
        # heading of every segment; standing segments inherit the last walking one
        headings, last = [], None
        for k in range(t.size - 1):
            d = p[k + 1] - p[k]
            if float(np.hypot(*d)) > _EPS and t[k + 1] - t[k] > _EPS:
                last = math.atan2(d[1], d[0])
            headings.append(last)
        first = next((h for h in headings if h is not None), 0.0)
        self._headings = [first if h is None else h for h in headings]
        self._first_heading = first

    @property
    def start(self) -> np.ndarray:
        """Position at t = 0 (m), shape (2,)."""
        return self.points[0].copy()

    @property
    def end(self) -> np.ndarray:
        """Final position (m), shape (2,)."""
        return self.points[-1].copy()

    @property
    def duration(self) -> float:
        """Time of the last knot (s)."""
        return float(self.times[-1])

    def max_speed(self) -> float:
        """Largest speed over any segment (m/s)."""
        dt = np.diff(self.times)
        dp = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        moving = dt > _EPS
        return float(np.max(dp[moving] / dt[moving])) if np.any(moving) else 0.0

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Position (m, (2,)), velocity (m/s, (2,)) and heading (rad) at time ``t`` (s)."""
        ts, ps = self.times, self.points
        if t <= ts[0] or ts.size == 1:
            return ps[0].copy(), np.zeros(2), self._first_heading
        if t >= ts[-1]:
            return ps[-1].copy(), np.zeros(2), self._headings[-1]
        k = int(np.searchsorted(ts, t, side="right") - 1)
        k = min(max(k, 0), ts.size - 2)
        span = ts[k + 1] - ts[k]
        if span <= _EPS:
            return ps[k + 1].copy(), np.zeros(2), self._headings[k]
        vel = (ps[k + 1] - ps[k]) / span
        return ps[k] + vel * (t - ts[k]), vel, self._headings[k]

    def to_list(self) -> list:
        """``[[t, x, y], ...]`` (JSON-ready)."""
        return [[float(t), float(x), float(y)] for t, (x, y) in zip(self.times, self.points)]

    @classmethod
    def from_list(cls, knots: Sequence[Sequence[float]]) -> "TimedPath":
        """Inverse of :meth:`to_list`."""
        k = np.asarray(knots, float).reshape(-1, 3)
        return cls(k[:, 0], k[:, 1:])


def walk(points, speed_mps: float, start_delay_s: float = 0.0,
         pauses: Sequence[tuple[int, float]] = ()) -> TimedPath:
    """A constant-speed walk through ``points`` with optional pauses.

    Parameters
    ----------
    points : array_like, shape (K, 2)
        Polyline in m (K >= 1).
    speed_mps : float
        Walking speed (> 0) between points.
    start_delay_s : float
        Time standing at the first point before walking (s).
    pauses : sequence of (int, float)
        ``(k, seconds)``: stand ``seconds`` at ``points[k]`` (``0 < k < K-1``)
        before walking on.

    Returns
    -------
    TimedPath
    """
    pts = np.asarray(points, float).reshape(-1, 2)
    dwell = dict(pauses)
    times, knots = [float(start_delay_s)], [pts[0]]
    for k in range(1, len(pts)):
        times.append(times[-1] + float(np.hypot(*(pts[k] - pts[k - 1]))) / float(speed_mps))
        knots.append(pts[k])
        if dwell.get(k, 0.0) > 0 and k < len(pts) - 1:
            times.append(times[-1] + float(dwell[k]))
            knots.append(pts[k])
    return TimedPath(times, knots)
