"""Scenario files: YAML -> validated :class:`ScenarioSpec` -> :class:`Game`.

Schema (``config/scenarios/*.yaml``)::

    name: four_unicycles
    dt: 0.1                  # step h (s), default 0.1
    horizon: 50              # steps T, default 50
    agents:
      - name: a1
        dynamics: unicycle   # unicycle | integrator | human
        dim: 6               # integrator only
        height: 1.0          # human only: body-centre height r (m); x0/goal may omit r
        x0: [0.0, 0.0, 0.785]
        goal: [3.0, 3.0, 0.0]
        Q: [1, 1, 0]         # diagonals; default 1 on positions, 0 elsewhere
        R: [1, 1]            # default 1
        Qf: [100, 100, 0]    # default 100 on positions, 0 elsewhere
        u_min: [-3, -3]      # optional box bounds (.inf allowed)
        u_max: [3, 3]
        x_min: [...]         # optional state bounds, steps 1..T
        x_max: [...]
    constraints:
      - {type: min_distance, agents: all, distance: 0.3, dims: [0, 1]}
      - {type: fixed_distance, agents: [cf1, cf2], distance: 0.5, dims: [0, 1, 2]}
      - {type: cylinder_clearance, agents: [cf1, cf2], around: [h1, h2], radius: 0.632, height: 2.0}
      - {type: sphere_obstacle, agents: [a1], center: [1, 1, 1], radius: 0.2, dims: [0, 1, 2]}
      - {type: cylinder_obstacle, agents: all, center: [1, 1], radius: 0.2, height: 2.0}
      - {type: max_speed, agents: [cf1], speed: 1.2, dims: [0, 1, 2]}   # on inputs
      - {type: arena, agents: [cf1, cf2], min: [-3, -2.5, 0.3], max: [3, 2.5, 2.5]}  # box (m)
    solver: {backend: ipopt, tol: 1.0e-6, max_iter: 500}
    bench: {...}             # benchmark starts (:class:`BenchSpec`, schema in
                             # :mod:`potgame_planner.sampling`), read by ``potgame bench``

``agents: all`` means every agent (for ``min_distance``: every pair).  Every
error names the file and the field, e.g. ``agents[1].x0: expected 3 numbers,
got 2``.

Roles (the one definition the planner, the simulator and the demo use)
----------------------------------------------------------------------
- a **drone** is an ``integrator`` agent of dimension 6, state
  ``[px, py, pz, roll, pitch, yaw]`` (the paper's quadrotor model):
  :func:`is_drone`, :attr:`ScenarioSpec.drones`;
- a **person** is a ``human`` agent, state ``[px, py, r, theta]``:
  :func:`is_person`, :attr:`ScenarioSpec.people`;
- a **rod** is a ``fixed_distance`` constraint between two drones over all
  three position components (``dims`` ``[0, 1, 2]``): :class:`RodSpec`,
  :attr:`ScenarioSpec.rods`.  A scenario may have any number of rods; a
  drone carries one at most, the drones start at the rod's length (within
  :data:`ROD_START_TOL_M`), and a person is never in a fixed distance.

Other agents (``unicycle``, integrators of other sizes) belong to offline
games only; the planner node refuses them and the simulator has no body for
them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List

import numpy as np

from potgame_shared import fields as F
from potgame_shared.yaml_file import YamlFileError, read_yaml

from . import constraints as C
from .costs import QuadraticCost
from .dynamics import DYNAMICS_KINDS, make_dynamics
from .game import Agent, Game
from .settings import SolverSettings

CONSTRAINT_TYPES = ("min_distance", "fixed_distance", "cylinder_clearance", "sphere_obstacle",
                    "cylinder_obstacle", "max_speed", "arena")
_TOP_KEYS = {"name", "dt", "horizon", "agents", "constraints", "solver", "bench", "description"}
_AGENT_KEYS = {"name", "dynamics", "dim", "height", "x0", "goal", "Q", "R", "Qf",
               "u_min", "u_max", "x_min", "x_max"}
_CONSTRAINT_KEYS = {
    "min_distance": {"agents", "distance", "dims"},
    "fixed_distance": {"agents", "distance", "dims"},
    "cylinder_clearance": {"agents", "around", "radius", "height"},
    "sphere_obstacle": {"agents", "center", "radius", "dims"},
    "cylinder_obstacle": {"agents", "center", "radius", "height"},
    "max_speed": {"agents", "speed", "dims"},
    "arena": {"agents", "min", "max"},
}
_BENCH_KEYS = {"samples", "perturb"}
_PERTURB_KEYS = {"position", "heading", "heading_towards_goal", "together"}


DRONE_STATE_DIM = 6
"""State size of a drone: ``[px, py, pz, roll, pitch, yaw]``."""


class ScenarioError(ValueError):
    """A scenario file is not valid; the message names the file and field."""


@dataclass
class AgentSpec:
    """One agent as written in the scenario (validated, full-length vectors)."""

    name: str
    dynamics: str
    x0: List[float]
    goal: List[float]
    Q: List[float]
    R: List[float]
    Qf: List[float]
    dim: int | None = None
    height: float | None = None
    u_min: List[float] | None = None
    u_max: List[float] | None = None
    x_min: List[float] | None = None
    x_max: List[float] | None = None


@dataclass
class ConstraintSpec:
    """One constraint entry; ``agents`` and ``around`` are expanded name lists."""

    type: str
    agents: List[str]
    distance: float | None = None
    dims: List[int] | None = None
    around: List[str] | None = None
    radius: float | None = None
    height: float | None = None
    center: List[float] | None = None
    speed: float | None = None
    lower: List[float] | None = None   # arena: the box's corners [x, y, z] (m)
    upper: List[float] | None = None


def is_drone(agent: "AgentSpec") -> bool:
    """A drone: an ``integrator`` agent with the 6-D state ``[px, py, pz, roll, pitch, yaw]``."""
    return agent.dynamics == "integrator" and agent.dim == DRONE_STATE_DIM


def is_person(agent: "AgentSpec") -> bool:
    """A person: a ``human`` agent, state ``[px, py, r, theta]``."""
    return agent.dynamics == "human"


@dataclass(frozen=True)
class RodSpec:
    """A rod carried by two drones: a ``fixed_distance`` pair over ``[px, py, pz]``.

    Attributes
    ----------
    drones : tuple of str, shape (2,)
        The carrying drones, in the constraint's order.
    length : float
        Distance between the drones' centres (m).
    """

    drones: tuple
    length: float


@dataclass
class ScenarioSpec:
    """A validated scenario file."""

    name: str
    dt: float
    horizon: int
    agents: List[AgentSpec]
    constraints: List[ConstraintSpec]
    solver: SolverSettings
    bench: Dict[str, Any] = field(default_factory=dict)
    source: str = "<dict>"

    def agent(self, name: str) -> AgentSpec:
        for a in self.agents:
            if a.name == name:
                return a
        raise KeyError(name)

    @property
    def drones(self) -> List[AgentSpec]:
        """The drone agents (:func:`is_drone`), in file order."""
        return [a for a in self.agents if is_drone(a)]

    @property
    def people(self) -> List[AgentSpec]:
        """The person agents (:func:`is_person`), in file order."""
        return [a for a in self.agents if is_person(a)]

    @property
    def rods(self) -> List[RodSpec]:
        """Every rod: a ``fixed_distance`` between two drones over all of ``[px, py, pz]``."""
        drones = {a.name for a in self.drones}
        return [RodSpec(tuple(c.agents), float(c.distance)) for c in self.constraints
                if c.type == "fixed_distance" and len(c.agents) == 2
                and set(c.agents) <= drones and set(c.dims or ()) >= {0, 1, 2}]

    @property
    def x0(self) -> Dict[str, np.ndarray]:
        return {a.name: np.asarray(a.x0, float) for a in self.agents}

    @property
    def goals(self) -> Dict[str, np.ndarray]:
        return {a.name: np.asarray(a.goal, float) for a in self.agents}

    def game(self, horizon: int | None = None, dt: float | None = None) -> Game:
        """Build the :class:`Game` (optionally with another horizon/step)."""
        return build_game(self, horizon=horizon, dt=dt)


# ---------------------------------------------------------------- helpers
class _Ctx:
    """Errors of one file: ``error`` is the :mod:`potgame_shared.fields` factory."""

    def __init__(self, source):
        self.source = source

    def error(self, where: str, msg: str) -> ScenarioError:
        # one line whatever the message quotes (a YAML problem spans several)
        lines = f"{self.source}: {where}: {msg}".splitlines()
        return ScenarioError(" ".join(line.strip() for line in lines if line.strip()))

    def fail(self, where: str, msg: str):
        raise self.error(where, msg)


def _number(ctx, where, v, positive=False, nonneg=False, allow_inf=False):
    return F.number(where, v, above=0.0 if positive else None,
                    minimum=0.0 if nonneg else None, allow_inf=allow_inf, error=ctx.error)


def _vector(ctx, where, v, size=None, allow_inf=False, nonneg=False):
    # YAML lists only: fields.vector would also take a set (!!set), in no fixed order
    if not isinstance(v, (list, tuple)):
        ctx.fail(where, f"expected a list of numbers, got {v!r}")
    return F.vector(where, v, size, minimum=0.0 if nonneg else None, allow_inf=allow_inf,
                    error=ctx.error)


def _int(ctx, where, v, minimum=None):
    return F.integer(where, v, minimum=minimum, error=ctx.error)


def _unknown(ctx, where, mapping, allowed):
    F.unknown_keys(where, mapping, allowed, error=ctx.error)


def _required(ctx, where, mapping, key):
    if key not in mapping or mapping[key] is None:
        ctx.fail(f"{where}.{key}" if where else key, "is missing")
    return mapping[key]


def _section(ctx, where, data, key, kind, default):
    """An optional section: absent or empty (``key:``) gives ``default``; else ``kind``."""
    value = data.get(key)
    if value is None:
        return default
    if not isinstance(value, kind):
        ctx.fail(where, f"expected a {'list' if kind is list else 'mapping'}, got {value!r}")
    return value


# ------------------------------------------------------------------ parse
def load_scenario(path) -> ScenarioSpec:
    """Read and validate a scenario YAML file.

    Raises
    ------
    ScenarioError
        With a one-line message naming the file and the offending field.
    """
    path = Path(path)
    try:
        data = read_yaml(path)
    except YamlFileError as e:
        _Ctx(path).fail(e.what, e.detail)
    return parse_scenario(data, source=str(path))


def parse_scenario(data: Any, source: str = "<dict>") -> ScenarioSpec:
    """Validate an already-parsed scenario mapping (see module docstring)."""
    ctx = _Ctx(source)
    if not isinstance(data, dict):
        ctx.fail("top level", "expected a mapping with name, agents, constraints, ...")
    _unknown(ctx, "top level", data, _TOP_KEYS)
    name = F.text("name", _required(ctx, "", data, "name"), nonempty=True, error=ctx.error)
    if "description" in data:
        F.text("description", data["description"], error=ctx.error)
    dt = _number(ctx, "dt", data.get("dt", 0.1), positive=True)
    horizon = _int(ctx, "horizon", data.get("horizon", 50), minimum=1)

    raw_agents = _required(ctx, "", data, "agents")
    if not isinstance(raw_agents, list) or not raw_agents:
        ctx.fail("agents", "expected a non-empty list")
    agents = [_agent(ctx, f"agents[{i}]", a) for i, a in enumerate(raw_agents)]
    names = [a.name for a in agents]
    for i, n in enumerate(names):
        if n in names[:i]:
            ctx.fail(f"agents[{i}].name", f"{n!r} is used twice")

    raw_cons = _section(ctx, "constraints", data, "constraints", list, [])
    agent_map = {a.name: a for a in agents}
    cons = [_constraint(ctx, f"constraints[{i}]", c, agent_map)
            for i, c in enumerate(raw_cons)]

    _check_rods(ctx, cons, agent_map)

    raw_solver = _section(ctx, "solver", data, "solver", dict, {})
    _unknown(ctx, "solver", raw_solver, SolverSettings.field_names())
    try:
        solver = SolverSettings(**raw_solver)
    except (TypeError, ValueError, OverflowError) as e:
        # OverflowError: math.isfinite of an integer beyond float range
        ctx.fail("solver", str(e))
    bench = _section(ctx, "bench", data, "bench", dict, {})
    spec = ScenarioSpec(name, dt, horizon, agents, cons, solver, bench, source)
    if bench:
        parse_bench(spec)        # checked on load like every other section
    return spec


def _agent(ctx, where, raw) -> AgentSpec:
    if not isinstance(raw, dict):
        ctx.fail(where, "expected a mapping")
    name = _required(ctx, where, raw, "name")
    if (not isinstance(name, str) or not name or "/" in name or not name.isprintable()
            or any(c.isspace() for c in name)):
        ctx.fail(f"{where}.name", f"expected a name without spaces or '/', got {name!r}")
    where = f"{where} ({name})"
    _unknown(ctx, where, raw, _AGENT_KEYS)
    kind = F.choice(f"{where}.dynamics", _required(ctx, where, raw, "dynamics"),
                    DYNAMICS_KINDS, error=ctx.error)
    dim = height = None
    if kind == "integrator":
        dim = _int(ctx, f"{where}.dim", _required(ctx, where, raw, "dim"), minimum=1)
    elif "dim" in raw:
        ctx.fail(f"{where}.dim", "only integrator dynamics take 'dim'")
    if kind == "human":
        height = _number(ctx, f"{where}.height", raw.get("height", 1.0), positive=True)
    elif "height" in raw:
        ctx.fail(f"{where}.height", "only human dynamics take 'height'")
    # an integrator's size is its dim: the model is built once x0 has that many numbers
    n = dim if kind == "integrator" else make_dynamics(kind).state_dim

    def state_vec(key):
        v = _required(ctx, where, raw, key)
        if kind == "human" and isinstance(v, list) and len(v) == 3:
            v = [v[0], v[1], height, v[2]]      # [px, py, theta] -> [px, py, r, theta]
        v = _vector(ctx, f"{where}.{key}", v, n)
        if kind == "human" and "height" in raw and abs(v[2] - height) > 1e-12:
            ctx.fail(f"{where}.{key}[2]", f"r = {v[2]:g} disagrees with height {height:g}")
        return v

    x0, goal = state_vec("x0"), state_vec("goal")
    dyn = make_dynamics(kind, dim)
    m = dyn.input_dim
    if kind == "human":
        if abs(goal[2] - x0[2]) > 1e-12:
            ctx.fail(f"{where}.goal[2]", f"r = {goal[2]:g} differs from x0's r = {x0[2]:g} "
                                         f"(a human's height is constant)")
        if x0[2] <= 0:
            ctx.fail(f"{where}.x0[2]", f"r must be a positive height, got {x0[2]:g}")
        height = x0[2]
    pos = set(dyn.position_indices)
    Q = _vector(ctx, f"{where}.Q", raw.get("Q", [1.0 if i in pos else 0.0 for i in range(n)]),
                n, nonneg=True)
    R = _vector(ctx, f"{where}.R", raw.get("R", [1.0] * m), m, nonneg=True)
    Qf = _vector(ctx, f"{where}.Qf",
                 raw.get("Qf", [100.0 if i in pos else 0.0 for i in range(n)]), n, nonneg=True)
    bounds = {}
    for key, size in (("u_min", m), ("u_max", m), ("x_min", n), ("x_max", n)):
        bounds[key] = (_vector(ctx, f"{where}.{key}", raw[key], size, allow_inf=True)
                       if raw.get(key) is not None else None)
    for lo, hi in (("u_min", "u_max"), ("x_min", "x_max")):
        # an infinite bound may only be the open side: x_min = .inf admits no state
        for key, wrong in ((lo, math.inf), (hi, -math.inf)):
            for i, v in enumerate(bounds[key] or ()):
                if v == wrong:
                    ctx.fail(f"{where}.{key}[{i}]", f"{v:g} admits no value")
        if bounds[lo] is not None and bounds[hi] is not None:
            for i, (a, b) in enumerate(zip(bounds[lo], bounds[hi])):
                if a > b:
                    ctx.fail(f"{where}.{lo}[{i}]", f"{a:g} exceeds {hi}[{i}] = {b:g}")
    if bounds["u_min"] is not None or bounds["u_max"] is not None:
        lo = bounds["u_min"] or [-math.inf] * m
        hi = bounds["u_max"] or [math.inf] * m
        if any(not a <= 0.0 <= b for a, b in zip(lo, hi)):
            ctx.fail(f"{where}.u_min/u_max", "the box must contain zero input (standing still)")
    return AgentSpec(name, kind, x0, goal, Q, R, Qf, dim, height, **bounds)


def _names(ctx, where, raw, agent_map, min_count=1):
    if isinstance(raw, str) and raw == "all":
        return list(agent_map)
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list) or len(raw) < min_count:
        ctx.fail(where, f"expected 'all' or a list of at least {min_count} agent name(s)")
    for i, n in enumerate(raw):
        if not isinstance(n, str) or n not in agent_map:
            ctx.fail(f"{where}[{i}]", f"unknown agent {n!r} (agents: {', '.join(agent_map)})")
    if len(set(raw)) != len(raw):
        ctx.fail(where, "names an agent twice")
    return list(raw)


def _dims(ctx, where, raw, default, agents, agent_map, stage="state"):
    dims = raw if raw is not None else default
    if not isinstance(dims, list) or not dims:
        ctx.fail(where, "expected a non-empty list of component indices")
    for i, d in enumerate(dims):
        _int(ctx, f"{where}[{i}]", d, minimum=0)
    if len(set(dims)) != len(dims):
        ctx.fail(where, f"{dims} repeats a component")
    for n in agents:
        dyn = make_dynamics(agent_map[n].dynamics, agent_map[n].dim)
        size = dyn.state_dim if stage == "state" else dyn.input_dim
        if max(dims) >= size:
            ctx.fail(where, f"index {max(dims)} out of range for agent {n!r} "
                            f"({stage} has {size} components)")
    return list(dims)


def _constraint(ctx, where, raw, agent_map) -> ConstraintSpec:
    if not isinstance(raw, dict):
        ctx.fail(where, "expected a mapping with a 'type'")
    kind = F.choice(f"{where}.type", _required(ctx, where, raw, "type"), CONSTRAINT_TYPES,
                    error=ctx.error)
    where = f"{where} ({kind})"
    _unknown(ctx, where, {k: v for k, v in raw.items() if k != "type"}, _CONSTRAINT_KEYS[kind])
    pairwise = kind in ("min_distance", "fixed_distance")
    agents = _names(ctx, f"{where}.agents", _required(ctx, where, raw, "agents"), agent_map,
                    min_count=2 if pairwise else 1)
    spec = ConstraintSpec(kind, agents)
    if kind == "fixed_distance" and len(agents) != 2:
        ctx.fail(f"{where}.agents", "a fixed distance joins exactly two agents")
    if kind == "fixed_distance":
        people = [n for n in agents if is_person(agent_map[n])]
        if people:
            ctx.fail(f"{where}.agents", f"{people[0]!r} is a person: a fixed distance (a rod) "
                                        f"joins two drones or other vehicles, never a person")
    if pairwise:
        spec.distance = _number(ctx, f"{where}.distance", _required(ctx, where, raw, "distance"),
                                positive=True)
        spec.dims = _dims(ctx, f"{where}.dims", raw.get("dims"),
                          [0, 1] if kind == "min_distance" else [0, 1, 2], agents, agent_map)
        for n in agents:
            pos = make_dynamics(agent_map[n].dynamics, agent_map[n].dim).position_indices
            if not set(spec.dims) <= set(pos):
                ctx.fail(f"{where}.dims", f"{spec.dims} are not all position components of "
                                          f"agent {n!r} (positions: {list(pos)})")
    elif kind == "cylinder_clearance":
        spec.around = _names(ctx, f"{where}.around", _required(ctx, where, raw, "around"),
                             agent_map)
        both = set(spec.agents) & set(spec.around)
        if both:
            ctx.fail(f"{where}.around", f"{sorted(both)} cannot keep out of their own cylinder")
        spec.radius = _number(ctx, f"{where}.radius", _required(ctx, where, raw, "radius"),
                              positive=True)
        spec.height = _number(ctx, f"{where}.height", raw.get("height", 2.0), positive=True)
        for n in spec.agents + spec.around:
            if len(make_dynamics(agent_map[n].dynamics, agent_map[n].dim).position_indices) < 2:
                ctx.fail(f"{where}", f"agent {n!r} has no planar position")
    elif kind in ("sphere_obstacle", "cylinder_obstacle"):
        size = 2 if kind == "cylinder_obstacle" else None
        spec.center = _vector(ctx, f"{where}.center", _required(ctx, where, raw, "center"), size)
        spec.radius = _number(ctx, f"{where}.radius", _required(ctx, where, raw, "radius"),
                              positive=True)
        if kind == "sphere_obstacle":
            spec.dims = _dims(ctx, f"{where}.dims", raw.get("dims"),
                              list(range(len(spec.center))), agents, agent_map)
            if len(spec.dims) != len(spec.center):
                ctx.fail(f"{where}.center", f"has {len(spec.center)} numbers but dims "
                                            f"has {len(spec.dims)}")
            for n in agents:
                pos = make_dynamics(agent_map[n].dynamics, agent_map[n].dim).position_indices
                if not set(spec.dims) <= set(pos):
                    ctx.fail(f"{where}.dims", f"{spec.dims} are not all position components "
                                              f"of agent {n!r} (positions: {list(pos)})")
        else:
            spec.height = _number(ctx, f"{where}.height", raw.get("height", 2.0), positive=True)
    elif kind == "max_speed":
        spec.speed = _number(ctx, f"{where}.speed", _required(ctx, where, raw, "speed"),
                             positive=True)
        # Default: the linear-velocity inputs (integrator) or the forward speed v.
        default = [0, 1, 2] if all(agent_map[n].dynamics == "integrator"
                                   and (agent_map[n].dim or 0) >= 3 for n in agents) else [0]
        spec.dims = _dims(ctx, f"{where}.dims", raw.get("dims"), default, agents, agent_map,
                          stage="input")
    elif kind == "arena":
        spec.lower = _vector(ctx, f"{where}.min", _required(ctx, where, raw, "min"), 3)
        spec.upper = _vector(ctx, f"{where}.max", _required(ctx, where, raw, "max"), 3)
        for i, (lo, hi) in enumerate(zip(spec.lower, spec.upper)):
            if not lo < hi:
                ctx.fail(f"{where}.max[{i}]", f"{hi} is not above min[{i}] = {lo}")
        for n in agents:
            if len(make_dynamics(agent_map[n].dynamics, agent_map[n].dim).position_indices) < 3:
                ctx.fail(f"{where}.agents", f"agent {n!r} has no 3-D position")
    return spec


ROD_START_TOL_M = 1e-3
"""How far (m) two drones joined by a ``fixed_distance`` may start from its length."""


def _check_rods(ctx, cons: List[ConstraintSpec], agent_map) -> None:
    """Fixed distances between drones: each drone in one at most, started at its length.

    A drone in two rods would make a chain of rods, which neither the
    simulator's bodies nor the demo's rod checks model (unsupported, so
    refused); a start off the length means the rod is already bent or broken
    and the first planned step would have to jump (the equality holds from
    step 1 on).  Only drone pairs are checked: offline games may use a fixed
    distance between other vehicles as they like.
    """
    owner: Dict[str, int] = {}
    for i, c in enumerate(cons):
        if c.type != "fixed_distance" or not all(is_drone(agent_map[n]) for n in c.agents):
            continue
        where = f"constraints[{i}] (fixed_distance)"
        for n in c.agents:
            if n in owner:
                ctx.fail(f"{where}.agents", f"drone {n!r} is already in the fixed distance "
                                            f"of constraints[{owner[n]}]; a drone carries "
                                            f"one rod at most")
            owner[n] = i
        a, b = (np.asarray(agent_map[n].x0, float)[c.dims] for n in c.agents)
        gap = float(np.linalg.norm(a - b))
        if abs(gap - c.distance) > ROD_START_TOL_M:
            ctx.fail(f"{where}.distance", f"{c.distance:g} m, but {c.agents[0]!r} and "
                                          f"{c.agents[1]!r} start {gap:.4g} m apart (x0 over "
                                          f"dims {c.dims}; tolerance {ROD_START_TOL_M:g} m)")


# ------------------------------------------------------------------ bench
@dataclass(frozen=True)
class BenchSpec:
    """A validated ``bench:`` section (how :mod:`.sampling` draws benchmark starts).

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


