"""``potgame bench``: solve many random initial conditions with several methods.

Methods (``--methods``, comma-separated):

* ``potential:ipopt``, ``potential:fatrop`` (``potential`` = the scenario's
  backend) -- the single OCP of Theorem 2, :class:`~potgame_planner.ocp.PotentialOCP`;
* ``certified:ipopt``, ``certified:fatrop`` -- the potential OCP plus its
  certificate and the descent restart when an agent can improve
  (:class:`CertifiedPotential`); its time includes the best-response solves;
* ``algames`` -- :class:`~potgame_planner.baselines.algames.AlgamesSolver`;
* ``ibr``, ``ibr:ipopt``, ``ibr:fatrop`` -- iterative best response.

Per sample and method the solver call is timed (each method's own
``solve_time_s``: the NLP call for the potential OCP, the Newton loop for
ALGAMES, the sweeps for IBR; every method had one untimed warm-up solve at the
scenario's nominal start, construction time is reported separately).  Then,
outside the timed region, the result is checked the same way for every
method: joint violation (:class:`~potgame_planner.baselines.JointResiduals`),
distances, and the best-response certificate
(:class:`~potgame_planner.certificate.EquilibriumCertifier`).  A *success*
needs all three: the solver reported convergence, the trajectories are
feasible, the Nash gap is within tolerance.  The raw solver-success count is
reported too, because a success flag alone is not evidence.
"""
from __future__ import annotations

import json
import os
import platform
import sys
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Callable, Dict, List, Mapping, Sequence

import numpy as np

from potgame_shared.yaml_file import YamlFileError, read_yaml

from .altro.codegen import find_compiler
from .baselines import JointResiduals
from .baselines.algames import AlgamesSettings, AlgamesSolver
from .baselines.ibr import IBRSettings, IterativeBestResponse
from .certificate import EquilibriumCertifier, solve_certified
from .constraints import CylinderClearance, FixedDistance, MinDistance
from .ocp import PotentialOCP
from .sampling import draw_initial_states
from .scenario import ScenarioSpec, load_scenario, parse_bench
from .backends import backend_names
from .settings import SolverSettings

DEFAULT_METHODS = ("potential:ipopt", "potential:fatrop", "algames", "ibr")
_PRESET_KEYS = {"scenario", "samples", "seed", "methods", "json", "plot", "tol", "options",
                "description"}


class BenchError(ValueError):
    """Bad benchmark input (methods, preset, options); the message is one line."""


@dataclass
class Tolerances:
    """What counts as a success (see module docstring).

    Attributes
    ----------
    nash_gap : float
        Relative best-response gap of the certificate.
    violation : float
        Largest joint violation (dynamics, constraints, bounds).
    distance : float
        Slack (m) on every distance constraint: ``min distance >= d - distance``.
    """

    nash_gap: float = 1e-4
    violation: float = 1e-5
    distance: float = 1e-4


# ----------------------------------------------------------------- methods
@dataclass
class Method:
    """One benchmarked method, built once for the game."""

    name: str
    solver: object
    build_time_s: float
    stats: Callable[[], dict] = field(default=lambda: {})
    ocp: object = None      # the joint potential OCP, for the KKT part of the certificate

    def solve(self, x0, goals):
        return self.solver.solve(x0, goals)


def parse_methods(text: str | Sequence[str]) -> List[str]:
    """Validate a method list (``"a,b"`` or a sequence); returns canonical names."""
    items = [t.strip() for t in text.split(",")] if isinstance(text, str) else list(text)
    out = []
    for t in items:
        if not isinstance(t, str) or not t:
            raise BenchError(f"--methods: empty method name in {text!r}")
        kind, _, backend = t.partition(":")
        if kind not in ("potential", "certified", "algames", "ibr"):
            raise BenchError(f"--methods: unknown method {t!r} (expected potential[:ipopt|"
                             f":fatrop], certified[:ipopt|:fatrop], algames, "
                             f"ibr[:ipopt|:fatrop])")
        if backend and (kind == "algames" or backend not in backend_names()):
            raise BenchError(f"--methods: {t!r}: unknown backend {backend!r}")
        if t in out:
            raise BenchError(f"--methods: {t!r} given twice")
        out.append(t)
    if not out:
        raise BenchError("--methods: no method given")
    return out


