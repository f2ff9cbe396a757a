# ALGAMES with this project's defaults on 50 samples (reference for the ablations).
description: ALGAMES ablation -- project defaults
scenario: ../scenarios/four_unicycles.yaml
samples: 50
seed: 0
methods: [algames]
json: ../../out/bench/algames_ablation_defaults.json
