"""What the planner, the simulator and their nodes share.

- :mod:`potgame_shared.fields`: the one field-checking helper every
  configuration (solver settings, scenario files, planner and simulator
  configs) validates with; errors name the field.
- :mod:`potgame_shared.ros`: the ROS helpers both nodes need (parameter
  checks, the package's installed files, message stamps).  Only that
  subpackage imports ROS.

Neither node's package imports the other's; both import this one.
"""
