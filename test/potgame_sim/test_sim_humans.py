"""Scripted humans: constant-speed walks and the kinematic cylinder body."""

import math

import numpy as np
import pybullet as pb
import pytest

from potgame_sim import DroneConfig, HumanConfig, Simulation, WorldConfig
from potgame_sim.humans import WalkPath


def test_walk_path_timing_and_speed():
    path = WalkPath((0, 0), (3, 4), speed=1.25)
    assert path.length == pytest.approx(5.0)
    assert path.duration == pytest.approx(4.0)
    pos, vel, heading = path.at(2.0)
    np.testing.assert_allclose(pos, (1.5, 2.0))
    assert np.linalg.norm(vel) == pytest.approx(1.25)
    assert heading == pytest.approx(math.atan2(4, 3))
    pos, vel, _ = path.at(10.0)
    np.testing.assert_allclose(pos, (3, 4))
    assert not vel.any() and path.arrived(4.0)


def test_walk_path_waypoints_and_delay():
    path = WalkPath((0, 0), (2, 2), waypoints=[(2, 0)], speed=1.0, start_delay=1.0)
    assert path.duration == pytest.approx(5.0)
    np.testing.assert_allclose(path.at(0.5)[0], (0, 0))
    np.testing.assert_allclose(path.at(3.0)[0], (2, 0))
    np.testing.assert_allclose(path.at(4.0)[0], (2, 1))
    assert path.at(4.0)[2] == pytest.approx(math.pi / 2)


def test_human_reaches_goal_at_configured_speed():
    human = HumanConfig("h1", start=(0.0, -2.0), goal=(0.0, 2.0), speed_mps=1.5,
                        radius=0.3, height=1.8)
    cfg = WorldConfig(drones=[DroneConfig("cf1", (3.0, 0.0, 1.0))], humans=[human])
    with Simulation(cfg) as sim:
        cid = sim.world.client
        body = sim.humans["h1"].body
        assert pb.getDynamicsInfo(body, -1, physicsClientId=cid)[0] == 0.0   # kinematic
        arrival = None
        samples = []
        while sim.time < 4.0:
            sim.step()
            pos, _ = sim.human_pose("h1")
            samples.append((sim.time, pos[1]))
            if arrival is None and np.allclose(pos[:2], (0.0, 2.0), atol=1e-9):
                arrival = sim.time
        assert arrival == pytest.approx(4.0 / 1.5, abs=1.0 / 240)
        t, y = np.array(samples).T
        moving = t < 2.5
        assert np.polyfit(t[moving], y[moving], 1)[0] == pytest.approx(1.5, rel=1e-3)
        pos, _ = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
        np.testing.assert_allclose(pos, (0.0, 2.0, 0.9), atol=1e-9)   # centre at height/2


def test_human_is_not_pushed_by_a_drone():
    human = HumanConfig("h1", start=(0.0, 0.0), goal=(0.0, 0.0), radius=0.2, height=2.0)
    cfg = WorldConfig(drones=[DroneConfig("cf1", (0.3, 0.0, 1.0))], humans=[human])
    from potgame_sim import Setpoint
    with Simulation(cfg) as sim:
        for _ in range(240):
            sim.set_setpoint("cf1", Setpoint.position_only((-0.5, 0.0, 1.0)))
            sim.step()
        pos, _ = sim.human_pose("h1")
        np.testing.assert_allclose(pos, (0.0, 0.0, 1.0), atol=1e-12)
        # the drone body (r 0.06 m) is stopped at the cylinder surface
        summary = sim.monitor.summary()
        assert summary.min_clearance_m < 0.2 + 0.06 + 0.01
        assert not summary.clearance_violated       # the centre never got inside
