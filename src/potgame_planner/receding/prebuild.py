"""Build a swarm's component OCPs before the flight (``potgame prebuild``).

With ``decompose`` every group of drones that meets in one interaction
component is an OCP of its own, and with altro each *shape* of group (how
many rod pairs, how many free drones: groups of one shape share a build,
:meth:`~potgame_planner.decomposition.DecomposedOCP.component_ocp`) compiles
a library of its own -- 1 to 80 s per shape on the 2-core test machine, in
the background while IPOPT plans if it happens during a flight.  This
module builds them ahead: for every number of rod pairs ``r`` and free
drones ``f`` with ``2 r + f`` drones up to ``decompose_primary_max_agents``
(or every drone), the OCP of one such group (the first ``r`` rods and the
first ``f`` free drones of the scenario), as the planner would build it
(people as data, with rows against every person: ``human_model:
exogenous``).  The compiled libraries land in the cache every planner on
this machine reads (``POTGAME_CACHE_DIR`` or ``~/.cache/potgame``).

Drones whose model, weights or bounds differ from the first ones of their
kind form other shapes, which are not covered (they compile in flight).
"""
from __future__ import annotations

import time
from typing import Callable, List, Optional, Tuple

from ..reachability import Component
from ..scenario import ScenarioSpec
from .components import ComponentSolver
from .config import PlannerConfig, PlannerConfigError
from .problem import build_problem


def group_shapes(drones, rods, limit: int = 0) -> List[Tuple[str, ...]]:
    """One group of drones per shape, largest first.

    Parameters
    ----------
    drones : sequence of str
        The planned drones, in scenario order.
    rods : sequence of (str, str)
        Rod pairs among them.
    limit : int
        Most drones per group (0 = all).

    Returns
    -------
    list of tuple of str
        Each group's drones in scenario order.
    """
    in_rod = {d for pair in rods for d in pair}
    pairs = [tuple(p) for p in rods if all(d in drones for d in p)]
    free = [d for d in drones if d not in in_rod]
    limit = limit or len(drones)
    out = []
    for r in range(len(pairs) + 1):
        for f in range(len(free) + 1):
            if 0 < 2 * r + f <= limit:
                members = {d for p in pairs[:r] for d in p} | set(free[:f])
                out.append(tuple(d for d in drones if d in members))
    return sorted(out, key=lambda g: (-len(g), g))


def prebuild(spec: ScenarioSpec, config: PlannerConfig,
             log: Optional[Callable[[str], None]] = None) -> List[dict]:
    """Build the OCP of every group shape of ``spec`` under ``config`` (blocking).

    What lasts beyond this process is altro's compiled libraries (in the
    cache); other backends' OCPs are built again by the planner, so for them
    this only shows the shapes.  Returns one record per shape: ``agents``,
    ``rods``, ``free`` (its rod pairs and free drones), ``seconds`` (its
    build; 0 if it shares an earlier one), ``path`` (how its first backend
    will solve, e.g. ``altro-compiled``, or the backend's name),
    ``compiled_now`` (its library was compiled, not found in the cache).

    Raises
    ------
    PlannerConfigError
        Without ``decompose: true`` and ``human_model: exogenous`` (nothing to
        prebuild: the joint OCP is built at the node's start).
    """
    if not config.decompose:
        raise PlannerConfigError("decompose", "prebuild is for decompose: true (without it "
                                 "the node builds its one OCP at start)")
    if config.human_model != "exogenous":
        raise PlannerConfigError("human_model", "prebuild needs exogenous (people as data); "
                                 f"with {config.human_model!r} people are in the groups")
    problem = build_problem(spec, config)
    # altro compiles in this process, one shape after the other (not in the background)
    for s in (problem.settings, problem.large_settings, problem.fallback_settings):
        if s is not None:
            s.altro_codegen = "auto"
    return build_shapes(ComponentSolver(problem), problem, config.decompose_primary_max_agents,
                        log)


def build_shapes(solver: ComponentSolver, problem, limit: int = 0,
                 log: Optional[Callable[[str], None]] = None,
                 with_fallback: bool = False) -> List[dict]:
    """:func:`prebuild` into ``solver`` (a :class:`ComponentSolver` of ``problem``):
    the OCP of one group per shape of :func:`group_shapes` (``limit`` drones at most);
    ``with_fallback``: also each shape's fallback-backend OCP (what a failed
    first attempt is solved again with; the planner's
    ``decompose_build_shapes``)."""
    rods = [r.drones for r in problem.spec.rods]
    shapes = group_shapes(problem.drones, rods, limit)
    out = []
    for k, agents in enumerate(shapes, 1):
        comp = solver.primary.with_every_guest(Component(agents, (), ()), problem.humans)
        t0 = time.perf_counter()
        built = solver.built
        first = solver.first_ocps(comp)
        view = first.component_ocp(comp)
        if with_fallback and solver.fallback is not None and first is solver.primary:
            solver.fallback.component_ocp(comp)
        seconds = time.perf_counter() - t0
        backend = view.ocp.backend
        path = getattr(backend, "path", view.settings.backend)
        codegen = getattr(backend, "codegen", {}) or {}
        n_rods = sum(1 for r in rods if set(r) <= set(agents))
        new = solver.built > built
        record = {"agents": list(agents), "rods": n_rods, "free": len(agents) - 2 * n_rods,
                  "seconds": round(seconds, 2) if new else 0.0, "path": path,
                  "compiled_now": bool(new and codegen.get("compiled")
                                       and not codegen.get("cached"))}
        out.append(record)
        if log is not None:
            how = ("shares an earlier build" if not new else
                   f"compiled in {seconds:.1f} s" if record["compiled_now"] else
                   f"built in {seconds:.1f} s" + (" (library cached)" if codegen.get("cached")
                                                  else ""))
            log(f"shape {k}/{len(shapes)}: {n_rods} rod pair(s) + {record['free']} free "
                f"drone(s) ({' '.join(agents)}): {path}, {how}")
    return out
