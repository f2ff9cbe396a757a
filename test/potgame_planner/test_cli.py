"""`potgame solve`: JSON contents, plots, exit codes and one-line errors."""
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from potgame_planner import cli

SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.mark.parametrize("backend", ["ipopt", "fatrop"])
def test_solve_four_unicycles_certified_json(scenario_dir, tmp_path, backend):
    out = tmp_path / "out.json"
    png = tmp_path / "paths.png"
    rc = cli.main(["solve", str(scenario_dir / "four_unicycles.yaml"), "--backend", backend,
                   "--certify", "--json", str(out), "--plot", str(png)])
    assert rc == 0
    data = json.loads(out.read_text())
    assert data["status"] == "solved" and data["backend"] == backend
    assert data["nash_gap"] <= 1e-4 and data["certified"] is True
    assert set(data["nash_gap_per_agent"]) == {"a1", "a2", "a3", "a4"}
    assert set(data["best_response_cost_per_agent"]) == {"a1", "a2", "a3", "a4"}
    assert all(v >= 0.3 - 1e-4 for v in data["min_distance"].values())
    for name, agent in data["agents"].items():
        assert len(agent["x"]) == 51 and len(agent["u"]) == 50
        assert all(abs(v) <= 3 + 1e-6 for row in agent["u"] for v in row)
    assert data["solve_time_s"] > 0 and data["iterations"] > 0
    assert png.stat().st_size > 10_000


