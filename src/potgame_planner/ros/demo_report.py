"""The demo summary's measures that need no ROS: percentiles, certification, guardian.

:func:`certification_summary` reads the planner's ``/planner/status``
messages (dicts, in arrival order); :func:`guardian_summary` reads the
guardian's hand-over records (``/guardian/status``).  Both are pure
functions so that they can be tested on synthetic message lists.
"""
from __future__ import annotations

from typing import Dict, Iterable, List, Optional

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


def guardian_summary(handovers: List[dict], clock_end_t: Optional[float],
                     alive_at_end: bool, exit_code: Optional[int]) -> dict:
    """The guardian's hand-overs, split into those during the flight and after it.

    Parameters
    ----------
    handovers : list of dict
        The guardian's records (its latest ``/guardian/status`` list): each
        with ``drone``, ``reason``, ``t`` (the guardian's steady clock, s:
        CLOCK_MONOTONIC, the clock of Python's ``time.monotonic``) and the
        service outcomes.
    clock_end_t : float or None
        ``time.monotonic()`` when the demo received the simulator's last
        ``/clock`` (None: never; then every hand-over counts as in flight).  When the simulator stops, its clock stops
        and with it the planner's sim-time setpoint timer, so the guardian
        sees silence and hands over ``silence_timeout_s`` later: a hand-over
        after the clock's end is the run's wind-down, not a fault in flight.
    alive_at_end : bool
        The guardian was still running when the simulator exited.
    exit_code : int or None

    Returns
    -------
    dict
        ``handovers`` (count while the simulator's clock ran), ``details``
        (those records), ``handovers_after_sim_end`` (count),
        ``alive_at_end``, ``exit_code``.
    """
    # without a clock end or a time, a hand-over counts as in flight (nothing hidden)
    during = [h for h in handovers
              if clock_end_t is None or h.get("t") is None or h["t"] <= clock_end_t]
    return {"handovers": len(during), "details": during,
            "handovers_after_sim_end": len(handovers) - len(during),
            "alive_at_end": bool(alive_at_end), "exit_code": exit_code}
