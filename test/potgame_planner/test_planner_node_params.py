"""config/planner.yaml mirrors PlannerConfig: known keys, the code defaults, valid."""
from dataclasses import MISSING, fields
from pathlib import Path

import yaml

from potgame_planner.receding import PlannerConfig

YAML = Path(__file__).resolve().parents[2] / "config" / "planner.yaml"


def _defaults():
    return {f.name: (f.default if f.default is not MISSING else f.default_factory())
            for f in fields(PlannerConfig)}


def test_planner_yaml_is_the_code_defaults():
    data = yaml.safe_load(YAML.read_text())
    assert list(data) == ["planner_node"] and list(data["planner_node"]) == ["ros__parameters"]
    params = data["planner_node"]["ros__parameters"]
    defaults = _defaults()
    assert set(params) <= set(defaults), set(params) - set(defaults)
    for key, value in params.items():
        assert value == defaults[key], (key, value, defaults[key])
        assert not (isinstance(value, list) and not value), f"{key}: empty list in a params file"
    # every field is listed, except the empty-list ones (an empty list reads as "not set")
    missing = {k for k, v in defaults.items() if k not in params}
    assert all(defaults[k] == [] for k in missing), missing
    PlannerConfig.from_dict(params)           # validates


def test_every_field_is_documented():
    doc = PlannerConfig.__doc__
    for f in fields(PlannerConfig):
        assert f"    {f.name} :" in doc or f" {f.name}," in doc or f", {f.name} :" in doc, f.name
        assert f.metadata["doc"] and f.metadata["kind"]
