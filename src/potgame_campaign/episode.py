"""One episode: its draws from (seed, index), its lockstep run, its outcome record.

An episode is fully determined by the preset, the campaign seed and its
index: every draw comes from ``numpy.random.default_rng([seed, index])`` in
a fixed order (family, drone offsets, disturbance, people).

Outcome (one line of ``episodes.jsonl``, see :func:`run_episode`):

- ``clearance``: per person, the smallest horizontal distance from a drone
  centre to the person's axis while that drone is below the person's
  height (m), and its margin to the keep-out radius (negative = inside);
- ``collision``: a drone centre inside a person's keep-out cylinder
  (``inside_keepout``), or physical contact (PyBullet contact points after a
  physics step) between a drone or the rod and a person or another drone
  (``contacts``: ``[a, b, first time]``);
- ``crashed`` (the simulator's monitor: below 3 cm or tilted > 80 deg),
  ``rod_broke``, ``left_arena`` (the simulator's monitor: a drone's body
  beyond a face of the box of one of the scenario's ``arena`` constraints,
  first time in ``left_arena_time_s``; ``null``: the scenario has no arena);
- ``deadline_misses``: cycles whose latency exceeded ``period_s``;
  ``modes``: cycles per planner mode after the cycle; ``statuses``: per
  solver status; ``latency_s``: p50/p95/max of the applied latencies.

Wall-clock facts (episode wall time, solve wall times, the in-flight
certificate counts) are returned
separately (``timing``), so that with a fixed latency the outcome record is
identical on every machine and worker count.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Dict, List

import numpy as np

from . import adapter
from .families import Corridor, Person, draw_people
from .lockstep import StepRecord, effective_config, run_lockstep
from .preset import Preset

TRACK_EVERY_S = 0.1
"""Sampling period of the stored paths (s)."""


def _sig(x, digits: int = 6):
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x) or x == 0.0:
        return x if math.isfinite(x) else None
    return float(f"{x:.{digits}g}")


@dataclass
class EpisodeDraw:
    """The random part of one episode."""

    seed: int
    index: int
    family: str
    starts: Dict[str, np.ndarray]
    goals: Dict[str, np.ndarray]
    drone_offsets: dict
    disturbance: dict
    people: List[Person]

    @property
    def named_people(self) -> list:
        return [(f"h{k + 1}", p.path) for k, p in enumerate(self.people)]

    def params(self) -> dict:
        """The drawn parameters (JSON-ready)."""
        return {"drone_offsets": self.drone_offsets, "disturbance": self.disturbance,
                "people": [dict(name=f"h{k + 1}", family=p.family, **p.params,
                                path=[[_sig(v, 7) for v in knot] for knot in p.path.to_list()])
                           for k, p in enumerate(self.people)]}


def draw_episode(preset: Preset, base: adapter.BaseScene, seed: int, index: int) -> EpisodeDraw:
    """Draw episode ``index`` of the campaign with ``seed``."""
    rng = np.random.default_rng([seed, index])
    fams = sorted(preset.weights)
    family = fams[int(rng.choice(len(fams), p=[preset.weights[f] for f in fams]))]
    d = preset.data["drones"]
    starts, goals, offsets = {}, {}, {}
    for group in base.rigid_groups:
        so = np.array([*rng.uniform(-d["start_xy_m"], d["start_xy_m"], 2),
                       rng.uniform(-d["start_z_m"], d["start_z_m"])])
        go = np.array([*rng.uniform(-d["goal_xy_m"], d["goal_xy_m"], 2),
                       rng.uniform(-d["goal_z_m"], d["goal_z_m"])])
        offsets["+".join(group)] = {"start": [_sig(v) for v in so], "goal": [_sig(v) for v in go]}
        for n in group:
            starts[n] = base.starts[n] + so
            goals[n] = base.goals[n] + go
    dist = preset.data["disturbance"]
    disturbance = {}
    if rng.uniform() < dist["probability"]:
        disturbance = {k: _sig(rng.uniform(*dist[k]))
                       for k in ("gust_std_n", "pose_noise_std_m", "yaw_noise_std_rad")}
        disturbance.update(gust_tau_s=dist["gust_tau_s"], seed=int(rng.integers(2**31 - 1)))
    starts_xy = np.array([starts[n][:2] for n in base.drones])
    goals_xy = np.array([goals[n][:2] for n in base.drones])
    corridor = Corridor(starts_xy.mean(axis=0), goals_xy.mean(axis=0), starts_xy,
                        preset.data["nominal_drone_speed_mps"],
                        preset.data["min_start_distance_m"])
    people = draw_people(rng, family, preset.ranges, corridor, preset.members)
    return EpisodeDraw(seed, index, family, starts, goals, offsets, disturbance, people)


class OutcomeRecorder:
    """Accumulates clearance, collisions and the paths, one control step at a time."""

    def __init__(self):
        self.geometry: Dict[str, tuple] = {}
        self.min_clear: Dict[str, float] = {}
        self.inside_keepout_t = None
        self.contacts: Dict[tuple, float] = {}
        self.track_t: List[float] = []
        self.track_d: Dict[str, list] = {}
        self.track_h: Dict[str, list] = {}
        self._next_track = 0.0

    def setup(self, sim) -> None:
        self.geometry = adapter.person_geometry(sim)
        self.min_clear = {n: math.inf for n in self.geometry}

    def __call__(self, rec: StepRecord) -> None:
        for name, (radius, height) in self.geometry.items():
            hp = rec.people[name]
            for dp in rec.drones.values():
                if dp[2] >= height:
                    continue
                dist = math.hypot(dp[0] - hp[0], dp[1] - hp[1])
                if dist < self.min_clear[name]:
                    self.min_clear[name] = dist
                if dist < radius and self.inside_keepout_t is None:
                    self.inside_keepout_t = rec.t
        for pair in rec.contacts:
            self.contacts.setdefault(pair, rec.t)
        if rec.t >= self._next_track - 1e-9:
            self._next_track += TRACK_EVERY_S
            self.track_t.append(rec.t)
            for n, p in rec.drones.items():
                self.track_d.setdefault(n, []).append(p[:3].copy())
            for n, p in rec.people.items():
                self.track_h.setdefault(n, []).append(p[:2].copy())

    def track(self) -> dict:
        """The sampled paths: ``t`` (K,), ``drones`` name -> (K, 3), ``people`` -> (K, 2)."""
        return {"t": np.asarray(self.track_t),
                "drones": {n: np.asarray(v) for n, v in self.track_d.items()},
                "people": {n: np.asarray(v) for n, v in self.track_h.items()},
                "radius": {n: g[0] for n, g in self.geometry.items()}}


def _pct(values, q):
    return _sig(np.percentile(values, q)) if len(values) else None


def run_episode(preset: Preset, seed: int, index: int) -> tuple[dict, dict, dict]:
    """Run one episode.

    Returns
    -------
    record : dict
        The ``episodes.jsonl`` line (no wall-clock values with fixed latency).
    timing : dict
        ``seed``, ``index``, ``wall_s`` and the solves' wall times.
    track : dict
        Sampled paths for plots (:meth:`OutcomeRecorder.track`).
    """
    t_wall = time.perf_counter()
    data = preset.data
    base = adapter.parse_base_scenario(data["base_scenario_text"], data["base_scenario"])
    draw = draw_episode(preset, base, seed, index)
    spec = adapter.episode_scenario(base, draw.starts, draw.goals, draw.named_people)
    config = effective_config(adapter.planner_config(data["planner"]), preset.latency)
    rec = OutcomeRecorder()
    res = run_lockstep(spec, draw.named_people, config, preset.latency, data["time_limit_s"],
                       draw.disturbance, on_step=rec, sim_setup=rec.setup)
    mon = res.monitor
    exits = mon["arena_exits"]
    lat = [c["latency_s"] for c in res.cycles if c["latency_s"] > 0]
    modes: Dict[str, int] = {}
    statuses: Dict[str, int] = {}
    for c in res.cycles:
        modes[c["mode"]] = modes.get(c["mode"], 0) + 1
        statuses[c["status"]] = statuses.get(c["status"], 0) + 1
    clearance = {n: {"min_m": _sig(d) if math.isfinite(d) else None,
                     "margin_m": _sig(d - rec.geometry[n][0]) if math.isfinite(d) else None}
                 for n, d in rec.min_clear.items()}
    finite = [d - rec.geometry[n][0] for n, d in rec.min_clear.items() if math.isfinite(d)]
    contacts = [[a, b, _sig(t)] for (a, b), t in sorted(rec.contacts.items(),
                                                        key=lambda kv: (kv[1], kv[0]))]
    person_contact = [c for c in contacts if c[1] in rec.geometry or c[0] in rec.geometry]
    collision_times = [t for t in [rec.inside_keepout_t] + [c[2] for c in contacts]
                       if t is not None]
    record = {
        "seed": seed, "index": index, "family": draw.family, "people": len(draw.people),
        "params": draw.params(),
        "latency": str(preset.latency),
        "arrived": bool(mon["arrived"]),
        "arrival_time_s": _sig(mon["arrival_time_s"]),
        "end": res.end_reason, "sim_time_s": _sig(res.sim_time_s),
        "clearance": clearance,
        "min_clearance_margin_m": _sig(min(finite)) if finite else None,
        "collision": bool(collision_times),
        "collision_time_s": _sig(min(collision_times)) if collision_times else None,
        "inside_keepout": rec.inside_keepout_t is not None,
        "person_contact": bool(person_contact),
        "contacts": contacts,
        "crashed": bool(mon["crashed"]), "crash_reason": mon["crash_reason"],
        "rod_broke": bool(mon["rod_broke"]),
        "max_rod_error_m": _sig(mon["max_rod_error_m"]),
        "left_arena": mon["left_arena"],
        "left_arena_time_s": _sig(min(e["t"] for e in exits.values())) if exits else None,
        "cycles": len(res.cycles),
        "deadline_misses": sum(1 for c in res.cycles
                               if c["latency_s"] > config.period_s + 1e-12),
        "fallbacks": int(res.planner_status.get("fallbacks", 0)),
        "modes": dict(sorted(modes.items())), "statuses": dict(sorted(statuses.items())),
        "latency_s": {"p50": _pct(lat, 50), "p95": _pct(lat, 95),
                      "max": _sig(max(lat)) if lat else None},
    }
    w = res.wall_solve_times_s
    timing = {"seed": seed, "index": index, "wall_s": _sig(time.perf_counter() - t_wall),
              "solve_wall_s": {"p50": _pct(w, 50), "p95": _pct(w, 95),
                               "max": _sig(max(w)) if w else None},
              "solve_wall_all_s": [_sig(x, 4) for x in w],
              # in-flight certification runs on wall time beside the episode, so
              # its counts are timing facts, not outcome (they vary run to run)
              "certification": {k: res.planner_status.get(k) for k in (
                  "plans_adopted", "plans_certified", "plans_not_certified",
                  "certification_skipped", "certification_pending")}}
    return record, timing, rec.track()
