#!/usr/bin/env python3
"""Certificate vs an independent best-response check at swarm size (issue 13).

Solves random games with the potential OCP and, for every converged solve,
compares :class:`potgame_planner.certificate.EquilibriumCertifier` with the
independent check of ``test/potgame_planner/independent_best_response.py``
(each agent's own OCP written from scratch, IPOPT warm-started at the
candidate).  Families: 16 unicycles on a circle (T = 50, perturbed starts)
and 8 rod-carrying drones passing two people (T = 5); ``--receding`` also
times the certificate of the planner's rod_two_humans game (T = 5, default
PlannerConfig) over a receding-horizon run.

Usage::

    .venv/bin/python scripts/certificate_swarm_benchmark.py [--games 5] [--backend altro]
        [--families unicycles16,drones8] [--receding 60] [--json OUT.json]

Prints one line per solve and the certified counts; a disagreement (the
independent check certifies, the certifier does not) is listed with the
certifier's reason and, when it claims an improving deviation, whether the
independent code confirms it.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "test" / "potgame_planner"))

from independent_best_response import (drones_with_people, independent_check,  # noqa: E402
                                       own_cost_and_violation, unicycle_circle)
from potgame_planner import PotentialOCP, SolverSettings  # noqa: E402
from potgame_planner.certificate import EquilibriumCertifier  # noqa: E402

FAMILIES = {"unicycles16": lambda rng: unicycle_circle(16, rng, horizon=50),
            "drones8": lambda rng: drones_with_people(rng, pairs=4, horizon=5)}


def _confirmed(game, x0, goals, sol, cert, tol) -> bool | None:
    """Does the independent code confirm the certifier's improving deviation?"""
    gaps = {n: g for n, g in cert.nash_gap_per_agent.items() if g is not None}
    if not gaps or cert.nash_gap <= tol:
        return None
    worst = max(gaps, key=gaps.get)
    br = cert.best_responses[worst]
    J_br, viol = own_cost_and_violation(game, x0, goals, br.states, br.inputs, worst)
    J, _ = own_cost_and_violation(game, x0, goals, sol.states, sol.inputs, worst)
    return bool(viol <= 1e-5 and J - J_br > tol * max(1.0, abs(J)))


def run_family(name: str, games: int, backend: str, tol: float, log=print) -> list:
    game, _, _ = FAMILIES[name](np.random.default_rng(0))
    t0 = time.perf_counter()
    ocp = PotentialOCP(game, SolverSettings(backend=backend))
    certifier = EquilibriumCertifier(game, ocp.settings, tol=tol)
    log(f"{name}: {len(game.agents)} agents, T = {game.horizon}, joint backend {backend}, "
        f"built in {time.perf_counter() - t0:.1f} s")
    rows = []
    for seed in range(games):
        _, x0, goals = FAMILIES[name](np.random.default_rng(seed))
        sol = ocp.solve(x0, goals)
        row = {"family": name, "seed": seed, "status": sol.status,
               "iterations": sol.iterations, "solve_time_s": sol.solve_time_s}
        if sol.success:
            t = time.perf_counter()
            ind = independent_check(game, x0, goals, sol.states, sol.inputs, tol=tol)
            ind_time = time.perf_counter() - t
            cert = certifier.certify(sol, x0, goals, ocp)
            starts = list(cert.start_per_agent.values())
            failed = {n: [a.describe() for a in att if not a.success]
                      for n, att in cert.attempts_per_agent.items()}
            row.update({
                "independent_certified": ind.certified,
                "independent_max_relative_gap": ind.max_relative_gap,
                "independent_time_s": ind_time,
                "certified": cert.certified, "nash_gap": cert.nash_gap,
                "reason": cert.reason, "certification_time_s": cert.time_s,
                "won_by_candidate": starts.count("candidate"),
                "won_by_fresh": starts.count("fresh"),
                "failed_starts": {n: f for n, f in failed.items() if f},
                "improvement_confirmed": _confirmed(game, x0, goals, sol, cert, tol)})
            log(f"  seed {seed}: {sol.status} in {sol.iterations} it. "
                f"{sol.solve_time_s:.2f} s | independent "
                f"{'certified' if ind.certified else 'NOT'} {ind.max_relative_gap:.1e} "
                f"({ind_time:.1f} s) | certifier {'certified' if cert.certified else 'NOT'} "
                f"{cert.nash_gap:.1e} ({cert.time_s:.1f} s; starts kept: "
                f"{row['won_by_candidate']} candidate, {row['won_by_fresh']} fresh)"
                + (f" reason: {cert.reason}" if cert.reason else ""))
            # The certificate's own lines for agents with a failed start or a negative gap.
            for line in cert.summary().splitlines()[1:]:
                log(f"  {line}")
        else:
            log(f"  seed {seed}: {sol.status} in {sol.iterations} it. (not converged)")
        rows.append(row)
    return rows


