# A one-minute check of the benchmark pipeline: 5 samples, every method.
#   potgame bench --preset config/benchmarks/four_unicycles_smoke.yaml
description: four unicycles, 5 perturbed starts (pipeline check, not a result)
scenario: ../scenarios/four_unicycles.yaml
samples: 5
seed: 0
methods: [potential:ipopt, potential:fatrop, algames, ibr]
json: ../../out/bench/four_unicycles_smoke.json
plot: ../../out/bench/four_unicycles_smoke.png
