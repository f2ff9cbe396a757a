"""The firmware commander: watchdog stages at 0.5 s and 2 s, hand-over, high-level moves."""
import numpy as np
import pytest

from potgame_sim.commander import Commander, CommanderMode
from potgame_sim.setpoint import Setpoint

P = np.array([1.0, 2.0, 1.0])


def _streaming(t_last=1.0):
    c = Commander(Setpoint.position_only(P))
    for k in range(21):
        assert c.feed_stream(Setpoint(P + [0.1 * k, 0, 0], velocity=[0.5, 0, 0]), 0.05 * k)
    return c


def test_watchdog_levels_at_half_a_second_and_cuts_the_motors_at_two():
    c = _streaming()                          # last setpoint at t = 1.0, z = 1.0
    here = np.array([3.2, 2.1, 0.95])
    assert c.output(1.5, here, 0.3).setpoint.velocity[0] == 0.5   # at 0.5 s: still streaming
    out = c.output(1.501, here, 0.3)
    assert c.mode is CommanderMode.WATCHDOG_LEVEL and out.level and not out.motors_off
    # x/y follow the drone (no x/y control), altitude is the last streamed one, yaw held
    np.testing.assert_allclose(out.setpoint.position, [3.2, 2.1, 1.0])
    assert out.setpoint.yaw == 0.3 and np.all(out.setpoint.velocity == 0)
    assert c.output(3.0, here, 0.3).level                         # exactly 2 s: still level
    out = c.output(3.001, here, 0.3)
    assert out.motors_off and out.setpoint is None and c.mode is CommanderMode.MOTORS_OFF
    assert (c.watchdog_levels, c.watchdog_shutdowns) == (1, 1)


def test_a_new_stream_recovers_from_the_level_stage():
    c = _streaming()
    c.output(1.6, P, 0.0)
    assert c.mode is CommanderMode.WATCHDOG_LEVEL
    assert c.feed_stream(Setpoint(P), 1.7)
    assert c.mode is CommanderMode.STREAMING and not c.output(1.75, P, 0.0).level


def test_notify_setpoints_stop_hands_over_to_a_hold_without_watchdog():
    c = _streaming()
    assert c.notify_setpoints_stop(1.0, remain_valid_ms=100)
    assert c.mode is CommanderMode.STREAMING                      # still valid for 0.1 s
    assert c.output(1.05, P, 0.0).setpoint.velocity[0] == 0.5
    here = np.array([3.1, 2.0, 1.02])
    out = c.output(1.1, here, 0.2)
    assert c.mode is CommanderMode.HIGH_LEVEL
    for t in (1.2, 2.5, 10.0):                                    # never levels, never cuts
        out = c.output(t, here + 0.05, 0.2)
        assert not out.level and not out.motors_off
        np.testing.assert_allclose(out.setpoint.position, here, atol=1e-12)
    assert (c.watchdog_levels, c.watchdog_shutdowns) == (0, 0)


def test_takeoff_go_to_and_land_are_smooth_and_land_ends_with_the_motors_off():
    c = Commander(Setpoint.position_only([0, 0, 0.015]), on_ground=True)
    assert c.output(0.0, [0, 0, 0.015], 0.0).motors_off
    assert c.takeoff(0.0, [0, 0, 0.015], 0.0, height=1.0, duration_s=2.0)[0]
    z = [c.output(t, [0, 0, 0], 0.0).setpoint.position[2] for t in np.linspace(0, 2, 21)]
    assert z[0] == pytest.approx(0.015) and z[-1] == pytest.approx(1.0)
    assert np.all(np.diff(z) >= 0)
    mid = c.output(1.0, [0, 0, 0.5], 0.0).setpoint
    assert mid.velocity[2] == pytest.approx(1.875 * 0.985 / 2.0)  # quintic peak speed
    assert c.output(5.0, [0, 0, 1.0], 0.0).setpoint.position[2] == pytest.approx(1.0)
    assert c.go_to(5.0, [0, 0, 1.0], 0.0, goal=[1, 0, 0], goal_yaw=0.0, duration_s=1.0,
                   relative=True)[0]
    np.testing.assert_allclose(c.output(6.5, [1, 0, 1], 0.0).setpoint.position, [1, 0, 1])
    assert c.land(7.0, [1, 0, 1], 0.0, height=0.0, duration_s=2.0)[0]
    assert c.output(8.0, [1, 0, 0.5], 0.0).setpoint.position[2] == pytest.approx(0.5)
    assert c.output(9.0, [1, 0, 0.0], 0.0).motors_off and c.mode is CommanderMode.LANDED
    ok, why = c.land(9.5, [1, 0, 0], 0.0, 0.0, 1.0)
    assert not ok and "landed" in why


