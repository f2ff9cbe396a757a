"""The safety monitor on hand-made samples (no physics)."""

import math

import numpy as np
import pytest

from potgame_sim import ArenaConfig, MonitorConfig, RodConfig, SafetyMonitor

LEVEL = np.eye(3)


def _tilted(deg):
    a = math.radians(deg)
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def _monitor(**kw):
    return SafetyMonitor(MonitorConfig(**kw), ["cf1", "cf2"],
                         {"cf1": (1, 0, 1), "cf2": (1, 0.5, 1)}, ["h1", "h2"],
                         [0.6, 0.6], [2.0, 2.0], rods=[RodConfig(("cf1", "cf2"), length=0.5)])


def test_clearance_and_human_distance():
    m = _monitor()
    drones = np.array([[0, 0, 1], [0, 0.5, 1]])
    humans = np.array([[0.0, 0.5 + 0.4, 1.0], [3, 0, 1]])
    m.update(0.0, drones, [LEVEL, LEVEL], humans)
    s = m.summary()
    assert s.min_clearance_m == pytest.approx(0.4)
    assert s.min_clearance_margin_m == pytest.approx(-0.2)
    assert s.clearance_violated
    assert s.min_human_distance_m == pytest.approx(math.hypot(3.0, 0.9))
    # above the cylinder top is not a violation
    m2 = _monitor()
    m2.update(0.0, drones + [0, 0, 1.5], [LEVEL, LEVEL], humans)
    assert not m2.summary().clearance_violated
    assert m2.summary().min_clearance_m == pytest.approx(0.4)


def test_rod_error_and_break():
    m = _monitor(rod_break_m=0.03)
    a, b = np.array([0, 0, 1.0]), np.array([0, 0.52, 1.0])
    rod = np.array([[0, 0.01, 1.0], [0, 0.51, 1.0]])
    m.update(0.0, np.array([a, b]), [LEVEL, LEVEL], None, [(np.array([a, b]), rod)])
    assert m.rod_error == pytest.approx(0.02)
    assert m.rods[0].separation == pytest.approx(0.01)
    assert not m.rod_broke
    rod_far = np.array([[0, 0.05, 1.0], [0, 0.55, 1.0]])
    m.update(0.1, np.array([a, b]), [LEVEL, LEVEL], None, [(np.array([a, b]), rod_far)])
    assert m.rod_broke
    m.update(0.2, np.array([a, a + [0, 0.5, 0]]), [LEVEL, LEVEL], None,
             [(np.array([a, a + [0, 0.5, 0]]), np.array([a, a + [0, 0.5, 0]]))])
    s = m.summary()
    assert s.rod_broke and s.rod_error_m == pytest.approx(0.0)        # latched
    assert s.max_rod_error_m == pytest.approx(0.02)


def test_arrival_needs_dwell():
    m = _monitor(goal_tolerance_m=0.1, arrival_dwell_s=0.5)
    at_goal = np.array([[1.05, 0, 1], [1, 0.5, 1.05]])
    m.update(0.0, np.array([[0, 0, 1], [0, 0.5, 1]]), [LEVEL, LEVEL])
    m.update(1.0, at_goal, [LEVEL, LEVEL])
    m.update(1.3, at_goal, [LEVEL, LEVEL])
    m.update(1.4, at_goal + [0.2, 0, 0], [LEVEL, LEVEL])     # leaves: restart
    assert not m.arrived
    for t in (2.0, 2.3, 2.49):
        m.update(t, at_goal, [LEVEL, LEVEL])
    assert not m.arrived
    m.update(2.5, at_goal, [LEVEL, LEVEL])
    assert m.arrived and m.summary().arrival_time_s == pytest.approx(2.0)


@pytest.mark.parametrize("z, deg, reason", [(0.01, 0, "below"), (1.0, 85, "tilted"),
                                            (1.0, 70, None)])
def test_crash_detection(z, deg, reason):
    m = _monitor()
    m.update(0.0, np.array([[0, 0, 1], [0, 0.5, z]]), [LEVEL, _tilted(deg)])
    s = m.summary()
    assert s.crashed == (reason is not None)
    if reason:
        assert reason in s.crash_reason and "cf2" in s.crash_reason


