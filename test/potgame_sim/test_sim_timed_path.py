"""Timed human paths: knots (t, x, y) in the simulator, its config, and sim_node's file."""
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from potgame_sim import DroneConfig, HumanConfig, Simulation, WorldConfig
from potgame_sim.config import ConfigError
from potgame_sim.humans import TimedPath, WalkPath, path_for
from potgame_sim.node_config import load_human_paths

SRC = Path(__file__).resolve().parents[2] / "src"


def test_timed_path_stands_walks_and_pauses():
    path = TimedPath.from_list([[1.0, 0, 0], [3.0, 2, 0], [4.0, 2, 0], [5.0, 2, 1]])
    pos, vel, heading = path.at(0.5)                 # standing at the first knot
    assert np.allclose(pos, [0, 0]) and not vel.any() and heading == pytest.approx(0)
    pos, vel, _ = path.at(2.0)                       # 1 m/s along x
    assert np.allclose(pos, [1, 0]) and np.allclose(vel, [1, 0])
    pos, vel, heading = path.at(3.5)                 # the pause keeps its heading
    assert np.allclose(pos, [2, 0]) and not vel.any() and heading == pytest.approx(0)
    pos, vel, heading = path.at(4.5)
    assert np.allclose(pos, [2, 0.5]) and np.allclose(vel, [0, 1])
    assert heading == pytest.approx(math.pi / 2)
    assert np.allclose(path.at(9.0)[0], [2, 1]) and path.arrived(5.0)
    assert path.max_speed() == pytest.approx(1.0) and path.duration == 5.0
    assert TimedPath.from_list(path.to_list()).to_list() == path.to_list()


@pytest.mark.parametrize("knots, field, message", [
    ([], "timed_path", "at least one"),
    ([[0, 0, 0], [0, 1, 0]], "timed_path[1]", "increase strictly"),
    ([[0, 0, 0], [2, 1, 0], [1, 2, 0]], "timed_path[2]", "increase strictly"),
    ([[0, 0, 0], [1, float("nan"), 0]], "timed_path[1][1]", "NaN"),
    ([[0, 0, 0], [float("inf"), 1, 0]], "timed_path[1][0]", "finite"),
    ([[0, 0, 0], [1, 2, 0]], "timed_path[1]", "above the 1.5 m/s limit"),
    ([[0, 0]], "timed_path[0]", "expected 3 numbers"),
])
def test_bad_knots_are_refused_naming_the_knot(knots, field, message):
    with pytest.raises(ConfigError) as err:
        TimedPath.from_list(knots)
    assert err.value.field == field and message in str(err.value)
    assert "\n" not in str(err.value)


def test_human_config_validates_its_timed_path():
    drone = DroneConfig("cf1", (3.0, 0.0, 1.0))
    bad = HumanConfig("h1", timed_path=[[0, 0, 0], [1, 0, 0], [1, 0, 1]])
    with pytest.raises(ConfigError) as err:
        WorldConfig(drones=[drone], humans=[bad]).validate()
    assert err.value.field == "humans[0].timed_path[2]"
    with pytest.raises(ConfigError, match=r"^humans\[0\]\.timed_path: expected a list"):
        WorldConfig(drones=[drone], humans=[HumanConfig("h1", timed_path="0 0 0")]).validate()
    ok = HumanConfig("h1", timed_path=[[0, 0, 0], [2, 1, 0]])
    WorldConfig(drones=[drone], humans=[ok]).validate()
    assert ok.timed_path == ((0.0, 0.0, 0.0), (2.0, 1.0, 0.0))
    assert isinstance(path_for(ok), TimedPath)
    assert isinstance(path_for(HumanConfig("h2", goal=(1.0, 0.0))), WalkPath)


