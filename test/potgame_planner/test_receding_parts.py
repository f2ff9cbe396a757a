"""Parts of the receding-horizon planner: config, estimator, plans and setpoints, swept keep-out."""
import math

import casadi as ca
import numpy as np
import pytest

from potgame_planner.estimation import (HumanEstimator, PoseSample, pose_problem,
                                        quaternion_to_euler, yaw_to_quaternion)
from potgame_planner.receding import (LookaheadClearance, PlannerConfig, PlannerConfigError,
                                      build_problem)
from potgame_planner.dynamics import make_dynamics
from potgame_planner.setpoints import Plan, sample


# ------------------------------------------------------------------ config
def test_config_defaults_validate():
    cfg = PlannerConfig().validate()
    assert cfg.period_s == 0.1 and cfg.setpoint_rate_hz >= 10
    assert cfg.certify and not cfg.certify_fresh_start      # in flight, from the plan


@pytest.mark.parametrize("key, value, fragment", [
    ("period_s", -1.0, "period_s"),
    ("period_s", "fast", "period_s: expected a number"),
    ("setpoint_rate_hz", 5.0, "setpoint_rate_hz: must be >= 10"),
    ("human_model", "polite", "human_model"),
    ("backend", "snopt", "backend"),
    ("goals", [1.0, 2.0, 3.0], "goals"),
    ("human_R", [1.0], "human_R"),
    ("drones", ["cf1", "cf1"], "drones"),
    ("certify", "yes", "certify: expected true or false"),
    ("certify_fresh_start", 1.5, "certify_fresh_start: expected true or false"),
    ("command", "velocity", "command"),
    ("command_interface", "crazyswarm", "command_interface: must be one of"),
    ("no_such_field", 1, "no_such_field: unknown parameter"),
])
def test_config_errors_name_the_field(key, value, fragment):
    with pytest.raises(PlannerConfigError) as e:
        PlannerConfig.from_dict({key: value})
    assert fragment in str(e.value)
    assert str(e.value).startswith(key)


def test_config_accepts_ints_for_floats():
    cfg = PlannerConfig.from_dict({"period_s": 1, "goals": [2, 0, 1, 0, 2, 1, 1, 0]})
    assert cfg.period_s == 1.0 and isinstance(cfg.goals[0], float)


def test_config_names_checked_against_the_scenario(rod_two_humans):
    with pytest.raises(PlannerConfigError, match=r"drones\[0\]: 'cf9' is not a drone"):
        build_problem(rod_two_humans, PlannerConfig(drones=["cf9"]))
    with pytest.raises(PlannerConfigError, match=r"humans\[0\]: 'cf1' is not a human"):
        build_problem(rod_two_humans, PlannerConfig(humans=["cf1"]))


def test_problem_inflates_keepout_and_drops_unplanned_agents(rod_two_humans):
    cfg = PlannerConfig(humans=["h1"], keepout_margin_m=0.2, human_lookahead_s=0.0)
    prob = build_problem(rod_two_humans, cfg)
    assert prob.humans == ("h1",)
    assert [a.name for a in prob.spec.agents] == ["cf1", "cf2", "h1"]
    cyl = [c for c in prob.spec.constraints if c.type == "cylinder_clearance"]
    assert len(cyl) == 1 and cyl[0].around == ["h1"]
    assert cyl[0].radius == pytest.approx(math.sqrt(0.4) + 0.2, abs=1e-9)
    # the human-human min distance needs two humans: dropped
    assert not [c for c in prob.spec.constraints if c.type == "min_distance"]
    # the scenario itself is untouched
    assert [c.radius for c in rod_two_humans.constraints if c.type == "cylinder_clearance"] \
        == [pytest.approx(0.6324555320)]


# --------------------------------------------------------------- estimation
def test_pose_problem_names_the_field():
    assert pose_problem([0, 0, 1], [0, 0, 0, 1]) is None
    assert "position" in pose_problem([0, float("nan"), 1], [0, 0, 0, 1])
    assert "orientation" in pose_problem([0, 0, 1], [0, 0, 0, float("inf")])
    assert "norm" in pose_problem([0, 0, 1], [0, 0, 0, 0])
    assert "stamp" in pose_problem([0, 0, 1], [0, 0, 0, 1], stamp=float("nan"))


def test_quaternion_roundtrip():
    for yaw in (-3.0, -0.5, 0.0, 1.2, 3.1):
        r, p, y = quaternion_to_euler(yaw_to_quaternion(yaw))
        assert abs(r) < 1e-12 and abs(p) < 1e-12 and y == pytest.approx(yaw)


