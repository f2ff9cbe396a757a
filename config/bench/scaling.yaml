# Scaling sweep (issue 10, item 4):
#   nice -n 19 .venv/bin/python scripts/scaling_benchmark.py --preset config/bench/scaling.yaml
# Every backend at every size in the same run; a backend is dropped for the
# larger sizes of a family once one solve takes longer than limit_s.  The
# first certify_repeats solved repetitions of each point are certified.
description: N unicycles on a circle (T = 50) and N drones with people (T = 5, 10)
backends: [altro, fatrop, ipopt]
limit_s: 10.0
repeats: 5
certify_repeats: 2
seed: 0
json: ../../docs/data/scaling.json
plot: ../../docs/img/scaling_sweep.png
families:
  - {name: drones_people_T5, scene: drones_people, horizon: 5, sizes: [4, 8, 16], perturb: 0.05}
  - {name: drones_people_T10, scene: drones_people, horizon: 10, sizes: [4, 8, 16],
     perturb: 0.05}
  - {name: unicycles_T50, scene: unicycles_circle, horizon: 50, sizes: [2, 4, 8, 16, 32],
     perturb: 0.02}
