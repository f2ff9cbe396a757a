# guardian_node parameters: every field of potgame_guardian.GuardianConfig with
# its default (the dataclass is the source of truth; a test keeps this file in
# sync).  The guardian hands every drone to its high-level commander
# (notify_setpoints_stop, then hold or land) when the planner goes silent.
guardian_node:
  ros__parameters:
    scenario: ""                 # empty = share/potgame/config/scenarios/rod_two_humans.yaml
    drones: []                   # empty = every drone of the scenario
    command_interface: standard  # standard | crazyswarm2
    silence_timeout_s: 0.3       # s without setpoints for a drone -> hand it over (< 0.5 s)
    heartbeat_timeout_s: 1.0     # s without /planner/status -> hand all over; 0 = off
    action: hold                 # hold | land after notify_setpoints_stop
    land_duration_s: 3.0         # land: descent time (s)
    land_height_m: 0.0           # land: final height (m)
    check_rate_hz: 50.0          # checks per second (steady wall clock)
