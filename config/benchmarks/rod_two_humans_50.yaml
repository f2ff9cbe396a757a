# The rod-and-two-humans scenario (the paper's hardware experiment, T = 5):
# 50 perturbed starts (the two drones moved together, so the rod holds).
# Run from anywhere:  potgame bench --preset config/benchmarks/rod_two_humans_50.yaml
description: rod pair and two humans, 50 perturbed starts, potential OCP vs ALGAMES vs IBR
scenario: ../scenarios/rod_two_humans.yaml
samples: 50
seed: 0
methods: [potential:ipopt, potential:fatrop, potential:altro, certified:fatrop, algames, ibr]
tol: 1.0e-4
json: ../../out/bench/rod_two_humans_50.json
plot: ../../out/bench/rod_two_humans_50.png
options:
  algames: {}
  ibr: {}
