#!/usr/bin/env python3
"""How large the interaction components of a drone swarm get, and how often they
merge and split (issue 10, item 5; docs/scaling.md).

Usage::

    nice -n 19 .venv/bin/python scripts/component_study.py [--drones 100]
        [--arena 20,20,3 --arena 10,10,3] [--horizons 5,10] [--duration 60]
        [--seed 0] [--scaling docs/data/scaling.json] [--json OUT] [--plot OUT.png]
    .venv/bin/python scripts/component_study.py --from-json OUT --scaling ... [--json OUT2]

A kinematic simulation, no physics: ``N`` drones start at random points of
the arena (at least 0.3 m apart), each flies straight to a random goal at
``speed`` (1.2 m/s, the drones' ``max_speed``) and draws a new goal on
arrival, so the traffic is stationary.  There is no collision avoidance:
the study asks how the planner's problem decomposes, not how the drones
avoid each other.  Every ``dt`` (0.1 s, the planner's period) the drones'
positions are the initial state of the planner's game -- every drone the
``rod_two_humans`` drone model (6-D integrator, 1.2 m/s), every pair
keeping 0.3 m, horizon ``T`` -- and
:class:`potgame_planner.reachability.InteractionModel` splits it into its
interaction components (two drones share one when they can come within
0.3 m + 1 mm during the horizon: ``|p_a - p_b| <= 0.301 + 2 T dt 1.2`` m).

Between consecutive periods the old and new partitions are compared: a new
component that takes agents from ``k > 1`` old ones counts ``k - 1``
merges, an old component whose agents go to ``k > 1`` new ones counts
``k - 1`` splits (so merges - splits = old count - new count, each step).

With ``--scaling`` (the JSON of scripts/scaling_benchmark.py) the power law
fitted to the median solve times (``--time cpu``, the default: the process
CPU time, less distorted by a loaded machine; or ``wall``) of the
``drones_people`` family of the same horizon (per backend) predicts the
solve time of each component: the largest component's is what a
one-host-per-component planner waits for.  A fit whose exponent is not
positive (noise on two points) is not used and says so.
``--from-json`` takes the component sizes and events of an earlier run's
JSON instead of simulating again (same summaries; add ``--scaling`` later).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from potgame_planner import Agent, Game, MaxSpeed, QuadraticCost, integrator  # noqa: E402
from potgame_planner.constraints import pairwise_min_distance  # noqa: E402
from potgame_planner.reachability import InteractionModel  # noqa: E402

SPEED = 1.2          # m/s, the drones' max_speed (rod_two_humans.yaml)
SEPARATION = 0.3     # m, drone-drone min_distance
DT = 0.1             # s, the planner's period and step


class StudyError(ValueError):
    """Bad command-line input; the message is one line naming the option."""


# --------------------------------------------------------------- the game
def drone_game(n: int, horizon: int) -> Game:
    """``n`` drones of the rod_two_humans model, every pair keeping 0.3 m (xyz)."""
    names = [f"cf{i + 1}" for i in range(n)]
    agents = [Agent(name, integrator(6), QuadraticCost([1] * 6, [1] * 6,
                                                       [100, 100, 100, 10, 10, 10]),
                    u_min=[-SPEED] * 3 + [-1.0] * 3, u_max=[SPEED] * 3 + [1.0] * 3)
              for name in names]
    cons = pairwise_min_distance(names, SEPARATION, dims=(0, 1, 2))
    cons += [MaxSpeed(name, SPEED, (0, 1, 2)) for name in names]
    return Game(agents, cons, dt=DT, horizon=horizon)


# --------------------------------------------------------------- the traffic
def _random_points(rng, n: int, arena: np.ndarray, min_gap: float) -> np.ndarray:
    """(n, 3) uniform points in the box [0, arena], pairwise >= ``min_gap`` apart."""
    pts: List[np.ndarray] = []
    for _ in range(200 * n):
        p = rng.uniform(0.0, 1.0, 3) * arena
        if all(np.linalg.norm(p - q) >= min_gap for q in pts):
            pts.append(p)
            if len(pts) == n:
                return np.array(pts)
    raise StudyError(f"--arena {','.join(f'{v:g}' for v in arena)}: cannot place {n} drones "
                     f"{min_gap} m apart")


def simulate(n: int, arena: Sequence[float], duration_s: float, rng) -> np.ndarray:
    """Straight-line goal seeking at ``SPEED``; new goal on arrival.

    Returns
    -------
    ndarray (steps + 1, n, 3)
        Positions (m) every ``DT`` s, arena frame (corner at the origin).
    """
    arena = np.asarray(arena, float)
    steps = int(round(duration_s / DT))
    pos = _random_points(rng, n, arena, SEPARATION)
    goals = rng.uniform(0.0, 1.0, (n, 3)) * arena
    out = np.empty((steps + 1, n, 3))
    out[0] = pos
    for k in range(steps):
        d = goals - pos
        dist = np.linalg.norm(d, axis=1)
        step = np.minimum(dist, SPEED * DT)
        pos = pos + d * (step / np.maximum(dist, 1e-12))[:, None]
        arrived = dist <= SPEED * DT
        goals[arrived] = rng.uniform(0.0, 1.0, (int(arrived.sum()), 3)) * arena
        out[k + 1] = pos
    return out


# --------------------------------------------------------------- components
def partition(model: InteractionModel, positions: np.ndarray) -> Tuple[Tuple[str, ...], ...]:
    """The interaction components (agent names) of the game from ``positions`` (n, 3)."""
    x0 = {a.name: np.concatenate([positions[i], np.zeros(3)])
          for i, a in enumerate(model.game.agents)}
    return tuple(c.agents for c in model.graph(x0).components)


def count_events(old: Sequence[Sequence[str]], new: Sequence[Sequence[str]]) -> Tuple[int, int]:
    """(merges, splits) from partition ``old`` to partition ``new`` (same agents).

    merges = sum over new components of (old components it draws from - 1);
    splits = sum over old components of (new components it goes to - 1).
    """
    where = {a: i for i, comp in enumerate(old) for a in comp}
    overlaps = {(where[a], j) for j, comp in enumerate(new) for a in comp}
    merges = len(overlaps) - len(new)
    splits = len(overlaps) - len(old)
    return merges, splits


@dataclass
class Run:
    """One arena and horizon: per step the component sizes and the events."""

    arena: Tuple[float, ...]
    horizon: int
    sizes: List[List[int]]           # per step, component sizes (descending)
    merges: List[int]                # per step transition k -> k+1
    splits: List[int]
    graph_time_s: float              # mean time of one InteractionModel.graph call

    def summary(self, n: int, duration_s: float) -> dict:
        largest = np.array([s[0] for s in self.sizes])
        counts = np.array([len(s) for s in self.sizes])
        per_agent = np.concatenate([np.repeat(s, s) for s in map(np.array, self.sizes)])
        return {"arena_m": list(self.arena), "horizon": self.horizon,
                "reach_m": SEPARATION + 2 * self.horizon * DT * SPEED,
                "steps": len(self.sizes), "duration_s": duration_s, "drones": n,
                "largest": {"median": float(np.median(largest)),
                            "p95": float(np.percentile(largest, 95)),
                            "max": int(largest.max()), "min": int(largest.min())},
                "components": {"median": float(np.median(counts)), "min": int(counts.min()),
                               "max": int(counts.max())},
                "agent_component_size": {"median": float(np.median(per_agent)),
                                         "p95": float(np.percentile(per_agent, 95)),
                                         "singletons": float(np.mean(per_agent == 1))},
                "merges": int(sum(self.merges)), "splits": int(sum(self.splits)),
                "merges_per_s": sum(self.merges) / duration_s,
                "splits_per_s": sum(self.splits) / duration_s,
                "steps_with_change": int(sum((m + s) > 0 for m, s in zip(self.merges,
                                                                        self.splits))),
                "graph_time_s": self.graph_time_s}


def study(n: int, arena: Sequence[float], horizon: int, duration_s: float, seed: int) -> Run:
    """Simulate ``n`` drones in ``arena`` and follow their components (horizon ``T``)."""
    traj = simulate(n, arena, duration_s, np.random.default_rng(seed))
    model = InteractionModel(drone_game(n, horizon))
    sizes, merges, splits, prev = [], [], [], None
    t0 = time.perf_counter()
    for pos in traj:
        parts = partition(model, pos)
        sizes.append(sorted((len(c) for c in parts), reverse=True))
        if prev is not None:
            m, s = count_events(prev, parts)
            merges.append(m)
            splits.append(s)
        prev = parts
    return Run(tuple(float(v) for v in arena), horizon, sizes, merges, splits,
               (time.perf_counter() - t0) / len(traj))


# --------------------------------------------------------------- solve time
def power_laws(scaling: dict, horizon: int, key: str = "cpu_median_s") -> Dict[str, dict]:
    """backend -> {"coef", "exponent", "n_max", "family", "points"}: ``t(N) = coef N^exponent``
    (s), fitted (least squares in log-log) to the measured medians ``key``
    (``cpu_median_s`` or ``median_s``) of the ``drones_people`` family with
    this horizon (N = drones).  A fit with exponent <= 0 is returned with
    ``"rejected"`` set instead of a usable law."""
    fams = [f for f in scaling["settings"]["families"]
            if f["scene"] == "drones_people" and f["horizon"] == horizon]
    out = {}
    for fam in fams:
        for b in scaling["settings"]["backends"]:
            rows = [p for p in scaling["points"] if p["family"] == fam["name"]
                    and p["backend"] == b and p["status"] == "measured" and p["repeats"]
                    and p.get(key)]
            if len(rows) < 2:
                continue
            x, y = np.log([p["n"] for p in rows]), np.log([p[key] for p in rows])
            k, c = np.polyfit(x, y, 1)
            out[b] = {"coef": float(math.exp(c)), "exponent": float(k),
                      "n_max": max(p["n"] for p in rows), "family": fam["name"],
                      "points": len(rows), "time": key}
            if not k > 0:
                out[b]["rejected"] = f"exponent {k:.2f} <= 0 over {len(rows)} points (noise)"
    return out


def predicted_times(run: Run, laws: Dict[str, dict], period_s: float = DT) -> Dict[str, dict]:
    """Per backend: the largest component's predicted solve time per step (median,
    p95, max in s) and the fraction of steps where it exceeds ``period_s``."""
    out = {}
    largest = np.array([s[0] for s in run.sizes], float)
    for b, law in laws.items():
        if "rejected" in law:
            out[b] = {"rejected": law["rejected"]}
            continue
        t = law["coef"] * largest ** law["exponent"]
        out[b] = {"median_s": float(np.median(t)), "p95_s": float(np.percentile(t, 95)),
                  "max_s": float(t.max()), "over_period": float(np.mean(t > period_s)),
                  "extrapolated_steps": float(np.mean(largest > law["n_max"])),
                  "exponent": law["exponent"]}
    return out


# --------------------------------------------------------------- output
def plot_runs(runs: Sequence[Run], path, n: int) -> Path:
    """Left: largest component size over time; right: the fraction of drones in
    a component of at least size s (one curve per arena and horizon)."""
    from potgame_planner.plotting import pyplot, save_figure
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10.0, 3.8), dpi=100)
    for r in runs:
        label = f"{'x'.join(f'{v:g}' for v in r.arena)} m, T = {r.horizon}"
        t = DT * np.arange(len(r.sizes))
        ax1.plot(t, [s[0] for s in r.sizes], lw=1, label=label)
        per_agent = np.sort(np.concatenate([np.repeat(s, s) for s in map(np.array, r.sizes)]))
        sizes = np.arange(1, n + 1)
        frac = 1.0 - np.searchsorted(per_agent, sizes, side="left") / per_agent.size
        ax2.step(sizes, frac, where="post", label=label)
    ax1.set_xlabel("time [s]")
    ax1.set_ylabel("largest component [drones]")
    ax1.set_ylim(0, n + 1)
    ax2.set_xscale("log")
    ax2.set_xlabel("component size s [drones]")
    ax2.set_ylabel("fraction of drones in a component >= s")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{n} drones, straight-line traffic at {SPEED} m/s, interaction "
                 f"components every {DT} s", fontsize=9)
    return save_figure(fig, path)


def _arena(text: str) -> Tuple[float, float, float]:
    try:
        v = tuple(float(s) for s in text.split(","))
    except ValueError:
        raise StudyError(f"--arena: expected three numbers 'X,Y,Z' in m, got {text!r}") from None
    if len(v) != 3 or not all(math.isfinite(x) and x > 0 for x in v):
        raise StudyError(f"--arena: expected three positive numbers 'X,Y,Z' in m, got {text!r}")
    return v


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drones", type=int, default=100)
    ap.add_argument("--arena", action="append", help="X,Y,Z in m (repeatable); "
                    "default 20,20,3 and 10,10,3")
    ap.add_argument("--horizons", default="5,10", help="planner horizons T (steps of 0.1 s)")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scaling", help="JSON of scripts/scaling_benchmark.py")
    ap.add_argument("--time", choices=("cpu", "wall"), default="cpu",
                    help="which measured median the --scaling fit uses")
    ap.add_argument("--from-json", help="reuse the runs of an earlier --json output")
    ap.add_argument("--json")
    ap.add_argument("--plot")
    args = ap.parse_args(argv)
    if args.drones < 2:
        raise StudyError(f"--drones: expected an integer >= 2, got {args.drones}")
    if not (math.isfinite(args.duration) and args.duration >= DT):
        raise StudyError(f"--duration: expected at least {DT} s, got {args.duration}")
    if args.seed < 0:
        raise StudyError(f"--seed: expected a non-negative integer, got {args.seed}")
    try:
        args.horizons = [int(h) for h in args.horizons.split(",")]
    except ValueError:
        raise StudyError(f"--horizons: expected integers 'T1,T2', got {args.horizons!r}"
                         ) from None
    if any(h < 1 for h in args.horizons):
        raise StudyError(f"--horizons: every horizon must be >= 1, got {args.horizons}")
    args.arena = [_arena(a) for a in (args.arena or ["20,20,3", "10,10,3"])]
    if args.from_json:
        try:
            old = json.loads(Path(args.from_json).read_text())
            args.from_json = (old, [Run(tuple(r["arena_m"]), int(r["horizon"]), sizes, m, s,
                                        float(r["graph_time_s"]))
                                    for r, sizes, m, s in zip(old["runs"], old["sizes"],
                                                              old["merges"], old["splits"])])
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise StudyError(f"--from-json: not a component_study JSON: {e}") from None
        old = args.from_json[0]
        args.drones, args.duration, args.seed = old["drones"], old["duration_s"], old["seed"]
    if args.scaling:
        try:
            args.scaling = json.loads(Path(args.scaling).read_text())
            args.scaling["settings"]["families"]
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise StudyError(f"--scaling: not a scaling_benchmark JSON: {e}") from None
    return args


def main(argv=None) -> int:
    try:
        args = parse_args(argv)
    except StudyError as e:
        print(f"component_study: {e}", file=sys.stderr)
        return 2
    runs, rows = [], []
    if args.from_json:
        todo = args.from_json[1]
    else:
        todo = ((arena, horizon) for arena in args.arena for horizon in args.horizons)
    for item in todo:
        if isinstance(item, Run):
            run, arena, horizon = item, item.arena, item.horizon
        else:
            arena, horizon = item
            try:
                run = study(args.drones, arena, horizon, args.duration, args.seed)
            except StudyError as e:
                print(f"component_study: {e}", file=sys.stderr)
                return 2
        row = run.summary(args.drones, args.duration)
        if args.scaling:
            key = "cpu_median_s" if args.time == "cpu" else "median_s"
            row["predicted_solve"] = predicted_times(run, power_laws(args.scaling, horizon, key))
        runs.append(run)
        rows.append(row)
        lg, cs = row["largest"], row["agent_component_size"]
        print(f"arena {'x'.join(f'{v:g}' for v in arena)} m, T = {horizon} "
              f"(reach {row['reach_m']:.2f} m): largest component median {lg['median']:.0f}"
              f", p95 {lg['p95']:.0f}, max {lg['max']}; a drone's component median "
              f"{cs['median']:.0f}, p95 {cs['p95']:.0f}, singletons "
              f"{100 * cs['singletons']:.0f} %; merges {row['merges_per_s']:.2f}/s, "
              f"splits {row['splits_per_s']:.2f}/s; graph {1e3 * row['graph_time_s']:.1f}"
              f" ms/step")
        for b, p in row.get("predicted_solve", {}).items():
            if "rejected" in p:
                print(f"    {b}: fit not used: {p['rejected']}")
                continue
            print(f"    {b}: largest component's predicted solve median "
                  f"{1e3 * p['median_s']:.0f} ms, p95 {1e3 * p['p95_s']:.0f} ms, "
                  f"> {DT:g} s in {100 * p['over_period']:.0f} % of periods "
                  f"(N^{p['exponent']:.2f}, extrapolated in "
                  f"{100 * p['extrapolated_steps']:.0f} %)")
    result = {"drones": args.drones, "duration_s": args.duration, "seed": args.seed,
              "speed_mps": SPEED, "separation_m": SEPARATION, "dt_s": DT, "runs": rows,
              "sizes": [r.sizes for r in runs], "merges": [r.merges for r in runs],
              "splits": [r.splits for r in runs]}
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result))
        print(f"component_study: wrote {path}", file=sys.stderr)
    if args.plot:
        print(f"component_study: wrote {plot_runs(runs, args.plot, args.drones)}",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
