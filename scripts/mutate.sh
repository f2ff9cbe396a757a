#!/usr/bin/env bash
# Mutation testing of the safety-critical modules with mutmut 3 (`make mutate`).
#
#   scripts/mutate.sh                                  every module in setup.cfg [mutmut]
#   scripts/mutate.sh src/potgame_sim/monitor.py       one module (make mutate MODULE=...)
#   scripts/mutate.sh src/a.py src/b.py                several (make mutate MODULE="src/a.py src/b.py")
#
# mutmut copies src/, test/ and config/ into mutants/ and runs the tests
# listed in setup.cfg [mutmut] against each mutant (only those tests that
# call the mutated function).  Results are kept in mutants/ and reused: a
# rerun only tests mutants of functions that changed; `rm -rf mutants` for a
# fresh run (after new tests were added, for instance).  Not part of CI:
# docs/testing.md has the timings and the surviving mutants.
# MUTMUT_CHILDREN (default 1: the test machine is shared) = parallel mutants;
# MUTMUT_NICE (default 10) = the niceness mutmut runs at.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
[ -x .venv/bin/mutmut ] || bash scripts/setup.sh

export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $$ % 101 + 1 ))}"
export MPLBACKEND=Agg

# src/potgame_sim/monitor.py -> potgame_sim.monitor.*  (mutmut's mutant names)
pattern=()
for arg in "$@"; do
    [ -n "$arg" ] || continue
    module="${arg#src/}"
    module="${module%.py}"
    grep -q "src/$module.py" setup.cfg \
        || { echo "[mutate] $arg is not in setup.cfg [mutmut] only_mutate" >&2; exit 2; }
    pattern+=("${module//\//.}.*")
done

# mutmut never overwrites a file it already copied: refresh the tests (and
# setup.cfg) so that edited tests take part; new test functions get their
# stats run automatically.  Naming modules re-tests all their mutants.
rm -rf mutants/test mutants/setup.cfg

start=$(date +%s)
nice -n "${MUTMUT_NICE:-10}" .venv/bin/mutmut run --max-children "${MUTMUT_CHILDREN:-1}" "${pattern[@]}"
echo "[mutate] $(( $(date +%s) - start )) s; survivors (mutmut show NAME for the diff):"
select='.'
if [ ${#pattern[@]} -gt 0 ]; then
    select="$(printf '%s|' "${pattern[@]}")"
    select="^ *(${select%|})"
fi
.venv/bin/mutmut results | grep -E "$select" | grep -v -E ": (killed|not checked)$" || true
