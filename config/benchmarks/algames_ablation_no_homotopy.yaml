# ALGAMES with one of this project's choices undone (docs/benchmarks.md,
# "ALGAMES as implemented"); 50 samples of the same draws as the main run.
description: "ALGAMES ablation -- defaults but no inflated-radius continuation stage"
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_no_homotopy.json
options:
  algames: {distance_homotopy: []}