def test_summary_dict_has_the_documented_keys():
    m = _monitor()
    m.update(0.0, np.array([[0, 0, 1], [0, 0.5, 1]]), [LEVEL, LEVEL],
             np.array([[5, 5, 1], [6, 6, 1]]))
    d = m.summary().to_dict()
    for key in ("arrived", "arrival_time_s", "min_clearance_m", "min_human_distance_m",
                "max_rod_error_m", "rod_broke", "crashed", "sim_time_s"):
        assert key in d
    import json
    json.dumps(d)
    json.dumps(m.snapshot())


def test_rod_force_is_the_larger_joint_load_and_its_maximum_latches():
    m = _monitor()
    pts = np.array([[0, 0, 1.0], [0, 0.5, 1.0]])
    drones = np.array([[0, 0, 1], [0, 0.5, 1]])
    assert m.summary().rod_force_n is None and m.snapshot()["max_rod_force_n"] is None
    m.update(0.0, drones, [LEVEL, LEVEL], None, [(pts, pts)], [[[0, 0.03, 0.04], [0, 0, 0.049]]])
    assert m.rod_force == pytest.approx(0.05)                    # |(0, 0.03, 0.04)|
    m.update(0.1, drones, [LEVEL, LEVEL], None, [(pts, pts)], [[[0, 0, 0.049], [0, 0, 0.049]]])
    s = m.summary()
    assert s.rod_force_n == pytest.approx(0.049) and s.max_rod_force_n == pytest.approx(0.05)
    snap = m.snapshot()
    assert snap["rod_force_n"] == 0.049 and snap["max_rod_force_n"] == 0.05
    assert "max_rod_force_n" in s.to_dict()


EPS = 1e-6
R = 0.6          # the humans' physical (cylinder) radius in _monitor()


def _near_h1(distance, z=1.0):
    """cf1 at ``distance`` m (horizontal) from h1's axis at height ``z``; cf2 far away."""
    m = _monitor()
    humans = np.array([[0.0, 0.0, 1.0], [10.0, 10.0, 1.0]])
    m.update(0.0, np.array([[distance, 0.0, z], [-5.0, 0.0, 1.0]]), [LEVEL, LEVEL], humans)
    return m.summary()


@pytest.mark.parametrize("distance, violated", [(R - EPS, True), (R, False), (R + EPS, False)])
def test_clearance_violation_is_flagged_at_the_physical_radius(distance, violated):
    s = _near_h1(distance)
    assert s.clearance_violated is violated
    assert s.min_clearance_m == pytest.approx(distance, abs=1e-12)
    assert s.min_clearance_margin_m == pytest.approx(distance - R, abs=1e-12)


@pytest.mark.parametrize("z, violated", [(2.0 - EPS, True), (2.0, False)])
def test_clearance_violation_ends_at_the_cylinder_top(z, violated):
    assert _near_h1(0.3, z=z).clearance_violated is violated


def test_clearance_uses_each_humans_own_radius_and_latches():
    m = SafetyMonitor(MonitorConfig(), ["cf1"], {"cf1": None}, ["h1", "h2"], [0.3, 0.9],
                      [2.0, 2.0])
    humans = np.array([[0.0, 0.0, 1.0], [3.0, 0.0, 1.0]])
    m.update(0.0, np.array([[0.7, 0.0, 1.0]]), [LEVEL], humans)      # 0.7 from h1 (r 0.3)
    assert not m.summary().clearance_violated
    assert m.summary().min_clearance_margin_m == pytest.approx(0.4)
    m.update(0.1, np.array([[2.2, 0.0, 1.0]]), [LEVEL], humans)      # 0.8 from h2 (r 0.9)
    s = m.summary()
    assert s.clearance_violated and s.min_clearance_margin_m == pytest.approx(-0.1)
    m.update(0.2, np.array([[1.5, 0.0, 1.0]]), [LEVEL], humans)      # clear of both again
    s = m.summary()
    assert s.clearance_violated and s.min_clearance_m == pytest.approx(0.7)     # latched
    assert s.min_clearance_margin_m == pytest.approx(-0.1)
    assert s.min_human_distance_m == pytest.approx(3.0)