def test_stream_preempts_a_high_level_move_and_bad_setpoints_are_refused():
    c = Commander(Setpoint.position_only(P))
    c.go_to(0.0, P, 0.0, goal=[5, 5, 1], goal_yaw=0.0, duration_s=3.0)
    assert not c.feed_stream(Setpoint([np.nan, 0, 1]), 0.5) and c.rejected == 1
    assert c.mode is CommanderMode.HIGH_LEVEL
    assert c.feed_stream(Setpoint(P), 0.6) and c.mode is CommanderMode.STREAMING
    np.testing.assert_allclose(c.output(0.7, P, 0.0).setpoint.position, P)


# ------------------------------------------------- properties (mutation audit)
from potgame_sim.commander import (SHUTDOWN_TIMEOUT_S, STABILIZE_TIMEOUT_S,  # noqa: E402
                                   _quintic, _Trajectory)

OFF = np.array([1.3, -2.7, 0.8])          # off the origin, every component different


def test_quintic_is_a_smooth_unit_step_clamped_outside_zero_to_one():
    assert _quintic(0.0) == (0.0, 0.0, 0.0)
    assert _quintic(1.0) == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    assert _quintic(-0.5) == _quintic(0.0) and _quintic(1.7) == _quintic(1.0)
    h = 1e-6
    for s in np.linspace(0.05, 0.95, 10):      # v = dp/ds, a = dv/ds
        (p0, v0, _), (p1, v1, _), (_, v, a) = _quintic(s - h), _quintic(s + h), _quintic(s)
        assert v == pytest.approx((p1 - p0) / (2 * h), rel=1e-6, abs=1e-6)
        assert a == pytest.approx((v1 - v0) / (2 * h), rel=1e-6, abs=1e-6)


