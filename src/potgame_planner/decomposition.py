"""Exact decomposition of the potential OCP into independent components.

The potential is the sum of the agents' own costs (Theorem 2's premise,
checked), and a shared constraint couples only the agents it names.  After
the rows that cannot be active during the horizon are pruned
(:mod:`potgame_planner.reachability`), the agents fall into connected
components that share no constraint: the joint OCP is then the product of
the components' OCPs (separate variables, separate costs, block-diagonal
constraints), its KKT system separates into theirs, and the joint optimum is
the tuple of the components' optima.  :class:`DecomposedOCP` solves each
component with the ordinary :class:`~potgame_planner.ocp.PotentialOCP`
(built once per component structure and cached, so a receding-horizon loop
whose components recur does not rebuild) and merges the results into one
joint :class:`~potgame_planner.solution.Solution`.  An agent whose inputs
are pinned (degenerate input box: the receding planner's ``exogenous``
people) has one trajectory, the rollout from its initial state: it is data
in every component that meets it (a parameter of a
:class:`~potgame_planner.ocp.TrajectoryOCP` whose free agents are the
component's), so it joins no components, and rows among such agents only are
constants in no OCP.  ``docs/scaling.md`` states the argument and its
conditions.
"""
from __future__ import annotations

import dataclasses
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Dict, List, Mapping, Sequence, Tuple

import casadi as ca
import numpy as np

from .constraints import CylinderClearance, MinDistance
from .costs import QuadraticCost
from .game import Game
from .ocp import PotentialOCP, TrajectoryOCP
from .potential import build_potential
from .reachability import Component, InteractionGraph, InteractionModel, interactions_of
from .settings import SolverSettings
from .solution import Solution, min_distances


@dataclass
class DecomposedSolve:
    """What the last :meth:`DecomposedOCP.solve` did.

    Attributes
    ----------
    graph : InteractionGraph
        Components and pruned rows of this solve.
    solutions : list of Solution
        One per component, in ``graph.components`` order.
    ocps : list of TrajectoryOCP
        The (cached) OCP of each component (a :class:`PotentialOCP` when it
        has no fixed agents).
    analysis_time_s : float
        Wall time of building the graph (s).
    """

    graph: InteractionGraph
    solutions: List[Solution]
    ocps: List[TrajectoryOCP]
    analysis_time_s: float


def _goal_couplings(game: Game, potential) -> List[Tuple[str, str]]:
    """Pairs (i, j) where agent i's cost reads agent j's goal: a sub-game
    without j could not even build i's cost, so they share a component."""
    x = ca.SX.sym("x", game.state_dim)
    u = ca.SX.sym("u", game.input_dim)
    g = ca.SX.sym("goal", game.state_dim)
    slices = game.state_slices()
    pairs = []
    for a in game.names:
        expr = potential.agent_running[a](x, u, g) + potential.agent_terminal[a](x, g)
        jac = ca.jacobian(expr, g).sparsity()
        used = {c for c in range(game.state_dim) if jac.has_nz(0, c)}
        pairs += [(a, b) for b, s in slices.items()
                  if b != a and any(s.start <= c < s.stop for c in used)]
    return pairs


class ComponentOCP:
    """One component's OCP: a (possibly shared) OCP over renamed agents, used
    with this component's names.

    Attributes
    ----------
    ocp : TrajectoryOCP
        The OCP built for this component's shape (agents ``m0, m1, ...`` or
        the component's own names).
    game : Game
        The component's sub-game with its own names (reports, certificates).
    """

    def __init__(self, ocp: TrajectoryOCP, game: Game):
        self.ocp, self.game = ocp, game
        self.settings = ocp.settings
        self._to = dict(zip(game.names, ocp.game.names))
        self._back = {c: n for n, c in self._to.items()}

    @property
    def backend(self):
        return self.ocp.backend

    def _rename(self, d):
        return None if d is None else {self._to[n]: v for n, v in d.items() if n in self._to}

    def solve(self, x0, goals, initial=None, warm_start=None, fixed_states=None,
              fixed_inputs=None, input_bounds=None) -> Solution:
        """:meth:`TrajectoryOCP.solve` with this component's names (in and out)."""
        sol = self.ocp.solve(self._rename(x0), self._rename(goals),
                             None if initial is None else tuple(self._rename(d) for d in initial),
                             warm_start, self._rename(fixed_states), self._rename(fixed_inputs),
                             self._rename(input_bounds))
        if self._to == self._back:      # not renamed
            return sol
        back = lambda d: {self._back[c]: v for c, v in d.items()}
        states = back(sol.states)
        extra = dict(getattr(sol, "__dict__", {}))
        out = dataclasses.replace(sol, states=states, inputs=back(sol.inputs),
                                  costs=back(sol.costs),
                                  min_distances=min_distances(self.game, states),
                                  free=tuple(self._back[c] for c in sol.free))
        for k, v in extra.items():      # attributes a backend set (altro_stats)
            if not hasattr(out, k):
                setattr(out, k, v)
        return out


