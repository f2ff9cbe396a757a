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


def test_human_pose_topics_form_is_checked():
    import pytest
    from potgame_planner.receding import PlannerConfigError
    assert PlannerConfig(human_pose_topics=["h1=/mocap/h1/pose"]).validate()
    for entries, message in (
            (["h1"], "human_pose_topics[0]: expected \"<person>=/<topic>\""),
            (["h1=mocap/h1"], "human_pose_topics[0]: expected"),
            (["h1=/a", "h1=/b"], "human_pose_topics[1]: person 'h1' given twice"),
            (["h1=/a", "h2=/a"], "human_pose_topics[1]: topic '/a' given twice")):
        with pytest.raises(PlannerConfigError) as err:
            PlannerConfig(human_pose_topics=entries).validate()
        assert str(err.value).startswith(message), str(err.value)