@pytest.mark.parametrize("z, crashed", [(0.03 - EPS, True), (0.03, False)])
def test_crash_height_boundary(z, crashed):
    m = _monitor(crash_height_m=0.03)
    m.update(0.0, np.array([[0, 0, 1], [0, 0.5, z]]), [LEVEL, LEVEL])
    assert m.summary().crashed is crashed


@pytest.mark.parametrize("deg, crashed", [(60.0 + 1e-4, True), (60.0 - 1e-4, False)])
def test_crash_tilt_boundary(deg, crashed):
    m = _monitor(crash_tilt_rad=math.radians(60.0))
    m.update(0.0, np.array([[0, 0, 1], [0, 0.5, 1]]), [_tilted(deg), LEVEL])
    s = m.summary()
    assert s.crashed is crashed
    assert (s.crash_reason is not None and "cf1 tilted" in s.crash_reason) is crashed


def test_a_crash_latches_with_its_first_reason():
    m = _monitor()
    m.update(0.0, np.array([[0, 0, 0.01], [0, 0.5, 1]]), [LEVEL, LEVEL])
    m.update(0.1, np.array([[0, 0, 1], [0, 0.5, 1]]), [LEVEL, _tilted(89)])
    s = m.summary()
    assert s.crashed and "cf1 below" in s.crash_reason


@pytest.mark.parametrize("separation, broke", [(0.03 + EPS, True), (0.03 - EPS, False)])
def test_rod_break_boundary(separation, broke):
    m = _monitor(rod_break_m=0.03)
    drones = np.array([[0, 0, 1.0], [0, 0.5, 1.0]])
    rod = drones + [[0, 0, separation], [0, 0, 0]]
    m.update(0.0, drones, [LEVEL, LEVEL], None, [(drones, rod)])
    assert m.rod_broke is broke
    assert m.summary().max_pivot_separation_m == pytest.approx(separation)


@pytest.mark.parametrize("error, arrived", [(0.25, True), (0.25 + EPS, False)])
def test_goal_tolerance_boundary(error, arrived):
    # 1.25 - 1 is exactly 0.25 in binary: the boundary itself counts as arrived
    m = _monitor(goal_tolerance_m=0.25, arrival_dwell_s=0.0)
    m.update(0.0, np.array([[1 + error, 0, 1], [1, 0.5, 1]]), [LEVEL, LEVEL])
    assert m.arrived is arrived


def _reference_distances(drones, humans):
    """Horizontal drone-axis and axis-axis distances by broadcasting (the definition)."""
    dh = np.linalg.norm(drones[:, None, :2] - humans[None, :, :2], axis=2)
    hh = np.linalg.norm(humans[:, None, :2] - humans[None, :, :2], axis=2)
    return dh, hh[np.triu_indices(len(humans), k=1)]


@pytest.mark.parametrize("seed", range(6))
def test_distances_away_from_the_origin_match_the_definition(seed):
    # every body off the origin and off the axes, asymmetric: a sign flip in
    # any coordinate difference (px + x, hy[i] + hy[j], ...) changes a minimum
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-8, 8, size=2)
    drones = np.column_stack([centre + rng.uniform(-2, 2, size=(2, 2)), rng.uniform(0.5, 2.5, 2)])
    humans = np.column_stack([centre + rng.uniform(-2, 2, size=(3, 2)), np.ones(3)])
    radii, heights = rng.uniform(0.2, 1.0, 3), rng.uniform(1.0, 2.0, 3)
    m = SafetyMonitor(MonitorConfig(), ["cf1", "cf2"], {}, ["h1", "h2", "h3"], radii, heights)
    m.update(0.0, drones, [LEVEL, LEVEL], humans)
    dh, hh = _reference_distances(drones, humans)
    s = m.summary()
    assert s.min_clearance_m == pytest.approx(dh.min(), abs=1e-12)
    assert s.min_clearance_margin_m == pytest.approx((dh - radii).min(), abs=1e-12)
    assert s.min_human_distance_m == pytest.approx(hh.min(), abs=1e-12)
    inside = (dh < radii) & (drones[:, 2:3] < heights)
    assert s.clearance_violated is bool(inside.any())


