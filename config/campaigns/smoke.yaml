# Smoke campaign (CI): a few short episodes of easy families, fixed latency,
# so that reruns and any worker count give identical episodes.jsonl.
description: CI smoke campaign (short, fixed latency)
base_scenario: ../scenarios/rod_two_humans.yaml
episodes: 3
seed: 0
time_limit_s: 4.0
latency: fixed:0.02
nominal_drone_speed_mps: 0.8
min_start_distance_m: 3.0
gallery: 2
planner: {max_iter: 60}
drones: {start_xy_m: 0.1, start_z_m: 0.05, goal_xy_m: 0.1, goal_z_m: 0.05}
disturbance: {probability: 0.5, gust_std_n: [0.0, 0.02], gust_tau_s: 0.5,
              pose_noise_std_m: [0.0, 0.003], yaw_noise_std_rad: [0.0, 0.005]}
families:
  crossing: {weight: 1, speed_mps: [0.5, 1.0], angle_deg: [60, 120]}
  stop_and_go: {weight: 1, speed_mps: [0.5, 1.0], pauses: [1, 2], pause_s: [0.5, 1.0]}
