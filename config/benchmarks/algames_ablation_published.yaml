# ALGAMES with the published defaults instead of this project's choices
# (docs/benchmarks.md, "ALGAMES as implemented"): rho0 = 1 for every constraint,
# rho x10 every outer iteration up to 1e7, 20 outer x 20 Newton iterations,
# squared-distance constraints, bow 0.1, no early exit of a stalled inner
# loop, no continuation stage, no restarts.  50 samples of the same draws.
description: ALGAMES ablation -- published defaults
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_published.json
options:
  algames: {rho0_distance: 1.0, rho_update: always, distance_form: squared, init_bow: 0.1,
            max_stalls: 20, rho_max: 1.0e+7, max_outer: 20, max_inner: 20,
            distance_homotopy: [], restart_bows: []}
