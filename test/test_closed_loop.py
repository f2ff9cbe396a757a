"""The closed loop: sim_node and planner_node as two processes over DDS (the demo).

Runs :func:`potgame_planner.ros.demo.run_demo` on the default scenario,
headless, at real time: the installed executables (``<install>/lib/potgame/``,
what ``ros2 run`` executes) when a colcon install is found, else the source
modules.  Own ROS domain, discovery limited to this machine.  Twice: in a
calm world, and with wind gusts on the drones and noise on their measured
poses (the simulator's ``disturbance.*`` parameters, fixed seed), where the
same properties must hold.  Each run also records every topic into
``demo.mcap``; the read-back test opens it with an independent reader (the
``mcap`` library with ``mcap_ros2``'s decoder, which decodes the CDR bytes
from the definitions embedded in the file) and checks topics, counts, rates
and that the recorded values tell the demo summary's story.  The guardian
flies along and must never have had to hand a drone over.

And, in-process and fast (the ``lockstep`` tests), the planner library and
the simulator library stepped together: the rod is the planner's doing (the
planned and flown drone distance holds without the physical rod), and every
plan keeps the keep-out margin from the predicted people.
"""
import os
from pathlib import Path

import numpy as np
import pytest

from potgame_planner.ros.demo import find_install_prefix, run_demo

DOMAIN_ID = 80 + os.getpid() % 20        # 80..99 (the node tests use 60..79)
RADIUS = 0.6324555320      # the scenario's keep-out radius sqrt(0.4) m
ROD_WEIGHT_SHARE_N = 0.010 * 9.81 / 2     # 10 g rod: each joint carries half at hover
# Upper bound on the rod's joint force (N): measured 0.084 N in the calm world
# with the planner's rod constraint, 0.17 N without it (issue 12's audit).
ROD_FORCE_MAX_N = 0.13
SCENARIO = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "rod_two_humans.yaml"
# Bound on the horizontal distance (m) between a drone and its current
# setpoint: measured in the lockstep runs below (0.060 m while the rod turns,
# 0.077 m passing the people; each run asserts it).  The closed loop over DDS
# uses it for "the planner's margin held up to the tracking error".
TRACKING_TOL_M = 0.1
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


def _flew_the_whole_way(demo):
    """Every property below is about a complete flight: a crash or a cut-off run fails it."""
    assert not demo["crashed"], demo.get("sim_result")
    assert demo["sim_exit_code"] == 0 and demo["arrived"], demo.get("sim_result")


def test_drones_arrive(demo):
    _flew_the_whole_way(demo)
    assert demo["arrival_time_s"] is not None


def test_humans_keep_their_distance(demo, request):
    _flew_the_whole_way(demo)
    # as strict as the simulator's monitor: never inside the physical cylinder
    assert not demo["clearance_violated"]
    assert demo["min_clearance_m"] >= RADIUS, demo["min_clearance_m"]
    # the planner's margin held, up to the tracking error (measured in the lockstep runs)
    margin = demo["keepout_margin_m"]
    assert margin > 0
    assert demo["min_clearance_m"] >= RADIUS + margin - TRACKING_TOL_M, demo["min_clearance_m"]
    # the recorded poses tell the same story, up to their measurement noise (4 sigma)
    noise = WORLDS[request.node.callspec.params["demo"]].get(
        "disturbance.pose_noise_std_m", 0.0)
    rec = demo["recorded"]
    assert rec["samples"] > 100 and rec["min_clearance_m"] >= RADIUS - 4 * noise, rec


def test_rod_holds(demo):
    _flew_the_whole_way(demo)
    assert demo["rod_broke"] is False
    assert demo["max_rod_error_m"] <= 0.03, demo["max_rod_error_m"]
    # the rod really hangs on the drones in flight: its joints carry at least its
    # weight ...
    flight = demo["max_rod_force_flight_n"]
    assert flight >= 0.95 * ROD_WEIGHT_SHARE_N, flight
    # ... and not much more: the planner keeps the drones at the rod's length, the
    # physical rod does not hold them together (without the planner's rod
    # constraint the joints pulled 0.17 N, see ROD_FORCE_MAX_N).  Lifting the rod
    # off the floor and setting it down (take-off, landing) is not flight.
    assert flight <= ROD_FORCE_MAX_N, flight


