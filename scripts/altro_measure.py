#!/usr/bin/env python3
"""Measurements of the ALTRO backend beyond ``potgame bench``.

``python scripts/altro_measure.py [--part rod|scaling|profile|riccati|all]`` prints the
machine (``potgame bench``'s :func:`~potgame_planner.bench.machine_info`), then
one table per part.  The paper's four-unicycle benchmark is ``potgame bench``
itself::

    potgame bench config/scenarios/four_unicycles.yaml \
        --methods potential:altro,potential:fatrop,potential:ipopt

``rod``
    Receding horizon on ``rod_two_humans`` (T = 5): solve, apply the first
    step, shift the solution (trajectory, multipliers, penalties), re-solve,
    for 60 s of simulated time.  The drones shuttle between x = -2 m and
    x = +2 m; the humans walk (scripted, 1 m/s, turning towards their
    target) back and forth between their start and goal, ignoring the
    drones.  The planner bounds each human's predicted speed and turn rate
    around the measured ones (``input_bounds``).
``scaling``
    N unicycles evenly on a circle of radius 2 m, each going to the antipode
    (four_unicycles weights, bounds and 0.3 m separation, T = 50); a few
    instances per N with small perturbations; median solve time and the
    growth exponent from a least-squares fit of log(time) on log(N).
``riccati``
    The two backward passes (``altro_riccati: unrolled`` / ``loops``) on the
    rod scene's perturbed starts (16 inputs per stage with its two people),
    solved alternately start by start.
``profile``
    Where an ALTRO solve spends its time (per compiled function), on the
    four unicycles from ``potgame bench``'s random starts and on N = 8, 16.

Timings are the solver's own ``solve_time_s`` (wall clock of one solve,
excluding the Python initial guess and the result bookkeeping, the same for
every backend); statistics are :func:`~potgame_planner.bench.time_stats`.
"""
from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path
from typing import Dict, Sequence

import numpy as np

from potgame_planner.altro import shift_solution
from potgame_planner.examples import circle_swap
from potgame_planner.bench import machine_info, time_stats
from potgame_planner.ocp import PotentialOCP
from potgame_planner.sampling import draw_initial_states
from potgame_planner.scenario import parse_bench
from potgame_planner.scenario import load_scenario
from potgame_planner.settings import SolverSettings

SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"


# ------------------------------------------------------------------ helpers
def _settings(spec_settings: SolverSettings, backend: str, **extra) -> SolverSettings:
    s = copy.deepcopy(spec_settings)
    s.backend = backend
    for k, v in extra.items():
        setattr(s, k, v)
    s.validate()
    return s


def ms_stats(times_s: Sequence[float]) -> Dict[str, float]:
    """:func:`~potgame_planner.bench.time_stats` in ms, keys without ``_s``."""
    return {k[:-2]: 1e3 * v for k, v in time_stats(times_s).items()}


def min_separation(sol) -> float:
    """Smallest pairwise distance (m) over steps 1..T (every MinDistance row)."""
    return min(sol.min_distances.values())


