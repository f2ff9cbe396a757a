"""The Setpoint record: three-vectors only, zero feed-forward by default, the reason it is unusable."""
import numpy as np
import pytest

from potgame_sim.setpoint import Setpoint


@pytest.mark.parametrize("field", ["position", "velocity", "acceleration"])
@pytest.mark.parametrize("value", [[1.0, 2.0], [1.0, 2.0, 3.0, 4.0], [[1.0, 2.0, 3.0]] * 2])
def test_every_vector_must_have_three_numbers(field, value):
    kw = {"position": [0.0, 0.0, 1.0], field: value}
    with pytest.raises(ValueError):
        Setpoint(**kw)


def test_position_only_has_zero_feed_forward_and_keeps_yaw_and_stamp():
    sp = Setpoint.position_only((1.5, -2.0, 0.7))
    np.testing.assert_array_equal(sp.position, [1.5, -2.0, 0.7])
    assert np.all(sp.velocity == 0) and np.all(sp.acceleration == 0)
    assert sp.yaw == 0.0 and sp.stamp == 0.0 and sp.problem() is None
    sp = Setpoint.position_only([1, 2, 3], yaw=0.4, stamp=12.5)
    assert sp.yaw == 0.4 and sp.stamp == 12.5 and sp.position.dtype == float


@pytest.mark.parametrize("kw, reason", [
    ({"position": [0, np.nan, 1]}, "non-finite position"),
    ({"position": [0, 0, 1], "velocity": [np.inf, 0, 0]}, "non-finite velocity"),
    ({"position": [0, 0, 1], "acceleration": [0, 0, -np.inf]}, "non-finite acceleration"),
    ({"position": [0, 0, 1], "yaw": np.nan}, "non-finite yaw"),
])
def test_problem_names_the_first_unusable_part(kw, reason):
    assert Setpoint(**kw).problem() == reason
