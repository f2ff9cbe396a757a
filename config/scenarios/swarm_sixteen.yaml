# Swarm scale, sixteen Crazyflies (issue 10) in the lab's flight arena of
# rod_two_humans_arena.yaml (box x [-3.5, 3.5], y [-2.5, 2.5], z [0.3, 2.2] m):
#
# - four rod pairs, each carrying a 0.5 m rod (lying along y) across the
#   room: cf1-cf2 east along y = -1 m and cf3-cf4 west along y = +1 m at
#   z = 1 m; above them cf5-cf6 west along y = -1 m and cf7-cf8 east along
#   y = +1 m at z = 1.7 m, so each lane is flown both ways, one above the other;
# - eight free drones (cf9-cf16) at z = 1.35 m, between the rods' heights,
#   each flying to the point opposite it through the room's centre: the four
#   corners and four points on the long walls;
# - the four walking people of swarm_eight.yaml (starting 6 m outside the
#   doors, so that they come in 3 s after the take-off; see there).
#
# Drones are 6-DOF single integrators (state [px, py, pz, phi, theta, psi],
# at most 1.2 m/s), people unicycles at constant height r = 1 m (state
# [px, py, r, theta], at most 1.5 m/s); drones keep 0.3 m apart (3-D),
# people 0.3 m (planar).  Receding horizon 0.5 s at 0.1 s steps (T = 5).
# Weights: the library's defaults for drones (Q 1 and Qf 100 on positions),
# the paper's for people.  As a ROS world: sim_node spawns everyone at x0,
# planner_node plans every drone toward its goal (every fixed_distance pair
# is a rod).
#
# NOT SAFE with today's settings on a 2-core machine (measured through the
# nodes, docs/scaling.md): contacts in 6 of 11 flights (drone-person, once
# drone-drone).  Where
# the drones cross, all 16 fall into one interaction component, its solve
# times out at the 0.1 s period and the planner evades as rigid groups, into
# people walking through a crowded room.  A test bench, not a lab scene.
name: swarm_sixteen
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
  - {name: cf5, dynamics: integrator, dim: 6, x0: [2.6, -1.25, 1.7, 0, 0, 0], goal: [-2.6, -1.25, 1.7, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf6, dynamics: integrator, dim: 6, x0: [2.6, -0.75, 1.7, 0, 0, 0], goal: [-2.6, -0.75, 1.7, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf7, dynamics: integrator, dim: 6, x0: [-2.6, 0.75, 1.7, 0, 0, 0], goal: [2.6, 0.75, 1.7, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf8, dynamics: integrator, dim: 6, x0: [-2.6, 1.25, 1.7, 0, 0, 0], goal: [2.6, 1.25, 1.7, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf9, dynamics: integrator, dim: 6, x0: [-3, -2.2, 1.35, 0, 0, 0], goal: [3, 2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf10, dynamics: integrator, dim: 6, x0: [3, 2.2, 1.35, 0, 0, 0], goal: [-3, -2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf11, dynamics: integrator, dim: 6, x0: [-3, 2.2, 1.35, 0, 0, 0], goal: [3, -2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf12, dynamics: integrator, dim: 6, x0: [3, -2.2, 1.35, 0, 0, 0], goal: [-3, 2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf13, dynamics: integrator, dim: 6, x0: [-1, -2.2, 1.35, 0, 0, 0], goal: [1, 2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf14, dynamics: integrator, dim: 6, x0: [1, 2.2, 1.35, 0, 0, 0], goal: [-1, -2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf15, dynamics: integrator, dim: 6, x0: [1, -2.2, 1.35, 0, 0, 0], goal: [-1, 2.2, 1.35, 0, 0, 0],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf16, dynamics: integrator, dim: 6, x0: [-1, 2.2, 1.35, 0, 0, 0], goal: [1, -2.2, 1.35, 0, 0, 0],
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
  - {type: fixed_distance, agents: [cf5, cf6], distance: 0.5, dims: [0, 1, 2]}
  - {type: fixed_distance, agents: [cf7, cf8], distance: 0.5, dims: [0, 1, 2]}
  - {type: min_distance, agents: [cf1, cf2, cf3, cf4, cf5, cf6, cf7, cf8, cf9, cf10, cf11, cf12, cf13, cf14, cf15, cf16], distance: 0.3, dims: [0, 1, 2]}
  - {type: cylinder_clearance, agents: [cf1, cf2, cf3, cf4, cf5, cf6, cf7, cf8, cf9, cf10, cf11, cf12, cf13, cf14, cf15, cf16], around: [h1, h2, h3, h4], radius: 0.6324555320, height: 2.0}
  - {type: min_distance, agents: [h1, h2, h3, h4], distance: 0.3, dims: [0, 1]}
  - {type: max_speed, agents: [cf1, cf2, cf3, cf4, cf5, cf6, cf7, cf8, cf9, cf10, cf11, cf12, cf13, cf14, cf15, cf16], speed: 1.2, dims: [0, 1, 2]}
  - {type: arena, agents: [cf1, cf2, cf3, cf4, cf5, cf6, cf7, cf8, cf9, cf10, cf11, cf12, cf13, cf14, cf15, cf16], min: [-3.5, -2.5, 0.3], max: [3.5, 2.5, 2.2]}
# The solver settings of rod_two_humans_arena.yaml (altro_penalty_init: see there).
solver: {backend: ipopt, tol: 1.0e-6, max_iter: 200, altro_penalty_init: 1000.0}