class DecomposedOCP:
    """The potential OCP of a game, solved component by component.

    Parameters
    ----------
    game : Game
        Must be a potential game (each cost reads only its agent's variables).
    settings : SolverSettings, optional
        Used for every component OCP (same backend, tolerances, wall-time
        cap per component).
    workers : int
        Components solved at once (threads); 1 = one after another.  The
        GIL bounds the gain (CasADi takes it back between C calls, altro's
        loops are Python) and IPOPT serialises its MUMPS calls across
        threads; see ``docs/scaling.md`` for what it measured on 2 cores.
    margin_m : float
        Pruning margin of :func:`~potgame_planner.reachability.interaction_graph`.
    """

    def __init__(self, game: Game, settings: SolverSettings | None = None, workers: int = 1,
                 margin_m: float = 1e-3):
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) \
                or workers < 1:
            raise ValueError(f"workers must be a positive integer, got {workers!r}")
        self.game = game
        self.settings = settings if settings is not None else SolverSettings()
        self.settings.validate()
        self.workers = int(workers)
        self.margin_m = float(margin_m)
        self.potential = build_potential(game, check=True)  # Theorem 2 premise, named error
        self.model = InteractionModel(game, _goal_couplings(game, self.potential))
        # each agent's rollout over the horizon, one call: X_1..T from (x_0, U)
        self._rollouts = {a.name: a.dynamics.discrete(game.dt).mapaccum(game.horizon)
                          for a in game.agents}
        self._labels = tuple(c.label() for c in game.constraints)
        self._cache: Dict[tuple, "ComponentOCP"] = {}     # per component structure
        self._shared: Dict[tuple, TrajectoryOCP] = {}     # per shape (see component_ocp)
        self.last: DecomposedSolve | None = None
        self._last_solution: Solution | None = None

    @property
    def built(self) -> int:
        """Number of component OCPs built so far (one per shape)."""
        return len(self._shared)

    def component_ocp(self, comp: Component) -> TrajectoryOCP:
        """The OCP of one component structure (built on first use).

        A :class:`PotentialOCP` of its agents, or with fixed agents a
        :class:`TrajectoryOCP` whose free agents are its decision agents and
        whose parameters hold the fixed agents' trajectories (its cost: the
        free agents' costs, the potential up to the fixed agents' constant
        costs).
        """
        key = (comp.agents, comp.constraints, comp.fixed)
        if key not in self._cache:
            members = tuple(sorted(comp.members, key=self.game.index))
            rows = tuple(self.game.constraints[i] for i in comp.constraints)
            sub = Game(tuple(self.game.agent(n) for n in members), rows,
                       dt=self.game.dt, horizon=self.game.horizon)
            # threads solve components at once: no OCP may serve two of them
            shape = None if self.workers > 1 else self._shape(members, rows, comp.agents)
            canon = sub if shape is None else shape[1]
            free = tuple(n for n, c in zip(members, canon.names) if n in comp.agents)
            skey = (key,) if shape is None else shape[0]
            if skey not in self._shared:
                free_c = tuple(c for n, c in zip(members, canon.names) if n in free)
                self._shared[skey] = (TrajectoryOCP(canon, self.settings, free=free_c)
                                      if comp.fixed else PotentialOCP(canon, self.settings))
            self._cache[key] = ComponentOCP(self._shared[skey], sub)
        return self._cache[key]

    def _shape(self, members, rows, free):
        """The sub-game with its agents renamed ``m0, m1, ...`` (game order) and
        its key, or None when it cannot be compared safely.

        Components whose renamed sub-games are equal -- the same library
        models, quadratic weights and bounds per position, the same rows
        between the same positions, the same free positions -- have the same
        OCP up to the names (``x0``, goals and fixed trajectories are its
        parameters), so they share one build (and one compiled altro library);
        not with ``workers > 1``, where components are solved at once.
        Only library models (recognised by :class:`InteractionModel`) with
        :class:`QuadraticCost` are compared; constraints are renamed in their
        agent fields ``a``, ``b``, ``around`` and must then name exactly the
        renamed agents.
        """
        canon = {n: f"m{i}" for i, n in enumerate(members)}
        agents, sig = [], []
        for n in members:
            a = self.game.agent(n)
            if self.model.driving[n] is None or type(a.cost) is not QuadraticCost:
                return None
            agents.append(dataclasses.replace(a, name=canon[n]))
            sig.append((a.dynamics.kind, a.dynamics.state_dim, a.dynamics.input_dim,
                        *(None if v is None else tuple(np.asarray(v, float).ravel())
                          for v in (a.cost.Q, a.cost.R, a.cost.Qf, a.u_min, a.u_max,
                                    a.x_min, a.x_max)), n in free))
        cons = []
        for c in rows:
            names = {f.name: canon[getattr(c, f.name)] for f in dataclasses.fields(c)
                     if f.name in ("a", "b", "around") and getattr(c, f.name) in canon}
            r = dataclasses.replace(c, **names)
            if tuple(r.agents) != tuple(canon[n] for n in c.agents):
                return None
            cons.append(r)
        try:
            key = (tuple(sig), tuple(cons))
            hash(key)
        except TypeError:                 # a field that cannot be compared
            return None
        return key, Game(tuple(agents), tuple(cons), dt=self.game.dt, horizon=self.game.horizon)

    def fixed_trajectories(self, names: Sequence[str], x0: Mapping[str, np.ndarray],
                           input_bounds: Mapping[str, Tuple[np.ndarray, np.ndarray]] | None
                           = None) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
        """The one trajectory of each pinned agent: its dynamics rolled out from
        ``x0`` under its pinned inputs (the ``lo`` of its box, per-solve or own).

        Returns
        -------
        states, inputs : dict name -> ndarray (T+1, n_i), (T, m_i)
        """
        T = self.game.horizon
        states, inputs = {}, {}
        for n in names:
            box = (input_bounds or {}).get(n) or self.game.agent(n).input_bounds()
            u = np.asarray(box[0], float).reshape(-1)
            x = np.asarray(x0[n], float).reshape(-1)
            U = np.tile(u, (T, 1))
            X = np.asarray(self._rollouts[n](x, U.T)).T          # (T, n_i): steps 1..T
            states[n], inputs[n] = np.vstack([x, X]), U
        return states, inputs

    def component_kwargs(self, comp: Component, fixed, input_bounds=None) -> dict:
        """What :meth:`TrajectoryOCP.solve` of ``comp`` needs besides the guess:
        its free agents' per-solve input boxes and its fixed agents' trajectories
        (``fixed``: :meth:`fixed_trajectories` of the graph's fixed agents)."""
        kw = {}
        if input_bounds:
            boxes = {n: b for n, b in input_bounds.items() if n in comp.agents}
            if boxes:
                kw["input_bounds"] = boxes
        if comp.fixed:
            kw["fixed_states"] = {n: fixed[0][n] for n in comp.fixed}
            kw["fixed_inputs"] = {n: fixed[1][n] for n in comp.fixed}
        return kw

    def solve(self, x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
              initial: Tuple[Mapping, Mapping] | None = None,
              warm_start: Solution | None = None,
              input_bounds: Mapping[str, Tuple[np.ndarray, np.ndarray]] | None = None
              ) -> Solution:
        """Solve every component and merge the results.

        Parameters
        ----------
        x0, goals : mapping name -> ndarray (n_i,)
            For every agent of the game.
        initial : (states, inputs), optional
            Initial guess per agent, arrays (T+1, n_i) and (T, m_i).
        warm_start : Solution, optional
            A previous joint solution; a component whose structure is the same
            as in the last solve is warm-started from its own last solution
            (duals, altro state), any other from the primal trajectories.
        input_bounds : mapping name -> (lo, hi), optional
            Per-solve input boxes (also tighten the reachability bounds; a
            degenerate one, ``lo == hi``, fixes its agent's trajectory).

        Returns
        -------
        Solution
            The joint solution: every agent's trajectories and cost (a fixed
            agent's: its rollout), ``objective`` the sum of the components'
            plus each fixed agent's cost once, ``max_violation`` the
            largest of the components' and of the pruned rows' (checked on
            the trajectories), ``status`` ``"solved"`` only if every component
            solved and the pruned rows hold (else the first failed
            component's status, or ``"infeasible"``); ``iterations`` the
            largest component's; ``solver_status`` the components' distinct
            statuses joined by ``" | "``; ``solve_time_s`` the summed solve
            times of the components (with ``workers > 1`` the wall time of
            the parallel section); ``w`` in the joint layout; ``lam_g``,
            ``lam_x`` ``None`` (there is no joint row layout).  Constant
            rows (``graph.constant``: among fixed agents only) count in
            neither ``status`` nor ``max_violation``: no decision can change
            them (``docs/scaling.md``, "Fixed agents").
        """
        game = self.game
        for n in game.names:
            if n not in goals:
                raise ValueError(f"goals: missing goal of agent {n!r}")
        t0 = time.perf_counter()
        graph = self.model.graph(x0, input_bounds, self.margin_m)
        analysis = time.perf_counter() - t0
        ocps = [self.component_ocp(c) for c in graph.components]
        fixed = self.fixed_trajectories(graph.fixed, x0, input_bounds)
        previous = {}
        if warm_start is not None and warm_start is self._last_solution and self.last:
            previous = {c: s for c, s in zip(self.last.graph.components, self.last.solutions)}
        jobs = []
        for comp, ocp in zip(graph.components, ocps):
            kw = self.component_kwargs(comp, fixed, input_bounds)
            prev = previous.get(comp)
            if prev is not None:
                kw["warm_start"] = prev
            elif warm_start is not None or initial is not None:
                src = (warm_start.states, warm_start.inputs) if warm_start is not None else initial
                kw["initial"] = ({n: src[0][n] for n in comp.agents},
                                 {n: src[1][n] for n in comp.agents})
            jobs.append((ocp, kw))
        t1 = time.perf_counter()
        if self.workers > 1 and len(jobs) > 1:
            with ThreadPoolExecutor(max_workers=min(self.workers, len(jobs))) as pool:
                sols = list(pool.map(lambda job: job[0].solve(x0, goals, **job[1]), jobs))
        else:
            sols = [ocp.solve(x0, goals, **kw) for ocp, kw in jobs]
        wall = time.perf_counter() - t1
        self.last = DecomposedSolve(graph, sols, ocps, analysis)
        merged = self._merge(graph, sols, wall if self.workers > 1 else
                             sum(s.solve_time_s for s in sols), fixed, goals)
        self._last_solution = merged
        return merged

    # ---------------------------------------------------------------- merge
    def _merge(self, graph: InteractionGraph, sols: Sequence[Solution],
               solve_time_s: float, fixed, goals) -> Solution:
        """The joint Solution of the components' ``sols`` (see :meth:`solve`);
        ``fixed``: the fixed agents' trajectories."""
        game = self.game
        states, inputs = dict(fixed[0]), dict(fixed[1])
        costs = _costs(game, self.potential, fixed[0], fixed[1], goals, graph.fixed)
        dists = {}
        for s in sols:
            states.update(s.states)
            inputs.update(s.inputs)
            costs.update(s.costs)
            dists.update(s.min_distances)
        pruned_viol, pruned_dist = _pruned_rows(game, graph.pruned, states, inputs,
                                                self._labels)
        dists.update(pruned_dist)
        for i in graph.constant:                 # reported, not checked: fixed data
            c = game.constraints[i]
            if isinstance(c, (MinDistance, CylinderClearance)):
                dists[c.label()] = float(np.min(c.distance(
                    {n: np.asarray(states[n], float)[1:] for n in c.agents})))
        viol = max([s.max_violation for s in sols] + [pruned_viol])
        bad = [s for s in sols if s.status != "solved"]
        if bad:
            status = bad[0].status
        else:
            status = "solved" if pruned_viol <= self.settings.feasibility_tol else "infeasible"
        raw = sorted({s.solver_status for s in sols})
        labels = [c.label() for c in game.constraints if c.label() in dists]
        return Solution(
            status=status, solver_status=" | ".join(raw),
            iterations=max((s.iterations for s in sols), default=0), solve_time_s=solve_time_s,
            backend=self.settings.backend,
            states={n: states[n] for n in game.names}, inputs={n: inputs[n] for n in game.names},
            costs={n: costs[n] for n in game.names},
            # the free agents' costs per component, each fixed agent's once
            objective=float(sum(s.objective for s in sols) + sum(costs[n] for n in graph.fixed)),
            max_violation=float(viol),
            min_distances={k: dists[k] for k in labels}, w=_joint_w(game, states, inputs),
            lam_g=None, lam_x=None, free=game.names)


