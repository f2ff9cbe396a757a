"""The campaign's walks: constant speed through points, with pauses.

:func:`walk` builds the :class:`potgame_sim.humans.TimedPath` (knots
``(t, x, y)``, the simulator's time-stamped human path) that a family of
:mod:`potgame_campaign.families` draws: a start delay, legs at one speed,
and stops at chosen corners.

World frame (ENU), metres, seconds of sim time.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from potgame_sim.humans import TimedPath


def walk(points, speed_mps: float, start_delay_s: float = 0.0,
         pauses: Sequence[tuple[int, float]] = ()) -> TimedPath:
    """A constant-speed walk through ``points`` with optional pauses.

    Parameters
    ----------
    points : array_like, shape (K, 2)
        Polyline in m (K >= 1).  A repeated point adds no knot (a path's
        knot times increase strictly).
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
        leg = float(np.hypot(*(pts[k] - pts[k - 1])))
        if leg > 0.0:
            times.append(times[-1] + leg / float(speed_mps))
            knots.append(pts[k])
        if dwell.get(k, 0.0) > 0 and k < len(pts) - 1:
            times.append(times[-1] + float(dwell[k]))
            knots.append(pts[k])
    return TimedPath(times, knots)
