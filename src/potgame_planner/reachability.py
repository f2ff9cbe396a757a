"""Which agents can interact during the horizon: the reachable-interaction graph.

A shared inequality constraint such as ``|p_a - p_b| >= d`` can be active
only when the two agents come within ``d`` of each other.  Over a horizon of
``T`` steps of ``dt`` seconds an agent whose state components ``S`` change
by at most ``rate`` per second moves them by at most ``T dt rate``, so if

``|x_a,0[S_a] - x_b,0[S_b]| - T dt (rate_a + rate_b) > d``

the row holds strictly at *every* trajectory the dynamics and input bounds
allow: it is redundant, and pruning it changes neither the feasible set nor
any KKT point (its multiplier is zero by complementary slackness).  The
agents joined by the remaining shared constraints form the graph whose
connected components :mod:`potgame_planner.decomposition` solves separately.

Rate bounds, per dynamics kind
------------------------------
The per-step change of the state components ``S`` is bounded by ``dt``
times the norm of the input components that drive them:

- ``integrator``: ``x_{k+1} = x_k + dt u_k``; component ``j`` is driven by
  input ``j``, so ``|dx[S]| = dt |u[S]|``.
- ``unicycle`` (``[px, py, theta]``, input ``[v, omega]``, forward Euler):
  ``px, py`` by ``v`` (``|d(px, py)| = dt |v|``), ``theta`` by ``omega``.
- ``human`` (``[px, py, r, theta]``): as the unicycle; ``r`` is constant.

The norm of the driving inputs ``J`` is bounded by the agent's input box
(``max(|lo_j|, |hi_j|)`` per component) combined with every ``max_speed``
row of the agent (``|u[D]| <= s`` bounds the part of ``J`` inside ``D``);
the smallest such bound is used.  A per-solve input box (the receding
planner's bounded humans) replaces the agent's own box, as it does in the
OCP.  The model is recognised by its ``kind`` *and* by its step function
being symbolically identical to the library's model of that kind; for any
other model, or an unbounded input, the rate is ``inf``: such an agent
interacts with every agent it shares a constraint with (conservative).

Agents with a fixed trajectory
------------------------------
An agent whose per-solve input box is degenerate (``lo == hi`` in every
component: the receding planner's ``exogenous`` people) has one feasible
trajectory, the rollout of its pinned inputs from ``x0``.  It is data, not
a decision, so it couples nobody: every component that keeps a row with it
gets its own copy of it (:attr:`Component.fixed`; the rows become
constraints of that component's agents against the fixed trajectory), and a
row among fixed agents only is a constant (:attr:`InteractionGraph.constant`,
in no OCP).

Which constraints can be pruned
-------------------------------
Only inequality rows whose activity is a distance condition between two
agents, declared by an :class:`Interaction` rule: :class:`MinDistance`,
:class:`CylinderClearance` and the receding planner's swept keep-out
(``LookaheadClearance``: the sweep adds ``lookahead_s`` times the human's
largest speed to the radius).  Equalities (the rod's ``fixed_distance``) are
always active and every other shared constraint is never pruned: they join
all of their agents.  Rules for new constraint types plug in with
:func:`register_interaction`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, Mapping, Sequence, Tuple

import casadi as ca
import numpy as np

from .constraints import Constraint, CylinderClearance, MaxSpeed, MinDistance
from .dynamics import DYNAMICS_KINDS, make_dynamics
from .game import Agent, Game


@dataclass(frozen=True)
class Interaction:
    """The distance condition under which a shared row can be active.

    The row can be active at step ``k`` only if
    ``|x_a,k[dims_a] - x_b,k[dims_b]| <= distance + sweep_s * v_b`` where
    ``v_b = max(sweep_min_speed, bound of |u_b[sweep_input]|)`` (no sweep
    when ``sweep_s == 0``).

    Attributes
    ----------
    a, b : str
        The two agents.
    dims_a, dims_b : tuple of int
        The state components of each whose difference is measured.
    distance : float
        The row's distance (m).
    sweep_s : float
        Extra reach along agent ``b``'s motion (s of travel at its speed).
    sweep_input : int
        Agent ``b``'s input component that is its speed.
    sweep_min_speed : float
        The sweep assumes at least this speed (m/s).
    """

    a: str
    dims_a: Tuple[int, ...]
    b: str
    dims_b: Tuple[int, ...]
    distance: float
    sweep_s: float = 0.0
    sweep_input: int = 0
    sweep_min_speed: float = 0.0


#: constraint type -> rule ``constraint -> tuple of Interaction``.
_RULES: Dict[type, Callable[[Constraint], Tuple[Interaction, ...]]] = {
    MinDistance: lambda c: (Interaction(c.a, tuple(c.dims), c.b, tuple(c.dims),
                                        float(c.min_distance)),),
    CylinderClearance: lambda c: (Interaction(c.a, tuple(c.dims_a), c.around,
                                              tuple(c.dims_around), float(c.radius)),),
}
_LOOKAHEAD_REGISTERED = False


def register_interaction(kind: type, rule: Callable[[Constraint], Tuple[Interaction, ...]]
                         ) -> None:
    """Declare when constraints of class ``kind`` (an inequality) can be active.

    ``rule(constraint)`` returns the pairs whose distance conditions cover
    every row of the constraint: the constraint is pruned only if none of
    them can be met during the horizon.
    """
    _RULES[kind] = rule


def _lookahead_rule(c) -> Tuple[Interaction, ...]:
    return (Interaction(c.a, tuple(c.dims_a), c.around, tuple(c.dims_around), float(c.radius),
                        float(c.lookahead_s), int(c.speed_index), float(c.min_speed)),)


def _rule_for(c: Constraint):
    global _LOOKAHEAD_REGISTERED
    if not _LOOKAHEAD_REGISTERED:
        # Imported on first use: receding builds on this library, not the other way.
        from .receding.lookahead import LookaheadClearance
        _RULES.setdefault(LookaheadClearance, _lookahead_rule)
        _LOOKAHEAD_REGISTERED = True
    return _RULES.get(type(c))


def interactions_of(c: Constraint) -> Tuple[Interaction, ...] | None:
    """The :class:`Interaction` conditions of a shared inequality ``c``, or
    ``None`` if it must never be pruned (equality, unknown type)."""
    if c.equality or not c.shared:
        return None
    rule = _rule_for(c)
    return None if rule is None else tuple(rule(c))


# ------------------------------------------------------------- rate bounds
def _driving_inputs(agent: Agent, dt: float) -> Tuple[Tuple[int, ...], ...] | None:
    """Per state component, the input components that drive it (``()`` for a
    constant component); ``None`` if the model is not recognised."""
    dyn = agent.dynamics
    if dyn.kind not in DYNAMICS_KINDS:
        return None
    try:
        ref = make_dynamics(dyn.kind, dyn.state_dim if dyn.kind == "integrator" else None)
    except ValueError:
        return None
    if (ref.state_dim, ref.input_dim) != (dyn.state_dim, dyn.input_dim):
        return None
    x, u = ca.SX.sym("x", dyn.state_dim), ca.SX.sym("u", dyn.input_dim)
    mine, theirs = dyn.step(x, u, dt), ref.step(x, u, dt)
    if not all(ca.is_equal(mine[i], theirs[i], 32) for i in range(dyn.state_dim)):
        return None
    if dyn.kind == "integrator":
        return tuple((j,) for j in range(dyn.state_dim))
    if dyn.kind == "unicycle":
        return ((0,), (0,), (1,))
    return ((0,), (0,), (), (1,))                  # human: r is constant


def input_norm_bound(agent: Agent, constraints: Sequence[Constraint], inputs: Sequence[int],
                     box: Tuple[np.ndarray, np.ndarray] | None = None) -> float:
    """Largest ``|u[inputs]|`` (Euclidean) any feasible input of ``agent`` has.

    Parameters
    ----------
    agent : Agent
    constraints : sequence of Constraint
        Its :class:`MaxSpeed` rows count (others are ignored).
    inputs : sequence of int
        Input components.
    box : (lo (m_i,), hi (m_i,)), optional
        Replaces the agent's own input box (a per-solve bound).

    Returns
    -------
    float
        In the inputs' units; ``inf`` if unbounded.
    """
    J = sorted(set(int(j) for j in inputs))
    if not J:
        return 0.0
    lo, hi = box if box is not None else agent.input_bounds()
    b2 = np.maximum(np.abs(np.asarray(lo, float)), np.abs(np.asarray(hi, float))) ** 2
    best = float(np.sqrt(np.sum(b2[J])))
    for c in constraints:
        if not isinstance(c, MaxSpeed) or c.a != agent.name:
            continue
        inside = [j for j in J if j in c.dims]
        if not inside:
            continue
        part = min(c.speed ** 2, float(np.sum(b2[inside])))
        best = min(best, float(np.sqrt(part + np.sum(b2[[j for j in J if j not in c.dims]]))))
    return best


def rate_bound(agent: Agent, game: Game, dims: Sequence[int],
               box: Tuple[np.ndarray, np.ndarray] | None = None, driving="derive",
               constraints: Sequence[Constraint] | None = None) -> float:
    """Largest rate of change (units/s) of ``|x[dims]|`` of ``agent``.

    ``|x_k[dims] - x_0[dims]| <= k dt rate`` on every trajectory its
    dynamics, input box (or ``box``) and ``max_speed`` rows allow; ``inf``
    when no bound can be derived (see the module docstring).  ``driving``:
    the agent's driving inputs if already derived (``None`` = unknown model);
    ``constraints``: the rows to read ``max_speed`` from (default all of the
    game's; a caller may pass just the agent's).
    """
    if driving == "derive":
        driving = _driving_inputs(agent, game.dt)
    if driving is None:
        return float("inf")
    inputs = [j for i in dims for j in driving[int(i)]]
    return input_norm_bound(agent, game.constraints if constraints is None else constraints,
                            inputs, box)


# ------------------------------------------------------------- the graph
@dataclass(frozen=True)
class Component:
    """One independent sub-problem: its agents and its kept constraints.

    Attributes
    ----------
    agents : tuple of str
        Its decision agents, in game order.
    constraints : tuple of int
        Indices into ``game.constraints`` (game order) of the rows kept.
    fixed : tuple of str
        Agents with a fixed trajectory that kept rows of this component
        involve (game order): parameters of its OCP, not decisions.  The
        same fixed agent may appear in several components.
    """

    agents: Tuple[str, ...]
    constraints: Tuple[int, ...]
    fixed: Tuple[str, ...] = ()

    @property
    def members(self) -> Tuple[str, ...]:
        """``agents`` and ``fixed`` (the agents of its sub-game), game order
        within each part."""
        return self.agents + self.fixed


@dataclass(frozen=True)
class InteractionGraph:
    """The reachable-interaction graph of a game from one initial state.

    Attributes
    ----------
    components : tuple of Component
        Ordered by their first agent in game order; together they hold every
        agent that is not fixed once (in ``agents``) and every constraint
        that is neither pruned nor constant once.
    pruned : tuple of int
        Indices of the constraints that cannot be active during the horizon.
    edges : tuple of (str, str)
        Agent pairs joined by a kept shared constraint (each pair once; a
        pair with a fixed agent is an edge but joins no components).
    fixed : tuple of str
        Agents with a fixed trajectory (degenerate per-solve input box), in
        game order: in no component's ``agents``.
    constant : tuple of int
        Kept constraints among fixed agents only: their values are fixed
        data, so they are in no OCP.
    """

    components: Tuple[Component, ...]
    pruned: Tuple[int, ...]
    edges: Tuple[Tuple[str, str], ...]
    fixed: Tuple[str, ...] = ()
    constant: Tuple[int, ...] = ()

    def component_of(self, name: str) -> Component:
        """The component whose decision agents hold ``name`` (KeyError if none:
        a fixed agent)."""
        for comp in self.components:
            if name in comp.agents:
                return comp
        raise KeyError(name)


class InteractionModel:
    """What of a game the graph needs, derived once: every agent's driving
    inputs (a symbolic check of its model) and every constraint's
    :class:`Interaction` conditions.  :meth:`graph` is then cheap per solve.

    Parameters
    ----------
    game : Game
    coupled_goals : sequence of (str, str)
        Extra agent pairs that must share a component (e.g. a cost that
        reads another agent's goal).
    """

    def __init__(self, game: Game, coupled_goals: Sequence[Tuple[str, str]] = ()):
        self.game = game
        for pair in coupled_goals:
            for n in pair:
                if n not in game.names:
                    raise ValueError(f"coupled_goals: {n!r} is not an agent of the game")
        self.coupled_goals = tuple(tuple(p) for p in coupled_goals)
        self.driving = {a.name: _driving_inputs(a, game.dt) for a in game.agents}
        self.interactions = tuple(interactions_of(c) for c in game.constraints)
        self._groups = _interaction_groups(game, self.interactions)
        # each agent's max_speed rows (the rate bounds read only those)
        self._speed_rows = {a.name: tuple(c for c in game.constraints
                                          if isinstance(c, MaxSpeed) and c.a == a.name)
                            for a in game.agents}

    def graph(self, x0: Mapping[str, np.ndarray],
              input_bounds: Mapping[str, Tuple[np.ndarray, np.ndarray]] | None = None,
              margin_m: float = 1e-3) -> InteractionGraph:
        """Prune the rows that cannot be active and split the agents into components.

        Parameters
        ----------
        x0 : mapping name -> ndarray (n_i,)
            Every agent's initial state.
        input_bounds : mapping name -> (lo (m_i,), hi (m_i,)), optional
            Per-solve input boxes (as :meth:`TrajectoryOCP.solve` takes them).
            An agent whose box (this one, else its own) is degenerate,
            ``lo == hi``, has a fixed trajectory (see the module docstring).
        margin_m : float
            A row is pruned only if its closest approach exceeds its distance
            by more than this (m): room for a solver's feasibility tolerance.
        """
        game = self.game
        names = game.names
        for n in names:
            if n not in x0:
                raise ValueError(f"x0: missing initial state of agent {n!r}")
            v = np.asarray(x0[n], float).reshape(-1)
            size = game.agent(n).dynamics.state_dim
            if v.size != size or not np.all(np.isfinite(v)):
                raise ValueError(f"x0[{n!r}] must be {size} finite numbers")
        if not (isinstance(margin_m, (int, float)) and np.isfinite(margin_m) and margin_m >= 0):
            raise ValueError(f"margin_m must be a non-negative number of metres, got {margin_m!r}")
        boxes = dict(input_bounds or {})
        for n in boxes:
            if n not in names:
                raise ValueError(f"input_bounds: {n!r} is not an agent of the game")
        cache: Dict[tuple, float] = {}

        def rate(name, dims):
            key = (name, tuple(dims))
            if key not in cache:
                cache[key] = rate_bound(game.agent(name), game, dims, boxes.get(name),
                                        self.driving[name], self._speed_rows[name])
            return cache[key]

        # every interaction's closest approach over steps 1..T at once, per
        # group of equal dims: |x_a,0 - x_b,0| - T dt (rate_a + rate_b), minus
        # the sweep's reach (one array pass per cycle)
        X0 = np.zeros((len(names), max(a.dynamics.state_dim for a in game.agents)))
        for k, n in enumerate(names):
            v = np.asarray(x0[n], float).reshape(-1)
            X0[k, :v.size] = v
        can = np.zeros(len(game.constraints), bool)
        travel = game.horizon * game.dt
        for (dims_a, dims_b), g in self._groups.items():
            ra, rb = np.zeros(len(names)), np.zeros(len(names))
            for k in np.unique(g.ia):
                ra[k] = rate(names[k], dims_a)
            for k in np.unique(g.ib):
                rb[k] = rate(names[k], dims_b)
            gap = np.linalg.norm(X0[g.ia][:, list(dims_a)] - X0[g.ib][:, list(dims_b)], axis=1) \
                - travel * (ra[g.ia] + rb[g.ib])
            for j in np.flatnonzero(g.sweep_s > 0):
                speed = input_norm_bound(game.agent(names[g.ib[j]]),
                                         self._speed_rows[names[g.ib[j]]],
                                         [int(g.sweep_input[j])], boxes.get(names[g.ib[j]]))
                gap[j] -= g.sweep_s[j] * max(speed, g.min_speed[j])
            with np.errstate(invalid="ignore"):
                meet = ~(gap > g.distance + margin_m)      # NaN (inf - inf) can meet
            np.logical_or.at(can, g.row, meet)

        parent = {n: n for n in names}

        def root(n):
            while parent[n] != n:
                parent[n] = parent[parent[n]]
                n = parent[n]
            return n

        def join(a, b):
            ra, rb = root(a), root(b)
            if ra != rb:
                parent[max(ra, rb, key=game.index)] = min(ra, rb, key=game.index)

        fixed = {n for n in names if _pinned(boxes.get(n) or game.agent(n).input_bounds())}
        pruned, constant, edges = [], [], set()
        guests: Dict[int, set] = {}          # kept row -> its fixed agents
        for i, (c, inters) in enumerate(zip(game.constraints, self.interactions)):
            if inters is not None and not can[i]:
                pruned.append(i)
                continue
            members = sorted(set(c.agents), key=game.index)
            deciding = [n for n in members if n not in fixed]
            if not deciding:
                constant.append(i)           # fixed data only: no decision
                continue
            # fixed agents join nobody: each component gets its own copy
            for a, b in zip(deciding, deciding[1:]):
                join(a, b)
            guests[i] = set(members) - set(deciding)
            for j, a in enumerate(members):
                for b in members[j + 1:]:
                    edges.add((a, b))
        copies: Dict[str, set] = {}          # goal couplings with a fixed agent
        for a, b in self.coupled_goals:
            if a in fixed and b in fixed:
                continue                     # a fixed agent's cost is a constant
            if a in fixed or b in fixed:
                d, f = (b, a) if a in fixed else (a, b)
                copies.setdefault(d, set()).add(f)
            else:
                join(a, b)
        groups: Dict[str, list] = {}
        for n in names:
            if n not in fixed:
                groups.setdefault(root(n), []).append(n)
        rows_of: Dict[str, list] = {}         # a kept row lies in its deciding agents' component
        for i in guests:
            first = next(n for n in game.constraints[i].agents if n not in fixed)
            rows_of.setdefault(root(first), []).append(i)
        comps = []
        for r, members in groups.items():
            rows = tuple(sorted(rows_of.get(r, ())))
            extra = set().union(*(guests[i] for i in rows),
                                *(copies.get(n, set()) for n in members))
            comps.append(Component(tuple(members), rows,
                                   tuple(sorted(extra, key=game.index))))
        comps.sort(key=lambda comp: game.index(comp.agents[0]))
        return InteractionGraph(tuple(comps), tuple(pruned),
                                tuple(sorted(edges, key=lambda e: (game.index(e[0]),
                                                                   game.index(e[1])))),
                                tuple(n for n in names if n in fixed), tuple(constant))


@dataclass(frozen=True)
class _Group:
    """Interactions with the same measured dims, as arrays (one entry each)."""

    row: np.ndarray          # constraint index
    ia: np.ndarray           # agent a / b, index in game order
    ib: np.ndarray
    distance: np.ndarray
    sweep_s: np.ndarray
    sweep_input: np.ndarray
    min_speed: np.ndarray


def _interaction_groups(game: Game, interactions) -> Dict[tuple, _Group]:
    """Every :class:`Interaction` of the game, grouped by ``(dims_a, dims_b)``."""
    raw: Dict[tuple, list] = {}
    for i, inters in enumerate(interactions):
        for it in inters or ():
            raw.setdefault((tuple(it.dims_a), tuple(it.dims_b)), []).append(
                (i, game.index(it.a), game.index(it.b), it.distance, it.sweep_s,
                 it.sweep_input, it.sweep_min_speed))
    out = {}
    for key, items in raw.items():
        cols = list(zip(*items))
        out[key] = _Group(
            *(np.asarray(c, int) for c in cols[:3]), *(np.asarray(c, float) for c in cols[3:5]),
            np.asarray(cols[5], int), np.asarray(cols[6], float))
    return out


def _pinned(box) -> bool:
    """Whether an input box ``(lo, hi)`` leaves one value per component (finite)."""
    lo, hi = (np.asarray(b, float).reshape(-1) for b in box)
    return bool(lo.size and np.all(np.isfinite(lo)) and np.array_equal(lo, hi))


def interaction_graph(game: Game, x0: Mapping[str, np.ndarray],
                      input_bounds: Mapping[str, Tuple[np.ndarray, np.ndarray]] | None = None,
                      margin_m: float = 1e-3, coupled_goals: Sequence[Tuple[str, str]] = ()
                      ) -> InteractionGraph:
    """One-shot :meth:`InteractionModel.graph` (see there for the parameters)."""
    return InteractionModel(game, coupled_goals).graph(x0, input_bounds, margin_m)