def test_planner_healthy_and_on_time(demo):
    _flew_the_whole_way(demo)
    assert demo["planner_alive_at_end"] and demo["planner_exit_code"] == 130
    assert demo["internal_errors"] == 0
    assert demo["status_messages"] >= 30 and demo["cycles"] >= 30
    assert demo["deadline_met_fraction"] >= 0.95, (demo["deadline_misses"], demo["cycles"])
    assert demo["watchdog_trips"] == {"cf1": 0, "cf2": 0}
    # the deadline is wall time: the simulator must really have run at real time
    assert demo["sim_speed_x_real_time"] >= 0.95
    assert demo["paths_png"].endswith("paths.png")


def test_floor_to_floor(demo):
    """Take-off from the floor -> planned flight -> arrival -> landing, as the sim monitor saw it."""
    _flew_the_whole_way(demo)
    life = demo["lifecycle"]
    assert life["confirmed"] is True, life
    for d, rec in life["drones"].items():
        ph = rec["phases"]
        # the planner streams only after the take-off and lands only after arriving
        assert ph["taking_off"] < ph["streaming"] < demo["arrival_time_s"] <= ph["landing"], \
            (d, ph, demo["arrival_time_s"])


def test_guardian_stood_by(demo):
    """The guardian watched the whole flight and never had a reason to hand a drone over."""
    _flew_the_whole_way(demo)
    g = demo["guardian"]
    assert g["alive_at_end"] and g["exit_code"] == 0, g
    assert g["handovers"] == 0, g["details"]