def _costs(game: Game, potential, states, inputs, goals, names) -> Dict[str, float]:
    """The own costs ``J_i`` of the agents ``names`` on their trajectories.

    Each cost reads only its agent's variables (the potential-game premise),
    so the other agents' parts of the joint vectors are zeros.
    """
    if not names:
        return {}
    T, sl = game.horizon, game.state_slices()
    X, U = np.zeros((game.state_dim, T + 1)), np.zeros((game.input_dim, T))
    usl = game.input_slices()
    for n in names:
        X[sl[n]] = np.asarray(states[n], float).reshape(T + 1, -1).T
        U[usl[n]] = np.asarray(inputs[n], float).reshape(T, -1).T
    costs = dict(zip(game.names, potential.agent_costs(X, U, game.stack(goals))))
    return {n: float(costs[n]) for n in names}


def _joint_w(game: Game, states, inputs) -> np.ndarray:
    """Trajectories in the joint OCP's layout ``[X_0, U_0, ..., X_T]``."""
    T = game.horizon
    X = np.hstack([np.asarray(states[n], float).reshape(T + 1, -1) for n in game.names])
    U = np.hstack([np.asarray(inputs[n], float).reshape(T, -1) for n in game.names])
    return np.concatenate([np.hstack([X[:T], U]).reshape(-1), X[T]])


