"""The closed loop: sim_node and planner_node as two processes over DDS (the demo).

Runs :func:`potgame_planner.ros.demo.run_demo` on the default scenario,
headless, at real time: the installed executables (``<install>/lib/potgame/``,
what ``ros2 run`` executes) when a colcon install is found, else the source
modules.  Own ROS domain, discovery limited to this machine.  Twice: in a
calm world, and with wind gusts on the drones and noise on their measured
poses (the simulator's ``disturbance.*`` parameters, fixed seed), where the
same properties must hold.
"""
import os

import pytest

from potgame_planner.ros.demo import find_install_prefix, run_demo

DOMAIN_ID = 80 + os.getpid() % 20        # 80..99 (the node tests use 60..79)
RADIUS = 0.6324555320      # the scenario's keep-out radius sqrt(0.4) m
ROD_WEIGHT_SHARE_N = 0.010 * 9.81 / 2     # 10 g rod: each joint carries half at hover
WORLDS = {
    "calm": {},
    "gusts": {"disturbance.gust_std_n": 0.01, "disturbance.pose_noise_std_m": 0.005,
              "disturbance.yaw_noise_std_rad": 0.01, "disturbance.seed": 1},
}


@pytest.fixture(scope="module", params=list(WORLDS))
def demo(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"closed_loop_{request.param}")
    prefix = find_install_prefix()
    summary = run_demo(prefix, out, timeout_s=40.0, real_time_factor=1.0, domain_id=DOMAIN_ID,
                       source=prefix is None, plot=True, sim_params=WORLDS[request.param],
                       log=lambda m: print(m, flush=True))
    print("\n".join(f"{k}: {v}" for k, v in summary.items()))
    return summary


def test_drones_arrive(demo):
    assert demo["sim_exit_code"] == 0, demo.get("sim_result")
    assert demo["arrived"] and demo["arrival_time_s"] is not None
    assert not demo["crashed"]


def test_humans_keep_their_distance(demo):
    assert demo["min_clearance_m"] >= RADIUS - 0.05, demo["min_clearance_m"]
    assert not demo["clearance_violated"]
    # the recorded poses tell the same story as the simulator's monitor
    rec = demo["recorded"]
    assert rec["samples"] > 100 and rec["min_clearance_m"] >= RADIUS - 0.05


def test_rod_holds(demo):
    assert demo["rod_broke"] is False
    assert demo["max_rod_error_m"] <= 0.03, demo["max_rod_error_m"]
    # the rod really hangs on the drones: its joints carry at least its weight
    assert demo["max_rod_force_n"] >= 0.95 * ROD_WEIGHT_SHARE_N, demo["max_rod_force_n"]


def test_planner_healthy_and_on_time(demo):
    # the demo stops the planner with SIGINT: a clean interrupted exit
    assert demo["planner_alive_at_end"] and demo["planner_exit_code"] == 130
    assert demo["internal_errors"] == 0
    assert demo["status_messages"] >= 30 and demo["cycles"] >= 30
    assert demo["deadline_met_fraction"] >= 0.95, (demo["deadline_misses"], demo["cycles"])
    assert demo["watchdog_trips"] == {"cf1": 0, "cf2": 0}
    # the deadline is wall time: the simulator must really have run at real time
    assert demo["sim_speed_x_real_time"] >= 0.95
    assert demo["paths_png"].endswith("paths.png")
