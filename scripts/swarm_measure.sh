#!/usr/bin/env bash
# Fly a swarm scene through the ROS nodes with the swarm planner settings and
# print the numbers issue 10 asks for (docs/scaling.md, "Swarms in real time").
#   bash scripts/swarm_measure.sh config/scenarios/swarm_eight.yaml [out/swarm8] [demo args...]
# Cold start: POTGAME_CACHE_DIR=$(mktemp -d) bash scripts/swarm_measure.sh ...
# The load average is printed before and after: real-time numbers depend on it.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SCENARIO="${1:?scenario file}"; OUT="${2:-out/swarm_measure}"; shift $(( $# >= 2 ? 2 : 1 ))
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-63}"
set +u
# shellcheck disable=SC1091
source "$ROOT/install/setup.bash"
set -u
echo "[swarm_measure] before: $(uptime)"
"$ROOT/.venv/bin/python" -m potgame_planner.ros.demo --install "$ROOT/install/potgame" \
    --out "$OUT" --domain-id "$ROS_DOMAIN_ID" --scenario "$SCENARIO" \
    --planner-params "$ROOT/config/planner_swarm.yaml" "$@" || true
echo "[swarm_measure] after: $(uptime)"
"$ROOT/.venv/bin/python" - "$OUT" <<'PY'
import json, sys
s = json.load(open(f"{sys.argv[1]}/summary.json"))
st = [json.loads(l) for l in open(f"{sys.argv[1]}/status.jsonl")]
print(json.dumps({k: s.get(k) for k in (
    "arrived", "arrival_time_s", "crashed", "rod_broke", "min_clearance_m", "keepout_radius_m",
    "solve_time_s", "cycle_time_s", "cycles", "deadline_misses", "deadline_met_fraction",
    "fallbacks", "modes", "components", "certified_fraction", "sim_connect_wait_s",
    "sim_speed_x_real_time")}, indent=1))
sim = json.load(open(f"{sys.argv[1]}/sim_summary.json"))    # the simulator's monitor
print("contacts:", sim["contacts"], "| closest drones:", sim["min_drone_distance_m"],
      "m | backend paths:", sorted({x.get("backend_path") for x in st if x.get("backend_path")}))
PY
