"""PyBullet stand-in for a Crazyflie swarm carrying a rod past walking humans.

No ROS here: the ROS layer is :mod:`potgame_sim.ros`. Main entry points:

- :class:`~potgame_sim.config.WorldConfig` (+ ``DroneConfig``, ``HumanConfig``,
  ``RodConfig``, ``RatesConfig``, ``MonitorConfig``, ``DisturbanceConfig``) and
  ``ConfigError``;
- :class:`~potgame_sim.simulation.Simulation` (``step``, ``set_setpoint``,
  ``drone_state``, ``measured_pose``, ``human_pose``, ``monitor``);
- :class:`~potgame_sim.setpoint.Setpoint`;
- :func:`~potgame_sim.scenario_adapter.world_config_from_scenario`.
"""

from .config import (ConfigError, DisturbanceConfig, DroneConfig, HumanConfig, MonitorConfig,
                     RatesConfig, RodConfig, WorldConfig)
from .controller import CascadedController, ControllerGains
from .crazyflie import CrazyflieParams, Mixer
from .disturbances import Disturbances
from .monitor import MonitorSummary, SafetyMonitor
from .setpoint import ControlMode, Setpoint, SetpointWatchdog
from .scenario_adapter import world_config_from_scenario
from .simulation import Simulation

__all__ = [
    "CascadedController", "ConfigError", "ControlMode", "ControllerGains", "CrazyflieParams",
    "DisturbanceConfig", "Disturbances", "DroneConfig", "HumanConfig", "Mixer", "MonitorConfig",
    "MonitorSummary", "RatesConfig", "RodConfig", "SafetyMonitor", "Setpoint",
    "SetpointWatchdog", "Simulation", "WorldConfig", "world_config_from_scenario",
]
