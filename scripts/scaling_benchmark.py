#!/usr/bin/env python3
"""Scaling sweep of the potential OCP over the number of agents (issue 10, item 4).

Usage::

    nice -n 19 .venv/bin/python scripts/scaling_benchmark.py --preset config/bench/scaling.yaml
        [--repeats K] [--json OUT.json] [--plot OUT.png] [--quiet]

The preset (``config/bench/*.yaml``, checked on load, one-line errors naming
the field) lists the backends, the families of scenes and their sizes.  Per
family, size ``N`` and backend (all backends in the same run):

1. build the joint :class:`~potgame_planner.ocp.PotentialOCP` (``build_s``:
   for ``altro`` this includes compiling its C code on a cold cache, see
   ``codegen``) and solve the nominal scene once, untimed (``warmup_s``);
2. solve ``repeats`` scenes with perturbed starts (seeded); the wall time of
   each whole ``solve`` call is the sample (median, p95);
3. certify the first ``certify_repeats`` solved samples with
   :class:`~potgame_planner.certificate.EquilibriumCertifier` (outside the
   timed region).  Each sample also records the process's CPU time: on a
   shared machine the wall time grows with the load, the CPU time much less.

A backend whose warm-up or any timed solve takes longer than ``limit_s`` is
dropped for the larger sizes of that family (the point is kept and marked
``exceeded``); backends that can stop on time (``enforces_wall_time``) get
``max_wall_time_s = limit_s`` so one slow solve costs at most that.  The JSON
records the machine (CPU, load average before and after, the BLAS kernel via
threadpoolctl when it is installed, ``OPENBLAS_CORETYPE`` as found -- never
changed); the plot shows median solve time against N on log-log axes with
the least-squares exponent per backend and family.

Families (``scene``):

* ``unicycles_circle`` -- :func:`potgame_planner.examples.circle_swap`.
* ``drones_people`` -- :func:`drones_with_people`: N free drones (the
  rod_two_humans drone model) on a circle swapping to the antipodes while a
  few people walk across it.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from potgame_planner.backends import backend_names, backend_spec  # noqa: E402
from potgame_planner.bench import machine_info, time_stats, write_json  # noqa: E402
from potgame_planner.certificate import EquilibriumCertifier  # noqa: E402
from potgame_planner.examples import circle_swap  # noqa: E402
from potgame_planner.ocp import PotentialOCP  # noqa: E402
from potgame_planner.scenario import parse_scenario  # noqa: E402
from potgame_planner.settings import SolverSettings  # noqa: E402
from potgame_shared import fields as F  # noqa: E402
from potgame_shared.yaml_file import YamlFileError, read_yaml  # noqa: E402

SCENES = ("unicycles_circle", "drones_people")
_TOP_KEYS = {"description", "backends", "limit_s", "repeats", "certify_repeats", "seed",
             "families", "json", "plot"}
_FAMILY_KEYS = {"name", "scene", "horizon", "sizes", "perturb", "skip"}
_SKIP_KEYS = {"from", "reason"}


class ScalingError(ValueError):
    """Bad preset or command line; the message is one line naming the field."""


def _error(where: str):
    return lambda fld, msg: ScalingError(f"{where}: {fld}: {msg}")


# ------------------------------------------------------------------ preset
@dataclass(frozen=True)
class Family:
    """One family of scenes swept over ``sizes``.

    Attributes
    ----------
    name : str
    scene : str
        One of :data:`SCENES`.
    horizon : int
        Steps of 0.1 s.
    sizes : tuple of int
        Numbers of agents (unicycles) or drones, increasing.
    perturb : float
        Start perturbation of the timed repetitions: U(-perturb, perturb) m
        per position component (and rad on unicycle headings).
    skip : dict backend -> (from_n, reason)
        Sizes ``>= from_n`` of that backend are not run; the result lists
        them as ``skipped`` with the reason (a cut stated, never silent).
    """

    name: str
    scene: str
    horizon: int
    sizes: tuple
    perturb: float
    skip: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Preset:
    """A checked sweep preset (see :func:`load_preset`)."""

    backends: tuple
    limit_s: float
    repeats: int
    certify_repeats: int
    seed: int
    families: tuple
    json: str | None = None
    plot: str | None = None
    description: str = ""
    source: str = "<dict>"


def parse_preset(data, source: str = "<dict>") -> Preset:
    """Check a preset mapping; relative ``json``/``plot`` paths are relative to
    the preset file's folder.  Raises :class:`ScalingError`."""
    err = _error(source)
    if not isinstance(data, dict):
        raise ScalingError(f"{source}: expected a mapping with backends, families, ...")
    F.unknown_keys("preset", data, _TOP_KEYS, error=err)
    for key in ("backends", "families"):
        if key not in data:
            raise err(key, "is required")
    raw_b = data["backends"]
    if not isinstance(raw_b, list) or not raw_b:
        raise err("backends", f"expected a non-empty list of backend names, got {raw_b!r}")
    backends = []
    for i, b in enumerate(raw_b):
        F.choice(f"backends[{i}]", b, backend_names(), error=err)
        if b in backends:
            raise err(f"backends[{i}]", f"{b!r} given twice")
        backends.append(b)
    limit_s = F.number("limit_s", data.get("limit_s", 10.0), above=0, error=err)
    repeats = F.integer("repeats", data.get("repeats", 5), minimum=1, error=err)
    certify = F.integer("certify_repeats", data.get("certify_repeats", 1), minimum=0, error=err)
    seed = F.integer("seed", data.get("seed", 0), minimum=0, error=err)
    raw_f = data["families"]
    if not isinstance(raw_f, list) or not raw_f:
        raise err("families", f"expected a non-empty list of families, got {raw_f!r}")
    families, names = [], set()
    for i, f in enumerate(raw_f):
        where = f"families[{i}]"
        if not isinstance(f, dict):
            raise err(where, f"expected a mapping with name, scene, horizon, sizes, got {f!r}")
        F.unknown_keys(where, f, _FAMILY_KEYS, error=err)
        for key in ("name", "scene", "horizon", "sizes"):
            if key not in f:
                raise err(f"{where}.{key}", "is required")
        name = F.text(f"{where}.name", f["name"], nonempty=True, error=err)
        if name in names:
            raise err(f"{where}.name", f"{name!r} given twice")
        names.add(name)
        scene = F.choice(f"{where}.scene", f["scene"], SCENES, error=err)
        horizon = F.integer(f"{where}.horizon", f["horizon"], minimum=1, error=err)
        sizes = f["sizes"]
        if not isinstance(sizes, list) or not sizes:
            raise err(f"{where}.sizes", f"expected a non-empty list of integers, got {sizes!r}")
        low = 2 if scene == "unicycles_circle" else 1
        sizes = [F.integer(f"{where}.sizes[{j}]", n, minimum=low, error=err)
                 for j, n in enumerate(sizes)]
        if any(b <= a for a, b in zip(sizes, sizes[1:])):
            raise err(f"{where}.sizes", f"must increase strictly, got {sizes}")
        perturb = F.number(f"{where}.perturb", f.get("perturb", 0.02), minimum=0, maximum=0.1,
                           error=err)
        raw_skip = f.get("skip", {})
        if not isinstance(raw_skip, dict):
            raise err(f"{where}.skip", f"expected a mapping backend -> {{from, reason}}, "
                      f"got {raw_skip!r}")
        skip = {}
        for b, rule in raw_skip.items():
            at = f"{where}.skip.{b}"
            if b not in backends:
                raise err(at, f"{b!r} is not one of the preset's backends")
            if not isinstance(rule, dict):
                raise err(at, f"expected a mapping with from, reason, got {rule!r}")
            F.unknown_keys(at, rule, _SKIP_KEYS, error=err)
            for key in _SKIP_KEYS:
                if key not in rule:
                    raise err(f"{at}.{key}", "is required")
            skip[b] = (F.integer(f"{at}.from", rule["from"], minimum=1, error=err),
                       F.text(f"{at}.reason", rule["reason"], nonempty=True, error=err))
        families.append(Family(name, scene, horizon, tuple(sizes), perturb, skip))
    base = Path(source).parent if source != "<dict>" else Path.cwd()
    paths = {}
    for key in ("json", "plot"):
        v = data.get(key)
        if v is not None:
            paths[key] = str((base / F.text(key, v, nonempty=True, error=err)).resolve())
    return Preset(tuple(backends), limit_s, repeats, certify, seed, tuple(families),
                  paths.get("json"), paths.get("plot"),
                  F.text("description", data.get("description", ""), error=err), source)