def run_receding(cycles: int, log=print) -> dict:
    """Certificate time per plan of the planner's rod_two_humans game (default config)."""
    import dataclasses

    from potgame_planner.receding.config import PlannerConfig
    from potgame_planner.receding.problem import build_problem
    from potgame_planner.receding.solver import LocalSolver
    from potgame_planner.scenario import load_scenario

    spec = load_scenario(ROOT / "config" / "scenarios" / "rod_two_humans.yaml")
    config = dataclasses.replace(PlannerConfig(), certify=True)
    solver = LocalSolver(build_problem(spec, config), config)
    ocp, certifier = solver.ocp, solver.certifier
    log(f"receding rod_two_humans: T = {ocp.game.horizon}, joint backend "
        f"{ocp.settings.backend}, best responses of {', '.join(certifier.best_response)}")
    x0, goals, initial = dict(spec.x0), spec.goals, None
    times, certified, solved = [], 0, 0
    for cycle in range(cycles):
        sol = ocp.solve(x0, goals, initial=initial)
        if not sol.success:
            initial = None
            continue
        solved += 1
        cert = certifier.certify(sol, x0, goals, ocp)
        times.append(cert.time_s)
        certified += cert.certified
        if not cert.certified:
            log(f"  cycle {cycle}: not certified: {cert.summary()}")
        # Advance one step along the plan and shift it as the next guess.
        x0 = {n: s[1] for n, s in sol.states.items()}
        initial = ({n: np.vstack([s[1:], s[-1:]]) for n, s in sol.states.items()},
                   {n: np.vstack([u[1:], u[-1:]]) for n, u in sol.inputs.items()})
    t = np.asarray(times) * 1e3
    out = {"cycles": cycles, "solved": solved, "certified": certified,
           "certification_ms": {"p50": float(np.percentile(t, 50)),
                                "p95": float(np.percentile(t, 95)),
                                "max": float(t.max())} if t.size else None}
    log(f"  {solved}/{cycles} solved, {certified} certified; certification "
        + (f"p50 {out['certification_ms']['p50']:.0f} ms, p95 "
           f"{out['certification_ms']['p95']:.0f} ms, max {out['certification_ms']['max']:.0f} ms"
           if t.size else "never ran"))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--games", type=int, default=5, help="random games per family")
    p.add_argument("--backend", default="altro", help="joint solve backend (default altro)")
    p.add_argument("--families", default=",".join(FAMILIES),
                   help=f"comma-separated, of {', '.join(FAMILIES)}")
    p.add_argument("--tol", type=float, default=1e-4, help="relative Nash-gap tolerance")
    p.add_argument("--receding", type=int, default=0, metavar="CYCLES",
                   help="also time the rod_two_humans planner game's certificate")
    p.add_argument("--json", metavar="OUT.json")
    args = p.parse_args(argv)
    families = [f for f in args.families.split(",") if f]
    for f in families:
        if f not in FAMILIES:
            p.error(f"--families: unknown family {f!r} (known: {', '.join(FAMILIES)})")
    print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    out = {"rows": [], "load_start": os.getloadavg()[0]}
    for f in families:
        rows = run_family(f, args.games, args.backend, args.tol)
        out["rows"] += rows
        conv = [r for r in rows if r["status"] == "solved"]
        ours = sum(r["certified"] for r in conv)
        ind = sum(r["independent_certified"] for r in conv)
        missed = [r["seed"] for r in conv if r["independent_certified"] and not r["certified"]
                  and not r["improvement_confirmed"]]
        ct = [r["certification_time_s"] for r in conv]
        print(f"{f}: {len(conv)}/{len(rows)} converged; certified: certifier {ours}, "
              f"independent {ind}; false negatives (independent yes, certifier no, no "
              f"confirmed improvement): {missed or 'none'}"
              + (f"; certification median {np.median(ct):.1f} s, max {max(ct):.1f} s"
                 if ct else ""))
    if args.receding:
        out["receding"] = run_receding(args.receding)
    out["load_end"] = os.getloadavg()[0]
    print(f"load at the end {out['load_end']:.1f}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
