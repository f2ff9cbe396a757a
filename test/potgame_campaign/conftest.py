"""Shared fixtures of the campaign tests."""
from pathlib import Path

import pytest

from potgame_campaign import adapter
from potgame_campaign.preset import load_preset

ROOT = Path(__file__).resolve().parents[2]
PEOPLE = ROOT / "config" / "campaigns" / "people.yaml"
SMOKE = ROOT / "config" / "campaigns" / "smoke.yaml"


@pytest.fixture(scope="session")
def people_preset():
    return load_preset(PEOPLE)


@pytest.fixture(scope="session")
def smoke_preset():
    return load_preset(SMOKE)


@pytest.fixture(scope="session")
def base_scene(people_preset):
    d = people_preset.data
    return adapter.parse_base_scenario(d["base_scenario_text"], d["base_scenario"])