def test_human_heading_and_speed_from_successive_poses():
    est = HumanEstimator(tau_s=0.15, min_speed_mps=0.15)
    heading = math.radians(30.0)
    v = 1.2 * np.array([math.cos(heading), math.sin(heading), 0.0])
    # first pose faces the other way: its yaw is the heading until motion is seen
    est.update(PoseSample(0.0, [0.0, 0.0, 1.0], yaw_to_quaternion(math.pi)))
    assert est.heading == pytest.approx(math.pi)
    for k in range(1, 20):
        est.update(PoseSample(0.1 * k, v * 0.1 * k + [0, 0, 1.0], yaw_to_quaternion(math.pi)))
    assert est.heading == pytest.approx(heading, abs=1e-6)
    assert est.speed == pytest.approx(1.2, rel=1e-6)
    state = est.state(height=1.0)
    assert state[2] == 1.0 and state[3] == pytest.approx(heading)
    # standing still: the speed decays, the heading is held
    p_last = est.last.position.copy()
    for k in range(20, 40):
        est.update(PoseSample(0.1 * k, p_last, yaw_to_quaternion(0.0)))
    assert est.speed < 0.15
    assert est.heading == pytest.approx(heading, abs=1e-6)


def test_human_estimator_filters_noise_and_ignores_duplicates():
    rng = np.random.default_rng(1)
    est = HumanEstimator(tau_s=0.3)
    for k in range(60):
        t = 0.1 * k
        p = np.array([0.0, 1.0 * t, 1.0]) + rng.normal(0, 0.01, 3)
        est.update(PoseSample(t, p))
        assert not est.update(PoseSample(t, p + 1.0))      # same stamp: ignored
    assert est.heading == pytest.approx(math.pi / 2, abs=0.05)
    assert est.speed == pytest.approx(1.0, abs=0.1)


# ------------------------------------------------------- plans and setpoints
def _plan(t0=10.0, dt=0.1):
    # a drone moving +x at 1 m/s for two steps, then +y at 2 m/s for two steps
    U = np.zeros((4, 6))
    U[:2, 0] = 1.0
    U[2:, 1] = 2.0
    X = np.zeros((5, 6))
    X[0] = [0.0, 0.0, 1.0, 0.0, 0.0, 0.5]
    for k in range(4):
        X[k + 1] = X[k] + dt * U[k]
    return Plan(t0, dt, {"cf1": X}, {"cf1": U})


def test_setpoint_interpolates_position_and_uses_input_velocity():
    plan = _plan()
    sp = sample(plan, "cf1", 10.05)
    assert np.allclose(sp.position, [0.05, 0.0, 1.0])
    assert np.allclose(sp.velocity, [1.0, 0.0, 0.0])
    assert sp.yaw == pytest.approx(0.5)
    sp = sample(plan, "cf1", 10.25)
    assert np.allclose(sp.position, [0.2, 0.1, 1.0])
    assert np.allclose(sp.velocity, [0.0, 2.0, 0.0])
    # acceleration: slope of the velocity through the step midpoints 0.15 -> 0.25 s
    sp = sample(plan, "cf1", 10.2)
    assert np.allclose(sp.acceleration, [-10.0, 20.0, 0.0])
    sp = sample(plan, "cf1", 10.2, max_accel=3.0, max_speed=1.5)
    assert np.linalg.norm(sp.acceleration) == pytest.approx(3.0)
    sp = sample(plan, "cf1", 10.35, max_speed=1.5)
    assert np.linalg.norm(sp.velocity) == pytest.approx(1.5)


def test_setpoint_past_the_end_hovers_at_the_last_state():
    plan = _plan()
    assert plan.end == pytest.approx(10.4) and plan.covers(10.39) and not plan.covers(10.4)
    sp = sample(plan, "cf1", 11.0)
    assert np.allclose(sp.position, plan.states["cf1"][-1, :3])
    assert np.allclose(sp.velocity, 0) and np.allclose(sp.acceleration, 0)


def test_shift_drops_elapsed_steps_and_repeats_the_last():
    plan = _plan()
    X, U = plan.states["cf1"], plan.inputs["cf1"]
    states, inputs = plan.shifted(1)
    assert np.allclose(states["cf1"][:4], X[1:]) and np.allclose(states["cf1"][4], X[4])
    assert np.allclose(inputs["cf1"][:3], U[1:]) and np.allclose(inputs["cf1"][3], U[3])
    x0 = np.arange(6.0)
    states, inputs = plan.shifted(2, {"cf1": x0})
    assert np.allclose(states["cf1"][0], x0)
    assert np.allclose(states["cf1"][1:3], X[3:]) and np.allclose(states["cf1"][3:], X[4])
    states, inputs = plan.shifted(99)          # clipped to T: all the last state
    assert np.allclose(states["cf1"], X[4]) and np.allclose(inputs["cf1"], U[3])
    assert states["cf1"].shape == X.shape and inputs["cf1"].shape == U.shape


