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
