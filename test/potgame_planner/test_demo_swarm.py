"""The demo with any scenario: every rod measured and drawn, a bad --scenario refused."""
from pathlib import Path

import numpy as np
import pytest

from potgame_planner.ros import demo
from potgame_planner.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "config" / "scenarios"


def _recorded_poses(spec, bend=None, steps=20):
    """Every body flying from x0 toward its goal; ``bend`` = (drone, m) stretches one rod."""
    poses = {}
    for a in spec.agents:
        x0, g = np.asarray(a.x0[:3], float), np.asarray(a.goal[:3], float)
        poses[a.name] = {}
        for k in range(steps):
            p = x0 + (g - x0) * k / (steps - 1)
            if bend and a.name == bend[0]:
                p = p + np.array([0.0, 0.0, bend[1]])
            poses[a.name][round(0.1 * k, 3)] = p
    return poses


def test_world_knows_every_rod_and_measures_each():
    path = SCENARIOS / "swarm_sixteen.yaml"
    world = demo._World.load(str(path))
    spec = load_scenario(path)
    assert world.rods == [(r.drones, r.length) for r in spec.rods] and len(world.rods) == 4
    stretched = world.rods[2][0][1]
    rec = demo._recorded_measures(_recorded_poses(spec, bend=(stretched, 0.3)), world.drones,
                                  world.humans, world.rods)
    errors = rec["rod_errors_m"]
    assert set(errors) == {f"{a}-{b}" for (a, b), _ in world.rods}
    bent = f"{world.rods[2][0][0]}-{stretched}"
    assert errors[bent] > 0.05 and rec["max_rod_error_m"] == errors[bent]
    assert all(v < 1e-9 for k, v in errors.items() if k != bent)


def test_paths_plot_of_sixteen_drones_has_one_colour_and_entry_each(tmp_path, monkeypatch):
    spec = load_scenario(SCENARIOS / "swarm_sixteen.yaml")
    world = demo._World.load(str(SCENARIOS / "swarm_sixteen.yaml"))
    from potgame_planner import plotting
    figures = []
    save = plotting.save_figure
    monkeypatch.setattr(plotting, "save_figure",
                        lambda fig, path: (figures.append(fig), save(fig, path))[1])
    out = demo.plot_paths(_recorded_poses(spec), world.drones, world.humans,
                          [d for d, _ in world.rods], world.keepout, world.goals,
                          tmp_path / "paths.png")
    assert out.is_file() and out.stat().st_size > 0
    ax = figures[0].axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [f"{h} (person)" for h in world.humans] + \
        [f"{d} (drone)" for d in world.drones]
    colours = {tuple(line.get_color()) if not isinstance(line.get_color(), str)
               else line.get_color() for line in ax.get_lines()
               if line.get_label() in {f"{d} (drone)" for d in world.drones}}
    assert len(colours) == len(world.drones) == 16


def test_bad_scenario_is_one_line_before_any_node_starts(tmp_path, capsys, monkeypatch):
    bad = tmp_path / "bad.yaml"
    bad.write_text((SCENARIOS / "swarm_eight.yaml").read_text().replace(
        "x0: [-2.6, -0.75, 1", "x0: [-2.6, -0.70, 1", 1))
    monkeypatch.setattr(demo, "run_demo", lambda *a, **k: (_ for _ in ()).throw(
        AssertionError("no node may start")))
    assert demo.main(["--scenario", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "constraints[0] (fixed_distance).distance" in err


def test_planner_params_file_is_read_after_planner_yaml_and_before_single_overrides(tmp_path):
    cmds = {e: [e] for e in demo.EXE}
    extra = tmp_path / "swarm.yaml"
    planner, _ = demo._node_commands(cmds, tmp_path, "s.yaml", tmp_path / "sum.json", 10.0, 1.0,
                                     {}, {"backend": "ipopt", "fallback_backend": ""},
                                     planner_params_file=extra)
    files = [planner[i + 1] for i, a in enumerate(planner) if a == "--params-file"]
    assert files == [str(tmp_path / "planner.yaml"), str(extra)]
    # ROS applies -p after the files; an empty value is YAML's empty string
    assert planner.index(str(extra)) < planner.index("backend:=ipopt")
    assert "fallback_backend:=''" in planner


@pytest.mark.parametrize("args, field", [
    (["--planner-params", "{missing}"], "--planner-params"),
    (["--planner-params", "{sim}"], "--planner-params"),
    (["--planner-param", "backend"], "--planner-param"),
])
def test_bad_planner_settings_are_one_line_before_any_node_starts(args, field, capsys,
                                                                  monkeypatch, tmp_path):
    root = SCENARIOS.parent
    args = [a.format(missing=tmp_path / "none.yaml", sim=root / "sim.yaml") for a in args]
    monkeypatch.setattr(demo, "run_demo", lambda *a, **k: (_ for _ in ()).throw(
        AssertionError("no node may start")))
    assert demo.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"demo: error: {field}:"), err


def test_the_swarm_planner_file_is_accepted_and_names_only_planner_fields():
    from potgame_planner.receding import PlannerConfig
    path = SCENARIOS.parent / "planner_swarm.yaml"
    assert demo.planner_params_problem(path) == ""
    import yaml
    params = yaml.safe_load(path.read_text())["planner_node"]["ros__parameters"]
    assert set(params) <= set(PlannerConfig.__dataclass_fields__)
    PlannerConfig.from_dict(params).validate()      # every value is valid
    assert params["decompose"] is True and params["human_model"] == "exogenous"


def test_several_planner_params_files_are_read_in_order(tmp_path, monkeypatch):
    """``--planner-params`` is repeatable, as the node's ``--params-file``: the
    swarm file, then its altro variant, each after planner.yaml, in order."""
    cmds = {e: [e] for e in demo.EXE}
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    planner, _ = demo._node_commands(cmds, tmp_path, "s.yaml", tmp_path / "sum.json", 10.0, 1.0,
                                     {}, {}, planner_params_file=[a, b])
    files = [planner[i + 1] for i, x in enumerate(planner) if x == "--params-file"]
    assert files == [str(tmp_path / "planner.yaml"), str(a), str(b)]
    seen = {}
    monkeypatch.setattr(demo, "run_demo", lambda *args, **kw: seen.update(kw) or
                        (_ for _ in ()).throw(demo.DemoError("stop here")))
    root = SCENARIOS.parent
    assert demo.main(["--planner-params", str(root / "planner_swarm.yaml"),
                      "--planner-params", str(root / "planner_swarm_altro.yaml")]) == 1
    assert seen["planner_params_file"] == [str(root / "planner_swarm.yaml"),
                                           str(root / "planner_swarm_altro.yaml")]


def test_the_swarm_altro_file_names_only_planner_fields_and_layers_validly():
    from potgame_planner.receding import PlannerConfig
    import yaml
    root = SCENARIOS.parent
    layered = {}
    for name in ("planner_swarm.yaml", "planner_swarm_altro.yaml"):
        assert demo.planner_params_problem(root / name) == ""
        params = yaml.safe_load((root / name).read_text())["planner_node"]["ros__parameters"]
        assert set(params) <= set(PlannerConfig.__dataclass_fields__)
        layered.update(params)
    PlannerConfig.from_dict(layered).validate()
    assert layered["backend"] == "altro" and layered["decompose"] is True
