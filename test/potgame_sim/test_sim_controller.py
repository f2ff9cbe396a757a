"""Closed-loop behaviour of the onboard controller in the PyBullet world.

Bounds (measured values in comments, defaults of ``ControllerGains``):
hover error < 5 mm over 5 s (measured ~0), 0.5 m step overshoot < 5 %
(measured < 0.1 %), settling into +-2.5 cm within 2 s (measured 1.15 s),
1 m/s full-state tracking error < 5 cm (measured 1.8 cm).
"""

import numpy as np
import pytest

from potgame_sim import DroneConfig, Setpoint, Simulation, WorldConfig

RATE = 240  # control steps per second (default rates)


def _single(start=(0.0, 0.0, 1.0), **kw):
    return Simulation(WorldConfig(drones=[DroneConfig("cf1", start, **kw)]))


def test_hover_holds_altitude():
    with _single() as sim:
        err = []
        for _ in range(5 * RATE):
            sim.step()
            err.append(np.abs(sim.drone_state("cf1").position - [0, 0, 1]).max())
        assert max(err) < 0.005
        assert sim.time == pytest.approx(5.0)
        assert not sim.monitor.crashed


def test_hover_recovers_from_offset_start():
    """Spawned 3 cm off the held setpoint, the drone returns without crashing."""
    with _single(start=(0.0, 0.0, 1.0)) as sim:
        sim.set_setpoint("cf1", Setpoint.position_only((0.03, -0.03, 1.03)))
        for _ in range(3 * RATE):
            sim.set_setpoint("cf1", Setpoint.position_only((0.03, -0.03, 1.03)))
            sim.step()
        np.testing.assert_allclose(sim.drone_state("cf1").position, [0.03, -0.03, 1.03],
                                   atol=0.005)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_step_response(axis):
    with _single() as sim:
        target = np.array([0.0, 0.0, 1.0])
        target[axis] += 0.5
        xs = []
        for _ in range(4 * RATE):
            sim.set_setpoint("cf1", Setpoint.position_only(target))
            sim.step()
            xs.append(sim.drone_state("cf1").position[axis])
        xs = np.array(xs) - (1.0 if axis == 2 else 0.0)
        overshoot = xs.max() - 0.5
        assert overshoot < 0.025                      # < 5 % of the step
        outside = np.nonzero(np.abs(xs - 0.5) > 0.025)[0]
        settle = (outside[-1] + 1) / RATE
        assert settle < 2.0
        assert abs(xs[-1] - 0.5) < 0.005


def test_full_state_tracking_with_feed_forward(trapezoid):
    move = trapezoid(2.0)
    with _single() as sim:
        errs = []
        while sim.time < 3.5:
            s, v, a = move(sim.time)
            ref = np.array([s, 0.0, 1.0])
            sim.set_setpoint("cf1", Setpoint(ref, (v, 0, 0), (a, 0, 0)))
            sim.step()
            errs.append(np.linalg.norm(sim.drone_state("cf1").position - ref))
        assert max(errs) < 0.05
        assert errs[-1] < 0.01


def test_position_only_yaw_is_tracked():
    with _single() as sim:
        for _ in range(3 * RATE):
            sim.set_setpoint("cf1", Setpoint.position_only((0.0, 0.0, 1.0), yaw=1.0))
            sim.step()
        rot = sim.drone_state("cf1").rotation
        assert np.arctan2(rot[1, 0], rot[0, 0]) == pytest.approx(1.0, abs=0.01)
        np.testing.assert_allclose(sim.drone_state("cf1").position, [0, 0, 1], atol=0.005)
