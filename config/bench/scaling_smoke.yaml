# Smoke version of scaling.yaml (CI: test/test_scaling_benchmark.py checks the
# outputs, not the times): N = 2, 4, one repetition, short horizons, IPOPT.
description: smoke sweep (outputs only)
backends: [ipopt]
limit_s: 60.0
repeats: 1
certify_repeats: 1
seed: 0
families:
  - {name: unicycles_T10, scene: unicycles_circle, horizon: 10, sizes: [2, 4]}
  - {name: drones_people_T3, scene: drones_people, horizon: 3, sizes: [2, 4], perturb: 0.05}
