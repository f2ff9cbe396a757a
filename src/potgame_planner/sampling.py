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
samples are drawn.  Goals are not perturbed.  The section is validated on
load with the rest of the file (:func:`potgame_planner.scenario.parse_bench`).
"""
from __future__ import annotations

from typing import Dict, List, Mapping

import numpy as np

from .dynamics import make_dynamics
from .scenario import BenchSpec, ScenarioSpec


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