def test_shift_with_dynamics_rolls_the_tail_out_with_the_last_input():
    plan = _plan()
    X, U = plan.states["cf1"], plan.inputs["cf1"]
    f = make_dynamics("integrator", 6).discrete(plan.dt)
    states, inputs = plan.shifted(2, dynamics={"cf1": f})
    assert np.allclose(states["cf1"][:3], X[2:])
    # the two new states continue at the last velocity (+y at 2 m/s)
    assert np.allclose(states["cf1"][3], X[4] + 0.1 * U[3])
    assert np.allclose(states["cf1"][4], X[4] + 0.2 * U[3])
    assert np.allclose(inputs["cf1"][2:], U[3])
    # the guess satisfies the model at every stage: no multiple-shooting defect
    for k in range(plan.horizon):
        x_next = np.asarray(f(states["cf1"][k], inputs["cf1"][k])).ravel()
        assert np.allclose(x_next, states["cf1"][k + 1])


# ---------------------------------------------------------- swept keep-out
def test_lookahead_clearance_rows_match_the_swept_discs(rod_two_humans):
    prob = build_problem(rod_two_humans, PlannerConfig(human_lookahead_s=2.0,
                                                       human_lookahead_points=4,
                                                       human_lookahead_min_speed_mps=0.0))
    con = next(c for c in prob.game.constraints
               if isinstance(c, LookaheadClearance) and c.a == "cf1" and c.around == "h1")
    assert con.stage == "input" and not con.equality
    xd = ca.DM([0.0, 0.0, 1.0, 0, 0, 0])
    ud = ca.DM([1.0, 0.0, 0.0, 0, 0, 0])           # drone next at (0.1, 0)
    xh = ca.DM([0.1, -3.0, 1.0, math.pi / 2])       # human walking +y at 1 m/s
    uh = ca.DM([1.0, 0.0])
    x = {"cf1": xd, "h1": xh}
    u = {"cf1": ud, "h1": uh}
    g = np.asarray(ca.evalf(con.expr(x, u))).ravel()
    r = con.radius
    centres = [(0.1, -3.0 + 0.1 + 0.5 * j) for j in range(1, 5)]   # 0.5 s spacing at 1 m/s
    want = [(r ** 2 - (0.1 - cx) ** 2 - (0.0 - cy) ** 2) / (2 * r) for cx, cy in centres]
    assert np.allclose(g, want)
    assert g[-1] < 0 < g[-1] + 1.0     # last disc centre 0.9 m away: outside (r ~ 0.78)


def test_lookahead_min_speed_keeps_a_sweep_for_standing_people(rod_two_humans):
    prob = build_problem(rod_two_humans, PlannerConfig(human_lookahead_s=2.0,
                                                       human_lookahead_points=2,
                                                       human_lookahead_min_speed_mps=1.0))
    con = next(c for c in prob.game.constraints if isinstance(c, LookaheadClearance))
    x = {con.a: ca.DM([0.0, 0.0, 1.0, 0, 0, 0]), con.around: ca.DM([0.0, -2.0, 1.0, math.pi / 2])}
    u = {con.a: ca.DM.zeros(6), con.around: ca.DM([0.0, 0.0])}   # the human stands
    g = np.asarray(ca.evalf(con.expr(x, u))).ravel()
    assert g[-1] > 0       # the disc 2 m ahead covers the drone: violated


def test_human_estimator_restarts_when_time_goes_backwards():
    est = HumanEstimator()
    q = np.array([0.0, 0.0, 0.0, 1.0])
    for k in range(5):
        est.update(PoseSample(10.0 + 0.1 * k, np.array([0.1 * k, 0.0, 1.0]), q))
    assert est.last.stamp == pytest.approx(10.4)
    # The simulator restarts: stamps begin again near 0 at another place.
    assert est.update(PoseSample(0.05, np.array([5.0, 5.0, 1.0]), q))
    assert est.last.stamp == 0.05
    assert np.allclose(est.state(1.0)[:2], [5.0, 5.0])


def test_planner_config_error_survives_pickling():
    # the solver worker process may hand errors back to the node
    import pickle
    err = pickle.loads(pickle.dumps(PlannerConfigError("period_s", "must be > 0")))
    assert isinstance(err, PlannerConfigError) and err.field == "period_s"
    assert str(err) == "period_s: must be > 0"
