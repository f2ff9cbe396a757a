"""Episode draws: reproducible from (seed, index), within the documented ranges."""
import numpy as np
import pytest

from potgame_campaign.episode import draw_episode
from potgame_campaign.families import DEFAULTS, START_ACCEL_MPS2, accelerate
from potgame_campaign.paths import walk

N_DRAWS = 400


@pytest.fixture(scope="module")
def draws(people_preset, base_scene):
    return [draw_episode(people_preset, base_scene, 0, i) for i in range(N_DRAWS)]


def test_same_seed_and_index_give_the_same_episode(people_preset, base_scene, draws):
    again = draw_episode(people_preset, base_scene, 0, 7)
    assert again.params() == draws[7].params() and again.family == draws[7].family
    other_seed = draw_episode(people_preset, base_scene, 1, 7)
    assert other_seed.params() != draws[7].params()
    assert len({str(d.params()) for d in draws}) == N_DRAWS


def test_every_family_is_drawn_about_as_weighted(draws, people_preset):
    counts = {}
    for d in draws:
        counts[d.family] = counts.get(d.family, 0) + 1
    assert set(counts) == set(people_preset.weights)
    for fam, w in people_preset.weights.items():
        assert abs(counts[fam] / N_DRAWS - w) < 0.08, (fam, counts[fam])


def test_people_start_far_from_every_drone(draws):
    closest = min(np.min(np.linalg.norm(np.array([s[:2] for s in d.starts.values()])
                                        - p.path.start, axis=1))
                  for d in draws for p in d.people)
    assert closest >= 3.0 - 1e-9


def test_speeds_and_counts_stay_in_their_ranges(draws, people_preset):
    for d in draws:
        n = len(d.people)
        if d.family == "mixed":
            assert 0 <= n <= 4
        elif d.family == "group":
            assert 2 <= n <= 3
        else:
            assert n == 1
        for p in d.people:
            lo, hi = people_preset.ranges[p.family]["speed_mps"]
            v = p.path.max_speed()
            assert lo - 1e-9 <= v <= hi + 1e-9, (d.index, p.family, v)
            assert p.params["start_delay_s"] >= 0


def test_groups_walk_side_by_side(draws, people_preset):
    lo, hi = people_preset.ranges["group"]["spacing_m"]
    groups = [d for d in draws if d.family == "group"]
    assert groups
    for d in groups:
        a, b = d.people[0].path, d.people[1].path
        for t in np.linspace(0, a.duration, 7):
            gap = np.hypot(*(a.at(t)[0] - b.at(t)[0]))
            assert lo - 1e-6 <= gap <= hi + 1e-6


def test_stop_and_go_pauses_and_standing_stays_in_the_corridor(draws):
    stops = [d for d in draws if d.family == "stop_and_go"]
    stands = [d for d in draws if d.family == "standing"]
    assert stops and stands
    for d in stops:
        path = d.people[0].path
        ts = np.linspace(0, path.duration, 3000)
        still = [np.allclose(path.at(t)[1], 0) for t in ts if t > path.times[0] + 1e-6]
        assert sum(still) * (ts[1] - ts[0]) >= 0.5 * d.people[0].params["pauses"] - 0.05
    for d in stands:
        end = d.people[0].path.end
        starts = np.array([s[:2] for s in d.starts.values()]).mean(axis=0)
        goals = np.array([g[:2] for g in d.goals.values()]).mean(axis=0)
        u = (goals - starts) / np.linalg.norm(goals - starts)
        along = float((end - starts) @ u)
        lateral = float(abs((end - starts) @ np.array([-u[1], u[0]])))
        length = float(np.linalg.norm(goals - starts))
        assert 0.3 * length - 1e-6 <= along <= 0.7 * length + 1e-6 and lateral <= 0.3 + 1e-6


def test_rod_drones_move_by_one_offset(draws, base_scene):
    a, b = base_scene.rigid_groups[0]
    for d in draws[:50]:
        assert np.allclose(d.starts[a] - base_scene.starts[a],
                           d.starts[b] - base_scene.starts[b])
        assert np.allclose(d.goals[a] - base_scene.goals[a], d.goals[b] - base_scene.goals[b])
        assert np.max(np.abs(d.starts[a] - base_scene.starts[a])) <= 0.2 + 1e-12


def test_defaults_document_every_family():
    assert set(DEFAULTS) == {"crossing", "head_on", "overtaking", "standing", "stop_and_go",
                             "sudden_turn", "group", "mixed"}


def _start_ups(path):
    """Times (s) at which the person begins to walk after standing (the first
    knot, and the end of each pause)."""
    moves = np.linalg.norm(np.diff(path.points, axis=0), axis=1) > 0
    return [float(path.times[k]) for k in range(len(moves))
            if moves[k] and (k == 0 or not moves[k - 1])]


def test_people_get_up_to_speed_at_a_bounded_acceleration(draws):
    """Nobody jumps from standing to walking speed: t s after a start the
    person is at most START_ACCEL_MPS2 t^2 / 2 from where they stood (up to
    the chords of the piecewise-linear start-up, < 1 cm)."""
    checked = 0
    for d in draws:
        for p in d.people:
            for t0 in _start_ups(p.path):
                here = p.path.at(t0)[0]
                for dt in (0.05, 0.1, 0.2, 0.4):
                    moved = float(np.hypot(*(p.path.at(t0 + dt)[0] - here)))
                    assert moved <= 0.5 * START_ACCEL_MPS2 * dt ** 2 + 0.01, (d.index, t0, dt)
                checked += 1
    assert checked > len(draws)           # every person starts at least once, pauses add


def test_a_start_up_delays_the_rest_of_the_walk_by_half_its_duration():
    v, a = 1.5, START_ACCEL_MPS2
    plain = walk([[0, 0], [3, 0], [5, 0]], v, 1.0, [(1, 1.0)])
    ramped = accelerate(plain, a)
    lag = v / (2 * a)                        # per start: the delay's end and the pause's end
    assert np.allclose(ramped.at(0.99)[0], [0, 0])            # still standing at the start
    assert np.allclose(ramped.at(1.0 + v / a + 0.2)[0], plain.at(1.0 + v / a + 0.2 - lag)[0])
    t_pause = plain.times[1] + lag                            # arrives at the pause later
    assert np.allclose(ramped.at(t_pause + 0.5)[0], [3, 0])   # and stands the whole pause
    assert np.allclose(ramped.at(t_pause + 1.0 + v / a + 0.1)[0],
                       plain.at(plain.times[2] + v / a + 0.1 - lag)[0])
    assert ramped.max_speed() == pytest.approx(v)
    assert ramped.times[-1] == pytest.approx(plain.times[-1] + 2 * lag)
