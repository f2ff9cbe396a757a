"""Random initial conditions for benchmarks (the paper's 200 perturbed starts).

The ``bench:`` section of a scenario file says how to draw them::

    bench:
      samples: 200             # default number of samples
      perturb:
        position: 0.3          # U(-a, a) m added to each position component
        heading: 0.3           # U(-a, a) rad added to the heading
        heading_towards_goal: true   # heading = direction from the (perturbed)
                                     # start to the goal, then perturbed
        together: [[cf1, cf2]]       # groups moved by one shared position
                                     # offset (a rod pair stays 0.5 m apart)

Sample ``i`` of seed ``s`` is drawn from its own generator
``numpy.random.default_rng([s, i])``, so it does not depend on how many
samples are drawn.  Goals are not perturbed.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Mapping

import numpy as np

from .dynamics import make_dynamics
from .scenario import ScenarioError, ScenarioSpec

_BENCH_KEYS = {"samples", "perturb"}
_PERTURB_KEYS = {"position", "heading", "heading_towards_goal", "together"}


@dataclass(frozen=True)
class BenchSpec:
    """A validated ``bench:`` section.

    Attributes
    ----------
    samples : int
        Default sample count (>= 1).
    position : float
        Half-width (m) of the uniform perturbation of each position component.
    heading : float
        Half-width (rad) of the uniform heading perturbation.
    heading_towards_goal : bool
        Point each agent's heading at its goal before perturbing it.
    together : tuple of tuple of str
        Groups of agents (same position size) whose positions get one shared
        offset, drawn for the group's first agent.
    """

    samples: int = 200
    position: float = 0.0
    heading: float = 0.0
    heading_towards_goal: bool = False
    together: tuple = ()


def _nonneg(source: str, where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
        raise ScenarioError(f"{source}: {where}: expected a finite number >= 0, got {v!r}")
    return float(v)


def parse_bench(spec: ScenarioSpec) -> BenchSpec:
    """Validate ``spec.bench``; errors name the file and the field (``bench.perturb.x``)."""
    raw, src = spec.bench, spec.source
    if not isinstance(raw, dict):
        raise ScenarioError(f"{src}: bench: expected a mapping")
    if not raw:
        raise ScenarioError(f"{src}: bench: missing; add e.g. 'bench: {{samples: 200, perturb: "
                            f"{{position: 0.3, heading: 0.3}}}}' to benchmark this scenario")
    extra = sorted(set(raw) - _BENCH_KEYS)
    if extra:
        raise ScenarioError(f"{src}: bench: unknown field(s) {', '.join(map(str, extra))} "
                            f"(allowed: {', '.join(sorted(_BENCH_KEYS))})")
    samples = raw.get("samples", BenchSpec.samples)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ScenarioError(f"{src}: bench.samples: expected an integer >= 1, got {samples!r}")
    perturb = raw.get("perturb", {}) or {}
    if not isinstance(perturb, dict):
        raise ScenarioError(f"{src}: bench.perturb: expected a mapping, got {perturb!r}")
    extra = sorted(set(perturb) - _PERTURB_KEYS)
    if extra:
        raise ScenarioError(f"{src}: bench.perturb: unknown field(s) "
                            f"{', '.join(map(str, extra))} "
                            f"(allowed: {', '.join(sorted(_PERTURB_KEYS))})")
    towards = perturb.get("heading_towards_goal", False)
    if not isinstance(towards, bool):
        raise ScenarioError(f"{src}: bench.perturb.heading_towards_goal: expected true or "
                            f"false, got {towards!r}")
    position = _nonneg(src, "bench.perturb.position", perturb.get("position", 0.0))
    heading = _nonneg(src, "bench.perturb.heading", perturb.get("heading", 0.0))
    if (heading > 0 or towards) and not any(
            make_dynamics(a.dynamics, a.dim).heading_index is not None for a in spec.agents):
        raise ScenarioError(f"{src}: bench.perturb.heading: no agent has a heading state")
    together = _groups(spec, perturb.get("together", []) or [])
    return BenchSpec(samples, position, heading, towards, together)


def _groups(spec: ScenarioSpec, raw: Any) -> tuple:
    src, where = spec.source, "bench.perturb.together"
    agents = {a.name: a for a in spec.agents}
    if not isinstance(raw, list) or not all(isinstance(g, list) for g in raw):
        raise ScenarioError(f"{src}: {where}: expected a list of agent-name lists, "
                            f"e.g. [[cf1, cf2]], got {raw!r}")
    seen = set()
    for i, group in enumerate(raw):
        for name in group:
            if name not in agents:
                raise ScenarioError(f"{src}: {where}[{i}]: unknown agent {name!r} "
                                    f"(agents: {', '.join(agents)})")
            if name in seen:
                raise ScenarioError(f"{src}: {where}[{i}]: {name!r} is in two groups")
            seen.add(name)
        sizes = {len(make_dynamics(agents[n].dynamics, agents[n].dim).position_indices)
                 for n in group}
        if len(sizes) > 1:
            raise ScenarioError(f"{src}: {where}[{i}]: the agents' positions differ in size "
                                f"({sorted(sizes)}); one offset cannot move them together")
    return tuple(tuple(g) for g in raw)


def draw_initial_states(spec: ScenarioSpec, bench: BenchSpec, seed: int,
                        count: int) -> List[Dict[str, np.ndarray]]:
    """``count`` perturbed copies of the scenario's initial states.

    Returns
    -------
    list of dict name -> ndarray (n_i,)
        Sample ``i`` uses ``default_rng([seed, i])``.
    """
    out = []
    for i in range(count):
        rng = np.random.default_rng([int(seed), i])
        out.append(perturbed_start(spec, bench, rng))
    return out


def perturbed_start(spec: ScenarioSpec, bench: BenchSpec,
                    rng: np.random.Generator) -> Dict[str, np.ndarray]:
    """One draw: every agent's start, position and heading perturbed (see module doc)."""
    x0: Dict[str, np.ndarray] = {}
    goals: Mapping[str, np.ndarray] = spec.goals
    leader = {n: g[0] for g in bench.together for n in g}
    offsets: Dict[str, np.ndarray] = {}
    for a in spec.agents:
        dyn = make_dynamics(a.dynamics, a.dim)
        x = np.asarray(a.x0, float).copy()
        pos = list(dyn.position_indices)
        key = leader.get(a.name, a.name)
        if key not in offsets:          # one draw per group (or per lone agent)
            offsets[key] = rng.uniform(-bench.position, bench.position, len(pos))
        x[pos] += offsets[key]
        h = dyn.heading_index
        if h is not None:
            if bench.heading_towards_goal and len(pos) >= 2:
                d = goals[a.name][pos[:2]] - x[pos[:2]]
                if np.linalg.norm(d) > 1e-9:
                    x[h] = float(np.arctan2(d[1], d[0]))
            x[h] += rng.uniform(-bench.heading, bench.heading)
        x0[a.name] = x
    return x0
