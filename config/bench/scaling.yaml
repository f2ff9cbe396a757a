# Scaling sweep (issue 10, item 4):
#   nice -n 19 .venv/bin/python scripts/scaling_benchmark.py --preset config/bench/scaling.yaml
# Every backend at every size in the same run; a backend is dropped for the
# larger sizes of a family once one solve takes longer than limit_s.  The
# first certify_repeats solved repetitions of each point are certified.
description: N unicycles on a circle (T = 50) and N drones with people (T = 5, 10)
backends: [altro, fatrop, ipopt]
limit_s: 10.0
repeats: 3
certify_repeats: 1
seed: 0
json: ../../docs/data/scaling.json
plot: ../../docs/img/scaling_sweep.png
# Cut (stated in the results, never silent): altro's generated C code for 16
# drones + 4 people is 86 MB; gcc -O3 had used 1.5 CPU-min in 5 wall-min on the
# shared machine (load 12-15) with no end in sight; 32 unicycles (96 states x 64
# inputs per stage against 112 x 104) is estimated at about half that size.
# Remove a skip entry to measure it where compiling is affordable.
families:
  - {name: drones_people_T5, scene: drones_people, horizon: 5, sizes: [4, 8, 16], perturb: 0.05,
     skip: {altro: {from: 16, reason: "altro C code too large to compile in the run"}}}
  - {name: drones_people_T10, scene: drones_people, horizon: 10, sizes: [4, 8, 16],
     perturb: 0.05,
     skip: {altro: {from: 16, reason: "altro C code too large to compile in the run"}}}
  - {name: unicycles_T50, scene: unicycles_circle, horizon: 50, sizes: [2, 4, 8, 16, 32],
     perturb: 0.02,
     skip: {altro: {from: 32, reason: "altro C code too large to compile in the run"}}}
