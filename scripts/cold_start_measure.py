"""Time to the first plan with an empty altro code cache (issue #10, "Cold start").

Runs what ``planner_node`` runs, without ROS: a :class:`WorkerSolver` (the
node's default ``solver_process: true``, its ``timeout_s``) behind a
:class:`RecedingPlanner` with the node's defaults (:class:`PlannerConfig`,
as config/planner.yaml), fed the scenario's start poses every period, on a
fresh ``POTGAME_CACHE_DIR``; ``--in-process``: the same LocalSolver the
worker builds, in this process (no worker timeout/restarts).  The clock starts before the worker is spawned
(the node's constructor); it records the first solved plan and its
``backend_path``, keeps cycling until the status reports ``altro-compiled``
(or ``--cycles`` / ``--max-time`` run out) and prints one JSON line.

Usage::

    nice -n 19 .venv/bin/python scripts/cold_start_measure.py rod   # config/scenarios/rod_two_humans.yaml
    nice -n 19 .venv/bin/python scripts/cold_start_measure.py sixteen  # 4 rods + 8 drones + 4 people
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def sixteen_drones() -> dict:
    """Scenario dict: 4 rod pairs + 8 free drones + 4 people (16 drones), T = 5.

    Rods fly +x at y = -2.5 .. 2.5 (0.5 m long along y), the free drones
    swap sides along y at x = -0.9 .. 0.9 in two heights; people walk along
    the edges.  The structure (every constraint of every pair) is what
    matters for a cold start, not how close the people come.
    """
    drone = {"dynamics": "integrator", "dim": 6, "Q": [1] * 6, "R": [1] * 6,
             "Qf": [100, 100, 100, 10, 10, 10],
             "u_min": [-1.2, -1.2, -1.2, -1, -1, -1], "u_max": [1.2, 1.2, 1.2, 1, 1, 1]}
    agents, cons, names = [], [], []
    for r in range(4):
        y = -2.25 + 1.5 * r
        pair = []
        for j, dy in enumerate((-0.25, 0.25)):
            n = f"cf{2 * r + j + 1}"
            agents.append({"name": n, **drone, "x0": [-2.5, y + dy, 1.0, 0, 0, 0],
                           "goal": [2.5, y + dy, 1.0, 0, 0, 0]})
            pair.append(n)
        cons.append({"type": "fixed_distance", "agents": pair, "distance": 0.5,
                     "dims": [0, 1, 2]})
        names += pair
    for i in range(8):
        n = f"cf{9 + i}"
        x = -0.9 + 0.6 * (i % 4)
        y0, z = (-3.0, 0.7) if i < 4 else (3.0, 1.6)
        agents.append({"name": n, **drone, "x0": [x, y0, z, 0, 0, 0],
                       "goal": [x, -y0, z, 0, 0, 0]})
        names.append(n)
    people = []
    # along the edges, clear of the drones' lanes (also of their swept keep-outs)
    for k, (x0, y0, gx, gy) in enumerate(((-4.0, -5.0, 4.0, -5.0), (4.0, 5.0, -4.0, 5.0),
                                          (-6.0, 4.0, -6.0, -4.0), (6.0, -4.0, 6.0, 4.0))):
        h = f"h{k + 1}"
        th = math.atan2(gy - y0, gx - x0)
        agents.append({"name": h, "dynamics": "human", "height": 1.0,
                       "x0": [x0, y0, 1.0, th], "goal": [gx, gy, 1.0, th],
                       "Q": [0.1, 0.1, 0, 0], "R": [1, 1], "Qf": [1, 1, 0, 0],
                       "u_min": [0.0, -2.0], "u_max": [1.5, 2.0]})
        people.append(h)
    cons += [{"type": "cylinder_clearance", "agents": names, "around": people,
              "radius": 0.6324555320, "height": 2.0},
             {"type": "min_distance", "agents": names, "distance": 0.3, "dims": [0, 1, 2]},
             {"type": "min_distance", "agents": people, "distance": 0.3, "dims": [0, 1]},
             {"type": "max_speed", "agents": names, "speed": 1.2, "dims": [0, 1, 2]}]
    return {"name": "sixteen_drones", "dt": 0.1, "horizon": 5, "agents": agents,
            "constraints": cons,
            "solver": {"backend": "ipopt", "tol": 1e-6, "max_iter": 200,
                       "altro_penalty_init": 1000.0}}


def scene(name: str):
    from potgame_planner.scenario import load_scenario, parse_scenario
    if name == "rod":
        return load_scenario(ROOT / "config/scenarios/rod_two_humans.yaml")
    if name == "sixteen":
        return parse_scenario(sixteen_drones(), "sixteen_drones")
    return load_scenario(name)


def poses(spec, now: float):
    """Every body's start pose, stamped ``now`` (drones hover at x0, people stand)."""
    from potgame_planner.estimation import PoseSample
    drones, people = {}, {}
    for a in spec.agents:
        x = np.asarray(a.x0, float)
        if a.dynamics == "human":
            th = x[3]
            q = np.array([0.0, 0.0, math.sin(th / 2), math.cos(th / 2)])
            people[a.name] = PoseSample(now, [x[0], x[1], x[2]], q)
        else:
            drones[a.name] = PoseSample(now, x[:3])
    return drones, people