def test_solve_rod_scenario_holds_rod_length(scenario_dir, tmp_path):
    out = tmp_path / "rod.json"
    assert cli.main(["solve", str(scenario_dir / "rod_two_humans.yaml"), "--certify",
                     "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    cf1 = data["agents"]["cf1"]["x"]
    cf2 = data["agents"]["cf2"]["x"]
    for a, b in zip(cf1[1:], cf2[1:]):
        d = sum((p - q) ** 2 for p, q in zip(a[:3], b[:3])) ** 0.5
        assert abs(d - 0.5) <= 1e-4
    assert data["nash_gap"] <= 1e-4


def _run(args, cwd):
    env = {"PYTHONPATH": str(SRC), "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "potgame_planner.cli", *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("content, fragment", [
    ("name: [unclosed\n", "not valid YAML"),
    (yaml.safe_dump({"name": "x", "agents": [{"name": "a", "dynamics": "warp",
                                              "x0": [0], "goal": [0]}]}), "dynamics: must be one of"),
])
def test_bad_input_is_one_line_no_traceback(tmp_path, content, fragment):
    p = tmp_path / "bad.yaml"
    p.write_text(content)
    r = _run(["solve", str(p)], tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and lines[0].startswith("potgame: error:")


def test_non_potential_game_is_an_input_error(tmp_path, monkeypatch):
    from potgame_planner import potential
    def refuse(game, check=True):
        raise potential.NotAPotentialGameError("agent 'a' depends on agent 'b'")
    monkeypatch.setattr("potgame_planner.ocp.build_potential", refuse)
    scen = Path(__file__).resolve().parents[2] / "config" / "scenarios" / "four_unicycles.yaml"
    assert cli.main(["solve", str(scen)]) == 2


def test_failed_solve_exits_nonzero_and_says_so(tmp_path, capsys):
    data = {"name": "stuck", "dt": 0.1, "horizon": 3,
            "agents": [{"name": n, "dynamics": "integrator", "dim": 2, "x0": x, "goal": x,
                        "u_min": [-0.1, -0.1], "u_max": [0.1, 0.1]}
                       for n, x in (("p", [0, 0]), ("q", [3, 0]))],
            "constraints": [{"type": "fixed_distance", "agents": ["p", "q"], "distance": 1.0,
                             "dims": [0, 1]}],
            "solver": {"max_iter": 50}}
    p = tmp_path / "stuck.yaml"
    p.write_text(yaml.safe_dump(data))
    out = tmp_path / "stuck.json"
    assert cli.main(["solve", str(p), "--json", str(out)]) == 1
    result = json.loads(out.read_text())
    assert result["status"] != "solved" and result["max_violation"] > 0.1
    assert "status" in capsys.readouterr().out


def test_a_bug_is_one_line_not_a_traceback(monkeypatch, capsys):
    # any unforeseen exception inside a command: exit 3, one line naming it
    def broken(args):
        raise ZeroDivisionError("division by zero")
    monkeypatch.delenv("POTGAME_DEBUG", raising=False)
    monkeypatch.setattr(cli, "_parser", _parser_with(cli, broken))
    assert cli.main(["solve", "x.yaml"]) == cli.EXIT_INTERNAL
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "internal error: ZeroDivisionError" in err
    monkeypatch.setenv("POTGAME_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        cli.main(["solve", "x.yaml"])


def test_ctrl_c_is_reported_not_a_traceback(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "_parser", _parser_with(cli, interrupted))
    assert cli.main(["solve", "x.yaml"]) == cli.EXIT_INTERRUPTED
    assert capsys.readouterr().err.strip() == "potgame: interrupted"


def _parser_with(cli, func):
    """The real parser, with every command routed to ``func``."""
    real = cli._parser

    def parser():
        p = real()
        p.set_defaults(func=func)
        sub = next(a for a in p._actions if a.__class__.__name__ == "_SubParsersAction")
        for sp in sub.choices.values():
            sp.set_defaults(func=func)
        return p
    return parser


# ------------------------------------------------ animate / campaign dispatch
def _tiny_flight(path, seconds=1.0):
    """A recording with one drone (it has a plan topic) and one person, 100 Hz poses."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg
    from rclpy.serialization import serialize_message

    from potgame_shared.recording import McapRecorder

    with McapRecorder(path) as rec:
        rec.write("/cf1/plan", "nav_msgs/msg/Path", serialize_message(PathMsg()), 1)
        for k in range(int(seconds * 100) + 1):
            t = 0.01 * k
            for name, xyz in (("cf1", (t, 0.0, 1.0)), ("h1", (1.0, 1.0 - t, 1.0))):
                m = PoseStamped()
                m.header.frame_id = "world"
                m.header.stamp.sec, m.header.stamp.nanosec = 0, int(round(t * 1e9))
                m.pose.position.x, m.pose.position.y, m.pose.position.z = map(float, xyz)
                m.pose.orientation.w = 1.0
                rec.write(f"/{name}/pose", "geometry_msgs/msg/PoseStamped",
                          serialize_message(m), int(t * 1e9) + 10)
    return path


def test_animate_subcommand_writes_the_gif(tmp_path, capsys):
    from PIL import Image

    rec = _tiny_flight(tmp_path / "flight.mcap")
    gif = tmp_path / "flight.gif"
    assert cli.main(["animate", str(rec), "-o", str(gif), "--fps", "5", "--speed", "2",
                     "--side"]) == 0
    assert "1 drones, 1 people" in capsys.readouterr().out
    with Image.open(gif) as im:
        assert im.n_frames == 6                  # 0.0, 0.2, ..., 1.0 s of sim time
        assert im.info["duration"] == pytest.approx(100, abs=10)   # --speed 2: 0.2 s / 2


def test_campaign_subcommand_reaches_the_campaign_cli(monkeypatch):
    import potgame_campaign.cli as campaign_cli

    seen = []
    monkeypatch.setattr(campaign_cli, "main", lambda argv=None: seen.append(argv) or 7)
    argv = ["replay", "out/episodes.jsonl", "--episode", "3"]
    assert cli.main(["campaign", *argv]) == 7
    assert seen == [argv]                        # the arguments unchanged, the status back


def test_help_lists_the_subcommands(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert "animate" in text and "campaign" in text and "MCAP" in text
    with pytest.raises(SystemExit) as e:
        cli.main(["animate", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: potgame animate") and "--side" in text and "--speed" in text
    with pytest.raises(SystemExit) as e:
        cli.main(["campaign", "--help"])
    assert e.value.code == 0 and "usage: potgame campaign" in capsys.readouterr().out


@pytest.mark.parametrize("args, fragment", [
    (["fly"], "invalid choice: 'fly'"),
    (["solve"], "the following arguments are required: scenario"),
    (["animate"], "the following arguments are required: recording, -o/--output"),
    (["animate", "{rec}", "-o", "{tmp}/f.gif", "--fps", "0"], "--fps and --speed must be"),
    (["animate", "{tmp}/missing.mcap", "-o", "{tmp}/f.gif"], "missing.mcap: no such file"),
    (["animate", "{rec}", "-o", "{tmp}/f.png"], "expected a .gif file"),
    (["animate", "{rec}", "-o", "{tmp}/no_dir_file/f.gif"], "--output: cannot write"),
    (["campaign", "{tmp}/missing.yaml"], "missing.yaml"),
])
def test_subcommand_bad_input_is_one_line(tmp_path, args, fragment):
    rec = _tiny_flight(tmp_path / "flight.mcap", seconds=0.1)
    (tmp_path / "no_dir_file").write_text("a file where a folder should be")
    args = [a.format(rec=rec, tmp=tmp_path) for a in args]
    r = _run(args, tmp_path)
    assert r.returncode == 2, r.stderr
    # pybullet's C extension prints its build date on import (the campaign imports the sim)
    lines = [x for x in r.stderr.strip().splitlines() if not x.startswith("pybullet build time")]
    assert len(lines) == 1 and fragment in lines[0], r.stderr
    assert lines[0].startswith("potgame"), lines
    assert not list(tmp_path.glob("*.gif")) and not list(tmp_path.glob("*.png"))
