"""Swarm scenario files: rods between drones and names, checked on load.

Property: each bad input gives one ScenarioError line naming the file and
the field; the shipped scenarios (every rod at its length, one rod per
drone) still load.
"""
from pathlib import Path

import numpy as np
import pytest

from potgame_planner.scenario import (ROD_START_TOL_M, ScenarioError, load_scenario,
                                      parse_scenario)

SCENARIOS = Path(__file__).resolve().parents[2] / "config" / "scenarios"


def _drone(name, x, y, z=1.0):
    return {"name": name, "dynamics": "integrator", "dim": 6,
            "x0": [x, y, z, 0, 0, 0], "goal": [x + 2, y, z, 0, 0, 0]}


def _swarm():
    """Two rods (cf1-cf2, cf3-cf4, 0.5 m), a free drone cf5 and a person h1."""
    return {"name": "swarm", "dt": 0.1, "horizon": 5,
            "agents": [_drone("cf1", 0, 0), _drone("cf2", 0, 0.5), _drone("cf3", 0, 2),
                       _drone("cf4", 0.3, 2.4), _drone("cf5", 2, 0),
                       {"name": "h1", "dynamics": "human", "x0": [3, 3, 1, 0],
                        "goal": [4, 3, 1, 0]}],
            "constraints": [
                {"type": "fixed_distance", "agents": ["cf1", "cf2"], "distance": 0.5},
                {"type": "fixed_distance", "agents": ["cf3", "cf4"], "distance": 0.5}]}


def _load_error(data):
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data, source="swarm.yaml")
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("swarm.yaml: "), msg
    return msg


def test_valid_swarm_with_two_rods_loads_both():
    spec = parse_scenario(_swarm())
    assert [r.drones for r in spec.rods] == [("cf1", "cf2"), ("cf3", "cf4")]


def test_rod_between_a_drone_and_a_person_is_refused():
    data = _swarm()
    data["agents"][-1]["x0"] = [0.5, 0.0, 1.0, 0.0]      # at the rod length, so only the role
    data["agents"][-1]["goal"] = [1.5, 0.0, 1.0, 0.0]
    data["constraints"].append({"type": "fixed_distance", "agents": ["cf5", "h1"],
                                "distance": 1.5, "dims": [0, 1]})
    msg = _load_error(data)
    assert "constraints[2] (fixed_distance).agents:" in msg and "'h1' is a person" in msg


@pytest.mark.parametrize("offset", [+1, -1], ids=["farther", "closer"])
def test_rod_whose_drones_start_off_its_length_is_refused(offset):
    data = _swarm()
    # cf4 moved along the rod's direction by twice the tolerance
    d = np.array([0.3, 0.4]) / 0.5
    x, y = np.array([0, 2]) + d * (0.5 + offset * 2 * ROD_START_TOL_M)
    data["agents"][3]["x0"][:2] = [float(x), float(y)]
    msg = _load_error(data)
    assert "constraints[1] (fixed_distance).distance:" in msg
    assert "'cf3' and 'cf4' start" in msg


def test_rod_start_within_the_tolerance_loads():
    data = _swarm()
    data["agents"][3]["x0"][2] += 0.5 * ROD_START_TOL_M     # a slightly tilted rod
    assert len(parse_scenario(data).rods) == 2


def test_two_rods_sharing_a_drone_are_refused():
    data = _swarm()
    data["agents"][4]["x0"] = [0.0, -0.5, 1.0, 0, 0, 0]     # cf5 0.5 m from cf1
    data["constraints"].append({"type": "fixed_distance", "agents": ["cf5", "cf1"],
                                "distance": 0.5})
    msg = _load_error(data)
    assert "constraints[2] (fixed_distance).agents:" in msg
    assert "'cf1' is already in the fixed distance of constraints[0]" in msg


def test_duplicate_names_in_a_swarm_are_refused():
    data = _swarm()
    data["agents"][4]["name"] = "cf2"
    msg = _load_error(data)
    assert "agents[4].name: 'cf2' is used twice" in msg


def test_fixed_distance_between_non_drones_may_start_off_its_length():
    # offline games (test_cli's stuck pair): only drone rods are checked
    data = {"name": "pair", "agents": [
        {"name": n, "dynamics": "integrator", "dim": 2, "x0": x, "goal": x}
        for n, x in (("p", [0, 0]), ("q", [3, 0]))],
        "constraints": [{"type": "fixed_distance", "agents": ["p", "q"], "distance": 1.0,
                         "dims": [0, 1]}]}
    assert parse_scenario(data).agent("q").x0 == [3.0, 0.0]


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_scenarios_load_with_every_rod_at_its_length(path):
    spec = load_scenario(path)
    carried = [n for r in spec.rods for n in r.drones]
    assert len(carried) == len(set(carried))
    for r in spec.rods:
        a, b = (np.asarray(spec.agent(n).x0[:3]) for n in r.drones)
        assert abs(np.linalg.norm(a - b) - r.length) <= ROD_START_TOL_M
    spec.game()
