"""Individual and shared constraints of a game.

Sign convention (the only one in this project)
----------------------------------------------
Inequalities are ``g(z) <= 0`` and equalities ``h(z) = 0``, as in the paper.
Distance-type constraints are written in a smooth "squared, rescaled" form,
e.g. ``g = (d_min^2 - |p_i - p_j|^2) / (2 d_min)``: it has no square root
(so no singular gradient when two agents coincide) and near the boundary it
equals ``d_min - |p_i - p_j|`` to first order, so violations read in metres.

Where a constraint holds
------------------------
State constraints hold at steps ``1..T`` (``x_0`` is given and may already
violate them); input constraints at steps ``0..T-1``.

A constraint that involves one agent is *individual*; one that involves two
or more is *shared*: every agent involved has it in its own problem (the
generalized Nash equilibrium of the paper).  Box bounds on an agent's own
inputs and states live on :class:`potgame_planner.game.Agent`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence, Tuple

import casadi as ca
import numpy as np

STATE, INPUT = "state", "input"


def _diff(x: Mapping[str, ca.SX], a: str, b: str, dims_a, dims_b):
    return ca.vertcat(*[x[a][i] for i in dims_a]) - ca.vertcat(*[x[b][j] for j in dims_b])


def _separation(x: Mapping[str, np.ndarray], a: str, b: str, dims_a, dims_b):
    """``|p_a - p_b|`` (m) over the given components: a float for states ``(n,)``,
    an array ``(K,)`` for trajectories ``(K, n)`` (one array operation)."""
    d = np.asarray(x[a], float)[..., list(dims_a)] - np.asarray(x[b], float)[..., list(dims_b)]
    r = np.linalg.norm(d, axis=-1)
    return float(r) if r.ndim == 0 else r


def _as_tuple(dims) -> Tuple[int, ...]:
    return tuple(int(d) for d in dims)


@dataclass(frozen=True)
class Constraint:
    """Base record; subclasses set the fields and implement :meth:`expr`.

    Attributes
    ----------
    agents : tuple of str
        Names of the agents the constraint involves.
    equality : bool
        ``True`` for ``h = 0``, ``False`` for ``g <= 0``.
    stage : str
        ``"state"`` (steps 1..T) or ``"input"`` (steps 0..T-1).
    """

    def expr(self, x: Mapping[str, ca.SX], u: Mapping[str, ca.SX] | None) -> ca.SX:
        raise NotImplementedError

    @property
    def shared(self) -> bool:
        return len(set(self.agents)) > 1

    def label(self) -> str:
        return f"{type(self).__name__}({', '.join(self.agents)})"

    def distance(self, x: Mapping[str, np.ndarray]) -> float | np.ndarray | None:
        """The physical distance (m) this constraint bounds, for reports; else None.

        ``x`` maps each agent to its state ``(n_i,)`` (a float is returned)
        or, for the pairwise distances, to a trajectory ``(K, n_i)`` (an
        array ``(K,)``).
        """
        return None


@dataclass(frozen=True)
class MinDistance(Constraint):
    """Collision avoidance ``|p_a - p_b| >= distance`` over state components ``dims``."""

    a: str
    b: str
    min_distance: float
    dims: Tuple[int, ...] = (0, 1)
    equality: bool = False
    stage: str = STATE

    @property
    def agents(self):
        return (self.a, self.b)

    def expr(self, x, u=None):
        d = _diff(x, self.a, self.b, self.dims, self.dims)
        return (self.min_distance ** 2 - ca.sumsqr(d)) / (2 * self.min_distance)

    def distance(self, x):
        return _separation(x, self.a, self.b, self.dims, self.dims)

    def label(self):
        return f"min_distance({self.a}, {self.b}) >= {self.min_distance:g} m"


@dataclass(frozen=True)
class FixedDistance(Constraint):
    """Rigid link ``|p_a - p_b| = distance`` (the rod carried by two drones)."""

    a: str
    b: str
    length: float
    dims: Tuple[int, ...] = (0, 1, 2)
    equality: bool = True
    stage: str = STATE

    @property
    def agents(self):
        return (self.a, self.b)

    def expr(self, x, u=None):
        d = _diff(x, self.a, self.b, self.dims, self.dims)
        return (ca.sumsqr(d) - self.length ** 2) / (2 * self.length)

    def distance(self, x):
        return _separation(x, self.a, self.b, self.dims, self.dims)

    def label(self):
        return f"fixed_distance({self.a}, {self.b}) = {self.length:g} m"


@dataclass(frozen=True)
class CylinderClearance(Constraint):
    """Keep agent ``a`` out of a vertical cylinder around agent ``around``.

    ``|p_a,xy - p_around,xy| >= radius``.  The cylinder's ``height`` (m) is
    kept for display and monitoring only: a drone flying above it is *not*
    exempted (the paper's constraint is horizontal).
    """

    a: str
    around: str
    radius: float
    height: float
    dims_a: Tuple[int, ...] = (0, 1)
    dims_around: Tuple[int, ...] = (0, 1)
    equality: bool = False
    stage: str = STATE

    @property
    def agents(self):
        return (self.a, self.around)

    def expr(self, x, u=None):
        d = _diff(x, self.a, self.around, self.dims_a, self.dims_around)
        return (self.radius ** 2 - ca.sumsqr(d)) / (2 * self.radius)

    def distance(self, x):
        return _separation(x, self.a, self.around, self.dims_a, self.dims_around)

    def label(self):
        return f"cylinder_clearance({self.a} around {self.around}) >= {self.radius:g} m"


@dataclass(frozen=True)
class SphereObstacle(Constraint):
    """Static sphere: ``|p_a - center| >= radius`` over state components ``dims``."""

    a: str
    center: Tuple[float, ...]
    radius: float
    dims: Tuple[int, ...] = (0, 1, 2)
    equality: bool = False
    stage: str = STATE

    @property
    def agents(self):
        return (self.a,)

    def expr(self, x, u=None):
        d = ca.vertcat(*[x[self.a][i] for i in self.dims]) - ca.DM(list(self.center))
        return (self.radius ** 2 - ca.sumsqr(d)) / (2 * self.radius)

    def distance(self, x):
        return float(np.linalg.norm(x[self.a][list(self.dims)] - np.asarray(self.center)))

    def label(self):
        return f"sphere_obstacle({self.a}) >= {self.radius:g} m"


@dataclass(frozen=True)
class CylinderObstacle(SphereObstacle):
    """Static vertical cylinder: ``|p_a,xy - center_xy| >= radius``.

    The same constraint as a sphere over the planar components; ``height``
    (m) is for display only: agents above it are not exempted.
    """

    dims: Tuple[int, ...] = (0, 1)
    height: float = field(default=float("inf"), kw_only=True)

    def label(self):
        return f"cylinder_obstacle({self.a}) >= {self.radius:g} m"


@dataclass(frozen=True)
class ArenaBounds(Constraint):
    """Keep agent ``a`` inside an axis-aligned box (a lab's walls, floor, ceiling).

    Rows ``lower_i - p_i <= 0`` and ``p_i - upper_i <= 0`` for every
    component ``dims[i]`` (metres, world frame); linear, so the violation
    reads in metres directly.  A state constraint (steps ``1..T``).
    """

    a: str
    lower: Tuple[float, ...]
    upper: Tuple[float, ...]
    dims: Tuple[int, ...] = (0, 1, 2)
    equality: bool = False
    stage: str = STATE

    @property
    def agents(self):
        return (self.a,)

    def expr(self, x, u=None):
        p = ca.vertcat(*[x[self.a][i] for i in self.dims])
        return ca.vertcat(ca.DM(list(self.lower)) - p, p - ca.DM(list(self.upper)))

    def distance(self, x):
        """Smallest distance (m) from the agent to a wall of the box (< 0 = outside)."""
        p = np.asarray(x[self.a], float)[list(self.dims)]
        return float(min(np.min(p - np.asarray(self.lower)), np.min(np.asarray(self.upper) - p)))

    def label(self):
        return f"arena({self.a}) in {list(self.lower)}..{list(self.upper)} m"


@dataclass(frozen=True)
class MaxSpeed(Constraint):
    """Individual input constraint ``|u_a[dims]| <= speed`` (Euclidean norm)."""

    a: str
    speed: float
    dims: Tuple[int, ...] = (0, 1, 2)
    equality: bool = False
    stage: str = INPUT

    @property
    def agents(self):
        return (self.a,)

    def expr(self, x, u):
        v = ca.vertcat(*[u[self.a][i] for i in self.dims])
        return (ca.sumsqr(v) - self.speed ** 2) / (2 * self.speed)

    def label(self):
        return f"max_speed({self.a}) <= {self.speed:g}"


def max_speed_caps(constraints: Sequence[Constraint], agents: Sequence) -> np.ndarray:
    """The bound ``max_speed`` rows put on each input component of ``agents``.

    A box bound ``|u_j| <= b`` with ``b >= cap_j`` is implied by the norm
    bound (``|u_j| <= |u[dims]| <= speed``): solvers that handle constraints
    as rows leave it out, because both rows active at ``u = (s, 0, 0)`` have
    parallel gradients that share one multiplier, and multiplier updates
    then converge at a crawl.  Same feasible set.

    Parameters
    ----------
    constraints : sequence of Constraint
        Only the :class:`MaxSpeed` rows of agents in ``agents`` count.
    agents : sequence of Agent
        Their inputs concatenated in this order index the result.

    Returns
    -------
    ndarray (sum of input sizes,)
        The smallest speed bounding each component, ``inf`` where none does.
    """
    start, offset = 0, {}
    for a in agents:
        offset[a.name] = start
        start += a.dynamics.input_dim
    cap = np.full(start, np.inf)
    for c in constraints:
        if isinstance(c, MaxSpeed) and c.a in offset:
            for j in c.dims:
                cap[offset[c.a] + j] = min(cap[offset[c.a] + j], c.speed)
    return cap


def pairwise_min_distance(names: Sequence[str], distance: float,
                          dims: Sequence[int] = (0, 1)) -> list[MinDistance]:
    """One :class:`MinDistance` for every unordered pair of ``names``."""
    names = list(names)
    return [MinDistance(a, b, float(distance), _as_tuple(dims))
            for i, a in enumerate(names) for b in names[i + 1:]]
