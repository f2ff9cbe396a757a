# ALGAMES with the project's defaults except init_bow: 0.1 (one choice undone), 50 samples.
description: "ALGAMES ablation -- defaults but init_bow: 0.1"
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_bow01.json
options:
  algames: {init_bow: 0.1}
