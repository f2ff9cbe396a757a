"""Config validation names the offending field."""

import dataclasses

import pytest

from potgame_shared.fields import FieldError

from potgame_sim import (ConfigError, DroneConfig, HumanConfig, MonitorConfig, RatesConfig,
                         RodConfig, WorldConfig)


def _world(**kw):
    base = dict(drones=[DroneConfig("cf1", (0, 0, 1)), DroneConfig("cf2", (0, 0.5, 1))],
                humans=[HumanConfig("h1", (1, 1), (2, 2))], rod=RodConfig(("cf1", "cf2")))
    base.update(kw)
    return WorldConfig(**base)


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
    (_world(rod=RodConfig(("cf1", "cf3"))), "rod.drones"),
    (_world(rod=RodConfig(("cf1", "cf1"))), "rod.drones"),
    (_world(rod=RodConfig(("cf1", "cf2"), mass=0.05)), "rod.mass"),
    (_world(rod=RodConfig(("cf1", "cf2"), length=0.8)), "rod.length"),
    (_world(monitor=MonitorConfig(goal_tolerance_m=0)), "monitor.goal_tolerance_m"),
    (_world(monitor=MonitorConfig(crash_tilt_rad=4.0)), "monitor.crash_tilt_rad"),
])
def test_bad_values_name_the_field(cfg, field):
    with pytest.raises(ConfigError) as err:
        cfg.validate()
    assert err.value.field == field
    assert str(err.value).startswith(field + ":")


def test_config_error_is_a_field_error():
    assert issubclass(ConfigError, FieldError) and issubclass(ConfigError, ValueError)
    assert dataclasses.is_dataclass(WorldConfig)


def test_config_error_survives_pickling():
    # errors cross process boundaries (worker processes, multiprocessing)
    import pickle
    err = pickle.loads(pickle.dumps(ConfigError("rates.physics_rate_hz", "must be >= 240")))
    assert isinstance(err, ConfigError) and err.field == "rates.physics_rate_hz"
    assert str(err) == "rates.physics_rate_hz: must be >= 240"