@pytest.mark.parametrize("offset", [(3.0, 0.0), (0.0, -4.0), (-2.5, 1.5)])
def test_a_violation_off_the_origin_is_flagged_and_a_mirror_image_is_not(offset):
    # a drone 0.3 m from a human at (ox, oy) is inside; mirrored through the
    # origin (what px + x would measure) it is not: both must be told apart
    ox, oy = offset
    humans = np.array([[ox, oy, 1.0], [ox + 5.0, oy + 5.0, 1.0]])
    m = SafetyMonitor(MonitorConfig(), ["cf1"], {}, ["h1", "h2"], [0.6, 0.6], [2.0, 2.0])
    m.update(0.0, np.array([[ox + 0.3, oy, 1.0]]), [LEVEL], humans)
    s = m.summary()
    assert s.clearance_violated and s.min_clearance_m == pytest.approx(0.3)
    m2 = SafetyMonitor(MonitorConfig(), ["cf1"], {}, ["h1", "h2"], [0.6, 0.6], [2.0, 2.0])
    m2.update(0.0, np.array([[-ox + 0.3, -oy, 1.0]]), [LEVEL], humans)
    assert not m2.summary().clearance_violated
    assert m2.summary().min_human_distance_m == pytest.approx(math.hypot(5.0, 5.0))


# ---------------------------------------------- reports and latches (mutation audit)
def test_a_fresh_monitor_reports_nothing_measured():
    m = SafetyMonitor(MonitorConfig(), ["cf1"], {"cf1": (1, 0, 1)})
    s = m.summary()
    assert s.sim_time_s == 0.0 and s.arrival_time_s is None and s.crash_reason is None
    assert m.rods == [] and not s.arrived and s.phases == {}
    m.update(0.5, np.array([[0.0, 0.0, 1.0]]), [LEVEL])
    s = m.summary()             # no humans, no rod: None, never inf
    assert s.min_clearance_m is None and s.min_clearance_margin_m is None
    assert s.min_human_distance_m is None and s.rod_error_m is None
    assert s.sim_time_s == 0.5 and s.arrived is False and s.crash_reason is None


def test_snapshot_is_the_summary_rounded_under_the_published_keys():
    m = _monitor(goal_tolerance_m=0.01)
    drones = np.array([[0.1234567, 0.0, 1.0], [0.0, 0.5123456, 1.0]])
    humans = np.array([[1.7654321, 0.3, 1.0], [-2.2222222, 1.1111111, 1.0]])
    pivots = [(drones, drones + [[0, 0, 0.0123456], [0, 0, 0]])]
    m.update(1.23456789, drones, [LEVEL, LEVEL], humans, pivots,
             [[[0, 0.0312345, 0.04], [0, 0, 0.049]]], {"cf1": "streaming", "cf2": "hold"})
    s, snap = m.summary(), m.snapshot()

    def r5(v):
        return round(float(v), 5)
    want = {"t": round(1.23456789, 4),
            "min_clearance_m": r5(s.min_clearance_m),
            "min_clearance_margin_m": r5(s.min_clearance_margin_m),
            "min_human_distance_m": r5(s.min_human_distance_m),
            "min_drone_distance_m": r5(s.min_drone_distance_m),
            "drone_distances_m": {"cf1-cf2": r5(s.drone_distances_m["cf1-cf2"])},
            "contacts": [], "left_arena": None, "arena_exits": {},
            "rods": {"rod:cf1-cf2": {k: r5(v) if isinstance(v, float) else v
                                     for k, v in s.rods["rod:cf1-cf2"].items()}},
            "rod_error_m": r5(s.rod_error_m), "max_rod_error_m": r5(s.max_rod_error_m),
            "rod_broke": s.rod_broke, "rod_force_n": r5(s.rod_force_n),
            "max_rod_force_n": r5(s.max_rod_force_n),
            "max_rod_force_flight_n": r5(s.max_rod_force_flight_n),
            "goal_error_m": [round(float(e), 4) for e in m.goal_errors],
            "arrived": False, "crashed": False, "crash_reason": None,
            "phases": {"cf1": "streaming", "cf2": "hold"},
            "phase_since": {"cf1": 1.2346, "cf2": 1.2346}}
    assert snap == want
    # nobody on the floor: the in-flight load is the load
    assert s.max_rod_force_flight_n == s.max_rod_force_n
    assert s.phases == {"cf1": "streaming", "cf2": "hold"} and s.sim_time_s == 1.23456789
    assert s.phase_log == {"cf1": [{"phase": "streaming", "t": 1.2346}],
                           "cf2": [{"phase": "hold", "t": 1.2346}]}


