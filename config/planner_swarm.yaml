# Planner settings for swarms (issue 10), layered over config/planner.yaml:
#   ros2 run potgame planner_node --ros-args --params-file config/planner.yaml \
#       --params-file config/planner_swarm.yaml -p scenario:=config/scenarios/swarm_eight.yaml
#   python -m potgame_planner.ros.demo --scenario config/scenarios/swarm_eight.yaml \
#       --planner-params config/planner_swarm.yaml
#   make demo SCENARIO=config/scenarios/swarm_eight.yaml PLANNER_PARAMS=config/planner_swarm.yaml
# Only the fields below differ from planner.yaml (a later params file
# overrides an earlier one, field by field); planner.yaml's defaults stay
# as they are.  docs/scaling.md ("Swarms in real time") has the measurements.
planner_node:
  ros__parameters:
    # Solve each cycle's reachable-interaction components as separate OCPs
    # (exact, docs/scaling.md): a swarm's joint OCP is too large for the period.
    decompose: true
    # People as constant-velocity predictions (inputs pinned to the
    # estimate): their trajectories are data, so a person near two drone
    # groups does not merge them into one OCP; each group plans against its
    # own copy of the prediction.  With "bounded" people are players and
    # merge every group they can reach.
    human_model: exogenous
    # A 0.3 s horizon (3 x 0.1 s) instead of the scenario's 0.5 s: two drones
    # share a component when they can come within 0.3 m during the horizon,
    # i.e. closer than 0.3 + 2 T dt 1.2 m: 1.02 m at T = 3 against 1.5 m at
    # T = 5.  At T = 5 the eight drones of swarm_eight meet in one component
    # where the free drones cross the rods in the middle, and swarm_sixteen's
    # sixteen drones are one component most of the time (its IPOPT solve
    # then takes longer than the period); at T = 3 the components stay small.
    # The people are kept out of by the evasive layer's 3 s window
    # (evasion_window_s, escape_check_s), which does not depend on T.
    horizon_steps: 3
    # IPOPT only: a swarm's many component shapes would each compile altro
    # code in the background for minutes, on the core the simulator and the
    # solver need; IPOPT solves a component of 1-4 drones at T = 3 in a few ms.
    backend: ipopt
    fallback_backend: ""
