# The swarm settings with altro per component (issue 10), layered over
# config/planner.yaml and config/planner_swarm.yaml:
#   potgame prebuild config/scenarios/swarm_eight.yaml --planner-params config/planner.yaml \
#       --planner-params config/planner_swarm.yaml --planner-params config/planner_swarm_altro.yaml
#   python -m potgame_planner.ros.demo --scenario config/scenarios/swarm_eight.yaml \
#       --planner-params config/planner_swarm.yaml --planner-params config/planner_swarm_altro.yaml
#   ros2 run potgame planner_node --ros-args --params-file config/planner.yaml \
#       --params-file config/planner_swarm.yaml --params-file config/planner_swarm_altro.yaml
# Build the libraries first (`potgame prebuild`, 135 s for swarm_eight's 14
# component shapes with the backward pass in C loops); without them the
# first flights plan with IPOPT while the shapes compile in the background,
# on the core the flight needs.
# Measured 2026-12-25 through the nodes (scripts/swarm_measure.sh, swarm_eight,
# one flight after the other, prebuilt libraries): 13 flights, all arrived, no
# contact, solve p95 28-64 ms, 1-10 of ~110 cycles late (0.9-8.8 %); IPOPT
# alone (planner_swarm.yaml) the same hour: p95 97-121 ms, 17-18 % late.
# Before the loops pass, 2 of 8 altro flights had contacts (altro failed on
# the 8-drone component and IPOPT had half the cycle left): docs/scaling.md.
planner_node:
  ros__parameters:
    backend: altro
    fallback_backend: ipopt
    # components of more drones than this go to IPOPT alone with the whole cap
    decompose_primary_max_agents: 8
    # every group shape's OCPs (altro's and IPOPT's) before the first plan:
    # a shape met for the first time in flight made its cycle 0.1-0.5 s late
    decompose_build_shapes: true
