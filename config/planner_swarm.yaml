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
    # The scenario's horizon (T = 5 x 0.1 s) is kept: a drone at 1.2 m/s needs
    # 0.4 s to stop at the setpoint filter's 3 m/s^2, so a 0.3 s horizon (T = 3,
    # smaller components) plans approaches it cannot take back.  Measured in
    # lockstep (scripts/swarm_lockstep.py, swarm_eight, fixed latency 0.04 s):
    # closest two drones 0.16 m at T = 3 against 0.28 m at T = 5 (0.3 m asked).
    # At T = 5 the eight drones of swarm_eight meet in one component where the
    # free drones cross the rods in the middle (docs/scaling.md).
    # IPOPT only: nothing to compile before a first flight.  altro per
    # component is config/planner_swarm_altro.yaml (read after this file;
    # its libraries compiled first with `potgame prebuild`): 2-3x faster
    # through the nodes (docs/scaling.md, "altro with the backward pass in C
    # loops").
    backend: ipopt
    fallback_backend: ""
