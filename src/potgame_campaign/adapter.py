"""The ONE place where the campaign touches the planner's and the simulator's APIs.

Everything the lockstep runner needs from :mod:`potgame_planner` and
:mod:`potgame_sim` goes through this module, so a change of their interfaces
is absorbed here:

- :func:`load_base_scenario`, :func:`episode_scenario`: the planner's
  :class:`~potgame_planner.scenario.ScenarioSpec` of one episode (the base
  scenario's drones, rods and constraints with the episode's people);
- :func:`make_planner`: a ROS-free
  :class:`~potgame_planner.receding.RecedingPlanner` with the node's
  configuration, reusing one in-process
  :class:`~potgame_planner.receding.LocalSolver` per problem structure (the
  OCP takes initial states and goals as parameters, so an episode with the
  same agents and constraints needs no new build: 1.6 ms instead of 0.6 s,
  18 s for the first altro compile);
- :func:`make_simulation`: the :class:`~potgame_sim.Simulation` of an episode,
  with the people driven along time-stamped paths
  (``HumanConfig.timed_path``: :class:`~potgame_sim.humans.TimedPath`);
- :func:`to_sim_setpoint`, :func:`drone_pose`, :func:`human_pose`: what the
  ROS conversions do on the wire, without ROS;
- :func:`contacts`: physical contact pairs (the simulator's
  :meth:`~potgame_sim.Simulation.contacts`).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, Mapping, Sequence

import numpy as np
import yaml

from potgame_planner.estimation import PoseSample, yaw_to_quaternion
from potgame_planner.receding import (LocalSolver, PlannerConfig, RecedingPlanner,
                                      build_problem)
from potgame_planner.scenario import (AgentSpec, ConstraintSpec, ScenarioError, ScenarioSpec,
                                      parse_scenario)
from potgame_sim import DisturbanceConfig, Setpoint as SimSetpoint, Simulation, \
    world_config_from_scenario
from potgame_sim.rotations import quat_to_yaw


# A person as in the shipped rod scenario (used when the base scenario has none).
DEFAULT_PERSON = dict(height=1.0, Q=[0.1, 0.1, 0.0, 0.0], R=[1.0, 1.0], Qf=[1.0, 1.0, 0.0, 0.0],
                      u_min=[0.0, -2.0], u_max=[1.5, 2.0])
DEFAULT_KEEPOUT_RADIUS_M = math.sqrt(0.4)
DEFAULT_KEEPOUT_HEIGHT_M = 2.0


@dataclasses.dataclass(frozen=True)
class BaseScene:
    """What the campaign takes from a base scenario.

    Attributes
    ----------
    spec : ScenarioSpec
        The scenario as loaded.
    drones : tuple of str
        The drones (6-D integrators), in file order.
    rigid_groups : tuple of tuple of str
        Drones that must move by one shared offset (each rod's pair; every
        other drone alone).
    starts, goals : dict name -> ndarray (3,)
        Drone start and goal positions (m).
    person_template : dict
        ``height, Q, R, Qf, u_min, u_max`` of a person agent.
    keepout_radius_m, keepout_height_m : float
        The people's keep-out cylinder (= their body in the simulator).
    """

    spec: ScenarioSpec
    drones: tuple
    rigid_groups: tuple
    starts: dict
    goals: dict
    person_template: dict
    keepout_radius_m: float
    keepout_height_m: float


def parse_base_scenario(text: str, source: str) -> BaseScene:
    """A scenario (YAML text of the file ``source``) as the base of a campaign.

    Raises
    ------
    potgame_planner.scenario.ScenarioError
        Bad scenario (the message names the file and field).
    ValueError
        No drone in the scenario.
    """
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        raise ScenarioError(f"{source}: not valid YAML") from None
    spec = parse_scenario(data, source=source)
    drones = tuple(a.name for a in spec.drones)
    if not drones:
        raise ValueError(f"{source}: the base scenario has no drone (6-D integrator agent)")
    grouped, groups = set(), []
    for rod in spec.rods:
        groups.append(tuple(rod.drones))
        grouped.update(rod.drones)
    groups += [(d,) for d in drones if d not in grouped]
    people = spec.people
    template = dict(DEFAULT_PERSON)
    if people:
        p = people[0]
        template = dict(height=float(p.height or p.x0[2]), Q=list(p.Q), R=list(p.R),
                        Qf=list(p.Qf), u_min=list(p.u_min) if p.u_min else None,
                        u_max=list(p.u_max) if p.u_max else None)
    radius, height = DEFAULT_KEEPOUT_RADIUS_M, DEFAULT_KEEPOUT_HEIGHT_M
    for c in spec.constraints:
        if c.type == "cylinder_clearance":
            radius, height = float(c.radius), float(c.height)
            break
    agent = {a.name: a for a in spec.agents}
    return BaseScene(spec, drones, tuple(groups),
                     {d: np.asarray(agent[d].x0[:3], float) for d in drones},
                     {d: np.asarray(agent[d].goal[:3], float) for d in drones},
                     template, radius, height)


def episode_scenario(base: BaseScene, starts: Mapping[str, np.ndarray],
                     goals: Mapping[str, np.ndarray], people: Sequence[tuple]) -> ScenarioSpec:
    """The planner's scenario of one episode.

    The base's drones (moved to ``starts``/``goals``), its constraints among
    drones, and one person agent per entry of ``people`` (start and end of
    their scripted walk: the planner knows where each person is headed, as
    with the shipped scenario), all kept out of every drone by the base's
    cylinder.  Constraints among people (``min_distance``) are dropped:
    scripted walkers do not avoid each other, and the planner's prediction
    of them must not become infeasible for that reason.

    Parameters
    ----------
    people : sequence of (name, :class:`~potgame_sim.humans.TimedPath`)
    """
    src = {a.name: a for a in base.spec.agents}
    agents: List[AgentSpec] = []
    for d in base.drones:
        a = src[d]
        x0, goal = list(a.x0), list(a.goal)
        x0[:3] = [float(v) for v in starts[d]]
        goal[:3] = [float(v) for v in goals[d]]
        agents.append(dataclasses.replace(a, x0=x0, goal=goal))
    t = base.person_template
    r = t["height"]
    names = []
    for name, path in people:
        start, end = path.start, path.end
        d = end - start
        heading = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-9 else path.at(0.0)[2]
        agents.append(AgentSpec(name=name, dynamics="human", height=r,
                                x0=[float(start[0]), float(start[1]), r, heading],
                                goal=[float(end[0]), float(end[1]), r, heading],
                                Q=list(t["Q"]), R=list(t["R"]), Qf=list(t["Qf"]),
                                u_min=t["u_min"], u_max=t["u_max"]))
        names.append(name)
    drones = set(base.drones)
    constraints: List[ConstraintSpec] = []
    for c in base.spec.constraints:
        if c.type == "cylinder_clearance":
            continue
        if set(c.agents) <= drones:
            constraints.append(c)
    if names:
        constraints.append(ConstraintSpec("cylinder_clearance", list(base.drones), around=names,
                                          radius=base.keepout_radius_m,
                                          height=base.keepout_height_m))
    return dataclasses.replace(base.spec, name=f"{base.spec.name}+campaign", agents=agents,
                               constraints=constraints)


# ------------------------------------------------------------------ planner
_SOLVERS: Dict[str, LocalSolver] = {}


def _structure_key(spec: ScenarioSpec, config: PlannerConfig) -> str:
    # everything that shapes the OCP; initial states and goals are parameters
    agents = [dataclasses.replace(a, x0=[], goal=[]) for a in spec.agents]
    return repr((agents, spec.constraints, spec.solver, spec.dt, spec.horizon, config))


def planner_config(overrides: Mapping) -> PlannerConfig:
    """The node's defaults with ``overrides`` (field names of PlannerConfig).

    Raises
    ------
    potgame_planner.receding.PlannerConfigError
        Unknown field or bad value (the message names it).
    """
    values = dict(overrides)
    values["solver_process"] = False
    return PlannerConfig.from_dict(values)


def make_planner(spec: ScenarioSpec, config: PlannerConfig, wrap) -> RecedingPlanner:
    """A RecedingPlanner on ``spec`` whose solver is ``wrap(local_solver)``.

    The :class:`LocalSolver` is cached per problem structure in this process.
    """
    key = _structure_key(spec, config)
    solver = _SOLVERS.get(key)
    if solver is None:
        solver = _SOLVERS[key] = LocalSolver(build_problem(spec, config), config)
    return RecedingPlanner(spec, config, solver=wrap(solver))


# ---------------------------------------------------------------- simulator
def make_simulation(spec: ScenarioSpec, people: Sequence[tuple],
                    disturbance: Mapping | None = None) -> Simulation:
    """The simulated world of an episode; each person follows their TimedPath.

    Parameters
    ----------
    spec : ScenarioSpec
        From :func:`episode_scenario`.
    people : sequence of (name, TimedPath)
    disturbance : mapping, optional
        :class:`potgame_sim.DisturbanceConfig` fields.
    """
    cfg = world_config_from_scenario(spec,
                                     disturbance=DisturbanceConfig(**dict(disturbance or {})))
    knots = {name: tuple(map(tuple, path.to_list())) for name, path in people}
    for h in cfg.humans:
        h.timed_path = knots[h.name]
    return Simulation(cfg)


def person_geometry(sim: Simulation) -> Dict[str, tuple]:
    """name -> (keep-out radius, height) of each simulated person (m)."""
    return {n: (float(h.radius), float(h.height)) for n, h in sim.humans.items()}


def to_sim_setpoint(sp, t: float) -> SimSetpoint:
    """A planner setpoint as the simulator receives it over ``cmd_full_state``.

    The yaw crosses the wire as a quaternion (``yaw_to_quaternion`` in the
    planner node, ``quat_to_yaw`` in the simulator node): same round trip.
    """
    yaw = quat_to_yaw(yaw_to_quaternion(float(sp.yaw)))
    return SimSetpoint(position=sp.position, velocity=sp.velocity,
                       acceleration=sp.acceleration, yaw=yaw, stamp=t)


def drone_pose(sim: Simulation, name: str) -> PoseSample:
    """The measured (noisy) pose of a drone now, as ``planner_node`` receives it."""
    pos, quat = sim.measured_pose(name)
    return PoseSample(sim.time, pos, quat)


def human_pose(sim: Simulation, name: str) -> PoseSample:
    """A person's pose now (body centre, heading quaternion)."""
    pos, quat = sim.human_pose(name)
    return PoseSample(sim.time, pos, np.asarray(quat, float))


def true_positions(sim: Simulation) -> tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
    """True drone centres (3,) and person centres (3,), m."""
    return ({n: sim.drone_state(n).position.copy() for n in sim.drone_names},
            {n: sim.humans[n].position.copy() for n in sim.human_names})


def contacts(sim: Simulation) -> List[tuple]:
    """Pairs ``(a, b)`` in physical contact after the last physics step.

    Bodies: every drone, every rod (``"rod:<a>-<b>"``) and every person;
    ground contacts are not listed (a drone on the ground is a crash).
    """
    return sim.contacts()
