# The paper's numerical simulation (Bhatt, Jia, Mehr, Sec. "Numerical Simulation"):
# four unicycles on the corners of a 3 m square swap to the opposite corners
# over 5 s (T = 50 steps of 0.1 s), keeping 0.3 m apart.
name: four_unicycles
dt: 0.1
horizon: 50
agents:
  - {name: a1, dynamics: unicycle, x0: [0.0, 0.0, 0.7853981634], goal: [3.0, 3.0, 0.0],
     Q: [1, 1, 0], R: [1, 1], Qf: [100, 100, 0], u_min: [-3, -3], u_max: [3, 3]}
  - {name: a2, dynamics: unicycle, x0: [3.0, 0.0, 2.3561944902], goal: [0.0, 3.0, 0.0],
     Q: [1, 1, 0], R: [1, 1], Qf: [100, 100, 0], u_min: [-3, -3], u_max: [3, 3]}
  - {name: a3, dynamics: unicycle, x0: [3.0, 3.0, -2.3561944902], goal: [0.0, 0.0, 0.0],
     Q: [1, 1, 0], R: [1, 1], Qf: [100, 100, 0], u_min: [-3, -3], u_max: [3, 3]}
  - {name: a4, dynamics: unicycle, x0: [0.0, 3.0, -0.7853981634], goal: [3.0, 0.0, 0.0],
     Q: [1, 1, 0], R: [1, 1], Qf: [100, 100, 0], u_min: [-3, -3], u_max: [3, 3]}
constraints:
  - {type: min_distance, agents: all, distance: 0.3, dims: [0, 1]}
solver: {backend: ipopt, tol: 1.0e-6, max_iter: 500}
# Random initial conditions for `potgame bench` (the paper's 200 samples):
# each start = its corner + U(-0.3, 0.3) m per position axis, heading towards
# its goal + U(-0.3, 0.3) rad.
bench:
  samples: 200
  perturb:
    position: 0.3
    heading: 0.3
    heading_towards_goal: true
