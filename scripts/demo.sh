#!/usr/bin/env bash
# `make demo`: set up, then run the closed loop the product is for: the
# PyBullet sim_node (two Crazyflies carrying a 0.5 m rod, two walking humans)
# and the planner_node, started as two processes from the colcon install
# (install/potgame/lib/potgame/{sim_node,planner_node}: what `ros2 run`
# executes), headless, until the drones arrive.  Prints a summary and writes
# out/demo/summary.json and out/demo/paths.png (out/ is git-ignored).
# Then solves and certifies the paper's four-unicycle game with the CLI
# (out/demo/four_unicycles.{json,png}).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/setup.sh"

mkdir -p "$ROOT/out/demo"
export MPLBACKEND="${MPLBACKEND:-Agg}"
# DDS stays on this machine; a domain of its own so parallel runs do not cross.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${POTGAME_ROS_DOMAIN_ID:-$(( $$ % 101 + 1 ))}"
# shellcheck disable=SC1091
source "$ROOT/install/setup.bash"

echo "[demo] closed loop: sim_node + planner_node (ROS_DOMAIN_ID=$ROS_DOMAIN_ID) ..."
"$ROOT/.venv/bin/python" -m potgame_planner.ros.demo --install "$ROOT/install/potgame" \
    --out out/demo --domain-id "$ROS_DOMAIN_ID" "$@"

echo "[demo] potgame solve config/scenarios/four_unicycles.yaml --certify ..."
"$ROOT/.venv/bin/potgame" solve config/scenarios/four_unicycles.yaml --certify \
    --json out/demo/four_unicycles.json --plot out/demo/four_unicycles.png
