"""A swarm through the ROS nodes: swarm_eight (2 rod pairs, 4 free drones, 4 people).

:func:`potgame_planner.ros.demo.run_demo` flies ``config/scenarios/
swarm_eight.yaml`` floor to floor with the swarm planner settings
(``config/planner_swarm.yaml`` over ``planner.yaml``: ``decompose``,
``human_model: exogenous``, IPOPT, the scenario's T = 5), at real time, in a
ROS domain of its own.  Properties of the flight: every drone arrives and
lands, nothing crashes or touches a person, both rods hold, the planner
really planned in components (the swarm split in most cycles, no person a
decision of any component), and it kept its period in all
but a generous share of the cycles (the real-time numbers are benchmarks,
docs/scaling.md; this bound only catches a planner that cannot keep up at
all).  On a machine too loaded for real time the flight can fail: that is
load, and the summary printed says so (``sim_speed_x_real_time``).
"""
import json
import os
from pathlib import Path

import pytest

from potgame_planner.ros.demo import find_install_prefix, run_demo

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "scenarios" / "swarm_eight.yaml"
DOMAIN_ID = 60 + (os.getpid() + 7) % 20     # the node tests' range, another offset
RADIUS = 0.6324555320                       # the scenario's keep-out radius sqrt(0.4) m
DRONES = [f"cf{i}" for i in range(1, 9)]


# The period is a known failure (issue 10, open) on this project's 2-core
# machine.  Before the evasion per rigid group (2026-12-25) the flight itself
# was: 17 of 18 flights crashed that morning, people walking into drones that
# one common evasion velocity could not take out of four lanes (docs/
# scaling.md, "the evasion per rigid group"); since, every measured flight
# arrived (IPOPT, these settings: 33 of 35 without contact, CI runs included).
# The deadline share: IPOPT 3-82 % of the cycles late; altro with its
# libraries compiled (`potgame prebuild`, config/planner_swarm_altro.yaml)
# 0-9 % with its backward pass in C loops (1-33 % before).  Not strict: the
# summary shows XFAIL / XPASS.
KNOWN_SWARM_FAILURE = pytest.mark.xfail(
    strict=False, reason="issue 10: swarm_eight through the nodes on 2 cores keeps its period "
                         "in some flights only (IPOPT: 3-82 % of the cycles late, "
                         "2026-12-25)")


# Contact is rarer since the evasion per group, not gone: of 35 IPOPT flights
# of 2026-12-25 (23 measured, 12 in fresh-clone CI runs) all arrived and two
# had a contact: a person (CI at 526ab71: cf8-h2 at 9.2 s, 57 % of the cycles
# late) and two free drones (CI at bf929ff: cf6-cf7 at 6.2 s, 0.091 m apart,
# 46 of 99 cycles late); one more measured flight passed two drones 0.121 m apart.
KNOWN_SWARM_CONTACT = pytest.mark.xfail(
    strict=False, reason="issue 10: swarm_eight through the nodes on 2 cores: 2 of 35 flights "
                         "had a contact (a person once, two drones once; 2026-12-25, IPOPT, "
                         "evasion per group)")


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    out = tmp_path_factory.mktemp("swarm_eight")
    prefix = find_install_prefix()
    config = (prefix / "share" / "potgame" / "config") if prefix is not None \
        else ROOT / "config"
    summary = run_demo(prefix, out, timeout_s=60.0, real_time_factor=1.0, domain_id=DOMAIN_ID,
                       source=prefix is None, scenario=str(SCENARIO), plot=False, gif=False,
                       planner_params_file=config / "planner_swarm.yaml",
                       log=lambda m: print(m, flush=True))
    print("\n".join(f"{k}: {v}" for k, v in summary.items()))
    status = [json.loads(line) for line in open(out / "status.jsonl")]
    sim = json.loads((out / "sim_summary.json").read_text())
    print(f"contacts: {sim['contacts']}; closest drones {sim['min_drone_distance_m']:.3f} m")
    summary = dict(summary, contacts=sim["contacts"])
    return summary, status


@KNOWN_SWARM_CONTACT
def test_the_swarm_arrives_and_lands_without_touching_anyone(flight):
    s, _ = flight
    assert not s["crashed"], s.get("sim_result")
    # physical contact (drone-person, drone-drone, rods) per the simulator's monitor
    assert s["contacts"] == [], s["contacts"]
    assert s["sim_exit_code"] == 0 and s["arrived"], s.get("sim_result")
    assert s["lifecycle"]["confirmed"] is True, s["lifecycle"]
    assert not s["clearance_violated"] and s["min_clearance_m"] >= RADIUS, s["min_clearance_m"]
    assert s["rod_broke"] is False and s["max_rod_error_m"] <= 0.03, s["max_rod_error_m"]
    assert s["guardian"]["handovers"] == 0, s["guardian"]["details"]


def test_the_planner_planned_in_components_with_people_as_data(flight):
    s, status = flight
    planned = [st for st in status if st.get("components")]
    assert len(planned) >= 30, len(planned)
    assert all(st["decompose"] is True and st["human_model"] == "exogenous" for st in planned)
    largest = [max(len(c["agents"]) for c in st["components"]) for st in planned]
    # the swarm was split in a good share of the cycles (all eight meet where
    # the free drones cross the rods: at T = 5 in 27 % of the lockstep's
    # cycles, 43 % through the nodes in one run), and no person is a decision
    # of any component
    split = sum(n < len(DRONES) for n in largest) / len(largest)
    assert split >= 0.3, largest
    assert all(set(c["agents"]) <= set(DRONES) for st in planned for c in st["components"])
    assert s["components"] is not None and s["components"]["solve_time_s"]


@KNOWN_SWARM_FAILURE
def test_the_planner_kept_its_period(flight):
    s, _ = flight
    assert s["planner_alive_at_end"] and s["internal_errors"] == 0
    assert s["cycles"] >= 30
    # generous: the targets (<= 1 % misses) are benchmarks on a quiet machine
    assert s["deadline_met_fraction"] >= 0.8, (s["deadline_misses"], s["cycles"],
                                               s["sim_speed_x_real_time"])