# ------------------------------------------------------ the recording (MCAP)
def _read_mcap(path):
    """``{topic: [(log_time_ns, decoded message)]}`` and ``{topic: schema name}``."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        types = {c.topic: summary.schemas[c.schema_id].name
                 for c in summary.channels.values()}
        messages = {t: [] for t in types}
        for _, channel, message, decoded in reader.iter_decoded_messages():
            messages[channel.topic].append((message.log_time, decoded))
    return messages, types


def _stamps(msgs):
    """Distinct header stamps (s) after t = 0, sorted (poses repeat t = 0 while the
    simulator waits for the planner)."""
    return np.array(sorted({m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                            for _, m in msgs} - {0.0}))


def _rate_hz(t):
    return (len(t) - 1) / (t[-1] - t[0])


def test_recording_reads_back(demo, request):
    """demo.mcap: every topic, at its rate, with the values the summary reports."""
    import json

    from PIL import Image

    _flew_the_whole_way(demo)
    messages, types = _read_mcap(demo["recording"]["mcap"])
    drones, people = ("cf1", "cf2"), ("h1", "h2")
    want = {f"/{b}/pose": "geometry_msgs/msg/PoseStamped" for b in drones + people}
    want.update({f"/{d}/cmd_full_state": "trajectory_msgs/msg/MultiDOFJointTrajectory"
                 for d in drones})
    want.update({f"/{d}/plan": "nav_msgs/msg/Path" for d in drones})
    want.update({"/clock": "rosgraph_msgs/msg/Clock", "/planner/status": "std_msgs/msg/String",
                 "/planner/markers": "visualization_msgs/msg/MarkerArray",
                 "/sim/monitor": "std_msgs/msg/String", "/rosout": "rcl_interfaces/msg/Log",
                 "/guardian/status": "std_msgs/msg/String"})
    assert {t: types.get(t) for t in want} == want
    assert {t: len(m) for t, m in messages.items()} == demo["recording"]["counts"]
    flight = demo["arrival_time_s"]
    streaming = demo["lifecycle"]["drones"]      # take-off -> landing: the planner streams
    # poses at 100 Hz of sim time (best effort on loopback: allow a few losses)
    for body in drones + people:
        t = _stamps(messages[f"/{body}/pose"])
        assert 80.0 <= _rate_hz(t) <= 120.0, (body, _rate_hz(t))
        assert t[-1] >= flight and len(t) >= 0.8 * 100 * flight, (body, len(t), t[-1])
    # setpoints at 20 Hz, one plan per 0.1 s cycle, status at 10 Hz of sim time
    for d in drones:
        t = _stamps(messages[f"/{d}/cmd_full_state"])
        phases = streaming[d]["phases"]
        span = (phases.get("landing") or t[-1]) - (phases.get("streaming") or t[0])
        assert 15.0 <= _rate_hz(t) <= 25.0 and len(t) >= 0.8 * 20 * span, (d, len(t), span)
        # a cycle without a plan yet publishes an empty path; the others the horizon
        horizons = [len(m.poses) for _, m in messages[f"/{d}/plan"] if m.poses]
        assert len(horizons) >= 0.8 * 10 * span and min(horizons) >= 2, (len(horizons), span)
    status = [json.loads(m.data) for _, m in messages["/planner/status"]]
    t = np.array([s["time"] for s in status])
    # in order; a lifecycle change may publish a second status at the same time
    assert np.all(np.diff(t) >= 0) and 7.0 <= _rate_hz(t) <= 13.0, _rate_hz(t)
    assert abs(len(status) - demo["status_messages"]) <= 2
    assert status[-1]["cycles"] == demo["cycles"]
    # one marker array per planning cycle (the planner plans from take-off to landing)
    assert len(messages["/planner/markers"]) >= 0.8 * 10 * span, span
    clock = np.array([m.clock.sec + 1e-9 * m.clock.nanosec for _, m in messages["/clock"]])
    assert np.all(np.diff(clock) >= 0) and clock[-1] >= flight
    log_times = np.array([lt for lt, _ in messages["/clock"]])
    assert np.all(np.diff(log_times) >= 0)
    # the recorded poses give the monitor's clearance (it sees every physics step and
    # the true positions; the poses are 100 Hz samples, with the world's pose noise)
    noise = WORLDS[request.node.callspec.params["demo"]].get(
        "disturbance.pose_noise_std_m", 0.0)
    track = {b: {round(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, 4):
                 (m.pose.position.x, m.pose.position.y) for _, m in messages[f"/{b}/pose"]}
             for b in drones + people}
    common = sorted(set.intersection(*(set(v) for v in track.values())))
    assert len(common) >= 0.8 * 100 * flight
    clearance = min(float(np.hypot(*(np.subtract(track[d][k], track[h][k]))))
                    for d in drones for h in people for k in common)
    assert abs(clearance - demo["min_clearance_m"]) <= 0.02 + 4 * noise, (
        clearance, demo["min_clearance_m"])
    monitor = [json.loads(m.data) for _, m in messages["/sim/monitor"]]
    assert monitor and len(monitor) >= 0.8 * 5 * flight
    # the GIF drawn from the recording: one frame per 0.1 s of sim time
    with Image.open(demo["gif"]) as gif:
        assert gif.n_frames >= 10 * flight, gif.n_frames


# ------------------------------------------------------- in-process lockstep
# The planner library and the simulator library in one process, stepped in
# lockstep (no DDS, no real time): each planning period one update on the
# measured poses, setpoints streamed at the planner's rate.  Fast enough for
# every run, and able to change the world (no physical rod) and to see the
# plans themselves.


def _lockstep(spec, world, config, t_end_s=25.0):
    """Fly ``spec`` in ``world`` with the in-process planner; what happened.

    Returns
    -------
    dict
        ``plans`` (every adopted Plan), ``drones``/``humans``: name ->
        (N, 3) flown positions at the setpoint times ``t`` (N,),
        ``tracking_m`` largest horizontal drone-to-setpoint distance,
        ``monitor`` the simulator monitor's summary, ``planner`` status.
    """
    from potgame_planner.estimation import PoseSample
    from potgame_planner.receding import RecedingPlanner
    from potgame_sim import Setpoint, Simulation

    planner = RecedingPlanner(spec, config)
    sim = Simulation(world)
    try:
        per_setpoint = max(1, round(1.0 / config.setpoint_rate_hz / sim.control_dt))
        per_plan = max(1, round(config.period_s / (per_setpoint * sim.control_dt)))
        plans, ts, tracking = [], [], 0.0
        flown = {n: [] for n in sim.drone_names + sim.human_names}
        k = 0
        while sim.time < t_end_s:
            t = sim.time
            if k % per_plan == 0:
                drones = {n: PoseSample(t, *sim.measured_pose(n)) for n in planner.drones}
                people = {h: PoseSample(t, *sim.human_pose(h)) for h in planner.humans}
                if planner.update(t, drones, people).solved:
                    plans.append(planner.active_plan)
            for n, sp in planner.setpoint(t).items():
                sim.set_setpoint(n, Setpoint(sp.position, sp.velocity, sp.acceleration,
                                             sp.yaw, t))
                err = sim.drone_state(n).position[:2] - sp.position[:2]
                tracking = max(tracking, float(np.hypot(*err)))
            ts.append(t)
            for n in sim.drone_names:
                flown[n].append(sim.drone_state(n).position.copy())
            for h in sim.human_names:
                flown[h].append(sim.human_pose(h)[0])
            summary = sim.monitor.summary()
            if summary.arrived or summary.crashed:
                break
            sim.step(per_setpoint)
            k += 1
        return {"plans": plans, "t": np.array(ts), "tracking_m": tracking,
                "flown": {n: np.array(v) for n, v in flown.items()},
                "monitor": sim.monitor.summary(), "planner": planner.status()}
    finally:
        sim.close()
        planner.close()


def _planned_gaps(plans, a, b, dims=3):
    """Distance between agents ``a`` and ``b`` at steps 1..T of every plan."""
    return np.concatenate([np.linalg.norm(p.states[a][1:, :dims] - p.states[b][1:, :dims],
                                          axis=1) for p in plans])


def test_lockstep_rod_is_the_planners_doing():
    """Without the physical rod, the planned (and flown) drone distance holds the rod length.

    No people, and the rod turns by 90 degrees on the way (from across the
    x axis to along it): two drones flying to their goals independently
    would come 0.15 m closer half-way.
    """
    import dataclasses

    from potgame_planner.receding import PlannerConfig
    from potgame_planner.scenario import load_scenario
    from potgame_sim import world_config_from_scenario

    full = load_scenario(SCENARIO)
    (rod,) = full.rods
    a, b = rod.drones
    drones = [dataclasses.replace(d, goal=[2.0 + (0.25 if d.name == b else -0.25), 0.0,
                                           *d.goal[2:]]) for d in full.drones]
    names = {d.name for d in drones}
    spec = dataclasses.replace(full, agents=drones, constraints=[
        c for c in full.constraints if set(c.agents) <= names and not c.around])
    world = dataclasses.replace(world_config_from_scenario(spec), rods=[])
    assert not world.rods and not world.humans
    run = _lockstep(spec, world, PlannerConfig())
    assert run["monitor"].arrived and not run["monitor"].crashed, run["monitor"]
    assert len(run["plans"]) >= 20
    planned = _planned_gaps(run["plans"], a, b)
    flown = np.linalg.norm(run["flown"][a] - run["flown"][b], axis=1)
    print(f"\nno physical rod: planned |{a}-{b}| {planned.min():.4f}..{planned.max():.4f} m, "
          f"flown {flown.min():.4f}..{flown.max():.4f} m (L = {rod.length} m), tracking "
          f"{run['tracking_m']:.4f} m")
    assert np.allclose(planned, rod.length, atol=1e-3)
    # each drone within its tracking error of a plan that holds the length
    assert np.all(np.abs(flown - rod.length) <= 2 * run["tracking_m"] + 1e-3)
    assert run["tracking_m"] <= TRACKING_TOL_M


def test_lockstep_plans_keep_the_margin_from_the_predicted_people():
    """Every adopted plan keeps radius + keepout_margin_m from the predicted people.

    The escape check's turn / speed-up hypotheses and the checked, graded
    evasion are off here: with them the planner refuses plans that pass a
    person at the margin and evades (at half the margin) instead, and this
    test is about the OCP's keep-out rows being held *and used*.
    """
    from potgame_planner.receding import PlannerConfig
    from potgame_planner.scenario import load_scenario
    from potgame_sim import world_config_from_scenario

    spec = load_scenario(SCENARIO)
    config = PlannerConfig(escape_turn_deg=0.0, escape_speed_mps=0.0, evasion_checked=False,
                           evasion_graded_margin=False)
    run = _lockstep(spec, world_config_from_scenario(spec), config)
    mon = run["monitor"]
    assert mon.arrived and not mon.crashed and not mon.clearance_violated, mon
    assert not mon.rod_broke
    want = RADIUS + config.keepout_margin_m
    planned = min(float(_planned_gaps(run["plans"], d.name, h.name, dims=2).min())
                  for d in spec.drones for h in spec.people)
    print(f"\nplanned clearance {planned:.4f} m (radius + margin {want:.4f} m), flown "
          f"{mon.min_clearance_m:.4f} m, tracking {run['tracking_m']:.4f} m, "
          f"arrival {mon.arrival_time_s:.2f} s, fallbacks {run['planner']['fallbacks']}")
    assert planned >= want - 1e-3
    # the people really came close: the margin was needed, not trivially met
    assert planned <= want + 0.05
    assert mon.min_clearance_m >= RADIUS
    assert run["tracking_m"] <= TRACKING_TOL_M
