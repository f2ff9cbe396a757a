"""The campaign's walks: pauses hold still, walking legs keep their speed."""
import numpy as np
import pytest

from potgame_campaign.paths import walk
from potgame_sim.humans import TimedPath


def test_walk_with_pause_stands_still_then_resumes():
    path = walk([[0, 0], [2, 0], [2, 3]], speed_mps=1.0, start_delay_s=0.5, pauses=[(1, 1.5)])
    # standing during the delay, at the start
    assert np.allclose(path.at(0.3)[0], [0, 0]) and np.allclose(path.at(0.3)[1], 0)
    # walking the first leg at 1 m/s
    pos, vel, heading = path.at(1.5)
    assert np.allclose(pos, [1, 0]) and np.allclose(vel, [1, 0]) and heading == pytest.approx(0)
    # pausing at the corner for 1.5 s, facing the way it came
    for t in (2.6, 3.0, 3.9):
        pos, vel, heading = path.at(t)
        assert np.allclose(pos, [2, 0]) and np.allclose(vel, 0) and heading == pytest.approx(0)
    # then up the second leg
    pos, vel, heading = path.at(5.0)
    assert np.allclose(pos, [2, 1]) and np.allclose(vel, [0, 1])
    assert heading == pytest.approx(np.pi / 2)
    assert path.duration == pytest.approx(0.5 + 2 + 1.5 + 3)
    assert np.allclose(path.at(100)[0], [2, 3]) and path.max_speed() == pytest.approx(1.0)


def test_path_is_continuous_and_round_trips():
    path = walk([[0, 0], [1, 1], [3, 1]], 0.7, 0.2, [(1, 0.4)])
    ts = np.linspace(0, path.duration + 1, 2000)
    pos = np.array([path.at(t)[0] for t in ts])
    step = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    assert step.max() <= 0.7 * (ts[1] - ts[0]) + 1e-9
    again = TimedPath.from_list(path.to_list())
    for t in ts[::97]:
        assert np.allclose(again.at(t)[0], path.at(t)[0])


def test_repeated_points_add_no_knot():
    # a zero-length leg would repeat a knot time, which a timed path refuses
    path = walk([[0, 0], [0, 0], [1, 0], [1, 0]], 0.5, 0.0, [(2, 1.0)])
    assert np.all(np.diff(path.times) > 0)
    assert path.duration == pytest.approx(3.0) and np.allclose(path.end, [1, 0])
