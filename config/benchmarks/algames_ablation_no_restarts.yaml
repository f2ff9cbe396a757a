# ALGAMES with one of this project's choices undone (docs/benchmarks.md,
# "ALGAMES as implemented"); 50 samples of the same draws as the main run.
description: "ALGAMES ablation -- defaults but no restarts from other initial-guess bows"
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_no_restarts.json
options:
  algames: {restart_bows: []}
