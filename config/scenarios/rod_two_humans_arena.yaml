# rod_two_humans.yaml inside a lab's flight arena (issue 9): the drones must
# stay in the box x [-3.5, 3.5], y [-2.5, 2.5], z [0.3, 2.2] m (walls, floor,
# ceiling), planned as a hard constraint and watched by the campaign.  The
# base scenario of config/campaigns/people.yaml (and its old-defaults and
# paper-model rows).
#
# The paper's hardware experiment: two Crazyflies (6-DOF single integrators,
# state [px, py, pz, phi, theta, psi]) carry a 0.5 m rod from x = -2 m to
# x = +2 m while two humans (unicycles at constant height r = 1 m, state
# [px, py, r, theta]) walk across their path.  Each human is a keep-out
# cylinder of radius sqrt(0.4) m and height 2 m; drones fly at most 1.2 m/s,
# humans walk at most 1.5 m/s; the humans keep 0.3 m apart.  Receding
# horizon 0.5 s at 0.1 s steps (T = 5).
#
# This file is also the world of the ROS demo: sim_node spawns the drones and
# humans at x0 and walks the humans to their goals; planner_node plans toward
# the goals given here.
name: rod_two_humans_arena
dt: 0.1
horizon: 5
agents:
  - {name: cf1, dynamics: integrator, dim: 6,
     x0: [-2.0, -0.25, 1.0, 0.0, 0.0, 0.0], goal: [2.0, -0.25, 1.0, 0.0, 0.0, 0.0],
     Q: [1, 1, 1, 1, 1, 1], R: [1, 1, 1, 1, 1, 1], Qf: [100, 100, 100, 10, 10, 10],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: cf2, dynamics: integrator, dim: 6,
     x0: [-2.0, 0.25, 1.0, 0.0, 0.0, 0.0], goal: [2.0, 0.25, 1.0, 0.0, 0.0, 0.0],
     Q: [1, 1, 1, 1, 1, 1], R: [1, 1, 1, 1, 1, 1], Qf: [100, 100, 100, 10, 10, 10],
     u_min: [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], u_max: [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
  - {name: h1, dynamics: human, height: 1.0,
     x0: [0.3, -2.2, 1.0, 1.5707963268], goal: [0.3, 2.5, 1.0, 1.5707963268],
     Q: [0.1, 0.1, 0, 0], R: [1, 1], Qf: [1, 1, 0, 0],
     u_min: [0.0, -2.0], u_max: [1.5, 2.0]}
  - {name: h2, dynamics: human, height: 1.0,
     x0: [-0.9, 2.4, 1.0, -1.5707963268], goal: [-0.9, -2.5, 1.0, -1.5707963268],
     Q: [0.1, 0.1, 0, 0], R: [1, 1], Qf: [1, 1, 0, 0],
     u_min: [0.0, -2.0], u_max: [1.5, 2.0]}
constraints:
  - {type: fixed_distance, agents: [cf1, cf2], distance: 0.5, dims: [0, 1, 2]}
  - {type: cylinder_clearance, agents: [cf1, cf2], around: [h1, h2], radius: 0.6324555320, height: 2.0}
  - {type: min_distance, agents: [h1, h2], distance: 0.3, dims: [0, 1]}
  - {type: max_speed, agents: [cf1, cf2], speed: 1.2, dims: [0, 1, 2]}
  - {type: arena, agents: [cf1, cf2], min: [-3.5, -2.5, 0.3], max: [3.5, 2.5, 2.2]}
# altro_penalty_init: the altro backend's first AL penalty. 1e3 instead of the
# library's 100 for this receding-horizon problem: in a lockstep closed loop
# (9 runs x 120 cycles) altro then failed in 1 cycle instead of 13 (four
# unicycles keep 100: with 1e3 only 192/200 of their solves were certified).
solver: {backend: ipopt, tol: 1.0e-6, max_iter: 200, altro_penalty_init: 1000.0}
# Random initial conditions for `potgame bench`: every start + U(-0.2, 0.2) m
# per position component and U(-0.2, 0.2) rad on headings; the two drones
# move by one shared offset, so the rod's 0.5 m holds at the start.
bench:
  samples: 50
  perturb: {position: 0.2, heading: 0.2, together: [[cf1, cf2]]}
