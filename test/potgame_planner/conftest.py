"""Shared fixtures of the planner-library tests."""
from pathlib import Path

import numpy as np
import pytest

from potgame_planner.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "config" / "scenarios"


@pytest.fixture(scope="session")
def scenario_dir() -> Path:
    return SCENARIOS


@pytest.fixture(scope="session")
def four_unicycles():
    return load_scenario(SCENARIOS / "four_unicycles.yaml")


@pytest.fixture(scope="session")
def rod_two_humans():
    return load_scenario(SCENARIOS / "rod_two_humans.yaml")


# ---------------------------------------------------------------- checks
# Property checks shared by the backend tests (test_ocp.py, test_altro.py):
# fixtures returning functions, so every backend is held to the same ones.

@pytest.fixture(scope="session")
def check_four_unicycles(four_unicycles):
    """``check(game, sol)``: solved, feasible, separated, |u| <= 3, goals reached, interacting."""
    def check(game, sol):
        assert sol.status == "solved", sol.summary()
        assert sol.max_violation <= 1e-5
        names = game.names
        for k in range(1, game.horizon + 1):
            for i, a in enumerate(names):
                for b in names[i + 1:]:
                    d = np.linalg.norm(sol.states[a][k, :2] - sol.states[b][k, :2])
                    assert d >= 0.3 - 1e-4, (a, b, k, d)
        for a in names:
            assert np.all(np.abs(sol.inputs[a]) <= 3 + 1e-6)
            assert np.allclose(sol.states[a][0], four_unicycles.x0[a])
            # Goal reached (the terminal weight is 100): within 10 cm.
            assert np.linalg.norm(sol.states[a][-1, :2] - four_unicycles.goals[a][:2]) < 0.1
        # Some collision constraint is active: the agents really interact.
        assert min(sol.min_distances.values()) == pytest.approx(0.3, abs=1e-3)
    return check


@pytest.fixture(scope="session")
def check_dynamics():
    """``check(game, sol, atol)``: every step of every agent is the model's step."""
    def check(game, sol, atol):
        for a in game.agents:
            f = a.dynamics.discrete(game.dt)
            X, U = sol.states[a.name], sol.inputs[a.name]
            for k in range(game.horizon):
                assert np.allclose(np.asarray(f(X[k], U[k])).ravel(), X[k + 1], atol=atol)
    return check


@pytest.fixture(scope="session")
def check_rod():
    """``check(game, sol)``: solved; rod 0.5 m +- 1e-4, drone speed <= 1.2, clearances held."""
    from potgame_planner.constraints import CylinderClearance

    def check(game, sol):
        assert sol.status == "solved", sol.summary()
        for k in range(1, game.horizon + 1):
            d = np.linalg.norm(sol.states["cf1"][k, :3] - sol.states["cf2"][k, :3])
            assert abs(d - 0.5) <= 1e-4
            for drone in ("cf1", "cf2"):
                assert np.linalg.norm(sol.inputs[drone][k - 1, :3]) <= 1.2 + 1e-6
        for c in game.constraints:
            if isinstance(c, CylinderClearance):
                assert sol.min_distances[c.label()] >= c.radius - 1e-4
    return check