def test_tilt_exactly_at_the_limit_is_not_a_crash():
    from potgame_sim.rotations import tilt_angle
    r = _tilted(61.0)
    m = _monitor(crash_tilt_rad=float(tilt_angle(r)))
    m.update(0.0, np.array([[0, 0, 1], [0, 0.5, 1]]), [r, LEVEL])
    assert not m.summary().crashed


def test_a_watchdog_cut_is_named_in_the_crash_reason():
    m = _monitor(crash_height_m=0.03)
    m.update(0.0, np.array([[0, 0, 1], [0, 0.5, 0.01]]), [LEVEL, LEVEL],
             phases={"cf1": "streaming", "cf2": "motors_off"})
    reason = m.summary().crash_reason
    assert reason.startswith("cf2 below 0.03 m") and reason.endswith(
        "motors stopped by the firmware watchdog (2 s without a streamed setpoint)")


@pytest.mark.parametrize("arrived, phases, landed", [
    (True, {"cf1": "landed", "cf2": "landed"}, True),
    (True, {"cf1": "landed", "cf2": "landing"}, False),
    (False, {"cf1": "landed", "cf2": "landed"}, False),
    (True, {"cf1": "landed"}, False),
])
def test_all_landed_after_arrival_needs_both(arrived, phases, landed):
    m = _monitor(goal_tolerance_m=0.1, arrival_dwell_s=0.0)
    at = np.array([[1, 0, 1], [1, 0.5, 1]]) if arrived else np.array([[5, 0, 1], [5, 0.5, 1]])
    m.update(0.0, at, [LEVEL, LEVEL], phases=phases)
    assert m.all_landed_after_arrival() is landed


def test_no_drones_have_not_landed():
    m = SafetyMonitor(MonitorConfig(), [], {})
    m.arrived = True                  # vacuous arrival: still not "all landed"
    assert m.all_landed_after_arrival() is False


def test_rod_maxima_keep_the_largest_and_the_break_is_strictly_beyond_the_limit():
    drones = np.array([[1.0, -2.0, 1.0], [1.0, -1.5, 1.0]])
    rod = drones + [[0.004, 0.0, 0.003], [0.0, 0.0, 0.0]]
    sep = float(np.linalg.norm(drones - rod, axis=1).max())
    m = _monitor(rod_break_m=sep)
    m.update(0.0, drones, [LEVEL, LEVEL], None, [(drones, rod)])
    assert not m.rod_broke                                   # exactly at the limit
    m.update(0.1, drones, [LEVEL, LEVEL], None, [(drones, drones)])
    assert m.summary().max_pivot_separation_m == pytest.approx(sep) and m.rods[0].separation == 0


def test_arrival_is_the_first_one_and_goal_errors_keep_updating_after_it():
    m = _monitor(goal_tolerance_m=0.1, arrival_dwell_s=0.5)
    at_goal = np.array([[1.0, 0.0, 1.0], [1.0, 0.5, 1.0]])
    m.update(0.0, at_goal, [LEVEL, LEVEL])
    m.update(0.5 - 1e-9, at_goal, [LEVEL, LEVEL])           # dwell met within 1e-9
    assert m.arrived and m.arrival_time == 0.0
    away = at_goal + [[0.3, -0.4, 0.0], [0.0, 0.0, 1.2]]
    m.update(1.0, away, [LEVEL, LEVEL])
    np.testing.assert_allclose(m.goal_errors, [0.5, 1.2])
    assert m.snapshot()["goal_error_m"] == [0.5, 1.2]
    for t in (2.0, 3.0):
        m.update(t, at_goal, [LEVEL, LEVEL])
    assert m.arrived and m.summary().arrival_time_s == 0.0


