"""Build a :class:`WorldConfig` from a planner scenario.

Uses the scenario's roles, defined once in :mod:`potgame_planner.scenario`
(duck-typed here: this module does not import the planner; pass a
``ScenarioSpec``):

- ``spec.drones`` (6-D integrators, state ``[px, py, pz, roll, pitch,
  yaw]``): start/goal position from ``x0[:3]`` / ``goal[:3]``, yaw from
  component 5;
- ``spec.people`` (``human`` agents, state ``[px, py, r, theta]``) walk from
  ``x0[:2]`` to ``goal[:2]``; their cylinder radius and height come from the
  ``cylinder_clearance`` constraints that name them in ``around`` (the largest
  radius; else the :class:`HumanConfig` defaults, height ``2 r``);
- every entry of ``spec.rods`` (a ``fixed_distance`` between two drones
  over all three position components) is a rod;
- every ``arena`` constraint (``agents``, ``lower``, ``upper``) is a box the
  monitor watches, for those of its agents that are drones;
- other agents (unicycles, integrators of other sizes) and constraints have no
  body in the simulator and are ignored.
"""

from __future__ import annotations

import dataclasses

from .config import ArenaConfig, DroneConfig, HumanConfig, RodConfig, WorldConfig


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
    spec : ScenarioSpec
        The loaded scenario (``drones``, ``people``, ``rods``, ``constraints``).
    human_speed_mps : float or mapping of str to float
        Walking speed in m/s, for all humans or per human name (missing names
        get :class:`HumanConfig`'s default).
    human_waypoints : mapping of str to sequence of (x, y), optional
        Intermediate points per human, m.
    rod : RodConfig, optional
        Template for every rod's physical fields (mass, radius, ...); its
        ``drones`` and ``length`` are taken from the scenario.
    **world_fields
        Further :class:`WorldConfig` fields (``rates``, ``monitor``, ``gui``,
        ``disturbance``).

    Returns
    -------
    WorldConfig
        Call :meth:`WorldConfig.validate` (``Simulation`` does).
    """
    drones = [DroneConfig(name=a.name, start=tuple(float(v) for v in a.x0[:3]),
                          yaw=float(a.x0[5]), goal=tuple(float(v) for v in a.goal[:3]),
                          goal_yaw=float(a.goal[5]))
              for a in spec.drones]
    waypoints = human_waypoints or {}
    humans = []
    for person in spec.people:
        radius, height = _human_geometry(spec, person.name)
        fields = {}
        if radius is not None:
            fields.update(radius=radius, height=height)
        elif person.height:
            fields.update(height=2.0 * float(person.height))
        if isinstance(human_speed_mps, dict):
            if person.name in human_speed_mps:
                fields["speed_mps"] = float(human_speed_mps[person.name])
        else:
            fields["speed_mps"] = float(human_speed_mps)
        humans.append(HumanConfig(
            name=person.name, start=tuple(float(v) for v in person.x0[:2]),
            goal=tuple(float(v) for v in person.goal[:2]),
            waypoints=tuple(tuple(float(c) for c in w) for w in waypoints.get(person.name, ())),
            **fields))
    rods = [dataclasses.replace(rod or RodConfig(), drones=tuple(r.drones), length=float(r.length))
            for r in spec.rods]
    drone_names = {d.name for d in drones}
    arenas = []
    for con in spec.constraints:
        inside = tuple(n for n in con.agents if n in drone_names)
        if con.type == "arena" and inside:
            arenas.append(ArenaConfig(drones=inside, lower=tuple(float(v) for v in con.lower),
                                      upper=tuple(float(v) for v in con.upper)))
    return WorldConfig(drones=drones, humans=humans, rods=rods, arenas=arenas, **world_fields)
