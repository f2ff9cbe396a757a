"""Closed-loop demo: ``sim_node`` (PyBullet Crazyflies + rod + walking humans),
``planner_node`` (receding-horizon potential-game planner) and ``guardian_node``
(hands every drone to its high-level commander if the planner goes silent) on
one ROS graph.

    ros2 launch potgame demo.launch.py                 # headless, real time
    ros2 launch potgame demo.launch.py gui:=true       # PyBullet window

The nodes read their parameter files from the package's share directory
(``share/potgame/config/sim.yaml``, ``planner.yaml``, ``guardian.yaml``) and the
same scenario; the planner runs on the simulator's clock (``use_sim_time``),
the guardian on the steady wall clock (a dead simulator clock must not stop
it).  The planner and the guardian start first (the guardian watches each
drone's setpoint stream from its first message on); the simulator starts
``sim_start_delay`` seconds
later (usually enough for the planner to build its OCP; the very first start
on a machine also compiles the altro backend, ~12 s) and then holds its
clock at 0 until every drone's setpoint topic has a publisher
(``start_when_connected`` in sim.yaml) and every drone's high-level
services have their two clients, the planner's and the guardian's
(``start_service_clients``), so neither the build nor DDS discovery time is
simulated.  ``human_start_delay``
lets the humans stand still for that many seconds of sim time (default 0:
they walk from t = 0, as the scenario says).  When the simulator exits (the drones arrived, a crash, or its
timeout) the whole launch shuts down.

For headless runs with a summary (``summary.json``, ``paths.png``, the
recording ``demo.mcap`` and ``demo.gif``) use ``python -m
potgame_planner.ros.demo`` (``make demo``) instead; it starts the same three
executables.  To record a launch yourself: ``ros2 bag record -a -s mcap``.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, LogInfo, RegisterEventHandler,
                            TimerAction)
from launch.event_handlers import OnProcessExit, OnProcessStart
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = 'potgame'


def generate_launch_description():
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    default_scenario = os.path.join(config, 'scenarios', 'rod_two_humans.yaml')

    args = [
        DeclareLaunchArgument('scenario', default_value=default_scenario,
                              description='scenario YAML shared by both nodes'),
        DeclareLaunchArgument('gui', default_value='false',
                              description='open the PyBullet GUI'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='sim seconds per wall second (the planner needs 1)'),
        DeclareLaunchArgument('human_start_delay', default_value='0.0',
                              description='sim seconds the humans stand before walking'),
        DeclareLaunchArgument('sim_start_delay', default_value='3.0',
                              description='wall seconds between starting the planner and '
                                          'the simulator'),
    ]
    scenario = ParameterValue(LaunchConfiguration('scenario'), value_type=str)

    planner = Node(
        package=PACKAGE, executable='planner_node', name='planner_node', output='screen',
        parameters=[os.path.join(config, 'planner.yaml'),
                    {'use_sim_time': True, 'scenario': scenario}])
    sim = Node(
        package=PACKAGE, executable='sim_node', name='sim_node', output='screen',
        parameters=[os.path.join(config, 'sim.yaml'),
                    {'scenario': scenario,
                     'gui': ParameterValue(LaunchConfiguration('gui'), value_type=bool),
                     'real_time_factor': ParameterValue(LaunchConfiguration('real_time_factor'),
                                                        value_type=float),
                     'human_start_delay_s': ParameterValue(
                         LaunchConfiguration('human_start_delay'), value_type=float),
                     # the planner's and the guardian's high-level clients matched
                     # before the clock starts (sim_node's start_service_clients)
                     'start_service_clients': 2}])

    guardian = Node(
        package=PACKAGE, executable='guardian_node', name='guardian_node', output='screen',
        parameters=[os.path.join(config, 'guardian.yaml'), {'scenario': scenario}])

    start_sim_after_planner = RegisterEventHandler(OnProcessStart(
        target_action=planner,
        on_start=[TimerAction(period=LaunchConfiguration('sim_start_delay'), actions=[sim])]))
    shutdown_when_sim_exits = RegisterEventHandler(OnProcessExit(
        target_action=sim,
        on_exit=[LogInfo(msg='sim_node exited (arrival, crash or timeout); shutting down'),
                 EmitEvent(event=Shutdown(reason='sim_node exited'))]))

    return LaunchDescription(args + [planner, guardian, start_sim_after_planner,
                                     shutdown_when_sim_exits])
