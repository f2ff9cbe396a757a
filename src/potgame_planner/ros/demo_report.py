"""The demo summary's measures that need no ROS: percentiles, certification, guardian.

:func:`certification_summary` reads the planner's ``/planner/status``
messages (dicts, in arrival order); :func:`guardian_summary` reads the
guardian's hand-over records (``/guardian/status``).  Both are pure
functions so that they can be tested on synthetic message lists.
"""
from __future__ import annotations

from bisect import bisect_right
from typing import Dict, Iterable, List, Optional, Tuple

import numpy as np

CERTIFICATION_COUNTERS = ("plans_adopted", "plans_certified", "plans_not_certified",
                          "certification_pending")
"""Counters the planner reports in ``/planner/status`` when it certifies in flight."""
NOT_REPORTED = "certification not reported by the planner"


def percentiles(values: Iterable[Optional[float]]) -> dict:
    """``{"p50", "p95", "max", "n"}`` of the values that are not None (None when empty)."""
    v = np.asarray([x for x in values if x is not None], float)
    if v.size == 0:
        return {"p50": None, "p95": None, "max": None, "n": 0}
    return {"p50": round(float(np.percentile(v, 50)), 5),
            "p95": round(float(np.percentile(v, 95)), 5),
            "max": round(float(v.max()), 5), "n": int(v.size)}


def certification_summary(status: List[dict]) -> dict:
    """Certified fraction, latency and the not-certified plans, from the planner's status.

    Parameters
    ----------
    status : list of dict
        ``/planner/status`` messages in arrival order.  A planner that
        certifies its plans in flight reports the counters
        :data:`CERTIFICATION_COUNTERS` (cumulative) and ``certificate``:
        ``{"plan_stamp": float (s), "certified": bool or None, "nash_gap":
        float or None, "latency_s": float or None (s from adoption to the
        verdict), "reason": str}`` for its most recent verdict, repeated
        until the next one.

    Returns
    -------
    dict
        ``reported`` (False when no message carries the counters: then
        ``certified_fraction`` is None and ``note`` says why), and when
        reported: ``certified_fraction`` (plans_certified / plans_adopted of
        the newest message with the counters; None when nothing was
        adopted), the four counters, ``latency_s`` (percentiles over the
        distinct verdicts seen, one per ``plan_stamp``), ``verdicts_seen``,
        ``not_certified`` (each verdict whose ``certified`` is not True:
        ``plan_stamp``, ``certified``, ``nash_gap``, ``reason``, by stamp)
        and ``not_certified_reasons`` (reason -> count).
    """
    last = next((s for s in reversed(status)
                 if all(k in s for k in CERTIFICATION_COUNTERS)), None)
    if last is None:
        return {"reported": False, "certified_fraction": None, "note": NOT_REPORTED}
    verdicts: Dict[float, dict] = {}
    for s in status:
        c = s.get("certificate")
        if isinstance(c, dict) and c.get("plan_stamp") is not None:
            verdicts[float(c["plan_stamp"])] = c          # the newest word on each plan
    adopted = last["plans_adopted"]
    counters = {k: last[k] for k in CERTIFICATION_COUNTERS}
    failed = [{"plan_stamp": stamp, "certified": c.get("certified"),
               "nash_gap": c.get("nash_gap"), "reason": c.get("reason", "")}
              for stamp, c in sorted(verdicts.items()) if c.get("certified") is not True]
    reasons: Dict[str, int] = {}
    for f in failed:
        reasons[f["reason"]] = reasons.get(f["reason"], 0) + 1
    return {
        "reported": True,
        "certified_fraction": (round(counters["plans_certified"] / adopted, 4)
                               if adopted else None),
        **counters,
        "latency_s": percentiles(c.get("latency_s") for c in verdicts.values()),
        "verdicts_seen": len(verdicts),
        "not_certified": failed,
        "not_certified_reasons": reasons,
    }


PAUSE_BELOW_S = 0.1
"""Sim time (s) below which a hand-over's silence counts as the simulator's pause:
two setpoint periods at the planner's 20 Hz."""


def _sim_time_at(clock, t: float) -> Optional[float]:
    """Sim time of the newest ``/clock`` that arrived at or before monotonic time ``t``."""
    i = bisect_right([c[0] for c in clock], t) - 1
    return clock[i][1] if i >= 0 else None


