"""Build a :class:`WorldConfig` from a planner scenario.

Duck-typed against ``potgame_planner.scenario.ScenarioSpec`` (this module does
not import the planner): ``spec.agents[i]`` has ``name``, ``dynamics``, ``x0``,
``goal`` (and ``height`` for humans); ``spec.constraints[j]`` has ``type``,
``agents``, ``distance``, ``dims``, ``around``, ``radius``, ``height``.

Mapping:

- ``integrator`` agents with at least 3 state components are drones; state
  ``[px, py, pz, phi, theta, psi]``: start/goal position from ``x0[:3]`` /
  ``goal[:3]``, yaw from component 5 when present;
- ``human`` agents (state ``[px, py, r, theta]``) walk from ``x0[:2]`` to
  ``goal[:2]``; their cylinder radius and height come from the
  ``cylinder_clearance`` constraints that name them in ``around`` (the largest
  radius; else the :class:`HumanConfig` defaults, height ``2 r``);
- a ``fixed_distance`` constraint between two drones over all three position
  components is the rod (length = ``distance``);
- other agents (``unicycle``) and constraints are ignored by the simulator.
"""

from __future__ import annotations

import dataclasses

from .config import ConfigError, DroneConfig, HumanConfig, RodConfig, WorldConfig


def _human_geometry(spec, name: str) -> tuple[float | None, float | None]:
    radius = height = None
    for con in spec.constraints:
        if con.type == "cylinder_clearance" and name in (con.around or []):
            if radius is None or con.radius > radius:
                radius, height = float(con.radius), float(con.height)
    return radius, height


def world_config_from_scenario(spec, human_speed_mps=1.0, human_waypoints=None,
                               rod: RodConfig | None = None, **world_fields) -> WorldConfig:
    """Translate a scenario into a (not yet validated) world configuration.

    Parameters
    ----------
    spec : ScenarioSpec-like
        The loaded scenario.
    human_speed_mps : float or mapping of str to float
        Walking speed in m/s, for all humans or per human name (missing names
        get :class:`HumanConfig`'s default).
    human_waypoints : mapping of str to sequence of (x, y), optional
        Intermediate points per human, m.
    rod : RodConfig, optional
        Template for the rod's physical fields (mass, radius, ...); its
        ``drones`` and ``length`` are taken from the scenario.
    **world_fields
        Further :class:`WorldConfig` fields (``rates``, ``monitor``, ``gui``).

    Returns
    -------
    WorldConfig
        Call :meth:`WorldConfig.validate` (``Simulation`` does).

    Raises
    ------
    ConfigError
        If an agent's state is too short to place it.
    """
    drones, humans = [], []
    waypoints = human_waypoints or {}
    for k, agent in enumerate(spec.agents):
        x0 = [float(v) for v in agent.x0]
        goal = [float(v) for v in agent.goal]
        if agent.dynamics == "integrator":
            if len(x0) < 3:
                continue
            drones.append(DroneConfig(
                name=agent.name, start=tuple(x0[:3]), yaw=x0[5] if len(x0) > 5 else 0.0,
                goal=tuple(goal[:3]), goal_yaw=goal[5] if len(goal) > 5 else 0.0))
        elif agent.dynamics == "human":
            if len(x0) < 2 or len(goal) < 2:
                raise ConfigError(f"agents[{k}].x0", "a human needs a planar position")
            radius, height = _human_geometry(spec, agent.name)
            centre = getattr(agent, "height", None)
            fields = {}
            if radius is not None:
                fields.update(radius=radius, height=height)
            elif centre:
                fields.update(height=2.0 * float(centre))
            if isinstance(human_speed_mps, dict):
                if agent.name in human_speed_mps:
                    fields["speed_mps"] = float(human_speed_mps[agent.name])
            else:
                fields["speed_mps"] = float(human_speed_mps)
            humans.append(HumanConfig(
                name=agent.name, start=tuple(x0[:2]), goal=tuple(goal[:2]),
                waypoints=tuple(tuple(float(c) for c in w) for w in waypoints.get(agent.name, ())),
                **fields))
    rod_cfg = None
    drone_names = {d.name for d in drones}
    for con in spec.constraints:
        if (con.type == "fixed_distance" and len(con.agents) == 2
                and set(con.agents) <= drone_names
                and set(con.dims or [0, 1, 2]) >= {0, 1, 2}):
            base = rod or RodConfig()
            rod_cfg = dataclasses.replace(base, drones=tuple(con.agents),
                                          length=float(con.distance))
            break
    return WorldConfig(drones=drones, humans=humans, rod=rod_cfg, **world_fields)
