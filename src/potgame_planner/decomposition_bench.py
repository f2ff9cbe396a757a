"""Joint vs decomposed solve time on separated groups of unicycles.

``python -m potgame_planner.decomposition_bench [--groups 4 --per-group 4
--horizon 50 --repeats 5 --backends altro,ipopt]`` solves the same scene
with the joint :class:`~potgame_planner.ocp.PotentialOCP` and with
:class:`~potgame_planner.decomposition.DecomposedOCP` (sequential and two
threads), each backend in the same run, and prints median solve times, the
largest state difference between the joint and the decomposed solution, and
the machine load before and after.
"""
from __future__ import annotations

import argparse
import os
import time
from typing import Dict, Tuple

import numpy as np

from .constraints import pairwise_min_distance
from .costs import QuadraticCost
from .decomposition import DecomposedOCP
from .dynamics import unicycle
from .game import Agent, Game
from .ocp import PotentialOCP
from .settings import SolverSettings


def separated_circles(groups: int, per_group: int, horizon: int = 50, dt: float = 0.1,
                      radius: float = 1.5, spacing: float | None = None,
                      min_distance: float = 0.3, speed: float = 3.0
                      ) -> Tuple[Game, Dict[str, np.ndarray], Dict[str, np.ndarray]]:
    """``groups`` circles of ``per_group`` unicycles, each swapping across its circle.

    Every pair of agents keeps ``min_distance`` (m) -- also across groups,
    so the decomposition has rows to prune.  Circle centres are ``spacing``
    (m) apart on the x axis; the default is just beyond what two agents
    driving at ``speed`` (m/s) toward each other cover in the horizon, so the
    groups are separate components.

    Returns
    -------
    (Game, x0, goals)
        ``x0``, ``goals``: name -> ndarray (3,) ``[px, py, theta]``.
    """
    if spacing is None:
        spacing = 2 * radius + 2 * speed * horizon * dt + min_distance + 1.0
    agents, x0, goals = [], {}, {}
    for k in range(groups):
        for i in range(per_group):
            name = f"g{k}u{i}"
            th = 2 * np.pi * i / per_group
            start = np.array([k * spacing + radius * np.cos(th), radius * np.sin(th)])
            goal = np.array([k * spacing - radius * np.cos(th), -radius * np.sin(th)])
            agents.append(Agent(name, unicycle(), QuadraticCost(Q=[1, 1, 0], R=[1, 1],
                                                                Qf=[100, 100, 0]),
                                u_min=[-speed, -speed], u_max=[speed, speed]))
            heading = np.arctan2(goal[1] - start[1], goal[0] - start[0])
            x0[name] = np.array([*start, heading])
            goals[name] = np.array([*goal, 0.0])
    names = [a.name for a in agents]
    return Game(agents, pairwise_min_distance(names, min_distance), dt=dt,
                horizon=horizon), x0, goals


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"load {one:.2f} (1 min), {five:.2f} (5 min), {os.cpu_count()} cores"


def measure(groups: int, per_group: int, horizon: int, repeats: int, backends) -> list:
    """Rows ``(backend, method, build_s, median_s, status, iterations, objective,
    max_state_diff_m)``.

    ``median_s``: median wall time of a whole ``solve`` call (s), for the
    decomposition including the graph and the merge; ``iterations``: the
    joint solve's, or the largest component's; ``max_state_diff_m``: largest
    difference to the joint solution's states (a different local
    equilibrium shows here and in ``objective``).
    """
    game, x0, goals = separated_circles(groups, per_group, horizon)
    rows = []
    for backend in backends:
        settings = SolverSettings(backend=backend)
        t0 = time.perf_counter()
        joint = PotentialOCP(game, settings)
        joint_build = time.perf_counter() - t0
        ref = joint.solve(x0, goals)                     # warm-up (altro code cache)
        times = []
        for _ in range(repeats):
            t1 = time.perf_counter()
            joint.solve(x0, goals)
            times.append(time.perf_counter() - t1)       # wall time of the whole call
        rows.append((backend, "joint", joint_build, float(np.median(times)), ref.status,
                     ref.iterations, ref.objective, 0.0))
        for workers in (1, 2):
            t0 = time.perf_counter()
            dec = DecomposedOCP(game, settings, workers=workers)
            sol = dec.solve(x0, goals)
            build = time.perf_counter() - t0 - sol.solve_time_s
            times = []
            for _ in range(repeats):
                t1 = time.perf_counter()
                dec.solve(x0, goals)
                times.append(time.perf_counter() - t1)    # graph + solves + merge
            diff = max(float(np.max(np.abs(sol.states[n] - ref.states[n]))) for n in game.names)
            rows.append((backend, f"decomposed, {workers} thread{'s' if workers > 1 else ''}",
                         build, float(np.median(times)), sol.status, sol.iterations,
                         sol.objective, diff))
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--groups", type=int, default=4)
    ap.add_argument("--per-group", type=int, default=4)
    ap.add_argument("--horizon", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--backends", default="altro,ipopt")
    args = ap.parse_args(argv)
    print(f"{args.groups} groups x {args.per_group} unicycles, T = {args.horizon}; "
          f"before: {_load()}")
    rows = measure(args.groups, args.per_group, args.horizon, args.repeats,
                   args.backends.split(","))
    print(f"{'backend':8} {'method':24} {'build s':>8} {'median ms':>10} {'status':8} "
          f"{'iter':>5} {'objective':>10} {'max |dx| vs joint':>18}")
    for backend, method, build, med, status, iters, obj, diff in rows:
        print(f"{backend:8} {method:24} {build:8.2f} {1e3 * med:10.1f} {status:8} {iters:5d} "
              f"{obj:10.3f} {diff:18.2e}")
    print(f"after: {_load()}")


if __name__ == "__main__":
    main()
