"""config/sim.yaml mirrors SimNodeConfig: every parameter, the code defaults, nothing else."""
from dataclasses import fields
from pathlib import Path

import pytest
import yaml

from potgame_sim.config import ConfigError, DisturbanceConfig
from potgame_sim.node_config import SimNodeConfig
from potgame_sim.commander import SHUTDOWN_TIMEOUT_S, STABILIZE_TIMEOUT_S, Commander
from potgame_sim.simulation import Simulation

YAML = Path(__file__).resolve().parents[2] / "config" / "sim.yaml"


def _flatten(mapping, prefix=""):
    out = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _plain(value):
    return list(value) if isinstance(value, tuple) else value


def test_sim_yaml_is_the_code_defaults():
    data = yaml.safe_load(YAML.read_text())
    assert list(data) == ["sim_node"] and list(data["sim_node"]) == ["ros__parameters"]
    params = _flatten(data["sim_node"]["ros__parameters"])
    declared = SimNodeConfig.parameters()
    assert list(params) == list(declared)              # every parameter, same order, no extra
    for name, (default, _) in declared.items():
        assert params[name] == _plain(default), (name, params[name], default)
        assert type(params[name]) is type(_plain(default)), name   # 1.0, not 1, in the file
    SimNodeConfig.from_parameters(params.__getitem__)  # valid as written


def test_every_parameter_is_documented():
    doc = SimNodeConfig.__doc__
    for f in fields(SimNodeConfig):
        assert f"    {f.name} :" in doc or f" {f.name}," in doc or f", {f.name} :" in doc, f.name
    for name, (_, text) in SimNodeConfig.parameters().items():
        assert text.strip(), name


def test_one_constant_per_firmware_timeout():
    # the node's defaults are the commander's and the simulation's (one constant each)
    cfg = SimNodeConfig()
    assert (cfg.watchdog_stabilize_s, cfg.watchdog_shutdown_s) == (STABILIZE_TIMEOUT_S,
                                                                  SHUTDOWN_TIMEOUT_S)
    assert Commander.__init__.__defaults__[-2:] == (STABILIZE_TIMEOUT_S, SHUTDOWN_TIMEOUT_S)
    assert Simulation.__init__.__defaults__[-2:] == (STABILIZE_TIMEOUT_S, SHUTDOWN_TIMEOUT_S)


def _values(**changes):
    values = {name: default for name, (default, _) in SimNodeConfig.parameters().items()}
    values.update(changes)
    return values.__getitem__


@pytest.mark.parametrize("name, value, message", [
    ("timeout_s", -1.0, "timeout_s: must be > 0, got -1"),
    ("timeout_s", "5", "timeout_s: expected a number, got '5'"),
    ("real_time_factor", -0.5, "real_time_factor: must be >= 0, got -0.5"),
    ("watchdog_stabilize_s", 0.0, "watchdog_stabilize_s: must be > 0, got 0"),
    ("watchdog_shutdown_s", 0.5, "watchdog_shutdown_s: must be > watchdog_stabilize_s (0.5)"),
    ("command_interface", "ros1", "command_interface: must be one of standard, crazyswarm2"),
    ("start_on_ground", "yes", "start_on_ground: expected true or false"),
    ("human_speed_mps", 2.0, "human_speed_mps: must be <= 1.5, got 2"),
    ("arrival_dwell_s", float("nan"), "arrival_dwell_s: is NaN"),
    ("gui", 1, "gui: expected true or false, got 1"),
    ("scenario", 3, "scenario: expected a string, got 3"),
    ("disturbance.seed", 1.5, "disturbance.seed: expected an integer, got 1.5"),
    ("start_subscribers", -1, "start_subscribers: must be >= 0, got -1"),
    ("start_subscribers", 2.0, "start_subscribers: expected an integer, got 2.0"),
    ("start_service_clients", -2, "start_service_clients: must be >= 0, got -2"),
    ("disturbance.wind_force_n", [0.0, 1.0], "disturbance.wind_force_n: expected 3 numbers"),
])
def test_bad_parameter_names_itself(name, value, message):
    with pytest.raises(ConfigError) as err:
        SimNodeConfig.from_parameters(_values(**{name: value}))
    assert str(err.value).startswith(message), str(err.value)


def test_numbers_become_floats_and_disturbances_are_kept():
    cfg = SimNodeConfig.from_parameters(_values(timeout_s=5, **{
        "disturbance.wind_force_n": [0.0, 0.02, 0.0], "disturbance.seed": 3}))
    assert cfg.timeout_s == 5.0 and isinstance(cfg.timeout_s, float)
    assert cfg.disturbance == DisturbanceConfig(wind_force_n=(0.0, 0.02, 0.0), seed=3)
