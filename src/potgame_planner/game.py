"""The game record: agents (dynamics, cost, own bounds) plus shared constraints.

Like TrajectoryGamesBase.jl, a :class:`Game` is plain data; solving it is the
job of :class:`potgame_planner.ocp.PotentialOCP`.  The joint state and input
are the agents' vectors stacked in agent order:
``x = (x^1, ..., x^N)`` of size ``n = sum n_i`` and ``u`` of size ``m``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Mapping, Sequence, Tuple

import casadi as ca
import numpy as np

from .constraints import Constraint
from .costs import QuadraticCost, StageView
from .dynamics import Dynamics


def _vector_or_none(value, size: int, label: str):
    if value is None:
        return None
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size != size:
        raise ValueError(f"{label} has {arr.size} entries, expected {size}")
    if np.any(np.isnan(arr)):
        raise ValueError(f"{label} contains NaN")
    return arr


@dataclass(frozen=True)
class Agent:
    """One player.

    Attributes
    ----------
    name : str
        Unique name (also the ROS namespace of a drone or human).
    dynamics : Dynamics
        Its discrete-time model.
    cost : QuadraticCost or CustomCost
        Its own cost ``J_i``; must depend on its own states and inputs only.
    u_min, u_max : ndarray (m_i,) or None
        Box bounds on its inputs (held at steps 0..T-1); ``+-inf`` allowed.
    x_min, x_max : ndarray (n_i,) or None
        Box bounds on its states (held at steps 1..T).
    """

    name: str
    dynamics: Dynamics
    cost: object
    u_min: np.ndarray | None = None
    u_max: np.ndarray | None = None
    x_min: np.ndarray | None = None
    x_max: np.ndarray | None = None

    def __post_init__(self):
        n, m = self.dynamics.state_dim, self.dynamics.input_dim
        for attr, size in (("u_min", m), ("u_max", m), ("x_min", n), ("x_max", n)):
            object.__setattr__(self, attr, _vector_or_none(getattr(self, attr), size,
                                                           f"agent {self.name!r} {attr}"))
        for lo, hi in (("u_min", "u_max"), ("x_min", "x_max")):
            a, b = getattr(self, lo), getattr(self, hi)
            if a is not None and b is not None and np.any(a > b):
                raise ValueError(f"agent {self.name!r}: {lo} > {hi}")
        if isinstance(self.cost, QuadraticCost):
            for label, w, size in (("Q", self.cost.Q, n), ("R", self.cost.R, m),
                                   ("Qf", self.cost.Qf, n)):
                if w.size != size:
                    raise ValueError(f"agent {self.name!r} {label} has {w.size} entries, "
                                     f"expected {size}")

    def input_bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        m = self.dynamics.input_dim
        lo = self.u_min if self.u_min is not None else np.full(m, -np.inf)
        hi = self.u_max if self.u_max is not None else np.full(m, np.inf)
        return lo, hi

    def state_bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        n = self.dynamics.state_dim
        lo = self.x_min if self.x_min is not None else np.full(n, -np.inf)
        hi = self.x_max if self.x_max is not None else np.full(n, np.inf)
        return lo, hi


@dataclass(frozen=True)
class Game:
    """A constrained dynamic game over ``horizon`` steps of ``dt`` seconds.

    Attributes
    ----------
    agents : tuple of Agent
    constraints : tuple of Constraint
        Individual and shared constraints (sign convention in
        :mod:`potgame_planner.constraints`).
    dt : float
        Step length h (s).
    horizon : int
        Number of steps T; trajectories have T+1 states and T inputs.
    """

    agents: Tuple[Agent, ...]
    constraints: Tuple[Constraint, ...] = ()
    dt: float = 0.1
    horizon: int = 50
    _index: Dict[str, int] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "agents", tuple(self.agents))
        object.__setattr__(self, "constraints", tuple(self.constraints))
        if not self.agents:
            raise ValueError("a game needs at least one agent")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {self.dt!r}")
        if not isinstance(self.horizon, (int, np.integer)) or self.horizon < 1:
            raise ValueError(f"horizon must be a positive integer, got {self.horizon!r}")
        for i, agent in enumerate(self.agents):
            if agent.name in self._index:
                raise ValueError(f"agent name {agent.name!r} is used twice")
            self._index[agent.name] = i
        for c in self.constraints:
            for name in c.agents:
                if name not in self._index:
                    raise ValueError(f"constraint {c.label()} names unknown agent {name!r}")

    # ------------------------------------------------------------------ layout
    @property
    def names(self) -> Tuple[str, ...]:
        return tuple(a.name for a in self.agents)

    def agent(self, name: str) -> Agent:
        return self.agents[self._index[name]]

    def index(self, name: str) -> int:
        return self._index[name]

    @property
    def state_dim(self) -> int:
        return sum(a.dynamics.state_dim for a in self.agents)

    @property
    def input_dim(self) -> int:
        return sum(a.dynamics.input_dim for a in self.agents)

    def state_slices(self) -> Dict[str, slice]:
        """Where each agent's state sits in the joint state vector."""
        return self._slices(lambda a: a.dynamics.state_dim)

    def input_slices(self) -> Dict[str, slice]:
        """Where each agent's input sits in the joint input vector."""
        return self._slices(lambda a: a.dynamics.input_dim)

    def _slices(self, size) -> Dict[str, slice]:
        out, start = {}, 0
        for a in self.agents:
            out[a.name] = slice(start, start + size(a))
            start += size(a)
        return out

    def split_state(self, x) -> Dict[str, object]:
        """Joint state (column, symbolic or numeric) -> ``{name: x_i}``."""
        return {n: x[s] for n, s in self.state_slices().items()}

    def split_input(self, u) -> Dict[str, object]:
        return {n: u[s] for n, s in self.input_slices().items()}

    def stack(self, per_agent: Mapping[str, Sequence[float]], kind: str = "state") -> np.ndarray:
        """``{name: vector}`` -> joint vector, checking every agent is present."""
        slices = self.state_slices() if kind == "state" else self.input_slices()
        out = np.zeros(slices[self.names[-1]].stop)
        for name, s in slices.items():
            if name not in per_agent:
                raise ValueError(f"missing {kind} for agent {name!r}")
            v = np.asarray(per_agent[name], dtype=float).reshape(-1)
            if v.size != s.stop - s.start:
                raise ValueError(f"{kind} of agent {name!r} has {v.size} entries, "
                                 f"expected {s.stop - s.start}")
            out[s] = v
        return out

    # ------------------------------------------------------------- functions
    def joint_step(self) -> ca.Function:
        """``F(x, u) -> x_next`` for the joint state (each agent its own model)."""
        x = ca.SX.sym("x", self.state_dim)
        u = ca.SX.sym("u", self.input_dim)
        xs, us = self.split_state(x), self.split_input(u)
        nxt = [a.dynamics.step(xs[a.name], us[a.name], self.dt) for a in self.agents]
        return ca.Function("joint_step", [x, u], [ca.vertcat(*nxt)], ["x", "u"], ["x_next"])

    def stage_view(self, x, u, goal, me: str) -> StageView:
        return StageView(self.split_state(x), None if u is None else self.split_input(u),
                         self.split_state(goal), me)

    def constraints_of(self, names: Sequence[str]) -> Tuple[Constraint, ...]:
        """Every constraint that involves at least one of the agents ``names``
        (in game order): the constraint set of their joint problem."""
        names = set(names)
        return tuple(c for c in self.constraints if names.intersection(c.agents))
