# The paper's comparison (Bhatt, Jia, Mehr, Fig. 4): four unicycles swapping
# corners from 200 random initial conditions, every method on the same draws.
# Run from anywhere:  potgame bench --preset config/benchmarks/four_unicycles_200.yaml
# Relative paths are relative to this file.  Flags on the command line
# (--samples, --seed, --methods, --json, --plot, --tol) override these values.
description: four unicycles, 200 perturbed starts, potential OCP vs ALGAMES vs IBR
scenario: ../scenarios/four_unicycles.yaml
samples: 200
seed: 0
methods: [potential:ipopt, potential:fatrop, potential:altro, certified:fatrop, algames, ibr]
tol: 1.0e-4                      # relative Nash-gap tolerance of a success
json: ../../out/bench/four_unicycles_200.json
plot: ../../docs/img/bench_four_unicycles_200.png
# Settings overrides of the baselines (fields of AlgamesSettings / IBRSettings);
# the defaults in code are the ones documented in docs/benchmarks.md.
options:
  algames: {}
  ibr: {}