def test_simulated_person_follows_the_timed_path():
    knots = [[0.0, 0.0, -2.0], [1.0, 0.0, -1.0], [2.5, 0.0, -1.0], [3.5, 1.0, -1.0]]
    human = HumanConfig("h1", start=(5.0, 5.0), goal=(6.0, 5.0), timed_path=knots,
                        radius=0.3, height=1.8)
    path = TimedPath.from_list(knots)
    cfg = WorldConfig(drones=[DroneConfig("cf1", (3.0, 3.0, 1.0))], humans=[human])
    with Simulation(cfg) as sim:
        assert np.allclose(sim.humans["h1"].position[:2], [0.0, -2.0])   # not start
        checked = 0
        while sim.time < 4.0:
            sim.step()
            if abs(sim.time / 0.25 - round(sim.time / 0.25)) < 1e-6:
                pos, quat = sim.human_pose("h1")
                assert np.allclose(pos[:2], path.at(sim.time)[0], atol=1e-9)
                assert pos[2] == pytest.approx(0.9)
                checked += 1
    assert checked >= 15


def _write(tmp_path, text, name="paths.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_paths_file_is_read_for_the_scenarios_people(tmp_path):
    path = _write(tmp_path, '{"h1": [[0, 0, 0], [2, 1, 0]], "h2": [[0.5, 3, 3]]}', "p.json")
    got = load_human_paths(path, ["h1", "h2"])
    assert got == {"h1": ((0.0, 0.0, 0.0), (2.0, 1.0, 0.0)), "h2": ((0.5, 3.0, 3.0),)}


@pytest.mark.parametrize("text, field, message", [
    ("h3: [[0, 0, 0]]\n", "human_paths_file[h3]", "no such person in the scenario "
                                                  "(people: h1, h2)"),
    ("h1: [[0, 0, 0], [0, 1, 0]]\n", "human_paths_file[h1][1]", "increase strictly"),
    ("h1: [[0, 0, 0], [1, 0]]\n", "human_paths_file[h1][1]", "expected 3 numbers"),
    ("h1: []\n", "human_paths_file[h1]", "at least one"),
    ("- [0, 0, 0]\n", "human_paths_file", "expected a mapping"),
    ("h1: [[0, 0\n", "human_paths_file", "not valid YAML or JSON"),
])
def test_bad_paths_file_names_the_field(tmp_path, text, field, message):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_human_paths(path, ["h1", "h2"])
    assert err.value.field == field and message in str(err.value)
    assert path in str(err.value) and "\n" not in str(err.value)


def test_missing_paths_file_names_the_field(tmp_path):
    with pytest.raises(ConfigError, match=r"^human_paths_file: cannot read"):
        load_human_paths(str(tmp_path / "none.yaml"), ["h1"])


SCENARIO = """\
name: timed_path_node_test
agents:
  - {name: cf1, dynamics: integrator, dim: 6,
     x0: [0.0, 0.0, 1.0, 0, 0, 0], goal: [0.3, 0.0, 1.0, 0, 0, 0]}
  - {name: h1, dynamics: human, height: 1.0,
     x0: [3.0, -2.0, 1.0, 1.57], goal: [3.0, 2.0, 1.0, 1.57]}
constraints:
  - {type: cylinder_clearance, agents: [cf1], around: [h1], radius: 0.6, height: 2.0}
"""


@pytest.mark.parametrize("text, message", [
    ("h9: [[0, 3, -2]]\n", "human_paths_file[h9]: no such person in the scenario (people: h1)"),
    ("h1: [[0, 3, -2], [1, 3, 2]]\n", "human_paths_file[h1][1]: reaching it walks at 4 m/s"),
])
def test_sim_node_exits_2_on_a_bad_paths_file(tmp_path, text, message):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(SCENARIO)
    paths = _write(tmp_path, text)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "42"),
               PYTHONPATH=os.pathsep.join(filter(None, [str(SRC),
                                                        os.environ.get("PYTHONPATH")])))
    env.pop("ROS_STATIC_PEERS", None)
    proc = subprocess.run([sys.executable, "-m", "potgame_sim.ros.sim_node", "--ros-args",
                           "-p", f"scenario:={scenario}", "-p", f"human_paths_file:={paths}",
                           "-p", "timeout_s:=1.0"],
                          env=env, capture_output=True, text=True, timeout=120)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 2, text
    assert message in text and "Traceback" not in text
    line = next(ln for ln in text.splitlines() if message in ln)
    assert line.startswith("sim_node: bad parameter: ")
