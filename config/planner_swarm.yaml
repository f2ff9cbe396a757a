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
