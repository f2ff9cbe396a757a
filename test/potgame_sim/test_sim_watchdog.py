"""The firmware-like setpoint watchdog (0.5 s silence -> hover in place)."""

import numpy as np

from potgame_sim import ControlMode, DroneConfig, Setpoint, SetpointWatchdog, Simulation, \
    WorldConfig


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
