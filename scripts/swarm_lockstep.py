"""A swarm scene flown in lockstep: the PyBullet simulator and the planner in one process.

``potgame_campaign.lockstep.run_lockstep`` with the node's timing (no DDS)
on a swarm scenario, its people walking from ``x0`` to ``goal`` at
``--people-speed`` (the simulator's default 1 m/s), the planner configured
as ``planner_node`` with ``config/planner.yaml`` + ``--params``
(default ``config/planner_swarm.yaml``) + ``--set FIELD=YAML``.  With
``--latency fixed:SECONDS`` every solve takes that long in sim time
(load-independent: the flight is a function of its inputs; the planner then
has no wall-time cap); ``measured`` uses the solve's wall time, as the
nodes do (load-sensitive).  Prints one JSON object: how the flight ended,
the simulator's monitor (clearances, drone-drone distance, contacts), the
cycle latencies, the component sizes and solve times, the machine's load
before and after.

Usage::

    nice -n 19 .venv/bin/python scripts/swarm_lockstep.py config/scenarios/swarm_eight.yaml
    nice -n 19 .venv/bin/python scripts/swarm_lockstep.py config/scenarios/swarm_sixteen.yaml \\
        --latency fixed:0.04 --set horizon_steps=5
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def planner_overrides(params_file, sets) -> dict:
    """PlannerConfig fields of a planner_node parameter file, then ``--set`` ones."""
    import yaml
    from potgame_planner.receding import PlannerConfig
    from potgame_planner.receding.config import read_params_file
    fields = set(PlannerConfig.__dataclass_fields__)
    out = {}
    if params_file:
        params = read_params_file(params_file)
        out.update({k: v for k, v in params.items() if k in fields})
    for item in sets:
        k, _, v = item.partition("=")
        out[k.strip()] = yaml.safe_load(v)
    return out


def walking_people(spec, speed_mps: float):
    """Each person of ``spec`` from ``x0`` to ``goal`` at ``speed_mps``, from t = 0."""
    from potgame_sim.humans import TimedPath
    out = []
    for a in spec.people:
        p0, p1 = np.asarray(a.x0[:2], float), np.asarray(a.goal[:2], float)
        out.append((a.name, TimedPath([0.0, float(np.linalg.norm(p1 - p0)) / speed_mps],
                                      [p0, p1])))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--params", default=str(ROOT / "config" / "planner_swarm.yaml"),
                    help="planner_node parameter file over planner.yaml ('' = none)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=YAML")
    ap.add_argument("--latency", default="measured", help="measured | fixed:SECONDS")
    ap.add_argument("--time-limit", type=float, default=40.0, help="sim time (s)")
    ap.add_argument("--people-speed", type=float, default=1.0, help="m/s")
    a = ap.parse_args(argv)
    from potgame_campaign import adapter
    from potgame_campaign.lockstep import Latency, effective_config, run_lockstep
    from potgame_planner.scenario import load_scenario
    load_before = os.getloadavg()
    spec = load_scenario(a.scenario)
    latency = Latency.parse(a.latency)
    extra = planner_overrides(a.params, a.set)
    overrides = {**planner_overrides(str(ROOT / "config" / "planner.yaml"), []), **extra}
    config = effective_config(adapter.planner_config(overrides), latency)
    sizes = Counter()

    t0 = time.perf_counter()
    res = run_lockstep(spec, walking_people(spec, a.people_speed), config, latency,
                       a.time_limit)
    wall = time.perf_counter() - t0
    st, mon = res.planner_status, res.monitor
    lat = np.array([c["latency_s"] for c in res.cycles if c["latency_s"] > 0], float)
    walls = np.array(res.wall_solve_times_s, float)
    for n, v in (st.get("component_solve_time_s") or {}).items():
        sizes[int(n)] = v["n"]
    pct = (lambda x, q: None if x.size == 0 else round(float(np.percentile(x, q)), 4))
    out = {
        "scenario": a.scenario, "latency": str(latency), "overrides": extra,
        "end": res.end_reason, "sim_time_s": res.sim_time_s, "wall_s": round(wall, 1),
        "arrival_time_s": mon.get("arrival_time_s"), "crashed": mon.get("crashed"),
        "crash_reason": mon.get("crash_reason"),
        "min_clearance_m": mon.get("min_clearance_m"),
        "min_drone_distance_m": mon.get("min_drone_distance_m"),
        "contacts": mon.get("contacts"), "max_rod_error_m": mon.get("max_rod_error_m"),
        "cycles": len(res.cycles),
        "modes": dict(Counter(c["mode"] for c in res.cycles)),
        "solve_wall_s": {"p50": pct(walls, 50), "p95": pct(walls, 95),
                         "max": None if walls.size == 0 else round(float(walls.max()), 4)},
        "cycles_over_period": int(np.sum(walls > config.period_s)),
        "latency_s_p95": pct(lat, 95),
        "component_sizes_solved": dict(sorted(sizes.items())),
        "component_solve_time_s": st.get("component_solve_time_s"),
        "partial_plans": st.get("partial_plans"), "fallbacks": st.get("fallbacks"),
        "failures_by_status": st.get("failures_by_status"),
        "load_before": [round(x, 2) for x in load_before],
        "load_after": [round(x, 2) for x in os.getloadavg()],
    }
    print(json.dumps(out, default=str))
    return 0 if res.end_reason == "arrived" else 1


if __name__ == "__main__":
    sys.exit(main())