# ------------------------------------------------------- rod receding horizon
def rod_receding_horizon(duration: float = 60.0, backend: str = "altro",
                         humans_mode: str = "game", human_speed: float = 1.0) -> dict:
    """Receding-horizon simulation of ``rod_two_humans`` (see module docstring).

    Parameters
    ----------
    duration : float
        Simulated time (s).
    backend : str
    humans_mode : {"game", "scripted"}
        ``game``: the humans execute the first step of the equilibrium like
        the drones (players of the game; their goals alternate between start
        and goal so they keep crossing the drones' path); ``scripted``: they
        walk at ``human_speed`` towards their current target ignoring the
        drones, and the planner bounds their predicted speed and turn rate
        around the measured ones (a stress test: the plan's prediction of the
        humans is then wrong, and the flown clearance can be violated).

    Returns
    -------
    dict with ``times`` (s), ``iterations``, ``solved`` (count), ``steps``,
    ``min_clearance`` (m, drone to human, horizontal, actually flown),
    ``max_rod_error`` (m, actually flown), ``stats``, ``statuses``.
    """
    if humans_mode not in ("game", "scripted"):
        raise ValueError(f"humans_mode must be 'game' or 'scripted', got {humans_mode!r}")
    spec = load_scenario(SCENARIOS / "rod_two_humans.yaml")
    game = spec.game()
    dt = game.dt
    ocp = PotentialOCP(game, _settings(spec.solver, backend))
    drones = [a.name for a in spec.drones]
    humans = [a.name for a in spec.people]
    state = {n: np.asarray(v, float).copy() for n, v in spec.x0.items()}
    ends = {n: (np.asarray(spec.x0[n], float), np.asarray(spec.goals[n], float))
            for n in game.names}
    target = {n: 1 for n in game.names}            # index into ends[n]
    goals = {n: ends[n][1].copy() for n in game.names}
    speed = {h: 0.0 for h in humans}
    omega = {h: 0.0 for h in humans}
    radius = {}
    for c in game.constraints:
        if hasattr(c, "radius") and hasattr(c, "around"):
            radius[(c.a, c.around)] = c.radius
    ocp.solve(state, goals)                        # warm-up
    prev = None
    out = {"times": [], "iterations": [], "solved": 0, "steps": 0, "min_clearance": np.inf,
           "max_rod_error": 0.0, "statuses": {}}
    for step in range(int(round(duration / dt))):
        ib = {}
        for h in (humans if humans_mode == "scripted" else ()):
            lo, hi = game.agent(h).input_bounds()
            vlo = max(lo[0], speed[h] - 0.3)
            vhi = min(hi[0], max(speed[h] + 0.3, vlo))
            wlo = max(lo[1], omega[h] - 0.5)
            whi = min(hi[1], max(omega[h] + 0.5, wlo))
            ib[h] = (np.array([vlo, wlo]), np.array([vhi, whi]))
        warm = shift_solution(ocp, prev, 1) if prev is not None else None
        sol = ocp.solve(state, goals, warm_start=warm, input_bounds=ib)
        out["times"].append(sol.solve_time_s)
        out["iterations"].append(sol.iterations)
        out["statuses"][sol.status] = out["statuses"].get(sol.status, 0) + 1
        out["steps"] += 1
        if sol.success:
            out["solved"] += 1
            prev = sol
        elif warm is not None:                   # failed: keep flying the last plan
            prev = warm
        if prev is not None:
            for d in drones:
                state[d] = prev.states[d][1].copy()
        for h in humans:
            x = state[h]
            tgt = ends[h][target[h]]
            if np.linalg.norm(tgt[:2] - x[:2]) < 0.2:
                target[h] = 1 - target[h]
                tgt = ends[h][target[h]]
                goals[h] = tgt.copy()
            if humans_mode == "game":              # a player: its equilibrium step
                if prev is not None:
                    state[h] = prev.states[h][1].copy()
                continue
            want = np.arctan2(tgt[1] - x[1], tgt[0] - x[0])
            err = (want - x[3] + np.pi) % (2 * np.pi) - np.pi
            omega[h] = float(np.clip(err / dt, -2.0, 2.0))
            speed[h] = human_speed
            x = x.copy()
            x[0] += dt * speed[h] * np.cos(x[3])
            x[1] += dt * speed[h] * np.sin(x[3])
            x[3] += dt * omega[h]
            state[h] = x
        centre = 0.5 * (state[drones[0]][:3] + state[drones[-1]][:3])
        tgt_c = 0.5 * (ends[drones[0]][target[drones[0]]][:3]
                       + ends[drones[-1]][target[drones[-1]]][:3])
        if np.linalg.norm(centre - tgt_c) < 0.15:
            for d in drones:
                target[d] = 1 - target[d]
                goals[d] = ends[d][target[d]].copy()
        if len(drones) == 2:
            rod = np.linalg.norm(state[drones[0]][:3] - state[drones[1]][:3])
            out["max_rod_error"] = max(out["max_rod_error"], abs(rod - 0.5))
        for (a, b), r in radius.items():
            out["min_clearance"] = min(out["min_clearance"],
                                       float(np.linalg.norm(state[a][:2] - state[b][:2])) - r)
    out["stats"] = ms_stats(out["times"])
    return out


