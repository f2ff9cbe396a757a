"""PyBullet stand-in for a Crazyflie swarm carrying a rod past walking humans.

No ROS here: the ROS layer is :mod:`potgame_sim.ros`. Main entry points:

- :class:`~potgame_sim.config.WorldConfig` (+ ``DroneConfig``, ``HumanConfig``,
  ``RodConfig``, ``ArenaConfig``, ``RatesConfig``, ``MonitorConfig``,
  ``DisturbanceConfig``) and ``ConfigError``;
- :class:`~potgame_sim.simulation.Simulation` (``step``, ``set_setpoint``,
  the high-level commands ``takeoff`` / ``land`` / ``go_to`` /
  ``notify_setpoints_stop``, ``mode``, ``phase``, ``drone_state``,
  ``measured_pose``, ``human_pose``, ``contacts``, ``monitor``);
- :class:`~potgame_sim.setpoint.Setpoint`; the firmware's commander
  :class:`~potgame_sim.commander.Commander` and its ``CommanderMode``;
- :func:`~potgame_sim.scenario_adapter.world_config_from_scenario`.
"""

from .config import (ArenaConfig, ConfigError, DisturbanceConfig, DroneConfig, HumanConfig,
                     MonitorConfig, RatesConfig, RodConfig, WorldConfig)
from .controller import CascadedController, ControllerGains
from .crazyflie import CrazyflieParams, Mixer
from .disturbances import Disturbances
from .monitor import MonitorSummary, SafetyMonitor
from .commander import Commander, CommanderMode
from .setpoint import Setpoint
from .scenario_adapter import world_config_from_scenario
from .simulation import Simulation

__all__ = [
    "ArenaConfig", "CascadedController", "Commander", "CommanderMode", "ConfigError",
    "ControllerGains", "CrazyflieParams",
    "DisturbanceConfig", "Disturbances", "DroneConfig", "HumanConfig", "Mixer", "MonitorConfig",
    "MonitorSummary", "RatesConfig", "RodConfig", "SafetyMonitor", "Setpoint",
    "Simulation", "WorldConfig", "world_config_from_scenario",
]
