"""The simulation's watch of contacts and of the arena, with real PyBullet bodies.

Hand computations: a person of radius ``R`` walking at 1 m/s along ``y =
off`` from ``x = -2`` first touches a drone hovering at the origin (collision
radius 0.06 m) when its axis is ``R + 0.06`` from the drone's centre, i.e. at
``t = 2 - sqrt((R + 0.06)^2 - off^2)`` s.
"""

import math

import numpy as np
import pytest

from potgame_sim import (ArenaConfig, DroneConfig, HumanConfig, RodConfig, Setpoint, Simulation,
                         WorldConfig)

RATE = 240
R = 0.3


def _walk_past(off, seconds=4.5, start_x=-2.0, radius=R, drones=None, rods=()):
    """Run a person walking along ``y = off`` past the drones; return the simulation."""
    cfg = WorldConfig(drones=drones or [DroneConfig("cf1", (0.0, 0.0, 1.0))],
                      humans=[HumanConfig("h1", (start_x, off), (-start_x, off), speed_mps=1.0,
                                          radius=radius, height=2.0)],
                      rods=list(rods))
    sim = Simulation(cfg)
    for _ in range(int(seconds * RATE)):
        sim.step()
    return sim


def test_a_person_walking_into_a_hovering_drone_is_a_contact_at_the_touching_time():
    with _walk_past(0.0) as sim:
        contacts = sim.monitor.summary().contacts
        assert [c[:2] for c in contacts] == [["cf1", "h1"]]
        touch = 2.0 - (R + 0.06)
        # seen in the control step after the person's pose was set (one step of lag)
        assert touch - 1e-9 <= contacts[0][2] <= touch + 2.0 / RATE
        assert sim.monitor.snapshot()["contacts"] == contacts


@pytest.mark.parametrize("gap", [1.0, 0.0005])
def test_no_contact_when_a_person_passes_the_drone(gap):
    """1 m away, and 0.5 mm away (PyBullet lists points up to a few mm apart there)."""
    with _walk_past(R + 0.06 + gap) as sim:
        assert sim.monitor.summary().contacts == [] and sim.contacts() == []
        assert not sim.monitor.crashed


def test_contacts_now_are_the_touching_pairs_after_the_last_step():
    """A person brushing the drone's side: touching for a while, then not any more."""
    with _walk_past(R + 0.01, seconds=0.0) as sim:
        now = []
        for _ in range(int(4.0 * RATE)):
            sim.step()
            now.append(sim.contacts())
        assert [("cf1", "h1")] in now and now[-1] == []
        assert {tuple(c) for c in now} == {(), (("cf1", "h1"),)}


def test_a_person_walking_into_the_rod_touches_the_rod_by_its_name():
    """A thin person (r 0.1 m) walks between the rod drones (0.25 m from each) into the rod."""
    drones = [DroneConfig("cf1", (0.0, 0.0, 1.0)), DroneConfig("cf2", (0.0, 0.5, 1.0))]
    with _walk_past(0.25, seconds=2.5, radius=0.1, drones=drones,
                    rods=[RodConfig(("cf1", "cf2"))]) as sim:
        first = sim.monitor.summary().contacts[0]
        assert first[:2] == ["rod:cf1-cf2", "h1"]
        touch = 2.0 - (0.1 + RodConfig().radius)
        assert touch - 1e-9 <= first[2] <= touch + 2.0 / RATE


def test_two_drones_flown_into_each_other_touch():
    cfg = WorldConfig(drones=[DroneConfig("cf1", (0.0, 0.0, 1.0)),
                              DroneConfig("cf2", (0.3, 0.0, 1.0))])
    with Simulation(cfg) as sim:
        for _ in range(RATE):
            sim.set_setpoint("cf1", Setpoint.position_only((0.2, 0.0, 1.0)))
            sim.set_setpoint("cf2", Setpoint.position_only((0.1, 0.0, 1.0)))
            sim.step()
        s = sim.monitor.summary()
        assert [c[:2] for c in s.contacts] == [["cf1", "cf2"]]
        # centre to centre: two collision radii at the touch (the bodies barely dent)
        assert s.min_drone_distance_m == pytest.approx(0.12, abs=0.005)


@pytest.mark.parametrize("goal, face", [((1.5, 0.0, 1.0), "x_max"), ((0.0, 0.0, 1.5), "z_max"),
                                        ((0.0, -1.5, 1.0), "y_min")])
def test_a_drone_flying_out_of_the_arena_is_recorded_with_its_face(goal, face):
    """Box x, y in [-1, 1], z in [0.3, 1.3] m; the drone flies from the centre to ``goal``."""
    cfg = WorldConfig(drones=[DroneConfig("cf1", (0.0, 0.0, 1.0)),
                              DroneConfig("cf2", (0.0, 0.5, 1.0))],
                      arenas=[ArenaConfig(("cf1", "cf2"), (-1.0, -1.0, 0.3), (1.0, 1.0, 1.3))])
    with Simulation(cfg) as sim:
        crossed = None
        half = np.array([sim.params.collision_radius] * 2 + [0.5 * sim.params.collision_height])
        for _ in range(4 * RATE):
            sim.set_setpoint("cf1", Setpoint.position_only(goal))
            sim.step()
            p = sim.drone_state("cf1").position
            if crossed is None and (np.any(p + half > [1.0, 1.0, 1.3])
                                    or np.any(p - half < [-1.0, -1.0, 0.3])):
                crossed = sim.time
        s = sim.monitor.summary()
        assert s.left_arena is True and list(s.arena_exits) == ["cf1"]     # cf2 stayed
        assert s.arena_exits["cf1"] == {"t": pytest.approx(crossed, abs=1e-4), "face": face}
        assert sim.monitor.snapshot()["arena_exits"] == s.arena_exits
        assert not s.crashed            # leaving only counts


def test_no_arena_exit_when_flying_inside():
    cfg = WorldConfig(drones=[DroneConfig("cf1", (0.0, 0.0, 1.0))],
                      arenas=[ArenaConfig(("cf1",), (-1.0, -1.0, 0.3), (1.0, 1.0, 1.3))])
    with Simulation(cfg) as sim:
        for _ in range(3 * RATE):
            sim.set_setpoint("cf1", Setpoint.position_only((0.8, -0.8, 1.2)))
            sim.step()
        assert math.dist(sim.drone_state("cf1").position, (0.8, -0.8, 1.2)) < 0.05
        s = sim.monitor.summary()
        assert s.left_arena is False and s.arena_exits == {}