def parse_bench(spec: ScenarioSpec) -> BenchSpec:
    """Validate ``spec.bench``; errors name the file and the field (``bench.perturb.x``).

    The section's schema is in :mod:`potgame_planner.sampling`.
    """
    ctx, raw = _Ctx(spec.source), spec.bench
    if not isinstance(raw, dict):
        ctx.fail("bench", "expected a mapping")
    if not raw:
        ctx.fail("bench", "missing; add e.g. 'bench: {samples: 200, perturb: "
                          "{position: 0.3, heading: 0.3}}' to benchmark this scenario")
    _unknown(ctx, "bench", raw, _BENCH_KEYS)
    samples = _int(ctx, "bench.samples", raw.get("samples", BenchSpec.samples), minimum=1)
    perturb = _section(ctx, "bench.perturb", raw, "perturb", dict, {})
    _unknown(ctx, "bench.perturb", perturb, _PERTURB_KEYS)
    towards = F.boolean("bench.perturb.heading_towards_goal",
                        perturb.get("heading_towards_goal", False), error=ctx.error)
    position = _number(ctx, "bench.perturb.position", perturb.get("position", 0.0), nonneg=True)
    heading = _number(ctx, "bench.perturb.heading", perturb.get("heading", 0.0), nonneg=True)
    if (heading > 0 or towards) and not any(
            make_dynamics(a.dynamics, a.dim).heading_index is not None for a in spec.agents):
        ctx.fail("bench.perturb.heading", "no agent has a heading state")
    together = _groups(ctx, spec, perturb.get("together"))
    return BenchSpec(samples, position, heading, towards, together)


