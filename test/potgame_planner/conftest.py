"""Shared fixtures of the planner-library tests."""
from pathlib import Path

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
