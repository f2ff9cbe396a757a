"""The ``potgame`` command line.

- ``potgame solve SCENARIO.yaml [...]``: solve (and certify) one game;
- ``potgame bench``: time the methods on random initial conditions;
- ``potgame prebuild SCENARIO.yaml [--planner-params FILE ...] [--set F=V ...]``:
  build (compile) a swarm's component OCPs before a flight
  (:mod:`potgame_planner.receding.prebuild`);
- ``potgame animate RECORDING.mcap -o flight.gif [--fps F] [--speed S] [--side]``:
  a GIF of a recorded flight (:func:`potgame_shared.animation.main`);
- ``potgame campaign PRESET.yaml [...]`` / ``potgame campaign replay ...``:
  the closed-loop safety campaign (:func:`potgame_campaign.cli.main`).

``animate`` and ``campaign`` hand their arguments to those functions
unchanged (``potgame animate --help`` is their help).  Errors in the input
(bad YAML, bad fields, a non-potential game, bad options) print one line to
stderr and exit with status 2; a solve that fails or is not certified when
``--certify`` is given exits with status 1, after writing what it has.
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import time
from pathlib import Path

from . import __version__
from .potential import NotAPotentialGameError
from .scenario import ScenarioError, load_scenario
from .backends import backend_names

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

DELEGATED = {
    "animate": ("potgame_shared.animation",
                "draw a recorded flight (rosbag2 MCAP, e.g. out/demo/demo.mcap) as a GIF: top "
                "view, optional side view (see potgame animate --help)"),
    "campaign": ("potgame_campaign.cli",
                 "run a randomized closed-loop safety campaign, or replay one of its "
                 "episodes (see potgame campaign --help)"),
}
"""Subcommands whose arguments go unchanged to ``<module>.main(argv)``."""


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line (``potgame solve: error: ...``, exit 2)."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="potgame", description=(
        "Plan constrained multi-agent trajectories as a dynamic potential game: one OCP "
        "whose cost is the sum of the agents' costs (Bhatt, Jia, Mehr)."))
    p.add_argument("--version", action="version", version=f"potgame {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("solve", help="solve one scenario file")
    s.add_argument("scenario", help="scenario YAML (see config/scenarios/)")
    s.add_argument("--backend", choices=backend_names(), help="override solver.backend")
    s.add_argument("--json", metavar="OUT.json", help="write trajectories and diagnostics")
    s.add_argument("--plot", metavar="OUT.png", help="draw paths with separation discs")
    s.add_argument("--certify", action="store_true",
                   help="solve every agent's best response and report the Nash gap")
    s.add_argument("--tol", type=float, default=1e-4,
                   help="relative Nash-gap tolerance of the certificate (default 1e-4)")
    s.set_defaults(func=cmd_solve)
    b = sub.add_parser("bench", help="time methods on random initial conditions "
                                     "(the scenario's bench: section)")
    b.add_argument("scenario", nargs="?", help="scenario YAML with a bench: section")
    b.add_argument("--preset", metavar="PRESET.yaml",
                   help="benchmark preset (config/benchmarks/); flags override it")
    b.add_argument("--samples", type=int, help="number of initial conditions "
                                               "(default: bench.samples)")
    b.add_argument("--seed", type=int, help="random seed (default 0)")
    b.add_argument("--methods", help="comma-separated: potential:ipopt, potential:fatrop, "
                                     "algames, ibr (default: all four)")
    b.add_argument("--json", metavar="OUT.json", help="write summary, per-sample records "
                                                      "and the agreement section")
    b.add_argument("--plot", metavar="OUT.png", help="solve-time histograms of all methods")
    b.add_argument("--tol", type=float, help="relative Nash-gap tolerance (default 1e-4)")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.set_defaults(func=cmd_bench)
    pb = sub.add_parser("prebuild", help="build (compile) a swarm's component OCPs before "
                                         "a flight, one per group shape")
    pb.add_argument("scenario", help="scenario YAML (e.g. config/scenarios/swarm_eight.yaml)")
    pb.add_argument("--planner-params", metavar="FILE", action="append", default=[],
                    help="a planner_node parameter file; repeat the option for several, "
                         "read in order (e.g. --planner-params config/planner.yaml "
                         "--planner-params config/planner_swarm.yaml)")
    pb.add_argument("--set", metavar="FIELD=VALUE", action="append", default=[],
                    help="one more planner parameter (YAML value), after the files")
    pb.set_defaults(func=cmd_prebuild)
    for name, (_, text) in DELEGATED.items():
        # listed for `potgame --help`; main() hands their arguments over before parsing
        sub.add_parser(name, help=text, add_help=False)
    return p


def _fail(msg: str) -> int:
    print(f"potgame: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def cmd_solve(args) -> int:
    from .certificate import EquilibriumCertifier, solve_certified
    from .ocp import PotentialOCP

    if not args.tol > 0:
        return _fail(f"--tol must be positive, got {args.tol}")
    try:
        spec = load_scenario(args.scenario)
        if args.backend:
            spec.solver.backend = args.backend
        game = spec.game()
        ocp = PotentialOCP(game, spec.solver)
    except (ScenarioError, NotAPotentialGameError) as e:
        return _fail(str(e))
    except ValueError as e:
        return _fail(f"{args.scenario}: {e}")
    except Exception as e:      # an input the validation did not foresee: still one line
        return _fail(f"{args.scenario}: cannot build the game: {type(e).__name__}: {e}")
    print(f"potgame: {spec.name}: {len(game.agents)} agents, T = {game.horizon} x "
          f"{game.dt:g} s, backend {spec.solver.backend} (built in {ocp.build_time_s:.2f} s)")
    if args.certify:
        certifier = EquilibriumCertifier(game, spec.solver, tol=args.tol)
        sol = solve_certified(ocp, certifier, spec.x0, spec.goals,
                              log=lambda m: print(f"potgame: {m}"))
    else:
        sol = ocp.solve(spec.x0, spec.goals)
    print(sol.summary())
    if sol.certificate is not None:
        print(sol.certificate.summary())
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        data = {"scenario": spec.name, **sol.to_dict()}
        out.write_text(json.dumps(data, indent=1))
        print(f"potgame: wrote {out}")
    if args.plot:
        from .plotting import plot_paths
        title = f"{spec.name}: {sol.status}, {1e3 * sol.solve_time_s:.0f} ms ({sol.backend})"
        print(f"potgame: wrote {plot_paths(game, sol.states, args.plot, title)}")
    if not sol.success:
        return EXIT_FAILED
    if args.certify and not sol.certificate.certified:
        return EXIT_FAILED
    return EXIT_OK


def cmd_prebuild(args) -> int:
    import yaml
    from .receding import PlannerConfig, PlannerConfigError
    from .receding.config import read_params_file
    from .receding.prebuild import prebuild

    params = {}
    try:
        for path in args.planner_params:
            params.update(read_params_file(path))
    except PlannerConfigError as e:
        return _fail(str(e))
    for item in args.set:
        key, eq, text = item.partition("=")
        if not eq or not key.strip():
            return _fail(f"--set {item!r}: expected FIELD=VALUE")
        try:
            params[key.strip()] = yaml.safe_load(text)
        except yaml.YAMLError as e:
            return _fail(f"--set {key.strip()}: not a YAML value ({str(e).splitlines()[0]})")
    params.pop("scenario", None)
    try:
        spec = load_scenario(args.scenario)
        config = PlannerConfig.from_dict(params, "planner")
        t0 = time.perf_counter()
        shapes = prebuild(spec, config, log=lambda m: print(f"potgame prebuild: {m}",
                                                             flush=True))
    except (ScenarioError, PlannerConfigError) as e:
        return _fail(str(e))
    compiled = sum(r["compiled_now"] for r in shapes)
    print(f"potgame prebuild: {spec.name}: {len(shapes)} group shapes, {compiled} compiled "
          f"now, {time.perf_counter() - t0:.1f} s")
    return EXIT_OK


def cmd_bench(args) -> int:
    from .bench import BenchError, run_from_args

    try:
        return run_from_args(args)
    except (ScenarioError, BenchError, NotAPotentialGameError) as e:
        return _fail(str(e))


def main(argv=None) -> int:
    """Run one command; exit status 0 ok, 1 solve/certificate failed, 2 bad input,
    3 internal error (a bug: one line, or the traceback with ``POTGAME_DEBUG=1``),
    130 interrupted.  ``animate`` and ``campaign`` return what their own
    ``main`` returns."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv and argv[0] in DELEGATED:
            return importlib.import_module(DELEGATED[argv[0]][0]).main(argv[1:])
        args = _parser().parse_args(argv)
        return args.func(args)
    except KeyboardInterrupt:
        print("potgame: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:          # a bug, not bad input: say so in one line
        if os.environ.get("POTGAME_DEBUG"):
            raise
        print(f"potgame: internal error: {type(e).__name__}: {e} (rerun with "
              f"POTGAME_DEBUG=1 for the traceback, and please report it)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
