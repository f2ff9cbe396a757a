"""The receding planner's solve split into interaction components (``decompose: true``).

Each cycle, :class:`ComponentSolver` computes the reachable-interaction graph
of the planner's game from the cycle's initial states
(:mod:`potgame_planner.reachability`: every drone's speed bound -- its input
box and ``max_speed`` rows -- and every person's, the per-solve boxes of the
bounded human model included, times the horizon; the swept keep-out adds its
sweep), prunes the shared rows of pairs that cannot interact (rows between two
components are in no OCP) and solves each component as its own potential
OCP (:class:`~potgame_planner.decomposition.DecomposedOCP`, built once per
group of agents and cached -- see :class:`_AgentKeyedOCP` --, solved one
after another in the solver's process: the worker process with
``solver_process: true``).  Their
solutions together are the joint plan: the joint OCP is the product of the
components' OCPs (``docs/scaling.md``, "Why it is exact").

With ``human_model: exogenous`` every person's inputs are pinned (lo == hi),
so their trajectories are data: a person near two drone groups joins
neither to the other.  Each component holds a copy of every person it can
reach (:attr:`~potgame_planner.reachability.Component.fixed`: a parameter
of its OCP, the keep-out rows constraints of its drones against that
trajectory), and the rows between people only are in no OCP
(``docs/scaling.md``, "Fixed agents").

A component whose solve fails is solved again with ``fallback_backend`` (if
configured); if that fails too, only that component falls back and the
others keep their solved plans: :class:`ComponentReport` says which, and
the planner (:meth:`RecedingPlanner.update`) fills the failed component's
part of the plan (see :mod:`potgame_planner.receding`, "Components").  With
``decompose_primary_max_agents``, a component larger than that is solved by
``fallback_backend`` alone (with the whole wall-time cap).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import List, Optional, Tuple

from ..decomposition import DecomposedOCP
from ..reachability import Component
from ..solution import Solution
from .problem import PlanningProblem


@dataclass
class ComponentReport:
    """One component of one decomposed solve (picklable).

    Attributes
    ----------
    agents : tuple of str
        Its decision agents (drones, and people who are players), in game order.
    status : str
        Its final status (``solved`` or a failure word).
    iterations : int
        Iterations of its final attempt.
    solve_time_s : float
        Wall time of its solves, both attempts (s).
    backend : str
        The backend of its final attempt.
    attempts : int
        1, or 2 when the fallback backend solved it again.
    fixed : tuple of str
        The people with a fixed trajectory (exogenous) in its OCP, as data.
    """

    agents: Tuple[str, ...]
    status: str
    iterations: int
    solve_time_s: float
    backend: str
    attempts: int = 1
    fixed: Tuple[str, ...] = ()


class _AgentKeyedOCP(DecomposedOCP):
    """A :class:`DecomposedOCP` whose component OCPs depend on the agents only.

    Each component OCP holds every row among its agents, also those pruned
    this cycle (redundant: they cannot be active, so the solution is the
    same).  The set of pruned rows changes almost every cycle as agents
    move, the set of agents per component far less often, so the OCPs are
    built once per *group of agents* (decision agents and fixed ones) and
    reused.  Rows between agents of different components, and rows among
    fixed agents only, are never in any OCP.
    """

    def with_every_guest(self, comp: Component, pinned) -> Component:
        """``comp`` with every fixed agent (of ``pinned``) it shares a row with.

        The graph gives a component only the fixed agents its drones can reach
        this horizon, and which people those are changes from cycle to cycle
        as people walk; each new set was a new OCP, built during the flight
        (0.1-0.2 s for 8 drones, in the cycle that needs it).  The rows
        against the others cannot be active (the same argument as for pruned
        rows), so the OCP with all of them has the same solution and depends
        on the decision agents only.
        """
        deciding, pinned = set(comp.agents), set(pinned)
        guests = set(comp.fixed)
        for c in self.game.constraints:
            members = set(c.agents)
            if deciding.intersection(members) and members <= deciding | pinned:
                guests |= members - deciding
        return Component(comp.agents, comp.constraints,
                         tuple(sorted(guests, key=self.game.index)))

    def component_ocp(self, comp):
        key = (comp.agents, comp.fixed)
        if key not in self._cache:
            members, deciding = set(comp.members), set(comp.agents)
            rows = tuple(i for i, c in enumerate(self.game.constraints)
                         if members.issuperset(c.agents) and deciding.intersection(c.agents))
            full = Component(comp.agents, rows, comp.fixed)
            self._cache[key] = super().component_ocp(full)
            # the parent cached it under its full structure: keep one entry per group
            self._cache.pop((full.agents, full.constraints, full.fixed), None)
        return self._cache[key]


class ComponentSolver:
    """Solves the planning problem component by component.

    Parameters
    ----------
    problem : PlanningProblem
        Its game, ``settings`` and ``fallback_settings``.
    """

    def __init__(self, problem: PlanningProblem):
        self.primary = _AgentKeyedOCP(problem.game, problem.settings)
        self.fallback = (_AgentKeyedOCP(problem.game, problem.fallback_settings)
                         if problem.fallback_settings is not None else None)
        # components larger than ``primary_max_agents``: the fallback backend alone
        self.large = (_AgentKeyedOCP(problem.game, problem.large_settings)
                      if problem.large_settings is not None else None)
        self.primary_max_agents = problem.primary_max_agents
        self.start_input_bounds = problem.start_input_bounds
        # groups of agents whose component the last cycle skipped (budget spent)
        self._skipped: set = set()

    def prebuild(self, x0, input_bounds=None) -> int:
        """Build the OCPs of the components at ``x0`` that they are first solved
        with (the scenario's start: what the first cycles need), with ``input_bounds``
        (default: the problem's ``start_input_bounds``, else the agents' own
        boxes).  Returns how many were built."""
        before = self.built
        boxes = self.start_input_bounds if input_bounds is None else input_bounds
        graph = self.primary.model.graph(x0, boxes)
        for comp in graph.components:
            self.first_ocps(comp).component_ocp(self.primary.with_every_guest(comp, graph.fixed))
        return self.built - before

    def first_ocps(self, comp) -> _AgentKeyedOCP:
        """The OCPs a component is solved with first (``large`` past the size limit)."""
        if self.large is not None and len(comp.agents) > self.primary_max_agents:
            return self.large
        return self.primary

    @property
    def built(self) -> int:
        """Component OCPs built so far (every backend)."""
        return sum(d.built for d in (self.primary, self.fallback, self.large) if d is not None)

    def solve(self, x0, goals, initial, input_bounds, budget_s: float = 0.0):
        """Solve every component (a failed one again with the fallback backend).

        Components are solved smallest first, except that those whose
        drones the previous cycle skipped go first (so a component is
        never skipped twice in a row for want of budget: on a loaded
        machine the same larger group would otherwise never be planned);
        once ``budget_s`` (s of wall time, 0 = none) is spent no further
        one starts (status ``skipped``), so a cycle takes at most the
        budget plus one component's capped solve.

        Parameters
        ----------
        x0, goals : dict name -> ndarray (n_i,)
        initial : (states, inputs)
            Initial guess per agent, (T+1, n_i) and (T, m_i).
        input_bounds : dict name -> (lo, hi) or None
        budget_s : float

        Returns
        -------
        solution : Solution or None
            The merged joint solution when every component was solved (its
            ``status`` ``solved`` only if all solved), else ``None``.
        states, inputs : dict name -> ndarray
            Every agent's trajectories: a solved or failed component's from
            its solver (a failed one's must not be flown), a skipped one's
            the initial guess.
        reports : list of ComponentReport
            One per component, in the graph's order.
        pruned : int
            Shared rows pruned (pairs that cannot interact this horizon).
        """
        dec = self.primary
        graph = dec.model.graph(x0, input_bounds, dec.margin_m)
        comps = [dec.with_every_guest(c, graph.fixed) for c in graph.components]
        fixed = dec.fixed_trajectories(graph.fixed, x0, input_bounds)
        sols: List[Optional[Solution]] = [None] * len(comps)
        reports: List[Optional[ComponentReport]] = [None] * len(comps)
        t0 = time.perf_counter()
        starved = self._skipped
        order = sorted(range(len(comps)), key=lambda i: (
            not starved.intersection(comps[i].agents), len(comps[i].agents)))
        self._skipped = set()
        for i in order:
            comp = comps[i]
            if budget_s > 0 and time.perf_counter() - t0 >= budget_s:
                reports[i] = ComponentReport(comp.agents, "skipped", 0, 0.0, "", 0, comp.fixed)
                self._skipped.update(comp.agents)
                continue
            kw = dec.component_kwargs(comp, fixed, input_bounds)
            kw["initial"] = ({n: initial[0][n] for n in comp.agents},
                             {n: initial[1][n] for n in comp.agents})
            first = self.first_ocps(comp)
            sol = first.component_ocp(comp).solve(x0, goals, **kw)
            attempts, spent = 1, sol.solve_time_s
            if not sol.success and self.fallback is not None and first is dec:
                sol = self.fallback.component_ocp(comp).solve(x0, goals, **kw)
                attempts, spent = 2, spent + sol.solve_time_s
            sols[i] = sol
            reports[i] = ComponentReport(comp.agents, sol.status, sol.iterations, spent,
                                         sol.backend, attempts, comp.fixed)
        states = {n: initial[0][n] for n in dec.game.names}
        inputs = {n: initial[1][n] for n in dec.game.names}
        states.update(fixed[0])
        inputs.update(fixed[1])
        for sol in sols:
            if sol is not None:
                states.update(sol.states)
                inputs.update(sol.inputs)
        merged = None
        if all(sol is not None for sol in sols):
            # the library's merge: objective, pruned rows checked on the trajectories
            merged = dec._merge(graph, sols, sum(r.solve_time_s for r in reports), fixed,
                                goals)
        return merged, states, inputs, reports, len(graph.pruned)


def failed_agents(reports: Optional[List[ComponentReport]]) -> List[Tuple[str, ...]]:
    """The agents of each failed component (empty without reports)."""
    return [r.agents for r in reports or () if r.status != "solved"]