def test_trajectory_feed_forward_is_the_time_derivative_of_its_position():
    traj = _Trajectory(OFF, OFF + [2.0, -1.0, 0.5], 0.4, -1.1, t0=3.0, duration=2.5,
                       kind="go_to")
    h = 1e-5
    for t in np.linspace(3.1, 5.4, 7):
        a, b, mid = traj.at(t - h), traj.at(t + h), traj.at(t)
        np.testing.assert_allclose(mid.velocity, (b.position - a.position) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(mid.acceleration, (b.velocity - a.velocity) / (2 * h),
                                   atol=1e-5)
        s = _quintic((t - 3.0) / 2.5)[0]          # yaw follows the same profile as position
        assert mid.yaw == pytest.approx(0.4 + s * (-1.1 - 0.4))
    assert traj.at(3.0).yaw == pytest.approx(0.4) and traj.at(5.5).yaw == pytest.approx(-1.1)
    assert not traj.done(5.5 - 1e-9) and traj.done(5.5)


@pytest.mark.parametrize("stab, shut", [(0.0, 2.0), (-0.1, 2.0), (1.0, 1.0), (2.0, 1.0)])
def test_watchdog_timeouts_must_be_ordered_and_positive(stab, shut):
    with pytest.raises(ValueError, match="^need 0 < stabilize_timeout_s < shutdown_timeout_s$"):
        Commander(Setpoint.position_only(P), stabilize_timeout_s=stab, shutdown_timeout_s=shut)


def test_defaults_are_the_firmware_timeouts_and_the_spawn_pose_is_held():
    c = Commander(Setpoint.position_only(OFF, yaw=0.7))
    assert (c.stabilize_timeout_s, c.shutdown_timeout_s) == (STABILIZE_TIMEOUT_S,
                                                             SHUTDOWN_TIMEOUT_S)
    out = c.output(0.3, OFF + 1.0, 0.0)
    assert c.mode is CommanderMode.HOLD_START and not out.level and not out.motors_off
    np.testing.assert_array_equal(out.setpoint.position, OFF)
    assert out.setpoint.yaw == 0.7
    assert c.phase(0.3) == "hold_start" and c.hold_position() is None
    assert c.streaming_since is None


def test_watchdog_stages_begin_strictly_after_their_timeouts():
    c = Commander(Setpoint.position_only(P))
    c.feed_stream(Setpoint(OFF), 0.0)        # silent time == now: no rounding
    assert not c.output(STABILIZE_TIMEOUT_S + 1e-9, OFF, 0.0).level
    assert c.mode is CommanderMode.STREAMING
    assert c.output(STABILIZE_TIMEOUT_S + 2e-9, OFF, 0.0).level
    assert not c.output(SHUTDOWN_TIMEOUT_S + 1e-9, OFF, 0.0).motors_off
    assert c.output(SHUTDOWN_TIMEOUT_S + 2e-9, OFF, 0.0).motors_off


def test_every_watchdog_stage_and_refusal_is_counted():
    c = Commander(Setpoint.position_only(P))
    t = 0.0
    for _ in range(2):                       # level, recover, level, fall, recover, fall
        c.feed_stream(Setpoint(OFF), t)
        c.output(t + 1.0, OFF, 0.0)
        c.output(t + 1.5, OFF, 0.0)          # still level: counted once per entry
        c.output(t + 3.0, OFF, 0.0)
        assert c.mode is CommanderMode.MOTORS_OFF
        t += 5.0
    assert (c.watchdog_levels, c.watchdog_shutdowns) == (2, 2)
    for k in range(3):
        assert not c.feed_stream(Setpoint(OFF, yaw=float("nan")), t + k)
    assert c.rejected == 3 and c.mode is CommanderMode.MOTORS_OFF
    assert c.streaming_since == pytest.approx(5.0)


def test_notify_setpoints_stop_only_while_streaming_and_the_hold_is_where_the_drone_is():
    c = Commander(Setpoint.position_only(P))
    assert not c.notify_setpoints_stop(0.0, 100)               # hold_start
    c.go_to(0.0, P, 0.0, OFF, 0.0, 1.0)
    assert not c.notify_setpoints_stop(0.5, 100) and c.mode is CommanderMode.HIGH_LEVEL
    c.feed_stream(Setpoint(P), 1.0)
    assert c.hold_position() is None
    assert c.notify_setpoints_stop(1.0)                        # default: hand over at once
    out = c.output(1.0, OFF, 0.6)
    assert c.mode is CommanderMode.HIGH_LEVEL and c.phase(1.0) == "hold"
    np.testing.assert_allclose(out.setpoint.position, OFF)
    assert out.setpoint.yaw == pytest.approx(0.6)
    np.testing.assert_allclose(c.hold_position(), OFF)
    assert c.phase(2.0) == "hold"
    np.testing.assert_allclose(c.output(2.0, P, 0.0).setpoint.position, OFF)
    assert c.output(2.0, P, 0.0).setpoint.yaw == pytest.approx(0.6)


def test_remain_valid_is_in_milliseconds_and_ends_exactly_then():
    c = Commander(Setpoint.position_only(P))
    c.feed_stream(Setpoint(P), 0.0)
    c.output(0.8, P, 0.0)
    assert c.mode is CommanderMode.WATCHDOG_LEVEL and c.notify_setpoints_stop(0.8, 1000)
    assert c.mode is CommanderMode.WATCHDOG_LEVEL
    assert c.output(0.8 + 0.9995, P, 0.0).level                # 1 s not yet over
    end = 0.8 + 1000 / 1000.0 - 1e-9
    c.output(end, OFF, 0.0)
    assert c.mode is CommanderMode.HIGH_LEVEL
    c2 = Commander(Setpoint.position_only(P))
    c2.feed_stream(Setpoint(P), 0.0)
    c2.notify_setpoints_stop(0.0, -500)                        # negative: at once
    c2.output(0.0, OFF, 0.0)
    assert c2.mode is CommanderMode.HIGH_LEVEL


def test_a_new_stream_cancels_the_hand_over():
    c = Commander(Setpoint.position_only(P))
    c.feed_stream(Setpoint(P), 0.0)
    c.notify_setpoints_stop(0.0, 100)
    c.feed_stream(Setpoint(OFF), 0.05)
    assert not c.output(0.2, P, 0.0).level and c.mode is CommanderMode.STREAMING
    np.testing.assert_allclose(c.output(0.2, P, 0.0).setpoint.position, OFF)


def test_takeoff_and_land_move_only_the_altitude_and_refuse_when_motors_are_cut():
    c = Commander(Setpoint.position_only(OFF), on_ground=True)
    assert c.phase(0.0) == "on_ground"
    assert c.land(0.0, OFF, 0.0, 0.0, 1.0) == (False, "cannot land: on_ground")
    assert c.go_to(0.0, OFF, 0.0, P, 0.0, 1.0) == (False, "cannot go_to: on_ground")
    assert c.takeoff(0.0, OFF, 0.3, 1.5, 2.0) == (True, "taking off")
    assert c.phase(1.0) == "taking_off"
    mid = c.output(1.0, OFF, 0.3).setpoint
    np.testing.assert_allclose(mid.position[:2], OFF[:2])
    assert mid.yaw == pytest.approx(0.3) and OFF[2] < mid.position[2] < 1.5
    np.testing.assert_allclose(c.hold_position(), [OFF[0], OFF[1], 1.5])
    assert c.phase(2.0) == "hold"
    top = OFF + [0.1, -0.2, 0.7]
    assert c.land(3.0, top, -0.4, 0.05, 1.0) == (True, "landing")
    assert c.phase(3.5) == "landing"
    mid = c.output(3.5, top, -0.4).setpoint
    np.testing.assert_allclose(mid.position[:2], top[:2])
    assert mid.yaw == pytest.approx(-0.4)
    assert c.output(4.0, top, 0.0).motors_off and c.phase(4.0) == "landed"
    assert c.hold_position() is None
    # a watchdog shutdown: no take-off, landing or go_to
    c.feed_stream(Setpoint(OFF), 5.0)
    c.output(8.0, OFF, 0.0)
    assert c.mode is CommanderMode.MOTORS_OFF
    assert c.takeoff(8.0, OFF, 0.0, 1.0, 1.0) == (False,
                                                  "motors are off after a watchdog shutdown")
    assert c.land(8.0, OFF, 0.0, 0.0, 1.0) == (False, "cannot land: motors_off")
    assert c.go_to(8.0, OFF, 0.0, P, 0.0, 1.0) == (False, "cannot go_to: motors_off")
    assert c.mode is CommanderMode.MOTORS_OFF and c.output(8.1, OFF, 0.0).motors_off


def test_go_to_absolute_by_default_relative_on_request():
    c = Commander(Setpoint.position_only(OFF))
    assert c.go_to(0.0, OFF, 0.5, P, -0.2, 2.0) == (True, "going")
    assert c.phase(1.0) == "going"
    mid = c.output(1.0, OFF, 0.5).setpoint                     # halfway, by symmetry
    np.testing.assert_allclose(mid.position, (OFF + P) / 2, atol=1e-12)
    assert mid.yaw == pytest.approx(0.15)
    end = c.output(2.5, P, 0.0).setpoint
    np.testing.assert_allclose(end.position, P)
    assert end.yaw == pytest.approx(-0.2) and np.all(end.velocity == 0)
    assert c.go_to(3.0, P, 0.5, [0.5, -1.0, 0.25], -0.2, 1.0, relative=True)[0]
    np.testing.assert_allclose(c.hold_position(), P + [0.5, -1.0, 0.25])
    end = c.output(4.5, P, 0.0).setpoint
    assert end.yaw == pytest.approx(0.3)                       # 0.5 + (-0.2)
    held = c.hold_position()
    held[:] = 0.0                                              # a copy, not the target
    np.testing.assert_allclose(c.hold_position(), P + [0.5, -1.0, 0.25])


def test_a_stream_clears_the_high_level_target():
    c = Commander(Setpoint.position_only(OFF))
    c.go_to(0.0, OFF, 0.0, P, 0.0, 2.0)
    c.feed_stream(Setpoint(P), 0.5)
    assert c.hold_position() is None and c.phase(0.6) == "streaming"
