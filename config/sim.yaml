# Parameters of sim_node (potgame_sim.ros.sim_node), loaded with
#   ros2 run potgame sim_node --ros-args --params-file config/sim.yaml
# The values below are the code defaults (potgame_sim.node_config.SimNodeConfig,
# checked by test/potgame_sim/test_sim_node_params.py); edit a copy to override.
# All are read-only after start.  Per human of the scenario there is also
# humans.<name>.speed_mps (default: human_speed_mps).
sim_node:
  ros__parameters:
    # Scenario YAML (drones, humans, rod, keep-out cylinders: the planner's
    # world).  Empty = share/potgame/config/scenarios/rod_two_humans.yaml
    # (or config/scenarios/ in a source checkout).
    scenario: ""
    gui: false
    # Sim seconds per wall second; 0 = as fast as possible.  The planner
    # replans every 0.1 s of sim time and needs ~10-50 ms of wall time per
    # solve: above ~1-2 it falls behind and the drones' watchdogs hold them.
    real_time_factor: 1.0
    physics_rate_hz: 480.0      # >= 240, an integer multiple of control_rate_hz
    control_rate_hz: 240.0      # onboard controller
    # /clock rate (sim time; also with every pose message); 0 = every control step.
    # Each /clock wakes every node with use_sim_time (and the demo recorder).
    clock_rate_hz: 100.0
    pose_rate_hz: 100.0         # /<name>/pose rate (sim time)
    monitor_rate_hz: 5.0        # /sim/monitor rate (sim time)
    timeout_s: 60.0             # sim-time limit; exit 1 when reached without arrival
    goal_tolerance_m: 0.1       # arrival: every drone within this of its goal ...
    arrival_dwell_s: 0.5        # ... for this long (sim time) -> exit 0
    exit_on_arrival: true
    # Instead: end (exit 0) when every drone has arrived and then landed.
    exit_when_landed: false
    # Hold sim time at 0 (poses and /clock published, no physics, humans standing)
    # until every drone's /<cf>/cmd_full_state or /<cf>/cmd_position has a
    # publisher (DDS discovery can take seconds); give up with exit 1 after
    # connect_timeout_s of wall time.
    start_when_connected: true
    # ... and until every pose topic and /clock has this many matched
    # subscriptions (0 = do not wait; the demo runner sets 2: planner + recorder).
    start_subscribers: 0
    # ... and until every drone's high-level services have this many clients
    # (0 = do not wait; the demo runner sets 2: planner + guardian).
    start_service_clients: 0
    connect_timeout_s: 30.0
    human_speed_mps: 1.0        # all humans (<= 1.5); per human: humans.<name>.speed_mps
    human_start_delay_s: 0.0    # humans wait this long before walking
    # YAML/JSON file: person name -> [[t, x, y], ...] (s, m, m) knots of a timed
    # walk (pauses allowed), followed instead of start -> goal; empty = none.
    human_paths_file: ""
    rod_mass_kg: 0.01
    # The Crazyflie firmware's commander watchdog, s of sim time after the last
    # streamed setpoint: level attitude, altitude kept (x/y drift) ...
    watchdog_stabilize_s: 0.5
    watchdog_shutdown_s: 2.0    # ... then motors off: the drone falls
    # Spawn on the floor, motors off, until takeoff (or a streamed setpoint).
    start_on_ground: false
    # Types of the per-drone and /all high-level services (takeoff, land, go_to,
    # notify_setpoints_stop): standard (stand-ins) | crazyswarm2 (crazyflie_interfaces).
    command_interface: standard
    summary_path: ""            # JSON run summary written at exit (empty = none)
    # Seeded disturbances for robustness tests (potgame_sim.disturbances); all
    # off here, and off they draw no random numbers (runs stay deterministic).
    disturbance:
      wind_force_n: [0.0, 0.0, 0.0]   # steady wind on every drone, N, world frame (floats)
      gust_std_n: 0.0           # gust force std per axis and drone, N (0 = off), e.g. 0.02
      gust_tau_s: 0.5           # gust correlation time, s (Ornstein-Uhlenbeck)
      pose_noise_std_m: 0.0     # noise on the published /<cf>/pose position, m per axis
      yaw_noise_std_rad: 0.0    # noise on the published yaw, rad
      seed: 0                   # same seed, same gusts and noise