# ----------------------------------------------------------------- scaling
def circle_game(n_agents: int, horizon: int = 50, radius: float = 2.0):
    """N unicycles on a circle going to the antipode: ``(game, x0, goals)``."""
    return circle_swap(n_agents, horizon, radius)


def scaling(sizes: Sequence[int] = (2, 4, 8, 16), instances: int = 5, backend: str = "altro",
            seed: int = 0, log=print, **settings) -> Dict[int, dict]:
    """Median solve time vs N on the circle swap (see module docstring).

    ``settings`` override :class:`SolverSettings` fields (e.g.
    ``altro_penalty_init=1000``).
    """
    rng = np.random.default_rng(seed)
    out = {}
    for N in sizes:
        game, x0, goals = circle_game(N)
        t0 = time.perf_counter()
        ocp = PotentialOCP(game, SolverSettings(backend=backend, **settings))
        build = time.perf_counter() - t0
        times, iters, solved, sep = [], [], 0, 0
        for k in range(instances):
            xk = {n: v + (np.r_[rng.uniform(-0.05, 0.05, 2), rng.uniform(-0.05, 0.05)]
                          if k else 0.0) for n, v in x0.items()}
            sol = ocp.solve(xk, goals)
            times.append(sol.solve_time_s)
            iters.append(sol.iterations)
            solved += sol.success
            sep += bool(sol.success and min_separation(sol) >= 0.3 - 1e-4)
        out[N] = {"build_s": build, "times": times, "iterations": iters, "solved": solved,
                  "separated": sep, "instances": instances, "stats": ms_stats(times),
                  "codegen": getattr(ocp.backend, "codegen", None)}
        if log:
            log(f"  N={N}: median {out[N]['stats']['median']:.1f} ms, {solved}/{instances} "
                f"solved, build {build:.1f} s")
    ns = np.array(sorted(out))
    med = np.array([out[n]["stats"]["median"] for n in ns])
    out["exponent"] = float(np.polyfit(np.log(ns), np.log(med), 1)[0]) if len(ns) > 1 else None
    return out


# ----------------------------------------------------------------- riccati
def riccati_variants(scenario: str = "rod_two_humans.yaml", samples: int = 50,
                     repeats: int = 3, seed: int = 0) -> Dict[str, dict]:
    """Both backward passes (``altro_riccati``) on one scenario's perturbed starts.

    The starts of the scenario's ``bench`` block; every start is solved by
    each variant in turn (side by side under the same load), ``repeats``
    times.  Returns per variant ``{"nu", "solved", "n", "stats"}``.
    """
    spec = load_scenario(SCENARIOS / scenario)
    starts = draw_initial_states(spec, parse_bench(spec), seed, samples)
    game = spec.game()
    ocps = {v: PotentialOCP(game, _settings(spec.solver, "altro", altro_riccati=v))
            for v in ("unrolled", "loops")}
    times = {v: [] for v in ocps}
    solved = {v: 0 for v in ocps}
    for _ in range(repeats):
        for x0 in starts:
            for v, ocp in ocps.items():
                sol = ocp.solve(x0, spec.goals)
                times[v].append(sol.solve_time_s)
                solved[v] += bool(sol.success)
    return {v: {"nu": ocps[v].backend.prob.nu, "solved": solved[v], "n": len(times[v]),
                "stats": ms_stats(times[v])} for v in ocps}