def test_rod_load_in_flight_leaves_out_the_floor_phases():
    """Lifting the rod off the floor is not flight: its load counts only in max_rod_force_n."""
    m = _monitor(goal_tolerance_m=0.01)
    drones = np.array([[0.0, 0.0, 0.02], [0.5, 0.0, 0.02]])
    pivots = [(drones, drones)]
    m.update(0.1, drones, [LEVEL, LEVEL], None, pivots, [[[0, 0, 0.3], [0, 0, 0.2]]],
             {"cf1": "taking_off", "cf2": "streaming"})
    assert m.summary().max_rod_force_n == pytest.approx(0.3)
    assert m.summary().max_rod_force_flight_n is None
    m.update(0.2, drones + [0, 0, 1], [LEVEL, LEVEL], None, [(drones + [0, 0, 1],) * 2],
             [[[0, 0, 0.05], [0, 0, 0.04]]], {"cf1": "streaming", "cf2": "streaming"})
    s = m.summary()
    assert s.max_rod_force_n == pytest.approx(0.3)
    assert s.max_rod_force_flight_n == pytest.approx(0.05)


# ---------------------------------------------- several rods, drone pairs, contacts, arena
def test_drone_distances_per_pair_and_overall_match_a_hand_computation():
    m = SafetyMonitor(MonitorConfig(), ["cf1", "cf2", "cf3"], {})
    m.update(0.0, np.array([[0, 0, 1], [3, 4, 1], [0, 0, 3]]), [LEVEL] * 3)
    m.update(0.1, np.array([[0, 0, 1], [1, 2, 3], [6, 8, 1]]), [LEVEL] * 3)
    s = m.summary()
    # cf1-cf2: min(5, 3); cf1-cf3: min(2, 10); cf2-cf3: min(sqrt(9 + 16 + 4), sqrt(25 + 36 + 4))
    assert s.drone_distances_m == pytest.approx({"cf1-cf2": 3.0, "cf1-cf3": 2.0,
                                                 "cf2-cf3": math.sqrt(29.0)})
    assert s.min_drone_distance_m == pytest.approx(2.0)
    assert m.snapshot()["min_drone_distance_m"] == 2.0


def test_one_drone_has_no_drone_distance():
    m = SafetyMonitor(MonitorConfig(), ["cf1"], {})
    m.update(0.0, np.array([[0, 0, 1]]), [LEVEL])
    assert m.summary().min_drone_distance_m is None and m.summary().drone_distances_m == {}


def test_each_rod_is_watched_on_its_own_and_the_old_keys_are_the_aggregate():
    rods = [RodConfig(("cf1", "cf2"), length=0.5), RodConfig(("cf3", "cf4"), length=0.4)]
    m = SafetyMonitor(MonitorConfig(rod_break_m=0.03), ["cf1", "cf2", "cf3", "cf4"], {},
                      rods=rods)
    pos = np.array([[0, 0, 1], [0, 0.51, 1], [2, 0, 1], [2, 0.4, 1]], dtype=float)
    pivots = [(pos[:2], pos[:2]), (pos[2:], pos[2:] + [[0, 0, 0.05], [0, 0, 0]])]
    forces = [[[0, 0, 0.05], [0, 0, 0.05]], [[0, 0, 0.2], [0, 0, 0.1]]]
    m.update(0.0, pos, [LEVEL] * 4, None, pivots, forces)
    s = m.summary()
    a, b = s.rods["rod:cf1-cf2"], s.rods["rod:cf3-cf4"]
    assert a["error_m"] == pytest.approx(0.01) and not a["broke"]
    assert b["error_m"] == pytest.approx(0.0) and b["broke"]             # 5 cm at one end
    assert a["max_force_n"] == pytest.approx(0.05) and b["max_force_n"] == pytest.approx(0.2)
    assert b["drones"] == ["cf3", "cf4"] and b["length_m"] == 0.4
    assert s.rod_error_m == pytest.approx(0.01) and s.rod_broke
    assert s.max_rod_force_n == pytest.approx(0.2)
    assert s.max_pivot_separation_m == pytest.approx(0.05)


def test_rod_load_in_flight_counts_only_the_rods_own_drones():
    rods = [RodConfig(("cf1", "cf2")), RodConfig(("cf3", "cf4"))]
    m = SafetyMonitor(MonitorConfig(), ["cf1", "cf2", "cf3", "cf4"], {}, rods=rods)
    pos = np.zeros((4, 3)) + [0, 0, 1]
    m.update(0.0, pos, [LEVEL] * 4, None, None, [[[0, 0, 0.1]] * 2, [[0, 0, 0.2]] * 2],
             {"cf1": "streaming", "cf2": "streaming", "cf3": "landing", "cf4": "streaming"})
    s = m.summary()
    assert s.rods["rod:cf1-cf2"]["max_force_flight_n"] == pytest.approx(0.1)
    assert s.rods["rod:cf3-cf4"]["max_force_flight_n"] is None
    assert s.max_rod_force_flight_n == pytest.approx(0.1)


