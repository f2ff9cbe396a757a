# ALGAMES with the project's defaults except distance_form: squared (one choice undone), 50 samples.
description: "ALGAMES ablation -- defaults but distance_form: squared"
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_squared.json
options:
  algames: {distance_form: squared}