def _groups(ctx, spec: ScenarioSpec, raw: Any) -> tuple:
    where = "bench.perturb.together"
    agents = {a.name: a for a in spec.agents}
    raw = [] if raw is None else raw
    if not isinstance(raw, list) or not all(isinstance(g, list) for g in raw):
        ctx.fail(where, f"expected a list of agent-name lists, e.g. [[cf1, cf2]], got {raw!r}")
    seen = set()
    for i, group in enumerate(raw):
        for name in group:
            if not isinstance(name, str) or name not in agents:
                ctx.fail(f"{where}[{i}]", f"unknown agent {name!r} (agents: {', '.join(agents)})")
            if name in seen:
                ctx.fail(f"{where}[{i}]", f"{name!r} is in two groups")
            seen.add(name)
        sizes = {len(make_dynamics(agents[n].dynamics, agents[n].dim).position_indices)
                 for n in group}
        if len(sizes) > 1:
            ctx.fail(f"{where}[{i}]", f"the agents' positions differ in size ({sorted(sizes)}); "
                                      f"one offset cannot move them together")
    return tuple(tuple(g) for g in raw)


# ------------------------------------------------------------------ build
def build_game(spec: ScenarioSpec, horizon: int | None = None, dt: float | None = None) -> Game:
    """Turn a validated spec into a :class:`Game`."""
    agents = []
    for a in spec.agents:
        agents.append(Agent(a.name, make_dynamics(a.dynamics, a.dim),
                            QuadraticCost(a.Q, a.R, a.Qf), u_min=a.u_min, u_max=a.u_max,
                            x_min=a.x_min, x_max=a.x_max))
    cons: list = []
    by_name = {a.name: a for a in agents}
    for c in spec.constraints:
        if c.type == "min_distance":
            cons += C.pairwise_min_distance(c.agents, c.distance, c.dims)
        elif c.type == "fixed_distance":
            cons.append(C.FixedDistance(c.agents[0], c.agents[1], c.distance, tuple(c.dims)))
        elif c.type == "cylinder_clearance":
            for a in c.agents:
                for h in c.around:
                    cons.append(C.CylinderClearance(
                        a, h, c.radius, c.height,
                        dims_a=by_name[a].dynamics.position_indices[:2],
                        dims_around=by_name[h].dynamics.position_indices[:2]))
        elif c.type == "sphere_obstacle":
            cons += [C.SphereObstacle(a, tuple(c.center), c.radius, tuple(c.dims))
                     for a in c.agents]
        elif c.type == "cylinder_obstacle":
            cons += [C.CylinderObstacle(a, tuple(c.center), c.radius,
                                        dims=by_name[a].dynamics.position_indices[:2],
                                        height=c.height)
                     for a in c.agents]
        elif c.type == "max_speed":
            cons += [C.MaxSpeed(a, c.speed, tuple(c.dims)) for a in c.agents]
        elif c.type == "arena":
            cons += [C.ArenaBounds(a, tuple(c.lower), tuple(c.upper),
                                   tuple(by_name[a].dynamics.position_indices[:3]))
                     for a in c.agents]
    return Game(agents, cons, dt=spec.dt if dt is None else dt,
                horizon=spec.horizon if horizon is None else horizon)
