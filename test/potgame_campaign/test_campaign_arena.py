"""The campaign's arena watch: ``left_arena`` from the scenario's ``arena`` box."""
import numpy as np

from potgame_campaign.episode import OutcomeRecorder
from potgame_campaign.lockstep import StepRecord
from potgame_campaign.stats import rates


def _feed(rec, path):
    for t, p in path:
        rec(StepRecord(t, {"cf1": np.array(p, float), "cf2": np.array([0.0, 0.0, 1.0])},
                       {}, []))


def test_a_drone_centre_outside_the_box_is_recorded_once_with_its_time():
    box = (np.array([-1.0, -1.0, 0.3]), np.array([1.0, 1.0, 2.0]))
    rec = OutcomeRecorder(box)
    _feed(rec, [(0.0, [0.0, 0.0, 1.0]), (0.1, [0.0, 0.0, 0.29]), (0.2, [1.5, 0.0, 1.0])])
    assert rec.left_arena_t == 0.1          # through the floor first
    inside = OutcomeRecorder(box)
    _feed(inside, [(0.0, [0.99, -0.99, 1.99]), (0.1, [-0.99, 0.99, 0.31])])
    assert inside.left_arena_t is None
    assert OutcomeRecorder().left_arena_t is None     # no arena: nothing watched


def test_left_arena_gets_a_rate():
    r = rates([{"left_arena": True}, {"left_arena": False}, {"left_arena": None}])
    assert r["left_arena"]["count"] == 1


def test_the_arena_scenario_keeps_its_box_in_every_episode():
    from pathlib import Path

    from potgame_campaign import adapter
    from potgame_sim.humans import TimedPath
    path = Path(__file__).resolve().parents[2] / "config/scenarios/rod_two_humans_arena.yaml"
    base = adapter.parse_base_scenario(path.read_text(), str(path))
    walker = TimedPath.from_list([[0.0, 3.0, 0.0], [5.0, -2.0, 0.0]])
    spec = adapter.episode_scenario(base, base.starts, base.goals, [("h1", walker)])
    arena = [c for c in spec.constraints if c.type == "arena"]
    assert len(arena) == 1 and arena[0].agents == ["cf1", "cf2"]
    assert arena[0].lower == [-3.5, -2.5, 0.3] and arena[0].upper == [3.5, 2.5, 2.2]