# ----------------------------------------------------------------- profile
def profile(ocp: PotentialOCP, cases, repeats: int = 1) -> Dict[str, dict]:
    """Where an ALTRO solve spends its time.

    Wraps every compiled solver function of ``ocp`` with a timer, solves every
    ``(x0, goals)`` in ``cases`` ``repeats`` times and splits the summed solve
    time into the functions' shares and the rest (Python: the iLQR/AL logic,
    NumPy multiplier updates, array copies).

    Returns
    -------
    dict name -> {"calls": int, "ms": float, "share": float}; plus
    ``"total"`` and ``"python"``.
    """
    fns = ocp.backend.fns
    acc = {name: [0, 0.0] for name in fns}
    originals = {name: b.ev for name, b in fns.items()}

    def timed(name, ev):
        def run():
            t = time.perf_counter()
            ev()
            acc[name][1] += time.perf_counter() - t
            acc[name][0] += 1
        return run

    total = 0.0
    try:
        for name, b in fns.items():
            b.ev = timed(name, originals[name])
        for _ in range(repeats):
            for x0, goals in cases:
                total += ocp.solve(x0, goals).solve_time_s
    finally:
        for name, b in fns.items():
            b.ev = originals[name]
    out = {name: {"calls": c, "ms": 1e3 * t, "share": t / total} for name, (c, t) in acc.items()}
    inside = sum(t for _, t in acc.values())
    out["python"] = {"calls": 0, "ms": 1e3 * (total - inside), "share": (total - inside) / total}
    out["total"] = {"calls": len(cases) * repeats, "ms": 1e3 * total, "share": 1.0}
    return out


def _profile_table(prof) -> str:
    rows = [[k, v["calls"], f"{v['ms']:.1f}", f"{100 * v['share']:.1f}",
             f"{1e3 * v['ms'] / v['calls']:.1f}" if v["calls"] and k != "total" else ""]
            for k, v in prof.items()]
    return _table(rows, ["part", "calls", "ms", "%", "us/call"])


# --------------------------------------------------------------------- CLI
def backends_rod(args):
    """Backends of the receding-horizon part (ALTRO always first)."""
    names = [b for b in args.backends.split(",") if b]
    return ["altro"] + [b for b in names if b != "altro"]


