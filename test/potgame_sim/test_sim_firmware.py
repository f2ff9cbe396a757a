"""The firmware commander in the physics: watchdog drift and fall, hand-over, floor start."""
import numpy as np
import pytest

from potgame_sim import CommanderMode, DroneConfig, Setpoint, Simulation, WorldConfig
from potgame_sim.commander import SHUTDOWN_TIMEOUT_S, STABILIZE_TIMEOUT_S

RATE = 240            # default control rate (Hz)


def _world(**kw):
    return WorldConfig(drones=[DroneConfig("cf1", (0, 0, 1))], **kw)


def _stream_ramp(sim, seconds=1.0, speed=0.5):
    """Stream a 0.5 m/s ramp along x at 1 m for ``seconds``; the sim time it ended."""
    for _ in range(int(seconds * RATE)):
        sim.set_setpoint("cf1", Setpoint((speed * sim.time, 0, 1.0), (speed, 0, 0)))
        sim.step()
    return sim.time


def test_silent_stream_drifts_after_half_a_second_and_falls_after_two():
    with Simulation(_world()) as sim:
        last = _stream_ramp(sim)
        x_last = sim.drone_state("cf1").position[0]
        level_at = cut_at = None
        level_z = []
        while sim.time < last + SHUTDOWN_TIMEOUT_S + 1.5 and not sim.monitor.crashed:
            sim.step()
            mode = sim.mode("cf1")
            if level_at is None and mode is CommanderMode.WATCHDOG_LEVEL:
                level_at, x_level = sim.time, sim.drone_state("cf1").position[0]
                v_level = sim.drone_state("cf1").velocity[0]
            if mode is CommanderMode.WATCHDOG_LEVEL:
                level_z.append(sim.drone_state("cf1").position[2])
            if cut_at is None and mode is CommanderMode.MOTORS_OFF:
                cut_at, x_cut = sim.time, sim.drone_state("cf1").position[0]
                v_cut = sim.drone_state("cf1").velocity[0]
        assert level_at is not None and cut_at is not None
        assert STABILIZE_TIMEOUT_S <= level_at - last <= STABILIZE_TIMEOUT_S + 2 / RATE
        assert SHUTDOWN_TIMEOUT_S <= cut_at - last <= SHUTDOWN_TIMEOUT_S + 2 / RATE
        # x/y are not held in the level stage: once level nothing brakes the drone (no drag in
        # the model), it keeps its speed and drifts far beyond a hold's 5 cm
        assert v_level > 0.05 and v_cut > 0.6 * v_level, (v_level, v_cut)
        assert x_cut - x_level > 0.1 and x_level > x_last, (x_last, x_level, x_cut)
        # ... while the altitude is
        assert np.max(np.abs(np.array(level_z) - 1.0)) < 0.05
        # motors off: the drone falls and the monitor says why
        assert sim.monitor.crashed, sim.drone_state("cf1").position
        assert "watchdog" in sim.monitor.crash_reason, sim.monitor.crash_reason
        assert sim.phase("cf1") == "motors_off"
        assert np.allclose(sim.drones["cf1"].commanded, 0.0)
        assert [e["phase"] for e in sim.monitor.phase_log["cf1"]] == [
            "hold_start", "streaming", "watchdog_level", "motors_off"]


def test_notify_setpoints_stop_hands_over_to_a_hold_and_no_watchdog_follows():
    with Simulation(_world()) as sim:
        _stream_ramp(sim)
        ok, _ = sim.notify_setpoints_stop("cf1", remain_valid_ms=0)
        assert ok
        rec = sim.commands[-1]
        assert rec["command"] == "notify_setpoints_stop" and rec["mode"] == "streaming"
        assert rec["stream_silence_s"] < 0.01
        sim.step()
        held = sim.commanders["cf1"].hold_position()
        for _ in range(int(4.0 * RATE)):       # far beyond both watchdog stages
            sim.step()
        pos = sim.drone_state("cf1").position
        assert sim.phase("cf1") == "hold" and not sim.monitor.crashed
        assert sim.commanders["cf1"].watchdog_levels == 0
        assert np.linalg.norm(pos - held) < 0.05, (pos, held)
        assert np.linalg.norm(sim.drone_state("cf1").velocity) < 0.05


def test_start_on_ground_takeoff_hold_land():
    with Simulation(_world(start_on_ground=True)) as sim:
        sim.step(RATE)                                  # 1 s on the floor, motors off
        assert sim.phase("cf1") == "on_ground"
        assert sim.drone_state("cf1").position[2] < 0.03
        assert not sim.monitor.crashed                  # resting is no crash
        assert np.allclose(sim.drones["cf1"].commanded, 0.0)
        assert not sim.land("cf1", 0.0, 1.0)[0]         # nothing to land
        assert sim.takeoff("cf1", 1.0, 2.0)[0]
        sim.step(RATE)
        assert sim.phase("cf1") == "taking_off"
        sim.step(2 * RATE)
        assert sim.phase("cf1") == "hold"
        assert abs(sim.drone_state("cf1").position[2] - 1.0) < 0.03
        assert sim.land("cf1", 0.0, 2.0)[0]
        sim.step(3 * RATE)
        assert sim.phase("cf1") == "landed" and sim.mode("cf1") is CommanderMode.LANDED
        assert sim.drone_state("cf1").position[2] < 0.03
        assert not sim.monitor.crashed, sim.monitor.crash_reason
        log = sim.monitor.summary().phase_log["cf1"]
        assert [e["phase"] for e in log] == ["on_ground", "taking_off", "hold", "landing",
                                             "landed"]
        assert all(a["t"] < b["t"] for a, b in zip(log, log[1:]))


def test_a_streamed_setpoint_lifts_a_drone_off_the_floor():
    # the firmware obeys a streamed setpoint on the floor too
    with Simulation(_world(start_on_ground=True)) as sim:
        for _ in range(3 * RATE):
            sim.set_setpoint("cf1", Setpoint.position_only((0, 0, 0.5)))
            sim.step()
        assert sim.phase("cf1") == "streaming"
        assert abs(sim.drone_state("cf1").position[2] - 0.5) < 0.03


def test_floor_crash_is_still_a_crash_when_flying():
    # low is fine on the floor, not in flight: a streamed setpoint into the floor crashes
    with Simulation(_world()) as sim:
        for _ in range(3 * RATE):
            sim.set_setpoint("cf1", Setpoint.position_only((0, 0, -0.5)))
            sim.step()
        assert sim.monitor.crashed and "below" in sim.monitor.crash_reason
        assert "watchdog" not in sim.monitor.crash_reason


@pytest.mark.parametrize("bad", [(np.nan, 0, 1), (0, np.inf, 1)])
def test_non_finite_stream_is_refused(bad):
    with Simulation(_world()) as sim:
        assert not sim.set_setpoint("cf1", Setpoint(bad))
        assert sim.mode("cf1") is CommanderMode.HOLD_START
