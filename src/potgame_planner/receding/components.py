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

A component whose solve fails is solved again with ``fallback_backend`` (if
configured); if that fails too, only that component falls back and the
others keep their solved plans: :class:`ComponentReport` says which, and
the planner (:meth:`RecedingPlanner.update`) fills the failed component's
part of the plan (see :mod:`potgame_planner.receding`, "Components").
"""
from __future__ import annotations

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
        Its agents (drones and people), in game order.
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
    """

    agents: Tuple[str, ...]
    status: str
    iterations: int
    solve_time_s: float
    backend: str
    attempts: int = 1


class _AgentKeyedOCP(DecomposedOCP):
    """A :class:`DecomposedOCP` whose component OCPs depend on the agents only.

    Each component OCP holds every row among its agents, also those pruned
    this cycle (redundant: they cannot be active, so the solution is the
    same).  The set of pruned rows changes almost every cycle as agents
    move, the set of agents per component far less often, so the OCPs are
    built once per *group of agents* and reused.  Rows between agents of
    different components are never in any OCP.
    """

    def component_ocp(self, comp):
        key = comp.agents
        if key not in self._cache:
            members = set(comp.agents)
            rows = tuple(i for i, c in enumerate(self.game.constraints)
                         if members.issuperset(c.agents))
            self._cache[key] = super().component_ocp(Component(comp.agents, rows))
            # the parent cached it under (agents, rows): keep one entry per group
            self._cache.pop((comp.agents, rows), None)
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

    def prebuild(self, x0) -> int:
        """Build the primary backend's OCPs of the components at ``x0`` (the
        scenario's start: what the first cycles need), with the agents' own
        input boxes.  Returns how many were built."""
        before = self.primary.built
        for comp in self.primary.model.graph(x0).components:
            self.primary.component_ocp(comp)
        return self.primary.built - before

    @property
    def built(self) -> int:
        """Component OCPs built so far (both backends)."""
        return self.primary.built + (self.fallback.built if self.fallback else 0)

    def solve(self, x0, goals, initial, input_bounds
              ) -> Tuple[Solution, List[ComponentReport], int]:
        """Solve every component (a failed one again with the fallback backend).

        Parameters
        ----------
        x0, goals : dict name -> ndarray (n_i,)
        initial : (states, inputs)
            Initial guess per agent, (T+1, n_i) and (T, m_i).
        input_bounds : dict name -> (lo, hi) or None

        Returns
        -------
        solution : Solution
            The merged joint solution (``status`` ``solved`` only if every
            component solved; a failed component's trajectories are its
            failed solver's and must not be flown).
        reports : list of ComponentReport
            One per component, in the graph's order.
        pruned : int
            Shared rows pruned (pairs that cannot interact this horizon).
        """
        dec = self.primary
        merged = dec.solve(x0, goals, initial=initial, input_bounds=input_bounds)
        last = dec.last
        sols = list(last.solutions)
        reports = [ComponentReport(c.agents, s.status, s.iterations, s.solve_time_s,
                                   s.backend) for c, s in zip(last.graph.components, sols)]
        retried = False
        for i, (comp, s) in enumerate(zip(last.graph.components, sols)):
            if s.success or self.fallback is None:
                continue
            again = self.fallback.component_ocp(comp).solve(
                x0, goals, initial=({n: initial[0][n] for n in comp.agents},
                                    {n: initial[1][n] for n in comp.agents}),
                input_bounds=None if input_bounds is None else
                {n: b for n, b in input_bounds.items() if n in comp.agents})
            sols[i], retried = again, True
            reports[i] = ComponentReport(comp.agents, again.status, again.iterations,
                                         s.solve_time_s + again.solve_time_s, again.backend, 2)
        if retried:
            # the same merge as the primary's, with the re-solved components
            merged = dec._merge(last.graph, sols, sum(r.solve_time_s for r in reports))
        return merged, reports, len(last.graph.pruned)


def failed_agents(reports: Optional[List[ComponentReport]]) -> List[Tuple[str, ...]]:
    """The agents of each failed component (empty without reports)."""
    return [r.agents for r in reports or () if r.status != "solved"]