def _table(rows, header):
    widths = [max(len(str(r[i])) for r in rows + [header]) for i in range(len(header))]
    line = lambda r: "  ".join(str(v).rjust(w) for v, w in zip(r, widths))
    return "\n".join([line(header), line(["-" * w for w in widths])] + [line(r) for r in rows])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/altro_measure.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--part", choices=("rod", "scaling", "profile", "riccati", "all"),
                    default="all")
    ap.add_argument("--samples", type=int, default=50, help="profile: random starts")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--sizes", default="2,4,8,16")
    ap.add_argument("--instances", type=int, default=5)
    ap.add_argument("--backends", default="altro,fatrop,ipopt")
    ap.add_argument("--riccati", default="unrolled,loops",
                    help="scaling: the altro_riccati variants to compare (comma-separated)")
    ap.add_argument("--penalties", default="100,1000",
                    help="scaling: initial penalties altro_penalty_init to compare")
    ap.add_argument("--plot", metavar="OUT.png",
                    help="scaling: write a log-log plot of median solve time against N")
    args = ap.parse_args(argv)
    info = machine_info()
    print("machine: " + "; ".join(f"{k} {v}" for k, v in info.items()))
    if args.part in ("profile", "all"):
        spec = load_scenario(SCENARIOS / "four_unicycles.yaml")
        ocp = PotentialOCP(spec.game(), _settings(spec.solver, "altro"))
        starts = draw_initial_states(spec, parse_bench(spec), args.seed, args.samples)
        cases = [(x0, spec.goals) for x0 in starts]
        ocp.solve(spec.x0, spec.goals)
        print(f"\nprofile: altro, four unicycles, {len(cases)} random starts")
        print(_profile_table(profile(ocp, cases)))
        for N in (8, 16):
            if str(N) not in args.sizes.split(","):
                continue
            game, x0, goals = circle_game(N)
            ocp = PotentialOCP(game, SolverSettings(backend="altro"))
            print(f"\nprofile: altro, {N} unicycles on the circle (one solve)")
            print(_profile_table(profile(ocp, [(x0, goals)])))
    if args.part in ("rod", "all"):
        rows = []
        for b in backends_rod(args):
            for mode in ("game", "scripted"):
                r = rod_receding_horizon(args.duration, b, mode)
                s = r["stats"]
                rows.append([b, mode, f"{r['solved']}/{r['steps']}", f"{s['mean']:.2f}",
                             f"{s['median']:.2f}", f"{s['p99']:.2f}", f"{s['max']:.2f}",
                             f"{np.mean(r['iterations']):.1f}", f"{r['min_clearance']:+.3f}",
                             f"{r['max_rod_error']:.1e}"])
        print(f"\nrod_two_humans receding horizon (T=5), {args.duration:g} s simulated "
              f"(one solve per 0.1 s); times in ms")
        print(_table(rows, ["backend", "humans", "solved", "mean", "median", "p99", "max",
                            "iters", "flown clearance - r (m)", "rod err (m)"]))
    if args.part in ("riccati", "all"):
        res = riccati_variants(samples=args.samples, seed=args.seed)
        rows = [[v, r["nu"], f"{r['solved']}/{r['n']}", f"{r['stats']['mean']:.2f}",
                 f"{r['stats']['median']:.2f}", f"{r['stats']['p95']:.2f}",
                 f"{r['stats']['max']:.2f}"] for v, r in res.items()]
        print(f"\nbackward pass variants on rod_two_humans (T=5), {args.samples} perturbed "
              "starts x 3, alternating; times in ms")
        print(_table(rows, ["altro_riccati", "inputs", "solved", "mean", "median", "p95",
                            "max"]))
    if args.part in ("scaling", "all"):
        sizes = [int(v) for v in args.sizes.split(",")]
        rows, exps, curves = [], [], {}
        configs = [(f"{r} mu0={mu:g}", {"altro_riccati": r, "altro_penalty_init": mu})
                   for r in args.riccati.split(",")
                   for mu in (float(v) for v in args.penalties.split(","))]
        for label, extra in configs:
            res = scaling(sizes, args.instances, **extra)
            exps.append(f"{label}: {res['exponent']:.2f}")
            curves[f"altro {label} (exponent {res['exponent']:.2f})"] = (
                sizes, [res[N]["stats"]["median"] for N in sizes],
                [res[N]["stats"]["max"] for N in sizes])
            rows += [[label, N, f"{res[N]['solved']}/{res[N]['instances']}",
                      f"{res[N]['separated']}/{res[N]['instances']}",
                      f"{res[N]['stats']['median']:.1f}", f"{res[N]['stats']['max']:.1f}",
                      f"{np.median(res[N]['iterations']):.0f}",
                      f"{1e3 * np.sum(res[N]['times']) / max(1, np.sum(res[N]['iterations'])):.2f}",
                      f"{res[N]['build_s']:.1f}"] for N in sizes]
        print("\nscaling: N unicycles on a circle (r = 2 m) to the antipode, T=50; times in ms")
        print(_table(rows, ["altro settings", "N", "solved", "separated", "median", "max", "iters",
                            "ms/iter", "build s"]))
        print(f"  growth exponent of the median (log-log fit): {'; '.join(exps)}")
        for label, (ns, med, _) in curves.items():
            for n_aim, aim_ms in ((16, 60.0), (32, 600.0)):
                if n_aim in ns:
                    m = med[list(ns).index(n_aim)]
                    verdict = "met" if m <= aim_ms else "NOT met"
                    print(f"  aim {n_aim} agents <= {aim_ms:g} ms median: {verdict} by "
                          f"{label} ({m:.0f} ms)")
        if args.plot:
            print(f"  wrote {plot_scaling(curves, args.plot, info)}")
    return 0


def plot_scaling(curves, path, info) -> Path:
    """Log-log plot of median (markers) and max (bars) solve time against N."""
    from potgame_planner.plotting import pyplot, save_figure
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=110)
    for label, (ns, med, mx) in curves.items():
        med, mx = np.asarray(med), np.asarray(mx)
        ax.errorbar(ns, med, yerr=[np.zeros_like(med), mx - med], marker="o", capsize=3,
                    label=label)
    ax.axhline(500, color="0.5", ls="--", lw=1, label="0.5 s aim at N = 16")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("agents N (unicycles on a 2 m circle, T = 50)")
    ax.set_ylabel("solve time [ms] (median, bar to max)")
    ax.set_title(f"scaling of the potential OCP ({info.get('cpu', '')}, "
                 f"{info.get('cores', '')} cores)", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return save_figure(fig, path)


if __name__ == "__main__":
    raise SystemExit(main())
