#!/usr/bin/env bash
# Set up potgame in this checkout; idempotent and fast when already done.
#
#   1. .venv/ (git-ignored) with Python 3.11: `python3.11 -m venv .venv`
#   2. the pins: pip install -r requirements.txt -c requirements-lock.txt,
#      only when one of the two files changed (a hash stamp in .venv/)
#   3. this repo, editable, into .venv: .venv/bin/potgame runs the CLI from
#      any folder (and src/ edits take effect at once)
#   4. colcon build --symlink-install  -> build/ install/ log/ (git-ignored)
#
# Usage: scripts/setup.sh               all of the above
#        scripts/setup.sh --build-only  step 4 only (`make build`)
# Environment: PYTHON=/path/to/python3.11 to choose the interpreter.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"
VPY="$VENV/bin/python"

log() { echo "[setup] $*"; }
die() { echo "[setup] ERROR: $*" >&2; exit 1; }

# Run a long command quietly, keeping its output in a log file that is shown
# (the end of it) only when the command fails.
run_logged() {
    local logfile="$1"; shift
    if ! "$@" >"$logfile" 2>&1; then
        echo "[setup] FAILED: $*" >&2
        tail -n 60 "$logfile" >&2
        echo "[setup] full log: $logfile" >&2
        exit 1
    fi
}

colcon_build() {
    [ -x "$VENV/bin/colcon" ] || die "no .venv/bin/colcon: run scripts/setup.sh (make setup) first"
    log "colcon build (symlink install) ..."
    # A clean environment for the build, so that install/setup.bash chains no
    # workspace that happened to be sourced in this shell.
    # --paths . : this repository is the one package; colcon never crawls
    # into .venv/ (which holds the package.xml files of the ROS wheels).
    # --symlink-install: install/ links to src/ and config/, so edits to the
    # Python code and to YAML files take effect without a rebuild and the
    # nodes that `ros2 run` starts run exactly the files the tests import.
    # A new file under config/ still needs a build (setup.py globs config/).
    env -u AMENT_PREFIX_PATH -u COLCON_PREFIX_PATH -u CMAKE_PREFIX_PATH \
        -u PYTHONPATH \
        "$VENV/bin/colcon" build --paths "$ROOT" --symlink-install \
        --event-handlers console_cohesion- console_stderr+ \
        desktop_notification- terminal_title- status- \
        >"$ROOT/log/colcon-build.out" 2>&1 || {
            cat "$ROOT/log/colcon-build.out" >&2
            die "colcon build failed (output above, logs in log/latest_build)"
        }
    log "built: install/potgame"
}

mkdir -p "$ROOT/log"

if [ "${1:-}" = "--build-only" ]; then
    colcon_build
    exit 0
fi

# ---- 1. virtual environment ------------------------------------------------
venv_ok() {
    [ -x "$VPY" ] && "$VPY" -c \
        'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' \
        >/dev/null 2>&1
}
if ! venv_ok; then
    PY="${PYTHON:-}"
    if [ -z "$PY" ]; then
        for cand in python3.11 python3; do
            if command -v "$cand" >/dev/null 2>&1 && "$cand" -c \
                'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)'; then
                PY="$cand"; break
            fi
        done
    fi
    [ -n "$PY" ] || die "Python 3.11 not found (set PYTHON=/path/to/python3.11)"
    [ -e "$VENV" ] && { log "removing broken .venv"; rm -rf "$VENV"; }
    log "creating .venv with $("$PY" --version 2>&1)"
    "$PY" -m venv "$VENV"
fi
# colcon must never take the ROS wheels' share/*/package.xml for packages of
# this workspace, whatever --paths/--base-paths a person types.
touch "$VENV/COLCON_IGNORE"

# ---- 2. pinned requirements -------------------------------------------------
STAMP="$VENV/.potgame-requirements.sha256"
want="$(cat requirements.txt requirements-lock.txt | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$STAMP" 2>/dev/null || true)" != "$want" ]; then
    log "installing pinned requirements into .venv (about 35 s on a fresh venv) ..."
    rm -f "$STAMP"
    run_logged "$ROOT/log/pip-install.log" "$VPY" -m pip install \
        --disable-pip-version-check --no-input \
        -r requirements.txt -c requirements-lock.txt
    echo "$want" >"$STAMP"
else
    log "requirements up to date"
fi

# ---- 3. potgame itself, editable --------------------------------------------
# setup.cfg sends console scripts to $base/lib/potgame (for `ros2 run`).  A
# legacy `setup.py develop` install (what pip does for a project without
# pyproject.toml when setuptools and wheel are importable) honours
# `[develop] script_dir` and would put the venv's scripts in
# .venv/lib/potgame, not .venv/bin.  --use-pep517 forces a PEP 660 editable
# wheel instead: pip then writes the console scripts itself, from the
# entry-point metadata, into .venv/bin; setup.cfg's script dirs are not used.
# --no-build-isolation builds with the pinned setuptools/wheel in .venv.
ESTAMP="$VENV/.potgame-editable.sha256"
ewant="$( (echo "$ROOT"; cat setup.py setup.cfg) | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$ESTAMP" 2>/dev/null || true)" != "$ewant" ] \
    || [ ! -x "$VENV/bin/potgame" ]; then
    log "installing potgame (editable) into .venv ..."
    rm -f "$ESTAMP"
    run_logged "$ROOT/log/pip-editable.log" "$VPY" -m pip install \
        --disable-pip-version-check --no-input \
        --no-deps --no-build-isolation --use-pep517 -e "$ROOT"
    [ -x "$VENV/bin/potgame" ] || die ".venv/bin/potgame was not created"
    [ ! -e "$VENV/lib/potgame" ] || die \
        ".venv/lib/potgame exists: console scripts went to the wrong folder"
    echo "$ewant" >"$ESTAMP"
else
    log "potgame editable install up to date"
fi

# ---- 4. colcon build ----------------------------------------------------------
colcon_build
log "done: .venv/bin/potgame, install/potgame (source install/setup.bash)"
