"""Config validation names the offending field."""

import dataclasses

import pytest

from potgame_shared.fields import FieldError

from potgame_sim import (ArenaConfig, ConfigError, DroneConfig, HumanConfig, MonitorConfig,
                         RatesConfig, RodConfig, WorldConfig)

FOUR = [DroneConfig("cf1", (0, 0, 1)), DroneConfig("cf2", (0, 0.5, 1)),
        DroneConfig("cf3", (2, 0, 1)), DroneConfig("cf4", (2, 0.5, 1))]


def _world(**kw):
    base = dict(drones=[DroneConfig("cf1", (0, 0, 1)), DroneConfig("cf2", (0, 0.5, 1))],
                humans=[HumanConfig("h1", (1, 1), (2, 2))], rods=[RodConfig(("cf1", "cf2"))])
    base.update(kw)
    return WorldConfig(**base)


def test_two_rods_and_a_free_drone_are_valid():
    drones = FOUR + [DroneConfig("cf5", (4, 0, 1))]
    cfg = _world(drones=drones, rods=[RodConfig(("cf1", "cf2")), RodConfig(("cf3", "cf4"))],
                 arenas=[ArenaConfig(("cf1", "cf5"), (-1, -1, 0.3), (5, 1, 2))]).validate()
    assert [r.name for r in cfg.rods] == ["rod:cf1-cf2", "rod:cf3-cf4"]


def test_defaults_are_valid():
    cfg = _world().validate()
    assert cfg.rates.substeps == 2
    assert cfg.rates.physics_rate_hz >= 240


@pytest.mark.parametrize("cfg, field", [
    (_world(rates=RatesConfig(physics_rate_hz=500, control_rate_hz=240)),
     "rates.physics_rate_hz"),
    (_world(rates=RatesConfig(physics_rate_hz=200, control_rate_hz=100)),
     "rates.physics_rate_hz"),
    (_world(rates=RatesConfig(physics_rate_hz=480, control_rate_hz=960)),
     "rates.physics_rate_hz"),
    (_world(rates=RatesConfig(control_rate_hz=0.0)), "rates.control_rate_hz"),
    (_world(humans=[HumanConfig("h1", (1, 1), (2, 2), speed_mps=1.6)]), "humans[0].speed_mps"),
    (_world(humans=[HumanConfig("h1", (1, 1), (2, 2), speed_mps=0.0)]), "humans[0].speed_mps"),
    (_world(humans=[HumanConfig("h1", (1, 1), (2, 2), radius=-1)]), "humans[0].radius"),
    (_world(humans=[HumanConfig("h1", (1, 1), (2, 2), waypoints=((1, float("nan")),))]),
     "humans[0].waypoints[0][1]"),
    (_world(humans=[HumanConfig("cf1", (1, 1), (2, 2))]), "humans[0].name"),
    (_world(drones=[]), "drones"),
    (_world(drones=[DroneConfig("cf1", (0, 0, 1)), DroneConfig("cf1", (0, 0.5, 1))]),
     "drones[1].name"),
    (_world(drones=[DroneConfig("cf1", (0, 0)), DroneConfig("cf2", (0, 0.5, 1))]),
     "drones[0].start"),
    (_world(drones=[DroneConfig("cf1", (0, 0, 0.0)), DroneConfig("cf2", (0, 0.5, 1))]),
     "drones[0].start"),
    (_world(rods=[RodConfig(("cf1", "cf3"))]), "rods[0].drones"),
    (_world(rods=[RodConfig(("cf1", "cf1"))]), "rods[0].drones"),
    (_world(rods=[RodConfig(("cf1", "cf2"), mass=0.05)]), "rods[0].mass"),
    (_world(rods=[RodConfig(("cf1", "cf2"), length=0.8)]), "rods[0].length"),
    (_world(rods=RodConfig(("cf1", "cf2"))), "rods"),
    (_world(arenas=[ArenaConfig(("cf1", "cf9"))]), "arenas[0].drones"),
    (_world(arenas=[ArenaConfig(("cf1",), (0, 0, 2), (1, 1, 1))]), "arenas[0].upper[2]"),
    (_world(arenas=[ArenaConfig(("cf1",), (0, 0), (1, 1, 1))]), "arenas[0].lower"),
    (_world(monitor=MonitorConfig(goal_tolerance_m=0)), "monitor.goal_tolerance_m"),
    (_world(monitor=MonitorConfig(crash_tilt_rad=4.0)), "monitor.crash_tilt_rad"),
])
def test_bad_values_name_the_field(cfg, field):
    with pytest.raises(ConfigError) as err:
        cfg.validate()
    assert err.value.field == field
    assert str(err.value).startswith(field + ":")


@pytest.mark.parametrize("rods, field, words", [
    # a rod from a drone to a person (the person's name is known, but not a drone's)
    ([RodConfig(("cf1", "h1"))], "rods[0].drones", "'h1' is a person"),
    ([RodConfig(("cf1", "cf9"))], "rods[0].drones", "unknown drone 'cf9'"),
    # two rods sharing a drone (cf2 - cf3 start 2.06 m apart: length to match)
    ([RodConfig(("cf1", "cf2")), RodConfig(("cf2", "cf3"), length=2.0616)], "rods[1].drones",
     "'cf2' already carries rods[0]"),
    # the second rod's drones start 0.5 m apart, farther than its 0.3 m
    ([RodConfig(("cf1", "cf2")), RodConfig(("cf3", "cf4"), length=0.3)], "rods[1].length",
     "drones start 0.500 m apart"),
])
def test_bad_rods_are_named(rods, field, words):
    with pytest.raises(ConfigError) as err:
        _world(drones=list(FOUR), rods=rods).validate()
    assert err.value.field == field and words in err.value.detail
    assert "\n" not in str(err.value)


def test_config_error_is_a_field_error():
    assert issubclass(ConfigError, FieldError) and issubclass(ConfigError, ValueError)
    assert dataclasses.is_dataclass(WorldConfig)


def test_config_error_survives_pickling():
    # errors cross process boundaries (worker processes, multiprocessing)
    import pickle
    err = pickle.loads(pickle.dumps(ConfigError("rates.physics_rate_hz", "must be >= 240")))
    assert isinstance(err, ConfigError) and err.field == "rates.physics_rate_hz"
    assert str(err) == "rates.physics_rate_hz: must be >= 240"
