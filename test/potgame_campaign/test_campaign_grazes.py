"""The grazes of seed 2029's 1000-episode campaign, flown again (fixed latency).

Seed 2029 was the reporting seed of 2026-12-21 (docs/safety.md); its three
collisions -- the drones' bodies touching a person with their centres
0.027-0.036 m outside the keep-out -- became the tuning cases of the fifth
round.  Each case flies one of them with ``planner_node``'s defaults (no
collision) and with the default that fixed it turned off (a collision), so
that the test shows the mechanism at work, not a scene that no longer
challenges the planner.  Fixed latency makes both flights a pure function
of the code.  Not cases: 403 no longer touches with the trapped rule on
or off since the evasion's wall stop changed (898d6dc), and 673 still
touches with the defaults (docs/safety.md, fifth round).
"""
import pytest

from potgame_campaign.episode import run_episode
from potgame_campaign.preset import preset_from_data


def _fly(people_preset, index, planner):
    data = dict(people_preset.data, latency="fixed:0.02", planner=planner)
    return run_episode(preset_from_data(data), 2029, index)[0]


@pytest.mark.parametrize("index, family, without", [
    # a walker crossing in front of the pair turns toward it; the trapped
    # evasion slowed to half speed toward the goals beside the person
    (692, "sudden_turn", {"evasion_trapped_robust": False}),
])
def test_a_graze_of_seed_2029_is_avoided_by_the_defaults(people_preset, index, family, without):
    record = _fly(people_preset, index, {})
    assert record["family"] == family
    assert not record["collision"], (record["contacts"], record["min_clearance_margin_m"])
    assert record["arrived"] and record["min_clearance_margin_m"] > 0.1
    # the same episode without that default still touches the person
    assert _fly(people_preset, index, without)["collision"]
