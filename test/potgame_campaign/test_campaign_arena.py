"""The campaign's arena watch: ``left_arena`` from the simulator's monitor of the arena box."""
from pathlib import Path

import numpy as np

from potgame_campaign import adapter
from potgame_campaign.episode import run_episode
from potgame_campaign.preset import preset_from_data
from potgame_sim.humans import TimedPath
from potgame_campaign.stats import rates

ARENA_SCENARIO = (Path(__file__).resolve().parents[2]
                  / "config/scenarios/rod_two_humans_arena.yaml")


def _episode_spec():
    base = adapter.parse_base_scenario(ARENA_SCENARIO.read_text(), str(ARENA_SCENARIO))
    walker = TimedPath.from_list([[0.0, 3.0, 0.0], [5.0, -2.0, 0.0]])
    return base, adapter.episode_scenario(base, base.starts, base.goals, [("h1", walker)]), walker


def test_the_episode_simulation_watches_the_scenarios_arena():
    """The episode's world carries the box to the monitor; drones sent through the floor leave."""
    base, spec, walker = _episode_spec()
    with adapter.make_simulation(spec, [("h1", walker)]) as sim:
        assert sim.monitor.summary().left_arena is False        # watched, inside
        low = np.array(base.starts["cf1"]) - [0.0, 0.0, 0.9]     # 0.1 m, below z_min 0.3
        for _ in range(480):
            for n in sim.drone_names:
                offset = low - base.starts["cf1"]
                sim.set_setpoint(n, adapter.SimSetpoint.position_only(base.starts[n] + offset))
            sim.step()
        exits = sim.monitor.summary().arena_exits
        assert set(exits) == {"cf1", "cf2"}
        assert {e["face"] for e in exits.values()} == {"z_min"}


def test_left_arena_gets_a_rate():
    r = rates([{"left_arena": True}, {"left_arena": False}, {"left_arena": None}])
    assert r["left_arena"]["count"] == 1


def test_the_arena_scenario_keeps_its_box_in_every_episode():
    _, spec, _ = _episode_spec()
    arena = [c for c in spec.constraints if c.type == "arena"]
    assert len(arena) == 1 and arena[0].agents == ["cf1", "cf2"]
    assert arena[0].lower == [-3.5, -2.5, 0.3] and arena[0].upper == [3.5, 2.5, 2.2]


def test_an_evasion_toward_a_wall_at_full_speed_stays_in_the_arena(people_preset):
    """Seed 2029, episode 144 (a head-on walker), with ``evasion_trapped_robust``
    and fixed latency: the trapped evasion flees west at 1.2 m/s along the
    corridor to the arena's x = -3.5 m wall.  Its stop used to be planned
    where the drones' positions left the evasion's box, 0.07 m before it,
    and a drone at 1.2 m/s needs 0.24 m to stop: the body crossed the wall
    at 10.59 s (``left_arena``).  The stop is now planned where the drones
    would come to rest (:func:`potgame_planner.receding.safety_filter.rigid_paths`)."""
    data = dict(people_preset.data, latency="fixed:0.02",
                planner={"evasion_trapped_robust": True})
    record = run_episode(preset_from_data(data), 2029, 144)[0]
    assert record["family"] == "head_on" and record["modes"].get("evade", 0) > 20
    assert record["left_arena"] is False, record["left_arena_time_s"]
    assert not record["collision"] and not record["crashed"]