def measure(name: str, cycles: int, in_process: bool, overrides=(),
            max_time_s: float = 1800.0) -> dict:
    from potgame_planner.receding import PlannerConfig, RecedingPlanner
    from potgame_planner.receding import LocalSolver, build_problem
    from potgame_planner.receding.worker import WorkerSolver
    spec = scene(name)
    cfg = PlannerConfig.from_dict(dict(overrides)).validate()
    t0 = time.perf_counter()
    if in_process:
        from potgame_planner.receding.worker import real_time_settings
        # what the worker builds (real_time_settings: background compile), in this process
        planner = RecedingPlanner(spec, cfg, solver_factory=lambda: LocalSolver(
            real_time_settings(build_problem(spec, cfg)), cfg))
    else:
        timeout = 1.0 + 2.0 * (cfg.max_solve_time_s or 1.0) + cfg.solve_delay_s
        planner = RecedingPlanner(spec, cfg, solver_factory=lambda: WorkerSolver(
            spec, cfg, timeout_s=timeout, start_timeout_s=600.0))
    t_ready = time.perf_counter() - t0
    first, paths, statuses, switched, converged = None, [], [], None, None
    try:
        for i in range(cycles):
            if time.perf_counter() - t0 > max_time_s:
                break
            now = time.perf_counter() - t0
            d, h = poses(spec, now)
            res = planner.update(now, d, h)
            path = planner.status().get("backend_path")
            paths.append(path)
            statuses.append(res.status)
            if res.solved and first is None:
                first = (time.perf_counter() - t0, path)
            if res.status in ("solved", "too_late") and converged is None:
                converged = (time.perf_counter() - t0, res.solve_time_s)
            if path == "altro-compiled" and switched is None:
                switched = time.perf_counter() - t0
            if first is not None and path in ("altro-compiled", None):
                break       # switched (or a backend that reports no path)
            time.sleep(max(0.0, cfg.period_s - (time.perf_counter() - t0 - now)))
    finally:
        st = planner.status()
        planner.close()
    switch = next((i for i, p in enumerate(paths) if p == "altro-compiled"), None)
    return {"scene": name, "agents": len(spec.agents), "in_process": in_process,
            "overrides": dict(overrides),
            "solver_ready_s": round(t_ready, 2),
            "first_plan_s": None if first is None else round(first[0], 2),
            "first_plan_path": None if first is None else first[1],
            # the first solve that converged, adopted or not (too_late: it took
            # longer than the horizon), and its solve time
            "first_converged_s": None if converged is None else round(converged[0], 2),
            "first_converged_solve_s": None if converged is None else round(converged[1], 3),
            "cycles": len(paths), "solved": int(sum(s == "solved" for s in statuses)),
            "first_compiled_cycle": switch,
            "compiled_path_at_s": None if switched is None else round(switched, 1),
            "statuses": {s: statuses.count(s) for s in set(statuses)},
            "solve_time_p50_s": st.get("solve_time_p50_s"),
            "load": os.getloadavg()[0]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", help="rod | sixteen | a scenario YAML")
    ap.add_argument("--cycles", type=int, default=3000, help="cycles at most (one per period)")
    ap.add_argument("--max-time", type=float, default=1800.0, help="stop after this (s)")
    ap.add_argument("--in-process", action="store_true",
                    help="the worker's LocalSolver (background compile) in this process")
    ap.add_argument("--cache-dir", default="", help="default: a fresh temporary directory")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=YAML",
                    help="PlannerConfig override (e.g. max_solve_time_s=0)")
    a = ap.parse_args(argv)
    os.environ["POTGAME_CACHE_DIR"] = a.cache_dir or tempfile.mkdtemp(prefix="potgame_cold_")
    import yaml
    overrides = [(k, yaml.safe_load(v)) for k, _, v in (x.partition("=") for x in a.set)]
    print(json.dumps(measure(a.scene, a.cycles, a.in_process, overrides, a.max_time)), flush=True)


if __name__ == "__main__":
    main()