def _dataclass_from(cls, raw, where):
    if raw is None:
        return cls()
    if not isinstance(raw, dict):
        raise BenchError(f"{where}: expected a mapping")
    names = {f.name for f in fields(cls)}
    extra = sorted(set(raw) - names)
    if extra:
        raise BenchError(f"{where}: unknown field(s) {', '.join(extra)} "
                         f"(allowed: {', '.join(sorted(names))})")
    try:
        obj = cls(**raw)
        if hasattr(obj, "validate"):
            obj.validate()
    except (TypeError, ValueError) as e:
        raise BenchError(f"{where}: {e}") from None
    return obj


def build_method(name: str, spec: ScenarioSpec, game, options: Mapping | None = None) -> Method:
    """Construct method ``name`` for ``game`` (``options``: per-kind settings overrides)."""
    options = options or {}
    kind, _, backend = name.partition(":")
    settings = SolverSettings(**{**vars(spec.solver), "backend": backend or spec.solver.backend})
    t0 = time.perf_counter()
    if kind == "potential":
        solver = PotentialOCP(game, settings)
        return Method(name, solver, time.perf_counter() - t0, ocp=solver)
    if kind == "certified":
        solver = CertifiedPotential(game, settings)
        return Method(name, solver, time.perf_counter() - t0,
                      lambda: {"certificate_rounds": solver.last_rounds}, ocp=solver.ocp)
    if kind == "algames":
        solver = AlgamesSolver(game, _dataclass_from(AlgamesSettings, options.get("algames"),
                                                     "options.algames"))
        return Method(name, solver, time.perf_counter() - t0,
                      lambda: {k: v for k, v in solver.last_stats.items() if k != "history"})
    solver = IterativeBestResponse(game, settings,
                                   _dataclass_from(IBRSettings, options.get("ibr"), "options.ibr"))
    return Method(name, solver, time.perf_counter() - t0, lambda: dict(solver.last_stats))


class CertifiedPotential:
    """The potential OCP followed by its certificate and, where an agent can
    still improve, the descent restart (:func:`~potgame_planner.certificate.solve_certified`).

    ``solve_time_s`` of its solutions covers the whole procedure: the joint
    solve, every best-response solve of the certificate and any restart.
    """

    def __init__(self, game, settings: SolverSettings):
        self.ocp = PotentialOCP(game, settings)
        self.certifier = EquilibriumCertifier(game, settings)
        self.last_rounds = 0

    def solve(self, x0, goals):
        t0 = time.perf_counter()
        sol = solve_certified(self.ocp, self.certifier, x0, goals)
        sol.solve_time_s = time.perf_counter() - t0
        self.last_rounds = sol.certificate_rounds
        return sol


# ------------------------------------------------------------ evaluation
def _distance_checks(game, sol, slack: float):
    """(worst min distance over MinDistance constraints in m, all distance constraints ok)."""
    worst, ok = None, True
    for c in game.constraints:
        label = c.label()
        if label not in sol.min_distances:
            continue
        d = sol.min_distances[label]
        if isinstance(c, MinDistance):
            worst = d if worst is None else min(worst, d)
            ok &= d >= c.min_distance - slack
        elif isinstance(c, CylinderClearance):
            ok &= d >= c.radius - slack
        elif isinstance(c, FixedDistance):
            ok &= abs(d - c.length) <= slack
    return worst, bool(ok)


def _positions(game, states) -> np.ndarray:
    """(N, T+1, p) array of every agent's position components.

    ``p`` is the largest position dimension; agents with fewer (a person in
    the plane next to a drone in space) are padded with zeros, which leaves
    the distance between two trajectories of the same agent unchanged.
    """
    parts = [np.asarray(states[a.name], float)[:, list(a.dynamics.position_indices)]
             for a in game.agents]
    p = max(x.shape[1] for x in parts)
    return np.stack([np.pad(x, ((0, 0), (0, p - x.shape[1]))) for x in parts])


