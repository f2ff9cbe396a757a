# ALGAMES with one of this project's choices undone (docs/benchmarks.md,
# "ALGAMES as implemented"); 50 samples of the same draws as the main run.
description: "ALGAMES ablation -- defaults but the published penalty cap rho_max: 1e7 with 20 x 20 iterations"
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_rho1e7.json
options:
  algames: {rho_max: 1.0e+7, max_outer: 20, max_inner: 20}
