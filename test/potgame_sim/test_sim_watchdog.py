"""The firmware-like setpoint watchdog (0.5 s silence -> hover in place)."""

import numpy as np
import pytest

from potgame_sim import ControlMode, DroneConfig, Setpoint, SetpointWatchdog, Simulation, \
    WorldConfig
from potgame_sim.setpoint import WATCHDOG_TIMEOUT_S


def test_watchdog_unit():
    wd = SetpointWatchdog(Setpoint.position_only((0, 0, 1)), timeout_s=0.5)
    assert wd.mode is ControlMode.HOLD_START
    # holding the start pose is not a watchdog event, however long
    assert np.allclose(wd.current(10.0, (9, 9, 9), 0.0).position, (0, 0, 1))
    assert wd.trips == 0
    assert wd.feed(Setpoint((1, 2, 3), (1, 0, 0)), now=10.0)
    assert wd.current(10.5, (5, 5, 5), 0.3).position.tolist() == [1, 2, 3]
    assert wd.mode is ControlMode.TRACKING
    held = wd.current(10.51, (1.1, 2.0, 3.0), 0.3)
    assert wd.mode is ControlMode.WATCHDOG_HOLD and wd.trips == 1
    assert held.position.tolist() == [1.1, 2.0, 3.0]
    assert held.velocity.tolist() == [0, 0, 0] and held.yaw == 0.3
    # hold stays put (not re-latched at the new position)
    assert wd.current(12.0, (7, 7, 7), 0.0).position.tolist() == [1.1, 2.0, 3.0]
    assert wd.feed(Setpoint.position_only((0, 0, 1)), now=12.0)
    assert wd.mode is ControlMode.TRACKING


def test_watchdog_rejects_non_finite():
    wd = SetpointWatchdog(Setpoint.position_only((0, 0, 1)))
    assert not wd.feed(Setpoint((np.nan, 0, 1)), now=0.0)
    assert not wd.feed(Setpoint((0, 0, 1), acceleration=(np.inf, 0, 0)), now=0.0)
    assert wd.rejected == 2 and wd.mode is ControlMode.HOLD_START


def test_watchdog_in_flight_holds_position():
    """A drone streamed along a ramp hovers where it was 0.5 s after the last setpoint."""
    with Simulation(WorldConfig(drones=[DroneConfig("cf1", (0, 0, 1))])) as sim:
        for _ in range(240):                          # 1 s of a 0.5 m/s ramp
            sim.set_setpoint("cf1", Setpoint((0.5 * sim.time, 0, 1.0), (0.5, 0, 0)))
            sim.step()
        last = sim.time
        trip_time = None
        while sim.time < last + 3.0:
            sim.step()
            if trip_time is None and sim.mode("cf1") is ControlMode.WATCHDOG_HOLD:
                trip_time = sim.time
                trip_pos = sim.drone_state("cf1").position.copy()
        assert trip_time is not None
        assert 0.5 <= trip_time - last <= 0.5 + 2 / 240
        assert sim.watchdogs["cf1"].trips == 1
        assert sim.mode("cf1") is ControlMode.WATCHDOG_HOLD
        pos = sim.drone_state("cf1").position
        assert np.linalg.norm(pos - trip_pos) < 0.05  # held where it was
        np.testing.assert_allclose(sim.watchdogs["cf1"].current(sim.time, pos, 0.0).position,
                                   trip_pos, atol=0.01)
        vel = sim.drone_state("cf1").velocity
        assert np.linalg.norm(vel) < 0.02


EPS = 1e-6


def _tracking(timeout_s, t0=10.0):
    wd = SetpointWatchdog(Setpoint.position_only((0, 0, 1)), timeout_s=timeout_s)
    assert wd.feed(Setpoint((1, 2, 3), (0.5, 0, 0), (0.1, 0, 0), yaw=0.2), now=t0)
    return wd


@pytest.mark.parametrize("timeout_s", [0.5, 0.25])
def test_timeout_boundary_on_both_sides(timeout_s):
    # exactly timeout_s of silence still tracks; a microsecond more trips
    wd = _tracking(timeout_s)
    assert wd.current(10.0 + timeout_s, (9, 9, 9), 0.0).position.tolist() == [1, 2, 3]
    assert wd.mode is ControlMode.TRACKING and wd.trips == 0
    wd = _tracking(timeout_s)
    held = wd.current(10.0 + timeout_s + EPS, (9, 8, 7), 0.4)
    assert wd.mode is ControlMode.WATCHDOG_HOLD and wd.trips == 1
    assert held.position.tolist() == [9, 8, 7] and held.yaw == 0.4 and held.stamp > 10.0
    assert held.velocity.tolist() == [0, 0, 0] and held.acceleration.tolist() == [0, 0, 0]


def test_default_timeout_is_the_firmware_half_second():
    wd = SetpointWatchdog(Setpoint.position_only((0, 0, 1)))
    assert wd.timeout_s == WATCHDOG_TIMEOUT_S == 0.5


def test_a_rejected_setpoint_neither_replaces_the_setpoint_nor_resets_the_timer():
    wd = _tracking(0.5)
    assert not wd.feed(Setpoint((np.nan, 0, 1)), now=10.4)
    assert wd.current(10.45, (9, 9, 9), 0.0).position.tolist() == [1, 2, 3]
    wd.current(10.5 + EPS, (9, 9, 9), 0.0)       # 0.5 s after the last *accepted* one
    assert wd.mode is ControlMode.WATCHDOG_HOLD and wd.rejected == 1


def test_a_new_setpoint_resumes_tracking_and_restarts_the_clock():
    wd = _tracking(0.5)
    wd.current(11.0, (1, 2, 3), 0.0)
    assert wd.mode is ControlMode.WATCHDOG_HOLD and wd.trips == 1
    assert wd.feed(Setpoint.position_only((4, 5, 6)), now=12.0)
    assert wd.mode is ControlMode.TRACKING
    assert wd.current(12.5, (0, 0, 0), 0.0).position.tolist() == [4, 5, 6]
    wd.current(12.5 + EPS, (0, 0, 0), 0.0)
    assert wd.mode is ControlMode.WATCHDOG_HOLD and wd.trips == 2     # each silence counts


@pytest.mark.parametrize("kw, problem", [
    (dict(position=(0, np.inf, 1)), "non-finite position"),
    (dict(position=(0, 0, 1), velocity=(np.nan, 0, 0)), "non-finite velocity"),
    (dict(position=(0, 0, 1), acceleration=(0, 0, -np.inf)), "non-finite acceleration"),
    (dict(position=(0, 0, 1), yaw=np.nan), "non-finite yaw"),
])
def test_non_finite_fields_are_named_and_rejected(kw, problem):
    sp = Setpoint(**kw)
    assert sp.problem() == problem
    wd = SetpointWatchdog(Setpoint.position_only((0, 0, 1)))
    assert not wd.feed(sp, now=0.0) and wd.mode is ControlMode.HOLD_START
    assert Setpoint.position_only((0, 0, 1), yaw=0.1).problem() is None


def test_the_simulation_uses_its_watchdog_timeout():
    with Simulation(WorldConfig(drones=[DroneConfig("cf1", (0, 0, 1))]),
                    watchdog_timeout_s=0.2) as sim:
        sim.set_setpoint("cf1", Setpoint.position_only((0, 0, 1)))
        t0 = sim.time
        while sim.mode("cf1") is ControlMode.TRACKING and sim.time < 1.0:
            sim.step()
        # the controller sees the watchdog at the start of each step (1/240 s)
        assert 0.2 < sim.time - t0 <= 0.2 + 2 / 240