def evaluate(game, method: Method, sol, x0, goals, certifier, residuals, tol: Tolerances):
    """Checks of one solution outside the timed region -> (record, positions or None)."""
    violation = residuals.violation(sol.states, sol.inputs, x0)
    worst_d, dist_ok = _distance_checks(game, sol, tol.distance)
    feasible = bool(np.isfinite(violation) and violation <= tol.violation and dist_ok)
    rec = {"status": sol.status, "solver_status": sol.solver_status,
           "raw_success": bool(sol.success), "solve_time_s": sol.solve_time_s,
           "iterations": int(sol.iterations), "violation": violation,
           "min_distance": worst_d, "feasible": feasible, "nash_gap": None,
           "nash_gap_per_agent": None, "kkt_residual": None, "certified": False,
           "costs": dict(sol.costs), "stats": method.stats()}
    if sol.success:
        cert = certifier.certify(sol, x0, goals, method.ocp)
        rec["nash_gap"] = cert.nash_gap if np.isfinite(cert.nash_gap) else None
        rec["nash_gap_per_agent"] = cert.nash_gap_per_agent
        if cert.kkt_residual_per_agent:
            rec["kkt_residual"] = max(cert.kkt_residual_per_agent.values())
        rec["certified"] = bool(cert.certified and rec["nash_gap"] is not None
                                and rec["nash_gap"] <= tol.nash_gap)
    rec["success"] = bool(rec["raw_success"] and feasible and rec["certified"])
    return rec, (_positions(game, sol.states) if rec["success"] else None)


# ----------------------------------------------------------------- stats
def _stat(values, fn):
    vals = [v for v in values if v is not None and np.isfinite(v)]
    return float(fn(vals)) if vals else None


def time_stats(times_s: Sequence[float]) -> Dict[str, float]:
    """Mean, std, median, p95, p99, max and min of solve times (s); NaN when empty."""
    t = np.asarray(times_s, float)
    keys = ("mean_s", "std_s", "median_s", "p95_s", "p99_s", "max_s", "min_s")
    if t.size == 0:
        return {k: float("nan") for k in keys}
    vals = (t.mean(), t.std(), np.median(t), np.percentile(t, 95), np.percentile(t, 99),
            t.max(), t.min())
    return {k: float(v) for k, v in zip(keys, vals)}


def summarize(records: List[dict], name: str, method: Method, warmup_s: float) -> dict:
    """Per-method summary over all samples (times over all samples, incl. failures)."""
    rs = [r["methods"][name] for r in records]
    claimed = [r for r in rs if r["raw_success"]]
    ok = [r for r in rs if r["success"]]
    return {
        "samples": len(rs), "successes": len(ok), "raw_successes": len(claimed),
        "feasible": sum(r["feasible"] for r in rs), "certified": sum(r["certified"] for r in rs),
        **time_stats([r["solve_time_s"] for r in rs]),
        "mean_s_successes": _stat([r["solve_time_s"] for r in ok], np.mean),
        "mean_iterations": float(np.mean([r["iterations"] for r in rs])),
        "worst_violation": _stat([r["violation"] for r in claimed], np.max),
        "worst_min_distance": _stat([r["min_distance"] for r in claimed], np.min),
        "mean_nash_gap": _stat([r["nash_gap"] for r in claimed], np.mean),
        "max_nash_gap_successes": _stat([r["nash_gap"] for r in ok], np.max),
        "build_time_s": method.build_time_s, "warmup_s": warmup_s,
    }


def agreement(names: List[str], records: List[dict], positions: Dict, same_tol: float = 1e-3):
    """For each pair of methods: distance between their trajectories where both succeed.

    Distance = max over agents and steps of the Euclidean position difference (m).
    """
    out = {}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            rows = []
            for r in records:
                k = r["sample"]
                pa, pb = positions[a].get(k), positions[b].get(k)
                if pa is None or pb is None:
                    continue
                d = float(np.max(np.linalg.norm(pa - pb, axis=-1)))
                rows.append({"sample": k, "distance_m": d,
                             "nash_gap_a": r["methods"][a]["nash_gap"],
                             "nash_gap_b": r["methods"][b]["nash_gap"]})
            dist = [row["distance_m"] for row in rows]
            out[f"{a} vs {b}"] = {
                "both_succeeded": len(rows),
                "same_equilibrium": sum(d <= same_tol for d in dist),
                "same_tol_m": same_tol,
                "median_distance_m": float(np.median(dist)) if dist else None,
                "max_distance_m": float(np.max(dist)) if dist else None,
                "samples": rows}
    return out


