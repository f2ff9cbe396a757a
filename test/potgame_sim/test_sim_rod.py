"""Two drones carrying the 0.5 m rod (capsule body on two ball joints)."""

import numpy as np
import pybullet as pb
import pytest

from potgame_sim import DroneConfig, RodConfig, Setpoint, Simulation, WorldConfig

RATE = 240

def _pair(axis="y", **rod_kw):
    b = (0.0, 0.5, 1.0) if axis == "y" else (0.5, 0.0, 1.0)
    cfg = WorldConfig(drones=[DroneConfig("cf1", (0.0, 0.0, 1.0)), DroneConfig("cf2", b)],
                      rods=[RodConfig(("cf1", "cf2"), **rod_kw)])
    return Simulation(cfg)


def test_rod_body_and_filters():
    with _pair() as sim:
        (rod,) = sim.rods.values()
        cid = sim.world.client
        assert pb.getDynamicsInfo(rod.body, -1, physicsClientId=cid)[0] == pytest.approx(0.010)
        drone_pts, rod_pts = rod.pivots()
        np.testing.assert_allclose(drone_pts, rod_pts, atol=1e-9)
        assert np.linalg.norm(rod_pts[0] - rod_pts[1]) == pytest.approx(0.5)
        for _ in range(RATE):
            sim.step()
        # the rod passes through both drones' collision cylinders: no contacts
        for body in (sim.drones["cf1"].body, sim.drones["cf2"].body):
            assert not pb.getContactPoints(rod.body, body, physicsClientId=cid)
        # the feed-forward carries half the rod each
        assert sim.controllers["cf1"].mass_ff == pytest.approx(0.027 + 0.005)


def test_hover_with_rod_holds_altitude():
    with _pair() as sim:
        z = []
        for _ in range(3 * RATE):
            sim.step()
            z += [sim.drone_state(n).position[2] for n in sim.drone_names]
        assert np.max(np.abs(np.array(z) - 1.0)) < 0.005
        # rod weight hangs on the joints: about 0.05 N each
        forces = sim.rods["cf1", "cf2"].constraint_forces()
        assert np.linalg.norm(forces, axis=1) == pytest.approx([0.049, 0.049], rel=0.1)


@pytest.mark.parametrize("axis, offset", [("x", 0.0), ("y", 0.0), ("y", 0.02)])
def test_rod_pair_translation_keeps_rod_attached(axis, offset, trapezoid):
    """Both setpoints move together at 1 m/s (trapezoid, 2 m/s^2), 0.5 m apart.

    Measured: drone distance error and pivot separation ~2e-6 m.
    """
    with _pair(axis, attach_offset_z=offset) as sim:
        starts = {n: np.array(sim.config.drone(n).start) for n in sim.drone_names}
        dist_err, sep = [], []
        move = trapezoid(2.0)
        while sim.time < move.duration + 1.5:
            s, vel, acc = move(sim.time)
            direction = np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)    # diagonal
            for n in sim.drone_names:
                sim.set_setpoint(n, Setpoint(starts[n] + s * direction, vel * direction,
                                             acc * direction))
            sim.step()
            dist_err.append(sim.monitor.rod_error)
            sep.append(sim.monitor.rods[0].separation)
        summary = sim.monitor.summary()
        assert max(dist_err) <= 0.03
        assert max(sep) < 0.005
        assert not summary.rod_broke and not summary.crashed
        final = sim.drone_state("cf1").position
        np.testing.assert_allclose(final, starts["cf1"] + move.d * direction, atol=0.02)


def test_two_rods_in_one_world_both_hold_their_length_while_flying(trapezoid):
    """Two rod pairs (0.5 m along y, 0.4 m along x) fly 2 m apart-ways; a free drone hovers."""
    starts = {"cf1": (0.0, 0.0, 1.0), "cf2": (0.0, 0.5, 1.0), "cf3": (2.0, 0.0, 1.0),
              "cf4": (2.4, 0.0, 1.0), "cf5": (1.0, -1.0, 1.0)}
    cfg = WorldConfig(drones=[DroneConfig(n, p) for n, p in starts.items()],
                      rods=[RodConfig(("cf1", "cf2")), RodConfig(("cf3", "cf4"), length=0.4)])
    with Simulation(cfg) as sim:
        assert list(sim.rods) == [("cf1", "cf2"), ("cf3", "cf4")]
        starts = {n: np.array(p) for n, p in starts.items()}
        heading = {"cf1": (-1, 1, 0), "cf2": (-1, 1, 0), "cf3": (1, 1, 0.2), "cf4": (1, 1, 0.2)}
        worst = {name: 0.0 for name in ("rod:cf1-cf2", "rod:cf3-cf4")}
        move = trapezoid(2.0)
        while sim.time < move.duration + 1.0:
            s, vel, acc = move(sim.time)
            for n, h in heading.items():
                u = np.array(h, dtype=float) / np.linalg.norm(h)
                sim.set_setpoint(n, Setpoint(starts[n] + s * u, vel * u, acc * u))
            sim.step()
            for rod in sim.monitor.rods:            # each rod's drones, nominal length
                worst[rod.name] = max(worst[rod.name], rod.error)
        summary = sim.monitor.summary()
        for name, rod in summary.rods.items():
            assert worst[name] <= 0.03 and rod["max_error_m"] == pytest.approx(worst[name])
            assert rod["max_pivot_separation_m"] < 0.005 and not rod["broke"]
            assert 0.0 < rod["max_force_flight_n"] < 1.0
        assert not summary.rod_broke and not summary.crashed and summary.contacts == []
        for n, h in heading.items():                # both pairs got where they were sent
            u = np.array(h, dtype=float) / np.linalg.norm(h)
            np.testing.assert_allclose(sim.drone_state(n).position, starts[n] + move.d * u, atol=0.03)
        assert np.linalg.norm(sim.drone_state("cf5").position - starts["cf5"]) < 0.01
        # the feed-forward: half a rod on each rod drone, none on the free one
        assert sim.controllers["cf3"].mass_ff == pytest.approx(0.027 + 0.005)
        assert sim.controllers["cf5"].mass_ff == pytest.approx(0.027)


def test_rod_resists_disagreeing_setpoints():
    """Setpoints 0.6 m apart: the joints hold the drones 0.5 m apart."""
    with _pair("x") as sim:
        for _ in range(2 * RATE):
            sim.set_setpoint("cf1", Setpoint.position_only((-0.05, 0, 1)))
            sim.set_setpoint("cf2", Setpoint.position_only((0.55, 0, 1)))
            sim.step()
        assert sim.monitor.max_rod_error < 0.01
        assert not sim.monitor.rod_broke
        gap = np.linalg.norm(sim.drone_state("cf1").position - sim.drone_state("cf2").position)
        assert gap == pytest.approx(0.5, abs=0.01)


def test_rod_start_distance_is_validated():
    from potgame_sim import ConfigError
    cfg = WorldConfig(drones=[DroneConfig("cf1", (0, 0, 1)), DroneConfig("cf2", (0, 0.8, 1))],
                      rods=[RodConfig(("cf1", "cf2"), length=0.5)])
    with pytest.raises(ConfigError) as err:
        cfg.validate()
    assert err.value.field == "rods[0].length"
