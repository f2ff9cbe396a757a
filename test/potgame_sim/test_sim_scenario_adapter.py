"""Scenario -> WorldConfig, through the scenario's roles (``spec.drones``, ``.people``, ``.rods``)."""

import math
from pathlib import Path

import pytest

from potgame_planner.scenario import load_scenario, parse_scenario
from potgame_sim import RodConfig, world_config_from_scenario


def _spec(rod_dims=(0, 1, 2)):
    return parse_scenario({
        "name": "adapter_test",
        "agents": [
            {"name": "cf1", "dynamics": "integrator", "dim": 6,
             "x0": [-2, -0.25, 1, 0, 0, 0.3], "goal": [2, -0.25, 1, 0, 0, 0]},
            {"name": "cf2", "dynamics": "integrator", "dim": 6,
             "x0": [-2, 0.25, 1, 0, 0, 0], "goal": [2, 0.25, 1.2, 0, 0, 0.2]},
            {"name": "h1", "dynamics": "human", "height": 1.0,
             "x0": [0.3, -2.2, 1.0, 1.57], "goal": [0.3, 2.5, 1.0, 1.57]},
            {"name": "h2", "dynamics": "human", "height": 1.0,
             "x0": [-0.9, 2.4, 1.0, -1.57], "goal": [-0.9, -2.5, 1.0, -1.57]},
            {"name": "u1", "dynamics": "unicycle", "x0": [0, 0, 0], "goal": [1, 1, 0]},
            # an integrator with 3 states is no drone (the planner's definition: dim 6)
            {"name": "p3", "dynamics": "integrator", "dim": 3,
             "x0": [5, 5, 1], "goal": [6, 6, 1]},
        ],
        "constraints": [
            {"type": "fixed_distance", "agents": ["cf1", "cf2"], "distance": 0.5,
             "dims": list(rod_dims)},
            {"type": "cylinder_clearance", "agents": ["cf1", "cf2"], "around": ["h1"],
             "radius": 0.632, "height": 2.0},
            {"type": "min_distance", "agents": ["h1", "h2"], "distance": 0.3},
        ],
    })


def test_adapter_maps_agents_rod_and_cylinders():
    cfg = world_config_from_scenario(_spec(), human_speed_mps={"h1": 1.2},
                                     rod=RodConfig(mass=0.012)).validate()
    assert [d.name for d in cfg.drones] == ["cf1", "cf2"]
    assert cfg.drones[0].start == (-2, -0.25, 1) and cfg.drones[0].yaw == pytest.approx(0.3)
    assert cfg.drones[1].goal == (2, 0.25, 1.2) and cfg.drones[1].goal_yaw == pytest.approx(0.2)
    h1, h2 = cfg.humans
    assert (h1.start, h1.goal, h1.radius, h1.height, h1.speed_mps) == \
        ((0.3, -2.2), (0.3, 2.5), 0.632, 2.0, 1.2)
    # h2 is in no cylinder constraint: default radius, height 2 r
    assert h2.radius == pytest.approx(math.sqrt(0.4)) and h2.height == 2.0
    (rod,) = cfg.rods
    assert rod.drones == ("cf1", "cf2") and rod.length == 0.5 and rod.mass == 0.012


def test_only_the_scenario_drones_get_a_body():
    spec = _spec()
    cfg = world_config_from_scenario(spec)
    assert [d.name for d in cfg.drones] == [a.name for a in spec.drones] == ["cf1", "cf2"]
    assert [h.name for h in cfg.humans] == [a.name for a in spec.people] == ["h1", "h2"]


def test_adapter_global_speed_and_waypoints():
    cfg = world_config_from_scenario(_spec(), human_speed_mps=0.8,
                                     human_waypoints={"h2": [(0.0, 0.0)]})
    assert [h.speed_mps for h in cfg.humans] == [0.8, 0.8]
    assert cfg.humans[1].waypoints == ((0.0, 0.0),)


def test_planar_fixed_distance_is_not_a_rod():
    assert world_config_from_scenario(_spec(rod_dims=(0, 1))).rods == []


def _drone(name, x, y):
    return {"name": name, "dynamics": "integrator", "dim": 6,
            "x0": [x, y, 1, 0, 0, 0], "goal": [x + 3, y, 1, 0, 0, 0]}


def test_every_rod_and_arena_of_a_swarm_scenario_reaches_the_world():
    spec = parse_scenario({
        "name": "two_rods",
        "agents": [_drone("cf1", 0, 0), _drone("cf2", 0, 0.5), _drone("cf3", 2, 0),
                   _drone("cf4", 2, 0.4), _drone("cf5", 4, 0),
                   {"name": "p3", "dynamics": "integrator", "dim": 3,
                    "x0": [5, 5, 1], "goal": [6, 6, 1]}],
        "constraints": [
            {"type": "fixed_distance", "agents": ["cf1", "cf2"], "distance": 0.5,
             "dims": [0, 1, 2]},
            {"type": "fixed_distance", "agents": ["cf3", "cf4"], "distance": 0.4,
             "dims": [0, 1, 2]},
            {"type": "arena", "agents": ["cf1", "cf5", "p3"], "min": [-1, -1, 0.3],
             "max": [8, 2, 2.5]},
            {"type": "arena", "agents": ["p3"], "min": [0, 0, 0], "max": [9, 9, 9]},
        ],
    })
    cfg = world_config_from_scenario(spec, rod=RodConfig(mass=0.012)).validate()
    assert [(r.drones, r.length, r.mass) for r in cfg.rods] == \
        [(("cf1", "cf2"), 0.5, 0.012), (("cf3", "cf4"), 0.4, 0.012)]
    # the arena binds the drones among its agents; one of no drone is not watched
    (arena,) = cfg.arenas
    assert arena.drones == ("cf1", "cf5")
    assert arena.lower == (-1, -1, 0.3) and arena.upper == (8, 2, 2.5)


def test_the_shipped_arena_scenario_is_watched():
    path = Path(__file__).resolve().parents[2] / "config/scenarios/rod_two_humans_arena.yaml"
    cfg = world_config_from_scenario(load_scenario(path)).validate()
    assert [(a.drones, a.lower, a.upper) for a in cfg.arenas] == \
        [(("cf1", "cf2"), (-3.5, -2.5, 0.3), (3.5, 2.5, 2.2))]
