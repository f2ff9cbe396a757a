"""RecedingPlanner details found by mutation testing (no solve runs)."""
import numpy as np
import pytest

from potgame_planner.receding import PlannerConfig, RecedingPlanner


class _NoSolver:
    """A solver the planner holds but these tests never ask."""

    build_time_s = 0.0

    def solve(self, req):            # pragma: no cover - never called here
        raise AssertionError("no solve expected")

    def close(self):
        pass


@pytest.fixture
def planner(rod_two_humans):
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(), solver=_NoSolver())
    yield pl
    pl.close()


def test_set_goal_keeps_position_and_yaw_with_zero_yaw_by_default(planner):
    planner.set_goal("cf2", [1.5, -0.5, 1.2])
    np.testing.assert_array_equal(planner.goals["cf2"], [1.5, -0.5, 1.2, 0.0, 0.0, 0.0])
    planner.set_goal("cf1", (0.5, 0.25, 0.75), yaw=0.3)
    np.testing.assert_array_equal(planner.goals["cf1"], [0.5, 0.25, 0.75, 0.0, 0.0, 0.3])


@pytest.mark.parametrize("xyz", [[1.0, 2.0], [1.0, 2.0, 3.0, 4.0], [[1.0, 2.0, 3.0]] * 2,
                                 [1.0, float("nan"), 1.0]])
def test_set_goal_refuses_anything_but_three_finite_numbers(planner, xyz):
    before = planner.goals["cf1"].copy()
    with pytest.raises(ValueError, match=r"^set_goal\(cf1\): need 3 finite coordinates"):
        planner.set_goal("cf1", xyz)
    np.testing.assert_array_equal(planner.goals["cf1"], before)


def test_set_goal_names_the_planned_drones(planner):
    with pytest.raises(ValueError) as e:
        planner.set_goal("h1", [0, 0, 1])
    assert str(e.value) == "set_goal: 'h1' is not a planned drone (cf1, cf2)"


def test_set_goal_accepts_a_one_row_array(planner):
    planner.set_goal("cf1", np.array([[0.5, 0.25, 0.75]]))
    np.testing.assert_array_equal(planner.goals["cf1"][:3], [0.5, 0.25, 0.75])
