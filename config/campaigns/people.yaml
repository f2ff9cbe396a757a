# The default safety campaign (issue 9): the rod pair of the shipped scenario
# among scripted people who do not react to the drones.  Ranges are [low, high]
# (uniform); every family and parameter is documented in
# src/potgame_campaign/families.py, every top-level field in
# src/potgame_campaign/preset.py.
description: rod pair among people who do not yield (issue 9)
base_scenario: ../scenarios/rod_two_humans_arena.yaml   # the rod pair in a lab arena box
episodes: 1000
seed: 2031                   # never run before the reported run (tuning: seeds 0, 1, 3, 5, 9 and 2029's collisions; held out: 4, 31-41; seeds 2026-2030 held earlier 1000-episode runs)
time_limit_s: 20.0           # sim seconds; not arrived by then = timeout
latency: measured            # the solve's wall time (fixed:SECONDS for identical reruns)
nominal_drone_speed_mps: 0.8 # people are timed to meet the drones flying at this speed
min_start_distance_m: 3.0    # every person starts at least this far from every drone
gallery: 8                   # worst episodes drawn in OUT/gallery/
planner: {}                  # planner_node's defaults (PlannerConfig fields override them)
drones: {start_xy_m: 0.2, start_z_m: 0.1, goal_xy_m: 0.2, goal_z_m: 0.1}
disturbance: {probability: 0.2, gust_std_n: [0.0, 0.02], gust_tau_s: 0.5,
              pose_noise_std_m: [0.0, 0.005], yaw_noise_std_rad: [0.0, 0.01]}
families:
  crossing:
    weight: 1
    crossing_fraction: [0.25, 0.75]
    angle_deg: [45, 135]
    approach_m: [3.0, 5.0]
    meet_offset_s: [-1.5, 1.5]
    speed_mps: [0.3, 1.5]
  head_on:
    weight: 1
    distance_m: [3.5, 6.0]
    lateral_m: [-0.5, 0.5]
    heading_deg: [-10, 10]
    start_delay_s: [0.0, 2.0]
    speed_mps: [0.3, 1.5]
  overtaking:
    weight: 1
    behind_m: [3.0, 3.5]
    lateral_m: [-0.4, 0.4]
    heading_deg: [-5, 5]
    start_delay_s: [0.0, 1.0]
    speed_mps: [1.2, 1.5]
  standing:
    weight: 1
    stop_fraction: [0.3, 0.7]
    stop_lateral_m: [-0.3, 0.3]
    approach_deg: [0, 360]
    approach_m: [3.0, 5.0]
    meet_offset_s: [-1.0, 1.0]
    speed_mps: [0.3, 1.5]
  stop_and_go:
    weight: 1
    crossing_fraction: [0.25, 0.75]
    angle_deg: [45, 135]
    approach_m: [3.0, 5.0]
    meet_offset_s: [-1.5, 1.5]
    speed_mps: [0.3, 1.5]
    pauses: [1, 3]
    pause_s: [0.5, 2.5]
  sudden_turn:
    weight: 1
    crossing_fraction: [0.25, 0.75]
    angle_deg: [45, 135]
    approach_m: [3.0, 5.0]
    meet_offset_s: [-1.5, 1.5]
    speed_mps: [0.3, 1.5]
    turn_before_m: [0.0, 2.0]
    turn_deg: [45, 135]
    after_m: [4.0, 6.0]
  group:
    weight: 1
    crossing_fraction: [0.25, 0.75]
    angle_deg: [45, 135]
    approach_m: [3.0, 5.0]
    meet_offset_s: [-1.5, 1.5]
    speed_mps: [0.3, 1.5]
    size: [2, 3]
    spacing_m: [0.7, 1.0]
  mixed:
    weight: 1
    count: [0, 4]
    members: [crossing, head_on, overtaking, standing, stop_and_go, sudden_turn]