def machine_info() -> dict:
    """CPU model, core count, load, library versions and the C compiler that
    ``altro`` code generation would use (for the report)."""
    import casadi
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = [round(v, 2) for v in os.getloadavg()]
    except OSError:
        load = None
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "casadi": casadi.__version__,
            "numpy": np.__version__, "compiler": find_compiler() or "none",
            "load_average_start": load}


# ----------------------------------------------------------------- runner
class Progress:
    """A text progress bar on a stream (``\\r`` updates on a TTY, periodic lines otherwise)."""

    def __init__(self, total: int, stream=None, width: int = 30, enabled: bool = True):
        stream = stream if stream is not None else sys.stderr
        self.total, self.stream, self.width, self.enabled = total, stream, width, enabled
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(stream, "isatty", lambda: False)())

    def update(self, done: int, note: str = "") -> None:
        if not self.enabled:
            return
        if not self.tty and done not in (0, self.total) and done % max(1, self.total // 20):
            return
        frac = done / self.total if self.total else 1.0
        fill = int(round(frac * self.width))
        el = time.perf_counter() - self.t0
        eta = el / done * (self.total - done) if done else 0.0
        line = (f"[{'#' * fill}{'.' * (self.width - fill)}] {done}/{self.total} "
                f"{el:.0f}s elapsed, ~{eta:.0f}s left {note}")
        self.stream.write(("\r" + line[:150].ljust(150)) if self.tty else line + "\n")
        if self.tty and done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def run_benchmark(spec: ScenarioSpec, methods: Sequence[str], samples: int, seed: int,
                  tol: Tolerances | None = None, options: Mapping | None = None,
                  progress: bool = True, log=None) -> dict:
    """Run the benchmark; returns the JSON-ready result (see :func:`write_json`)."""
    tol = tol or Tolerances()
    log = log or (lambda m: None)
    bench = parse_bench(spec)
    game = spec.game()
    info = machine_info()
    built: Dict[str, Method] = {}
    for name in methods:
        built[name] = build_method(name, spec, game, options)
        log(f"built {name} in {built[name].build_time_s:.2f} s")
    t0 = time.perf_counter()
    certifier = EquilibriumCertifier(game, SolverSettings(**{**vars(spec.solver),
                                                             "backend": "ipopt"}),
                                     tol=tol.nash_gap)
    residuals = JointResiduals(game)
    cert_build = time.perf_counter() - t0
    warmup = {}
    for name, m in built.items():       # untimed warm-up at the nominal start
        t0 = time.perf_counter()
        m.solve(spec.x0, spec.goals)
        warmup[name] = time.perf_counter() - t0
    starts = draw_initial_states(spec, bench, seed, samples)
    records, positions = [], {n: {} for n in methods}
    bar = Progress(samples, enabled=progress)
    bar.update(0)
    for k, x0 in enumerate(starts):
        rec = {"sample": k, "x0": {n: v.tolist() for n, v in x0.items()}, "methods": {}}
        notes = []
        for name, m in built.items():
            sol = m.solve(x0, spec.goals)
            r, pos = evaluate(game, m, sol, x0, spec.goals, certifier, residuals, tol)
            rec["methods"][name] = r
            if pos is not None:
                positions[name][k] = pos
            notes.append(f"{name} {'ok' if r['success'] else 'FAIL'}")
        records.append(rec)
        bar.update(k + 1, "| " + ", ".join(notes))
    try:
        info["load_average_end"] = [round(v, 2) for v in os.getloadavg()]
    except OSError:
        info["load_average_end"] = None
    summaries = {n: summarize(records, n, m, warmup[n]) for n, m in built.items()}
    return {
        "scenario": spec.name, "scenario_file": spec.source, "samples": samples, "seed": seed,
        "bench": vars(bench), "tolerances": vars(tol), "machine": info,
        "certifier_build_time_s": cert_build,
        "methods": summaries,
        "speed_ratios": speed_ratios(summaries),
        "agreement": agreement(list(methods), records, positions),
        "records": records,
    }


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, float) and not np.isfinite(o):
        return None
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(o):
    """Replace non-finite floats by None (strict JSON)."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (float, np.floating)):
        return float(o) if np.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    return o


def speed_ratios(summaries: Mapping[str, dict]) -> Dict[str, float]:
    """``"<baseline> / <potential method>"`` -> ratio of mean solve times (same run).

    Baselines are the game solvers (``algames``, ``ibr...``); the potential
    methods are ``potential:*`` and ``certified:*``.  The paper's ratio
    (ALGAMES / ALTRO) is about 22.
    """
    out = {}
    for b, sb in summaries.items():
        if b.split(":")[0] not in ("algames", "ibr"):
            continue
        for p, sp in summaries.items():
            if p.split(":")[0] in ("potential", "certified") and sb.get("mean_s") \
                    and sp.get("mean_s"):
                out[f"{b} / {p}"] = sb["mean_s"] / sp["mean_s"]
    return out


def write_json(result: dict, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_clean(result), indent=1, default=_json_default,
                               allow_nan=False))
    return path


def format_table(result: dict) -> str:
    """The per-method results as a Markdown table (times in ms)."""
    head = ("| method | successes | solver-reported | mean ± std [ms] | median | p95 | max | "
            "mean iters | worst violation | worst min dist [m] | mean nash gap |")
    lines = [head, "|" + "---|" * 11]
    n = result["samples"]

    def ms(v):
        return "-" if v is None else f"{1e3 * v:.1f}"

    def sci(v):
        return "-" if v is None else f"{v:.1e}"

    for name, s in result["methods"].items():
        dist = s["worst_min_distance"]
        lines.append(
            f"| {name} | {s['successes']}/{n} | {s['raw_successes']}/{n} | "
            f"{ms(s['mean_s'])} ± {ms(s['std_s'])} | {ms(s['median_s'])} | {ms(s['p95_s'])} | "
            f"{ms(s['max_s'])} | {s['mean_iterations']:.1f} | {sci(s['worst_violation'])} | "
            f"{'-' if dist is None else f'{dist:.4f}'} | {sci(s['mean_nash_gap'])} |")
    return "\n".join(lines)


# ------------------------------------------------------------------ plot
def plot_histograms(result: dict, path, log_ratio: float = 30.0) -> Path:
    """Solve-time histograms of every method on one figure (the paper's Fig. 4).

    The x axis (ms) is logarithmic when the slowest and fastest solve times
    differ by more than ``log_ratio``.
    """
    from .plotting import pyplot, save_figure
    plt = pyplot()

    times = {n: 1e3 * np.array([r["methods"][n]["solve_time_s"] for r in result["records"]])
             for n in result["methods"]}
    lo = min(float(t.min()) for t in times.values())
    hi = max(float(t.max()) for t in times.values())
    log = hi / max(lo, 1e-9) > log_ratio
    bins = (np.geomspace(lo * 0.9, hi * 1.1, 50) if log else np.linspace(0, hi * 1.05, 50))
    fig, ax = plt.subplots(figsize=(7.0, 3.8), dpi=100)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (name, t) in enumerate(times.items()):
        s = result["methods"][name]
        color = colors[i % len(colors)]
        ax.hist(t, bins=bins, alpha=0.5, color=color,
                label=f"{name}: {1e3 * s['mean_s']:.0f} ± {1e3 * s['std_s']:.0f} ms "
                      f"({s['successes']}/{s['samples']} ok)")
        failed = [1e3 * r["methods"][name]["solve_time_s"] for r in result["records"]
                  if not r["methods"][name]["success"]]
        if failed:
            ax.hist(failed, bins=bins, histtype="step", hatch="////", color=color, linewidth=0.8)
    if log:
        from matplotlib.ticker import FuncFormatter, LogLocator
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.set_xlabel("solve time [ms]" + (" (log scale)" if log else "")
                  + "; hatched: failed samples")
    ax.set_ylabel("samples")
    ax.set_title(f"{result['scenario']}: {result['samples']} random initial conditions "
                 f"(seed {result['seed']})", fontsize=10)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


# ----------------------------------------------------------- presets/CLI
def load_preset(path) -> dict:
    """Read a benchmark preset (``config/benchmarks/*.yaml``).

    Keys: ``scenario`` (required), ``samples``, ``seed``, ``methods`` (list),
    ``json``, ``plot``, ``tol`` and ``options`` (``{algames: {...}, ibr:
    {...}}`` settings overrides).  Relative paths are relative to the preset
    file's directory.
    """
    path = Path(path)
    try:
        data = read_yaml(path)
    except YamlFileError as e:
        raise BenchError(f"{path}: {e}") from None
    if not isinstance(data, dict):
        raise BenchError(f"{path}: expected a mapping with scenario, samples, methods, ...")
    extra = sorted(set(data) - _PRESET_KEYS)
    if extra:
        raise BenchError(f"{path}: unknown field(s) {', '.join(map(str, extra))} "
                         f"(allowed: {', '.join(sorted(_PRESET_KEYS))})")
    if not isinstance(data.get("scenario"), str):
        raise BenchError(f"{path}: scenario: expected the path of a scenario file")
    for key in ("scenario", "json", "plot"):
        if data.get(key) is not None:
            if not isinstance(data[key], str):
                raise BenchError(f"{path}: {key}: expected a path")
            data[key] = str((path.parent / data[key]).resolve())
    for key in ("samples", "seed"):
        v = data.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0
                              or (key == "samples" and v < 1)):
            kind = "positive" if key == "samples" else "non-negative"
            raise BenchError(f"{path}: {key}: expected a {kind} integer, got {v!r}")
    if data.get("methods") is not None:
        try:
            data["methods"] = parse_methods(data["methods"])
        except BenchError as e:
            raise BenchError(f"{path}: methods: {e}".replace("--methods: ", "")) from None
    if data.get("options") is not None and not isinstance(data["options"], dict):
        raise BenchError(f"{path}: options: expected a mapping")
    extra = sorted(set(data.get("options") or {}) - {"algames", "ibr"})
    if extra:
        raise BenchError(f"{path}: options: unknown method(s) {', '.join(extra)} "
                         f"(allowed: algames, ibr)")
    return data


def run_from_args(args) -> int:
    """Body of ``potgame bench``; raises BenchError/ScenarioError on bad input."""
    preset = load_preset(args.preset) if args.preset else {}
    scenario = args.scenario or preset.get("scenario")
    if not scenario:
        raise BenchError("give a scenario file or --preset")
    spec = load_scenario(scenario)
    bench = parse_bench(spec)
    samples = args.samples if args.samples is not None else preset.get("samples", bench.samples)
    seed = args.seed if args.seed is not None else preset.get("seed", 0)
    if samples < 1:
        raise BenchError(f"--samples must be >= 1, got {samples}")
    if seed < 0:
        raise BenchError(f"--seed must be >= 0, got {seed}")
    methods = parse_methods(args.methods) if args.methods else preset.get(
        "methods", list(DEFAULT_METHODS))
    tol = args.tol if args.tol is not None else preset.get("tol", 1e-4)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not tol > 0:
        raise BenchError(f"--tol must be a positive number, got {tol!r}")
    options = preset.get("options") or {}
    # Build every method's settings now, so that bad options fail before any solve.
    for kind, cls in (("algames", AlgamesSettings), ("ibr", IBRSettings)):
        _dataclass_from(cls, options.get(kind), f"options.{kind}")
    out_json = args.json or preset.get("json")
    out_plot = args.plot or preset.get("plot")
    print(f"potgame bench: {spec.name}, {samples} samples, seed {seed}, methods "
          f"{', '.join(methods)}", file=sys.stderr)
    result = run_benchmark(spec, methods, samples, seed, Tolerances(nash_gap=float(tol)),
                           options, progress=not args.quiet,
                           log=lambda m: print(f"potgame bench: {m}", file=sys.stderr))
    print(format_table(result))
    for pair, r in result["speed_ratios"].items():
        print(f"speed ratio {pair} (mean solve time, this run): {r:.1f}x")
    for pair, a in result["agreement"].items():
        d = a["max_distance_m"]
        print(f"agreement {pair}: both succeeded on {a['both_succeeded']}, same equilibrium "
              f"(<= {a['same_tol_m']:g} m) on {a['same_equilibrium']}, max distance "
              f"{'-' if d is None else f'{d:.3f} m'}")
    if out_json:
        print(f"potgame bench: wrote {write_json(result, out_json)}", file=sys.stderr)
    if out_plot:
        print(f"potgame bench: wrote {plot_histograms(result, out_plot)}", file=sys.stderr)
    return 0
