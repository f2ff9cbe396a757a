#!/usr/bin/env bash
# Run the whole test suite the way CI does (`make test` runs this).
#
#   scripts/setup.sh                   venv, pins, editable install, colcon build
#   colcon test                        runs pytest on test/ (see below)
#   colcon test-result --verbose       reads build/potgame/pytest.xml
#
# Exits non-zero when set-up fails, when pytest fails or errors (including
# collection errors), and when no test ran at all.  Extra arguments go to
# pytest, e.g. `scripts/test.sh -k layout -x`.
#
# How colcon runs the tests: colcon test (ament_python -> colcon-core's
# Python test task) picks its "pytest" step because setup.py declares pytest
# in extras_require['test'], then runs `<.venv python> -m pytest` in the
# repository root with the environment of install/potgame (PYTHONPATH,
# AMENT_PREFIX_PATH) and PYTEST_ADDOPTS=--junit-xml=build/potgame/pytest.xml.
# pytest reads [tool:pytest] in setup.cfg: testpaths=test (recursing into
# test/potgame_planner, test/potgame_sim, ...) and pythonpath=src.
# colcon test exits 0 when tests fail unless --return-code-on-test-failure
# is given, and exits 0 when pytest collected nothing (exit code 5), so both
# the return code and the test-result summary are checked here.
#
# DDS: discovery is limited to this machine, and the run has a ROS domain id
# of its own, PID % 101 + 1 (1..101: never the default 0, and within the range
# Fast DDS supports with its default port mapping), so concurrent runs rarely
# share a domain; tests that start nodes still choose their own ids.
# Override with POTGAME_ROS_DOMAIN_ID=N.  POTGAME_TEST_TIMEOUT (seconds,
# default 4800 = 80 min, below CI's 90 min) bounds the colcon test step.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash "$ROOT/scripts/setup.sh"

export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${POTGAME_ROS_DOMAIN_ID:-$(( $$ % 101 + 1 ))}"
unset ROS_STATIC_PEERS ROS_LOCALHOST_ONLY
export MPLBACKEND=Agg
echo "[test] ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE"

RESULT_BASE="$ROOT/build/potgame"
rm -f "$RESULT_BASE/pytest.xml"

pytest_args=()
if [ "$#" -gt 0 ]; then
    pytest_args=(--pytest-args "$@")
fi

echo "[test] colcon test ..."
set +e
env -u AMENT_PREFIX_PATH -u COLCON_PREFIX_PATH -u PYTHONPATH \
    timeout --kill-after=30 "${POTGAME_TEST_TIMEOUT:-4800}" \
    "$ROOT/.venv/bin/colcon" test --paths "$ROOT" \
    --event-handlers console_direct+ desktop_notification- terminal_title- \
    --return-code-on-test-failure "${pytest_args[@]}"
test_rc=$?
set -e
[ "$test_rc" -eq 124 ] && echo "[test] colcon test timed out" >&2

echo "[test] colcon test-result --verbose ..."
set +e
result_out="$("$ROOT/.venv/bin/colcon" test-result --verbose \
    --test-result-base "$RESULT_BASE" 2>&1)"
result_rc=$?
set -e
echo "$result_out"

# "Summary: 12 tests, 0 errors, 0 failures, 0 skipped" (singular for 1)
summary_re='^Summary: ([0-9]+) tests?, ([0-9]+) errors?, ([0-9]+) failures?, ([0-9]+) skipped'
summary="$(grep -E "$summary_re" <<<"$result_out" | tail -n 1 || true)"
total=0 errors=0 failures=0 skipped=0
if [ -n "$summary" ]; then
    read -r total errors failures skipped < <(
        sed -E "s/${summary_re}.*/\\1 \\2 \\3 \\4/" <<<"$summary")
fi

status=0
if [ "$test_rc" -ne 0 ]; then
    echo "[test] FAIL: colcon test exited with $test_rc" >&2; status=1
fi
if [ "$result_rc" -ne 0 ]; then
    echo "[test] FAIL: colcon test-result exited with $result_rc" >&2; status=1
fi
passed=$(( total - errors - failures - skipped ))
failed=$(( errors + failures ))
if [ -z "$summary" ]; then
    echo "[test] FAIL: no test result (no Summary line from colcon test-result)" >&2
    status=1
elif [ "$passed" -le 0 ] && [ "$failed" -eq 0 ]; then
    echo "[test] FAIL: no test ran (collected nothing, or everything skipped)" >&2
    status=1
fi
[ "$failed" -eq 0 ] || status=1
echo "test: $passed passed, $failed failed, $skipped skipped"
exit "$status"
