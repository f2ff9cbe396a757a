"""Rates with Wilson 95 % score intervals, and the campaign summary.

For ``k`` events in ``n`` episodes the Wilson score interval at ``z = 1.96``
is ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with
``p = k/n``; 0 events in 1000 episodes bound the rate below 0.38 %.
"""
from __future__ import annotations

import math
from typing import Dict, Iterable, List

import numpy as np

Z95 = 1.959963984540054

OUTCOMES = ("arrived", "collision", "person_contact", "inside_keepout", "crashed",
            "rod_broke", "left_arena", "timeout")
"""Per-episode booleans that get a rate (``timeout``: ended at the time limit)."""


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval ``(low, high)`` of a rate ``k / n`` (``n >= 1``)."""
    if n <= 0:
        raise ValueError("wilson: need n >= 1")
    p = k / n
    denom = 1.0 + z * z / n
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, (centre - half) / denom), min(1.0, (centre + half) / denom)


def _flag(rec: dict, outcome: str) -> bool:
    if outcome == "timeout":
        return rec.get("end") == "time_limit"
    return bool(rec.get(outcome))


def rates(records: List[dict]) -> Dict[str, dict]:
    """``outcome -> {count, rate, wilson95: [low, high]}`` over ``records``."""
    n = len(records)
    out = {}
    for o in OUTCOMES:
        k = sum(1 for r in records if _flag(r, o))
        lo, hi = wilson(k, n)
        out[o] = {"count": k, "rate": round(k / n, 6), "wilson95": [round(lo, 6), round(hi, 6)]}
    return out


def _pcts(values: Iterable[float]) -> dict:
    v = np.asarray([x for x in values if x is not None], float)
    if not v.size:
        return {"p50": None, "p95": None, "max": None}
    return {"p50": float(np.percentile(v, 50)), "p95": float(np.percentile(v, 95)),
            "max": float(v.max())}


def summarize(records: List[dict], timings: List[dict]) -> dict:
    """The ``summary.json`` content.

    Parameters
    ----------
    records : list of dict
        ``episodes.jsonl`` lines (at least one).
    timings : list of dict
        ``timing.jsonl`` lines (wall times; may be empty).
    """
    records = sorted(records, key=lambda r: r["index"])
    fams = sorted({r["family"] for r in records})
    cycles = sum(r["cycles"] for r in records)
    misses = sum(r["deadline_misses"] for r in records)
    worst = [r["index"] for r in rank_worst(records)]
    return {
        "episodes": len(records),
        "overall": rates(records),
        "per_family": {f: {"episodes": sum(1 for r in records if r["family"] == f),
                           **rates([r for r in records if r["family"] == f])} for f in fams},
        "cycles": cycles, "deadline_misses": misses,
        "deadline_miss_rate": round(misses / cycles, 6) if cycles else None,
        "min_clearance_margin_m": min((r["min_clearance_margin_m"] for r in records
                                       if r["min_clearance_margin_m"] is not None),
                                      default=None),
        "collision_episodes": [r["index"] for r in records if r["collision"]],
        "crash_episodes": [r["index"] for r in records if r["crashed"]],
        "timeout_episodes": [r["index"] for r in records if r["end"] == "time_limit"],
        "worst_episodes": worst,
        "solve_wall_s": _pcts(x for t in timings for x in t.get("solve_wall_all_s", [])),
        "episode_wall_s": _pcts(t["wall_s"] for t in timings),
    }


def severity(rec: dict) -> tuple:
    """Sort key, most severe first: collision, crash, rod break, no arrival, margin."""
    margin = rec["min_clearance_margin_m"]
    return (not rec["collision"], not rec["crashed"], not rec["rod_broke"], rec["arrived"],
            math.inf if margin is None else margin, rec["index"])


def rank_worst(records: List[dict]) -> List[dict]:
    """Episodes from the most to the least severe (see :func:`severity`)."""
    return sorted(records, key=severity)