def test_contacts_keep_the_first_time_of_each_pair():
    m = _monitor()
    pos = np.array([[0, 0, 1], [0, 0.5, 1]])
    m.update(0.1, pos, [LEVEL, LEVEL], contacts=[("cf1", "h1")])
    m.update(0.2, pos, [LEVEL, LEVEL], contacts=[("cf1", "h1"), ("rod:cf1-cf2", "h2")])
    m.update(0.3, pos, [LEVEL, LEVEL])
    assert m.summary().contacts == [["cf1", "h1", 0.1], ["rod:cf1-cf2", "h2", 0.2]]


BOX = ((-1.0, -2.0, 0.5), (1.0, 2.0, 2.0))
HALF = (0.06, 0.0125)


def _arena_monitor():
    return SafetyMonitor(MonitorConfig(), ["cf1", "cf2"], {},
                         arenas=[ArenaConfig(("cf1",), *BOX)], drone_half_extents=HALF)


@pytest.mark.parametrize("axis, side, face", [(0, 0, "x_min"), (0, 1, "x_max"), (1, 0, "y_min"),
                                              (1, 1, "y_max"), (2, 0, "z_min"), (2, 1, "z_max")])
@pytest.mark.parametrize("beyond", [EPS, -EPS])
def test_arena_exit_is_the_body_crossing_a_face(axis, side, face, beyond):
    """The body's edge (centre +- 0.06 m horizontally, +- 0.0125 m vertically) just out / in."""
    half = HALF[0] if axis < 2 else HALF[1]
    p = np.array([0.0, 0.0, 1.0])
    wall = BOX[side][axis]
    if side == 0:
        p[axis] = wall + half - beyond          # body's low edge at wall - beyond
    else:
        p[axis] = wall - half + beyond          # body's high edge at wall + beyond
    m = _arena_monitor()
    m.update(0.0, np.array([[0.0, 0.0, 1.0]]).repeat(2, axis=0), [LEVEL] * 2)
    far = np.array([[5.0, 5.0, 5.0]])            # cf2 is in no arena: never an exit
    m.update(0.25, np.vstack([p, far]), [LEVEL] * 2)
    s = m.summary()
    if beyond > 0:
        assert s.left_arena and s.arena_exits == {"cf1": {"t": 0.25, "face": face}}
    else:
        assert s.left_arena is False and s.arena_exits == {}


def test_arena_exit_latches_the_first_time_and_face():
    m = _arena_monitor()
    m.update(0.1, np.array([[1.5, 0.0, 1.0], [0, 0, 1]]), [LEVEL] * 2)
    m.update(0.2, np.array([[0.0, 0.0, 3.0], [0, 0, 1]]), [LEVEL] * 2)
    assert m.summary().arena_exits == {"cf1": {"t": 0.1, "face": "x_max"}}


def test_the_most_crossed_face_names_a_corner_exit():
    m = _arena_monitor()
    m.update(0.1, np.array([[1.1, 2.5, 1.0], [0, 0, 1]]), [LEVEL] * 2)
    assert m.summary().arena_exits["cf1"]["face"] == "y_max"


def test_below_the_arena_floor_is_no_exit_while_on_the_ground():
    m = _arena_monitor()
    on_floor = np.array([[0.0, 0.0, 0.02], [0, 0, 1]])
    m.update(0.0, on_floor, [LEVEL] * 2, phases={"cf1": "on_ground", "cf2": "streaming"})
    m.update(0.1, on_floor, [LEVEL] * 2, phases={"cf1": "taking_off", "cf2": "streaming"})
    assert m.summary().arena_exits == {}
    m.update(0.2, on_floor + [0, 0, 0.2], [LEVEL] * 2,
             phases={"cf1": "streaming", "cf2": "streaming"})
    assert m.summary().arena_exits == {"cf1": {"t": 0.2, "face": "z_min"}}


def test_without_an_arena_left_arena_is_none():
    assert _monitor().summary().left_arena is None and _monitor().snapshot()["left_arena"] is None