def load_preset(path) -> Preset:
    """Read and check a sweep preset file (see :func:`parse_preset`)."""
    path = Path(path)
    try:
        data = read_yaml(path)
    except YamlFileError as e:
        raise ScalingError(f"{path}: {e}") from None
    return parse_preset(data, str(path))


# ------------------------------------------------------------------ scenes
_DRONE = {"dynamics": "integrator", "dim": 6, "Q": [1] * 6, "R": [1] * 6,
          "Qf": [100, 100, 100, 10, 10, 10], "u_min": [-1.2] * 3 + [-1.0] * 3,
          "u_max": [1.2] * 3 + [1.0] * 3}
_PERSON = {"dynamics": "human", "height": 1.0, "Q": [0.1, 0.1, 0, 0], "R": [1, 1],
           "Qf": [1, 1, 0, 0], "u_min": [0.0, -2.0], "u_max": [1.5, 2.0]}


def people_count(n_drones: int) -> int:
    """People crossing a scene of ``n_drones`` drones: 2 to 4 (one per 4 drones)."""
    return min(4, max(2, n_drones // 4))


def drones_with_people(n_drones: int, horizon: int = 5, rng=None, perturb: float = 0.0):
    """``n_drones`` drones on a circle swapping to the antipodes, people walking across.

    Drones (``rod_two_humans.yaml``'s model: 6-D integrators, 1.2 m/s) start
    at 1 m height on a circle of radius ``max(1.5, 0.7 N / (2 pi))`` m
    (neighbours >= 0.68 m apart), keep 0.3 m from each other and out of every
    person's keep-out cylinder (radius 0.632 m, height 2 m).
    :func:`people_count` people start 1.2 m outside the circle, alternately
    south and north, spread over its width, and walk straight across; they
    keep 0.3 m from each other.  With ``rng``, every start moves by
    U(-perturb, perturb) m per position component (drones x, y, z; people
    x, y), drawn in agent order.

    Returns
    -------
    (Game, dict name -> x0, dict name -> goal)
    """
    radius = max(1.5, 0.7 * n_drones / (2 * np.pi))
    agents, drones, people = [], [], []

    def jitter(size):
        return rng.uniform(-perturb, perturb, size) if rng is not None else np.zeros(size)

    for i in range(n_drones):
        a = 2 * np.pi * i / n_drones
        p = np.array([radius * np.cos(a), radius * np.sin(a), 1.0])
        start = p + jitter(3)
        name = f"cf{i + 1}"
        agents.append({"name": name, **_DRONE, "x0": [*start, 0, 0, 0],
                       "goal": [-p[0], -p[1], 1.0, 0, 0, 0]})
        drones.append(name)
    k = people_count(n_drones)
    for j in range(k):
        x = radius * (-0.6 + 1.2 * j / max(1, k - 1))
        side = -1.0 if j % 2 == 0 else 1.0
        start = np.array([x, side * (radius + 1.2)]) + jitter(2)
        heading = -side * np.pi / 2
        name = f"h{j + 1}"
        agents.append({"name": name, **_PERSON, "x0": [*start, 1.0, heading],
                       "goal": [x, -side * (radius + 2.5), 1.0, heading]})
        people.append(name)
    cons = [{"type": "min_distance", "agents": drones, "distance": 0.3, "dims": [0, 1, 2]},
            {"type": "cylinder_clearance", "agents": drones, "around": people,
             "radius": 0.6324555320, "height": 2.0},
            {"type": "min_distance", "agents": people, "distance": 0.3, "dims": [0, 1]},
            {"type": "max_speed", "agents": drones, "speed": 1.2, "dims": [0, 1, 2]}]
    spec = parse_scenario({"name": f"drones_people_{n_drones}", "dt": 0.1, "horizon": horizon,
                           "agents": agents, "constraints": cons})
    return spec.game(), spec.x0, spec.goals


def build_scene(family: Family, n: int, rng=None):
    """(game, x0, goals) of ``family`` at size ``n``; nominal without ``rng``."""
    if family.scene == "unicycles_circle":
        return circle_swap(n, family.horizon, rng=rng, position=family.perturb,
                           heading=family.perturb)
    return drones_with_people(n, family.horizon, rng, family.perturb)


# ------------------------------------------------------------------ machine
def blas_info() -> dict:
    """Which BLAS NumPy runs (threadpoolctl, if installed) and the
    ``OPENBLAS_CORETYPE`` / ``OPENBLAS_L2_SIZE`` found in the environment."""
    env = {k: os.environ.get(k) for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    try:        # what NumPy was built against (not which kernel runs)
        built = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
    except Exception:   # noqa: BLE001 -- show_config's layout is informational only
        built = None
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return {"threadpoolctl": None, "environment": env, "numpy_built_with": built,
                "note": "threadpoolctl not installed: running kernel not determined"}
    libs = [{k: d.get(k) for k in ("internal_api", "version", "architecture", "num_threads",
                                   "filepath")} for d in threadpool_info()]
    return {"threadpoolctl": libs, "environment": env, "numpy_built_with": built}


def _load() -> List[float] | None:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return None


# ------------------------------------------------------------------ sweep
@dataclass
class Point:
    """What one (family, N, backend) measured (JSON-ready via :meth:`to_dict`)."""

    family: str
    n: int
    agents: int
    backend: str
    status: str = "measured"          # "measured" | "exceeded" | "skipped"
    build_s: float = float("nan")
    warmup_s: float = float("nan")
    warmup_status: str = ""
    times_s: List[float] = field(default_factory=list)
    cpu_times_s: List[float] = field(default_factory=list)
    solver_times_s: List[float] = field(default_factory=list)
    statuses: List[str] = field(default_factory=list)
    iterations: List[int] = field(default_factory=list)
    certified: List[bool] = field(default_factory=list)
    nash_gaps: List[float | None] = field(default_factory=list)
    certify_time_s: float = 0.0
    codegen: dict | None = None       # altro: compiled/cached/compile_time_s
    note: str = ""

    def to_dict(self) -> dict:
        stats, cpu = time_stats(self.times_s), time_stats(self.cpu_times_s)
        return {"family": self.family, "n": self.n, "agents": self.agents,
                "backend": self.backend, "status": self.status, "note": self.note,
                "build_s": self.build_s, "warmup_s": self.warmup_s,
                "warmup_status": self.warmup_status, "repeats": len(self.times_s),
                "codegen": self.codegen,
                "times_s": self.times_s, "cpu_times_s": self.cpu_times_s,
                "solver_times_s": self.solver_times_s,
                "cpu_median_s": cpu["median_s"], "cpu_p95_s": cpu["p95_s"],
                "statuses": self.statuses, "iterations": self.iterations,
                "median_s": stats["median_s"], "p95_s": stats["p95_s"], "max_s": stats["max_s"],
                "solved": sum(s == "solved" for s in self.statuses),
                "certify_attempted": len(self.certified), "certified": sum(self.certified),
                "nash_gaps": self.nash_gaps, "certify_time_s": self.certify_time_s}


def run_point(family: Family, n: int, backend: str, preset: Preset, log) -> Point:
    """Measure one point (see the module docstring)."""
    game, x0, goals = build_scene(family, n)
    pt = Point(family.name, n, len(game.agents), backend)
    cap = preset.limit_s if backend_spec(backend).enforces_wall_time else 0.0
    settings = SolverSettings(backend=backend, max_wall_time_s=cap)
    t0 = time.perf_counter()
    ocp = PotentialOCP(game, settings)
    pt.build_s = time.perf_counter() - t0
    info = getattr(ocp.backend, "codegen", None)
    if isinstance(info, dict):
        pt.codegen = {k: info.get(k) for k in ("compiled", "cached", "compile_time_s")}
    t0 = time.perf_counter()
    sol = ocp.solve(x0, goals)
    pt.warmup_s, pt.warmup_status = time.perf_counter() - t0, sol.status
    # altro compiles its code in the constructor (build_s), so the warm-up is a plain solve.
    if pt.warmup_s > preset.limit_s or sol.status == "timeout":
        pt.status = "exceeded"
        pt.note = f"warm-up solve: {pt.warmup_s:.1f} s ({sol.status}) > {preset.limit_s:g} s"
        return pt
    rng = np.random.default_rng([preset.seed, n])
    certifier = None
    for rep in range(preset.repeats):
        _, x0r, goals_r = build_scene(family, n, rng)
        t0, c0 = time.perf_counter(), time.process_time()
        sol = ocp.solve(x0r, goals_r)
        wall = time.perf_counter() - t0
        pt.times_s.append(wall)
        pt.cpu_times_s.append(time.process_time() - c0)
        pt.solver_times_s.append(float(sol.solve_time_s))
        pt.statuses.append(sol.status)
        pt.iterations.append(int(sol.iterations))
        if sol.success and len(pt.certified) < preset.certify_repeats:
            t0 = time.perf_counter()
            if certifier is None:
                certifier = EquilibriumCertifier(game, settings)
            cert = certifier.certify(sol, x0r, goals_r, ocp)
            pt.certify_time_s += time.perf_counter() - t0
            pt.certified.append(bool(cert.certified))
            pt.nash_gaps.append(float(cert.nash_gap) if math.isfinite(cert.nash_gap) else None)
        log(f"{family.name} N={n} {backend} rep {rep + 1}/{preset.repeats}: "
            f"{1e3 * wall:.1f} ms {sol.status}")
        if wall > preset.limit_s or sol.status == "timeout":
            pt.status = "exceeded"
            pt.note = f"repetition {rep + 1}: {wall:.1f} s ({sol.status}) > {preset.limit_s:g} s"
            break
    return pt


def fit_exponent(ns: Sequence[float], times: Sequence[float]) -> float | None:
    """Least-squares slope of log(time) on log(N); ``None`` with < 2 points."""
    pts = [(n, t) for n, t in zip(ns, times) if t is not None and t > 0 and math.isfinite(t)]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def exponents(points: Sequence[dict], key: str = "median_s"
              ) -> Dict[str, Dict[str, float | None]]:
    """family -> backend -> fitted exponent over its points that completed
    (``measured``, at least one timed repetition) -- ``key`` (median wall
    time, or ``cpu_median_s``) vs N."""
    out: Dict[str, Dict[str, float | None]] = {}
    for p in points:
        out.setdefault(p["family"], {}).setdefault(p["backend"], None)
    for fam, per in out.items():
        for b in per:
            rows = [p for p in points if p["family"] == fam and p["backend"] == b
                    and p["status"] == "measured" and p["repeats"]]
            per[b] = fit_exponent([p["n"] for p in rows], [p[key] for p in rows])
    return out


def run_sweep(preset: Preset, log=lambda m: None) -> dict:
    """Run every family, size and backend; returns the JSON-ready result."""
    info = machine_info()
    info["blas"] = blas_info()
    t_start = time.time()
    points, dropped = [], []
    for fam in preset.families:
        active = list(preset.backends)
        for n in fam.sizes:
            for b in list(active):
                if b in fam.skip and n >= fam.skip[b][0]:
                    game, _, _ = build_scene(fam, n)
                    pt = Point(fam.name, n, len(game.agents), b, status="skipped",
                               note=f"skipped: {fam.skip[b][1]}")
                else:
                    pt = run_point(fam, n, b, preset, log)
                d = pt.to_dict()
                points.append(d)
                log(f"{fam.name} N={n} {b}: {d['status']}, median "
                    f"{1e3 * d['median_s']:.1f} ms, solved {d['solved']}/{d['repeats']}, "
                    f"certified {d['certified']}/{d['certify_attempted']} {pt.note}")
                if pt.status == "exceeded":
                    active.remove(b)
                    rest = [m for m in fam.sizes if m > n]
                    if rest:
                        dropped.append({"family": fam.name, "backend": b, "after_n": n,
                                        "skipped_sizes": rest})
    info["load_average_end"] = _load()
    info["wall_time_s"] = time.time() - t_start
    return {"preset": preset.source, "description": preset.description,
            "settings": {"backends": list(preset.backends), "limit_s": preset.limit_s,
                         "repeats": preset.repeats, "certify_repeats": preset.certify_repeats,
                         "seed": preset.seed,
                         "families": [{"name": f.name, "scene": f.scene, "horizon": f.horizon,
                                       "sizes": list(f.sizes), "perturb": f.perturb}
                                      for f in preset.families]},
            "machine": info, "points": points, "dropped": dropped,
            "exponents": exponents(points), "exponents_cpu": exponents(points, "cpu_median_s")}


# ------------------------------------------------------------------ output
def format_table(result: dict) -> str:
    """One Markdown row per point (times in ms)."""
    lines = ["| family | N | agents | backend | median [ms] | p95 [ms] | CPU median [ms] | solved "
             "| certified | warm-up [s] | note |",
             "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---|"]

    def ms(v):
        return "-" if v is None or not math.isfinite(v) else f"{1e3 * v:.1f}"

    def sec(v):
        return "-" if v is None or not math.isfinite(v) else f"{v:.1f}"

    for p in result["points"]:
        lines.append(f"| {p['family']} | {p['n']} | {p['agents']} | {p['backend']} | "
                     f"{ms(p['median_s'])} | {ms(p['p95_s'])} | {ms(p['cpu_median_s'])} | "
                     f"{p['solved']}/{p['repeats']} | "
                     f"{p['certified']}/{p['certify_attempted']} | {sec(p['warmup_s'])} | "
                     f"{p['note'] or p['status']} |")
    return "\n".join(lines)


def plot_sweep(result: dict, path) -> Path:
    """Median solve time vs N (log-log), one panel per family, exponent in the legend.

    Points that exceeded the limit are drawn hollow at their slowest solve
    (or the warm-up time when no repetition ran).
    """
    from potgame_planner.plotting import pyplot, save_figure
    plt = pyplot()
    fams = [f["name"] for f in result["settings"]["families"]]
    fig, axes = plt.subplots(1, len(fams), figsize=(4.2 * len(fams), 3.8), dpi=100,
                             squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    limit = result["settings"]["limit_s"]
    for ax, fam in zip(axes[0], fams):
        for i, b in enumerate(result["settings"]["backends"]):
            rows = [p for p in result["points"] if p["family"] == fam and p["backend"] == b]
            ok = [p for p in rows if p["status"] == "measured" and p["repeats"]]
            over = [p for p in rows if p["status"] == "exceeded"]
            k = result["exponents"][fam].get(b)
            kc = result["exponents_cpu"][fam].get(b)
            label = f"{b}" + (f" wall ~N^{k:.2f}" if k is not None else "") + \
                (f", CPU ~N^{kc:.2f}" if kc is not None else "")
            col = colors[i % len(colors)]
            ax.plot([p["n"] for p in ok], [1e3 * p["median_s"] for p in ok], "o-", color=col,
                    label=label)
            ax.plot([p["n"] for p in ok], [1e3 * p["cpu_median_s"] for p in ok], "x--",
                    color=col, lw=0.8)
            if over:
                ax.plot([p["n"] for p in over],
                        [1e3 * (p["max_s"] if p["repeats"] else p["warmup_s"]) for p in over],
                        "o", mfc="none", color=col)
        ax.axhline(1e3 * limit, color="0.5", ls=":", lw=1)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("N (agents / drones)")
        ax.set_ylabel("median solve [ms] (dashed: CPU)")
        ax.set_title(fam, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    load = result["machine"].get("load_average_start")
    fig.suptitle(f"{result['machine']['cpu']}, load {load} -> "
                 f"{result['machine'].get('load_average_end')}; hollow: > {limit:g} s",
                 fontsize=8)
    return save_figure(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", required=True, help="sweep preset (config/bench/*.yaml)")
    ap.add_argument("--repeats", type=int, help="override the preset's repeats")
    ap.add_argument("--json", help="output JSON (overrides the preset)")
    ap.add_argument("--plot", help="output PNG (overrides the preset)")
    ap.add_argument("--quiet", action="store_true", help="no per-solve lines")
    args = ap.parse_args(argv)
    try:
        preset = load_preset(args.preset)
        if args.repeats is not None:
            F.integer("--repeats", args.repeats, minimum=1,
                      error=lambda f, m: ScalingError(f"{f}: {m}"))
            preset = Preset(**{**vars(preset), "repeats": args.repeats})
    except ScalingError as e:
        print(f"scaling_benchmark: {e}", file=sys.stderr)
        return 2
    out_json, out_plot = args.json or preset.json, args.plot or preset.plot

    def log(msg):
        if not args.quiet:
            print(f"scaling_benchmark: {msg}", file=sys.stderr, flush=True)

    result = run_sweep(preset, log)
    print(format_table(result))
    for what, key in (("wall", "exponents"), ("CPU", "exponents_cpu")):
        for fam, per in result[key].items():
            print(f"exponents ({what}) {fam}: " + ", ".join(
                f"{b} {'-' if k is None else f'{k:.2f}'}" for b, k in per.items()))
    for d in result["dropped"]:
        print(f"dropped {d['backend']} after N = {d['after_n']} in {d['family']}: "
              f"skipped N = {d['skipped_sizes']}")
    print(f"load average {result['machine']['load_average_start']} -> "
          f"{result['machine']['load_average_end']}, {result['machine']['wall_time_s']:.0f} s")
    if out_json:
        print(f"scaling_benchmark: wrote {write_json(result, out_json)}", file=sys.stderr)
    if out_plot:
        print(f"scaling_benchmark: wrote {plot_sweep(result, out_plot)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
