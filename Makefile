# potgame: the two commands a new user types are `make demo` and `make test`.
SHELL := /bin/bash
PYTHON ?= python3.11

.PHONY: help setup build test demo clean distclean lock mutate

help:
	@echo "make setup     .venv + pinned requirements + editable install + colcon build"
	@echo "make build     colcon build only (after setup)"
	@echo "make test      set up, then colcon test + colcon test-result (what CI runs)"
	@echo "make demo      set up, fly the closed loop (sim + planner + guardian), record out/demo/demo.mcap"
	@echo "               and demo.gif, then solve the four-unicycle game; replaces the last run's out/demo/"
	@echo "               SCENARIO=config/scenarios/swarm_eight.yaml flies that scenario instead,"
	@echo "               PLANNER_PARAMS=config/planner_swarm.yaml adds planner settings (swarms)"
	@echo "make clean     remove build/ install/ log/ out/ (keeps .venv)"
	@echo "make distclean clean, and remove .venv too"
	@echo "make lock      regenerate requirements-lock.txt from requirements.txt in a scratch venv"
	@echo "make mutate    mutation testing (mutmut) of the safety modules; MODULE=src/... for one"

setup:
	bash scripts/setup.sh

build:
	bash scripts/setup.sh --build-only

test:
	bash scripts/test.sh

# SCENARIO=config/scenarios/swarm_eight.yaml flies another scenario (default rod_two_humans);
# PLANNER_PARAMS=config/planner_swarm.yaml is read after config/planner.yaml (swarm settings);
# several files ("config/planner_swarm.yaml config/planner_swarm_altro.yaml") are read in order
demo:
	bash scripts/demo.sh $(if $(SCENARIO),--scenario $(abspath $(SCENARIO))) \
	    $(foreach f,$(PLANNER_PARAMS),--planner-params $(abspath $(f)))

# Not part of CI (minutes per module, see docs/testing.md).
mutate:
	bash scripts/mutate.sh $(MODULE)

clean:
	rm -rf build install log out

distclean: clean
	rm -rf .venv

# Resolve requirements.txt afresh (no constraints) and freeze every package,
# so that transitive versions are pinned too.  pip itself is left out.
lock:
	@set -euo pipefail; tmp="$$(mktemp -d)"; trap 'rm -rf "$$tmp"' EXIT; \
	$(PYTHON) -m venv "$$tmp/venv"; \
	"$$tmp/venv/bin/python" -m pip install -q --disable-pip-version-check -r requirements.txt; \
	{ echo "# Full lock of the venv made from requirements.txt (make lock); used by"; \
	  echo "# scripts/setup.sh as: pip install -r requirements.txt -c requirements-lock.txt"; \
	  "$$tmp/venv/bin/python" -m pip freeze --all --exclude-editable \
	    --disable-pip-version-check | grep -v -i '^pip=='; } > requirements-lock.txt; \
	echo "[lock] wrote requirements-lock.txt ($$(grep -vc '^#' requirements-lock.txt) packages)"