def guardian_summary(handovers: List[dict], clock: List[Tuple[float, float]],
                     alive_at_end: bool, exit_code: Optional[int],
                     stalls: Optional[dict] = None,
                     pause_below_s: float = PAUSE_BELOW_S) -> dict:
    """The guardian's hand-overs: in flight, while the simulator paused, after its end.

    The guardian counts silence on the steady wall clock; the planner streams
    on the simulator's clock.  On hardware the two run together.  Here the
    simulator can stall (a loaded machine) or stop (the end of the run), and
    the planner's setpoints stop with it: the guardian then hands over
    although the planner did nothing wrong.  Each hand-over is therefore
    placed by what the simulator's clock did during its silence.

    Parameters
    ----------
    handovers : list of dict
        The guardian's records (its latest ``/guardian/status`` list): each
        with ``drone``, ``reason``, ``t`` (the guardian's steady clock, s:
        CLOCK_MONOTONIC, the clock of Python's ``time.monotonic``),
        ``silence_s`` and the service outcomes.
    clock : list of (float, float)
        Every ``/clock`` the demo received: ``(time.monotonic(), sim time)``
        in s, in arrival order.
    alive_at_end : bool
        The guardian was still running when the simulator exited.
    exit_code : int or None
    stalls : dict, optional
        The guardian's own stalls: ``stall_count`` and ``longest_stall_s`` (s).
    pause_below_s : float
        A hand-over whose silence saw less sim time pass than this (s) was
        caused by the simulator's pause.

    Returns
    -------
    dict
        ``handovers``: the count in flight with the simulator's clock
        running (the planner really went silent: 0 in a healthy run);
        ``details``: those records, each with ``sim_advance_s`` (sim time
        passed during its silence); ``handovers_sim_paused`` (count) and
        ``paused_details``; ``handovers_after_sim_end`` (after the last
        ``/clock``: the run's wind-down); ``own_stalls`` (count) and
        ``longest_own_stall_s`` (None without one); ``alive_at_end``,
        ``exit_code``.
        A record without a time, or any record when no ``/clock`` arrived,
        counts as in flight (nothing is hidden).
    """
    clock = list(clock)
    end = clock[-1][0] if clock else None
    flight, paused, after = [], [], []
    for h in handovers:
        t, silence = h.get("t"), h.get("silence_s")
        if end is None or t is None:
            flight.append(dict(h, sim_advance_s=None))
            continue
        if t > end:
            after.append(h)
            continue
        now = _sim_time_at(clock, t)
        before = _sim_time_at(clock, t - (silence or 0.0))
        advance = None if now is None or before is None else round(now - before, 4)
        record = dict(h, sim_advance_s=advance)
        (paused if advance is not None and advance < pause_below_s else flight).append(record)
    return {"handovers": len(flight), "details": flight,
            "handovers_sim_paused": len(paused), "paused_details": paused,
            "handovers_after_sim_end": len(after),
            "own_stalls": int((stalls or {}).get("stall_count") or 0),
            "longest_own_stall_s": (stalls or {}).get("longest_stall_s") or None,
            "alive_at_end": bool(alive_at_end), "exit_code": exit_code}


LIFECYCLE = ("on_ground", "taking_off", "streaming", "landing", "landed")
"""The phases a floor-to-floor flight passes through, in order (the simulator's names)."""


def lifecycle_summary(phase_log: Dict[str, List[dict]] | None, from_floor: bool) -> dict:
    """Did every drone go on the floor -> take-off -> planned flight -> landing -> landed?

    Parameters
    ----------
    phase_log : dict drone -> list of {"phase": str, "t": float}
        The simulator monitor's phase log (sim time, s), in time order.
    from_floor : bool
        The run started on the floor (else only the flight is expected).

    Returns
    -------
    dict
        ``confirmed`` (bool, or None without a log), ``expected`` (the phase
        sequence), and per drone the sim time each expected phase first began
        (``None`` if it never did) and ``order_ok``.
    """
    expected = LIFECYCLE if from_floor else ("streaming",)
    if not phase_log:
        return {"confirmed": None, "expected": list(expected), "drones": {}}
    drones = {}
    for name, log in phase_log.items():
        first = {}
        for entry in log:
            first.setdefault(entry.get("phase"), entry.get("t"))
        times = [first.get(p) for p in expected]
        order_ok = all(t is not None for t in times) and times == sorted(times)
        drones[name] = {"phases": dict(zip(expected, times)), "order_ok": order_ok}
    return {"confirmed": all(d["order_ok"] for d in drones.values()),
            "expected": list(expected), "drones": drones}
