"""Bad input: one-line errors naming the field, exit 2, nothing written."""
import socket
import time
from pathlib import Path

import pytest
import yaml

from potgame_campaign.cli import main


SMOKE = Path(__file__).resolve().parents[2] / "config" / "campaigns" / "smoke.yaml"


def _preset(tmp_path, **changes):
    data = yaml.safe_load(SMOKE.read_text())
    data["base_scenario"] = str((SMOKE.parent / data["base_scenario"]).resolve())
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    path = tmp_path / "preset.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _fails(capsys, argv, out: Path, field: str):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and field in err, err
    assert not out.exists()
    return err


@pytest.mark.parametrize("changes, field", [
    ({"bogus": 1}, "bogus"),
    ({"families": {}}, "families"),
    ({"families": {"crossing": {"weight": 1, "speed_mps": [-0.5, 1.0]}}},
     "families.crossing.speed_mps[0]"),
    ({"families": {"crossing": {"weight": 0}, "head_on": {"weight": 0}}}, "families"),
    ({"families": {"crossing": {"weight": 1, "sped_mps": [0.5, 1.0]}}}, "sped_mps"),
    ({"families": {"walking_backwards": {"weight": 1}}}, "walking_backwards"),
    ({"latency": "fixed:-1"}, "latency"),
    ({"planner": {"period_s": -1}}, "planner.period_s"),
    ({"base_scenario": "/nonexistent/scenario.yaml"}, "base_scenario"),
])
def test_bad_presets_name_the_field(tmp_path, capsys, changes, field):
    out = tmp_path / "out"
    err = _fails(capsys, [str(_preset(tmp_path, **changes)), "--out", str(out)], out, field)
    if "weight" in str(changes) and "0}" in str(changes):
        assert "positive" in err


def test_bad_arguments_and_a_used_folder_are_refused(tmp_path, capsys):
    preset = str(_preset(tmp_path))
    out = tmp_path / "out"
    _fails(capsys, [preset, "--out", str(out), "--episodes", "0"], out, "--episodes")
    _fails(capsys, [preset, "--out", str(out), "--workers", "1", "--scheduler", "tcp://x:1"],
           out, "--scheduler")
    _fails(capsys, [preset, "--out", str(out), "--resume"], out, "--resume")
    used = tmp_path / "used"
    used.mkdir()
    (used / "something").write_text("x")
    assert main([preset, "--out", str(used)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert sorted(p.name for p in used.iterdir()) == ["something"]


def test_an_unreachable_scheduler_fails_fast(tmp_path, capsys):
    with socket.socket() as s:          # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "out"
    t0 = time.monotonic()
    _fails(capsys, [str(_preset(tmp_path)), "--out", str(out), "--scheduler",
                    f"tcp://127.0.0.1:{port}"], out, "--scheduler")
    assert time.monotonic() - t0 < 20.0


def test_replay_of_a_missing_campaign_is_bad_input(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "episodes.jsonl"), "--episode", "0"]) == 2
    assert "campaign.json" in capsys.readouterr().err