def _pruned_rows(game: Game, pruned: Sequence[int], states, inputs, labels=None):
    """Largest violation (upper bound, m) of the pruned rows on the merged
    trajectories, and the reported distance of each distance-type one.

    A pruned row is a distance condition (:class:`Interaction`); with
    ``r`` the measured separation minus the sweep, ``g = (d^2 - r^2)/(2d)``
    is at most ``d - r`` whenever it is positive.  Rows with the same
    measured dims are checked together (one array operation per group).
    ``labels``: the constraints' labels, if already made.
    """
    worst, dists = 0.0, {}
    groups: Dict[tuple, list] = {}
    for i in pruned:
        for it in interactions_of(game.constraints[i]):
            groups.setdefault((tuple(it.dims_a), tuple(it.dims_b)), []).append((i, it))
    for (dims_a, dims_b), items in groups.items():
        pa = np.stack([np.asarray(states[it.a], float)[1:, list(dims_a)] for _, it in items])
        pb = np.stack([np.asarray(states[it.b], float)[1:, list(dims_b)] for _, it in items])
        r = np.linalg.norm(pa - pb, axis=2)                  # (rows, T)
        for (i, it), ri in zip(items, r):
            c = game.constraints[i]
            if isinstance(c, (MinDistance, CylinderClearance)):
                dists[labels[i] if labels is not None else c.label()] = float(ri.min())
        sweep = np.array([it.sweep_s for _, it in items])
        if np.any(sweep > 0):
            v = np.stack([np.abs(np.asarray(inputs[it.b], float)[:, it.sweep_input])
                          for _, it in items])
            floor = np.array([it.sweep_min_speed for _, it in items])[:, None]
            r = r - sweep[:, None] * np.maximum(v, floor)
        d = np.array([it.distance for _, it in items])[:, None]
        worst = max(worst, float(np.max(d - r)))
    return max(worst, 0.0), dists


def solve_decomposed(game: Game, x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
                     settings: SolverSettings | None = None, workers: int = 1,
                     **solve_kw) -> Solution:
    """One-shot :meth:`DecomposedOCP.solve` (builds the component OCPs; keep a
    :class:`DecomposedOCP` to solve repeatedly without rebuilding)."""
    return DecomposedOCP(game, settings, workers).solve(x0, goals, **solve_kw)
