# Swarm scale, eight Crazyflies (issue 10) in the lab's flight arena of
# rod_two_humans_arena.yaml (box x [-3.5, 3.5], y [-2.5, 2.5], z [0.3, 2.2] m):
#
# - two rod pairs (cf1-cf2, cf3-cf4), each carrying a 0.5 m rod across the
#   room in opposite directions along the lanes y = -1 m and y = +1 m at
#   z = 1 m (the rod lies along y, as in the paper's experiment);
# - four free drones (cf5-cf8) swapping opposite corners at z = 1.35 m, so
#   their diagonals cross each other and both rod lanes;
# - four people walking across the room along y (x = -2.1, -0.7, 0.7, 2.1 m),
#   alternately north and south from y = -9.1 / +9.1 m (6 m outside the
#   doors at y = -3.1 / +3.1 m) to the opposite door, each a keep-out
#   cylinder of radius sqrt(0.4) m and height 2 m for every drone.  At the
#   sim's 1 m/s they come in 6 s after the start, about 3 s after the drones
#   have taken off and started their crossing, and cross the room while the
#   drones do.  (From the doors a person reached a rod pair's start 1 s into
#   its 2.5 s take-off, which the planner does not steer; from 3 m outside,
#   the moment the drones began to plan, with cf5 cornered by the arena
#   walls, h1 and the rod pair cf1-cf2.)
#
# Drones are 6-DOF single integrators (state [px, py, pz, phi, theta, psi],
# at most 1.2 m/s), people unicycles at constant height r = 1 m (state
# [px, py, r, theta], at most 1.5 m/s); drones keep 0.3 m apart (3-D),
# people 0.3 m (planar).  Receding horizon 0.5 s at 0.1 s steps (T = 5).
# Weights: the library's defaults for drones (Q 1 and Qf 100 on positions),
# the paper's for people.  As a ROS world: sim_node spawns everyone at x0,
# planner_node plans every drone toward its goal (every fixed_distance pair
# is a rod).
name: swarm_eight
dt: 0.1
horizon: 5
agents:
  - {name: cf1, dynamics: integrator, dim: 6, x0: [-2.6, -1.25, 1, 0, 0, 0], goal: [2.6, -1.25, 1, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf2, dynamics: integrator, dim: 6, x0: [-2.6, -0.75, 1, 0, 0, 0], goal: [2.6, -0.75, 1, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf3, dynamics: integrator, dim: 6, x0: [2.6, 0.75, 1, 0, 0, 0], goal: [-2.6, 0.75, 1, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf4, dynamics: integrator, dim: 6, x0: [2.6, 1.25, 1, 0, 0, 0], goal: [-2.6, 1.25, 1, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf5, dynamics: integrator, dim: 6, x0: [-3, -2.2, 1.35, 0, 0, 0], goal: [3, 2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf6, dynamics: integrator, dim: 6, x0: [3, 2.2, 1.35, 0, 0, 0], goal: [-3, -2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf7, dynamics: integrator, dim: 6, x0: [-3, 2.2, 1.35, 0, 0, 0], goal: [3, -2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf8, dynamics: integrator, dim: 6, x0: [3, -2.2, 1.35, 0, 0, 0], goal: [-3, 2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: h1, dynamics: human, height: 1.0, x0: [-2.1, -9.1, 1.0, 1.5707963268], goal: [-2.1, 3.1, 1.0, 1.5707963268],
     Q: [0.1, 0.1, 0, 0], R: [1, 1], Qf: [1, 1, 0, 0], u_min: [0.0, -2.0], u_max: [1.5, 2.0]}
  - {name: h2, dynamics: human, height: 1.0, x0: [-0.7, 9.1, 1.0, -1.5707963268], goal: [-0.7, -3.1, 1.0, -1.5707963268],
     Q: [0.1, 0.1, 0, 0], R: [1, 1], Qf: [1, 1, 0, 0], u_min: [0.0, -2.0], u_max: [1.5, 2.0]}
  - {name: h3, dynamics: human, height: 1.0, x0: [0.7, -9.1, 1.0, 1.5707963268], goal: [0.7, 3.1, 1.0, 1.5707963268],
     Q: [0.1, 0.1, 0, 0], R: [1, 1], Qf: [1, 1, 0, 0], u_min: [0.0, -2.0], u_max: [1.5, 2.0]}
  - {name: h4, dynamics: human, height: 1.0, x0: [2.1, 9.1, 1.0, -1.5707963268], goal: [2.1, -3.1, 1.0, -1.5707963268],
     Q: [0.1, 0.1, 0, 0], R: [1, 1], Qf: [1, 1, 0, 0], u_min: [0.0, -2.0], u_max: [1.5, 2.0]}
constraints:
  - {type: fixed_distance, agents: [cf1, cf2], distance: 0.5, dims: [0, 1, 2]}
  - {type: fixed_distance, agents: [cf3, cf4], distance: 0.5, dims: [0, 1, 2]}
  - {type: min_distance, agents: [cf1, cf2, cf3, cf4, cf5, cf6, cf7, cf8], distance: 0.3, dims: [0, 1, 2]}
  - {type: cylinder_clearance, agents: [cf1, cf2, cf3, cf4, cf5, cf6, cf7, cf8], around: [h1, h2, h3, h4], radius: 0.6324555320, height: 2.0}
  - {type: min_distance, agents: [h1, h2, h3, h4], distance: 0.3, dims: [0, 1]}
  - {type: max_speed, agents: [cf1, cf2, cf3, cf4, cf5, cf6, cf7, cf8], speed: 1.2, dims: [0, 1, 2]}
  - {type: arena, agents: [cf1, cf2, cf3, cf4, cf5, cf6, cf7, cf8], min: [-3.5, -2.5, 0.3], max: [3.5, 2.5, 2.2]}
# The solver settings of rod_two_humans_arena.yaml (altro_penalty_init: see there).
solver: {backend: ipopt, tol: 1.0e-6, max_iter: 200, altro_penalty_init: 1000.0}
