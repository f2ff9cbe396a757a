#!/usr/bin/env bash
# `make demo`: set up, then solve the four-unicycle game, certify the result
# and write out/demo/four_unicycles.{json,png} (out/ is git-ignored).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/setup.sh"

mkdir -p "$ROOT/out/demo"
export MPLBACKEND="${MPLBACKEND:-Agg}"
echo "[demo] potgame solve config/scenarios/four_unicycles.yaml --certify ..."
"$ROOT/.venv/bin/potgame" solve config/scenarios/four_unicycles.yaml --certify \
    --json out/demo/four_unicycles.json --plot out/demo/four_unicycles.png
echo "[demo] wrote out/demo/four_unicycles.json and out/demo/four_unicycles.png"
