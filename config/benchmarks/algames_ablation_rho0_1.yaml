# ALGAMES with the project's defaults except rho0_distance: 1.0 (one choice undone), 50 samples.
description: "ALGAMES ablation -- defaults but rho0_distance: 1.0"
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_rho0_1.json
options:
  algames: {rho0_distance: 1.0}
