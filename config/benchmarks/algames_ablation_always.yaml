# ALGAMES with the project's defaults except rho_update: always (one choice undone), 50 samples.
description: "ALGAMES ablation -- defaults but rho_update: always"
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_always.json
options:
  algames: {rho_update: always}
