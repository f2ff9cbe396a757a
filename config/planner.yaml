# Parameters of planner_node (potgame_planner.ros.planner_node), loaded with
#   ros2 run potgame planner_node --ros-args --params-file config/planner.yaml \
#       -p use_sim_time:=true
# The values below are the code defaults (potgame_planner.receding.PlannerConfig,
# the one source of truth; its docstring explains every field).  Bad values
# stop the node with an error naming the parameter.  List parameters whose
# default is empty ("take it from the scenario") are left commented out: an
# empty list in a ROS params file is read as "not set".
planner_node:
  ros__parameters:
    # Scenario YAML (the game: drones, humans, rod, keep-out cylinders,
    # horizon T = 5 x 0.1 s).  Empty = share/potgame/config/scenarios/
    # rod_two_humans.yaml (or config/scenarios/ in a source checkout).
    scenario: ""
    # drones: [cf1, cf2]          # default: every 6-D integrator agent
    # humans: [h1, h2]            # default: every human agent
    # rod: [cf1, cf2]             # default: the scenario's fixed_distance pair
    # goals: [2.0, -0.25, 1.0, 0.0, 2.0, 0.25, 1.0, 0.0]   # x y z yaw per drone
    period_s: 0.1                 # one solve per period (s)
    setpoint_rate_hz: 20.0        # setpoint streaming rate (Hz, >= 10)
    command: full_state           # full_state (cmd_full_state) | position (cmd_position)
    # Message types of the setpoint stream: "standard" (trajectory_msgs/
    # MultiDOFJointTrajectory, geometry_msgs/PoseStamped; this project's
    # simulator) or "crazyswarm2" (crazyflie_interfaces/FullState, Position
    # with yaw in degrees; real Crazyflies via the Crazyswarm2 server, needs
    # a sourced Crazyswarm2 workspace).  Same topic names either way.
    command_interface: standard
    pose_timeout_s: 0.3           # older poses are stale -> fallback (s)
    keepout_margin_m: 0.25        # added to the keep-out radius in the planner (m)
    backend: altro                # ipopt | fatrop | altro; empty = the scenario's
    fallback_backend: ipopt       # second attempt when backend fails (empty = none)
    tol: 1.0e-4                   # KKT tolerance of each solve (0 = the scenario's)
    max_iter: 0                   # 0 = the scenario's
    max_solve_time_s: 0.1         # wall-time cap of a cycle's solve, half per attempt with a fallback (s, 0 = none)
    warm_start: true              # previous plan, shifted by the elapsed steps
    solver_process: true          # solve in a worker process (CasADi re-acquires the GIL)
    # Certify every adopted plan in flight: its best-response Nash gap, computed
    # in the solver process between solves (never delaying a cycle); reported
    # in /planner/status as "certificate" and the plans_* counters.
    certify: true
    certify_tol: 0.001
    certify_fresh_start: false    # best responses also from a fresh start (slower)
    # Human model: "bounded" = players whose predicted speed stays in
    # [estimate, estimate + human_speed_tol_mps] and turn rate within
    # human_turn_rate_max (they keep walking, as people do); "game" = the
    # paper's yielding humans with the scenario's bounds; "exogenous" =
    # constant-velocity obstacles (inputs pinned to the estimate).
    human_model: bounded
    # Planning horizon in steps of the scenario's dt (0 = the scenario's).
    horizon_steps: 0
    # No solved plan and people present: fly the rigid evasion that keeps
    # the most clearance from everyone's constant-velocity prediction over
    # evasion_window_s (inside the arena) instead of the tail or a hover.
    evasive_fallback: true
    evasion_window_s: 3.0
    # With evasive_fallback: a solved plan is flown only if, 0.3 s along it,
    # some evasion still keeps the drones out of every keep-out; otherwise
    # the planner evades now, while it can (0 = off).
    escape_check_s: 0.3
    # Evasion and escape check: a walking person may also stop where they are.
    evade_stopping_people: true
    # Escape check: a walking person may also turn by up to escape_turn_deg
    # either way, or walk at up to escape_speed_mps; each such hypothesis
    # (one person at a time) needs an escape of its own (0 = not checked).
    escape_turn_deg: 135.0
    escape_speed_mps: 1.5
    # ... and a standing person may start walking at escape_speed_mps within
    # escape_standing_turn_deg of the way they face or last walked (off: it
    # can trap the drones in evasion near a standing person, docs/safety.md).
    escape_standing_people: false
    escape_standing_turn_deg: 45.0
    # Evasion: nothing clear of the full margin -> try half of it, then the
    # drones' body radius (drone_radius_m, m) before the latest-entry rule.
    evasion_graded_margin: true
    drone_radius_m: 0.06
    # Evasion: fly the best safe candidate that passes the escape check itself.
    evasion_checked: true
    # Checked evasion, trapped (no candidate passes the escape check): fly the one
    # with the most clearance under every hypothesis (false: the closest to the goals).
    evasion_trapped_robust: true
    # Evasion: each rigid group (drones joined by rods, or a drone alone) takes its
    # own velocity, kept apart from the others (false: one velocity for every drone).
    evasion_per_group: true
    evasive_guess: false          # retry a failed solve from the evasive plan
    human_speed_tol_mps: 0.1
    human_turn_rate_max: 0.0
    # Swept keep-out: the drones stay out of where a person walks within the
    # next human_lookahead_s (0 = the paper's constraints only).
    human_lookahead_s: 0.0
    human_lookahead_points: 8
    human_lookahead_min_speed_mps: 1.0
    # human_Q: [0.1, 0.1, 0.0, 0.0]   # cost overrides; default: the scenario's
    # human_R: [1.0, 1.0]
    # human_Qf: [1.0, 1.0, 0.0, 0.0]
    human_filter_tau_s: 0.05      # velocity low-pass time constant (s; 0.15 before issue 9's fourth round)
    human_min_speed_mps: 0.15     # slower = standing: heading held
    max_setpoint_speed_mps: 1.2
    max_setpoint_accel_mps2: 3.0
    solve_delay_s: 0.0            # TEST HOOK: sleep in every solve (s); keep 0
    # Lifecycle (planner_node).  Drones measured below takeoff_below_m are on
    # the floor: each takes off (/<cf>/takeoff) to its scenario start height,
    # then planning begins (0 = never take off).
    takeoff_below_m: 0.1
    takeoff_duration_s: 2.5
    takeoff_tolerance_m: 0.1      # take-off done: every drone this close to its start (m)
    arrival_tolerance_m: 0.1      # arrival: every drone this close to its goal (m) ...
    arrival_dwell_s: 0.5          # ... for this long (s)
    on_arrival: hold              # hold (keep planning, stream the goal) | land
    # SIGINT/SIGTERM/internal error: stop streaming, notify_setpoints_stop (the
    # high-level commander holds each drone), then hold | land.
    on_shutdown: hold
    land_duration_s: 3.0          # descent time of a land (s)
    # human_pose_topics: ["h1=/mocap/h1/pose"]   # per person; default /<person>/pose
    certify_delay_s: 0.0          # TEST HOOK: sleep before each best response (s); keep 0
    # Solve the reachable-interaction components of each cycle (agents that
    # can come within a constraint's distance during the horizon, at their
    # speed bounds) as separate OCPs: exact (docs/scaling.md), and pairs
    # that cannot interact get no constraint rows.  A component whose solve
    # fails falls back alone (evades rigidly or holds).  false = one joint OCP.
    decompose: false
    # With decompose: components of more agents than this skip backend and are
    # solved by fallback_backend alone, with the whole max_solve_time_s
    # (0 = no limit; for altro in swarms, config/planner_swarm.yaml).
    decompose_primary_max_agents: 0
    # With decompose: build every group shape's OCPs (both backends) before the
    # first plan, not in the first cycle that meets the shape (that cycle is
    # late); costs start-up time (config/planner_swarm_altro.yaml turns it on).
    decompose_build_shapes: false
