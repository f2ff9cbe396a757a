"""`potgame bench`: sampling, success accounting, JSON layout, CLI errors."""
import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from potgame_planner import cli
from potgame_planner.baselines import JointResiduals
from potgame_planner.bench import (BenchError, Tolerances, build_method, evaluate,
                                   load_preset, parse_methods)
from potgame_planner.certificate import EquilibriumCertifier
from potgame_planner.initial_guess import straight_bowed_guess
from potgame_planner.sampling import draw_initial_states
from potgame_planner.scenario import BenchSpec, ScenarioError, load_scenario, parse_bench
from potgame_planner.solution import Solution, evaluate_costs, min_distances

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "config" / "scenarios" / "four_unicycles.yaml"
SUMMARY_KEYS = {"successes", "raw_successes", "mean_s", "std_s", "median_s", "p95_s", "max_s",
                "mean_iterations", "worst_violation", "worst_min_distance", "mean_nash_gap",
                "build_time_s"}


# ---------------------------------------------------------------- sampling
def test_bench_spec_of_the_paper_scenario(four_unicycles):
    b = parse_bench(four_unicycles)
    assert b == BenchSpec(samples=200, position=0.3, heading=0.3, heading_towards_goal=True)


def test_samples_are_reproducible_bounded_and_independent_of_count(four_unicycles):
    b = parse_bench(four_unicycles)
    five = draw_initial_states(four_unicycles, b, seed=3, count=5)
    again = draw_initial_states(four_unicycles, b, seed=3, count=2)
    other = draw_initial_states(four_unicycles, b, seed=4, count=2)
    for n in four_unicycles.x0:
        assert np.array_equal(five[0][n], again[0][n]) and np.array_equal(five[1][n], again[1][n])
        assert not np.array_equal(five[0][n], other[0][n])
    for s in five:
        for n, x in s.items():
            nominal, goal = four_unicycles.x0[n], four_unicycles.goals[n]
            assert np.all(np.abs(x[:2] - nominal[:2]) <= 0.3)
            towards = np.arctan2(*(goal[1::-1] - x[1::-1]))
            assert abs((x[2] - towards + np.pi) % (2 * np.pi) - np.pi) <= 0.3 + 1e-12
    spread = np.std([s["a1"][0] for s in draw_initial_states(four_unicycles, b, 0, 50)])
    assert 0.1 < spread < 0.25                        # uniform on +-0.3 has std 0.17


@pytest.mark.parametrize("bench, field", [
    ({"samples": 0}, "bench.samples"),
    ({"samples": 2, "perturb": {"position": -1}}, "bench.perturb.position"),
    ({"perturb": {"heading": "x"}}, "bench.perturb.heading"),
    ({"perturb": {"heading_towards_goal": 1}}, "bench.perturb.heading_towards_goal"),
    ({"perturb": {"spin": 1}}, "bench.perturb"),
    ({"sample": 3}, "bench"),
    ({}, "bench: missing"),
])
def test_bad_bench_spec_names_the_field(four_unicycles, bench, field):
    spec = copy.copy(four_unicycles)
    spec.bench = bench
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        parse_bench(spec)


# ------------------------------------------------------------- accounting
def test_a_solver_success_flag_alone_is_not_a_success(four_unicycles):
    """A 'solved' flag on colliding straight lines: raw success, not a success."""
    spec = four_unicycles
    game = spec.game()
    method = build_method("potential:ipopt", spec, game)
    states, inputs = straight_bowed_guess(game, spec.x0, spec.goals, bow=0.0)
    liar = Solution("solved", "claimed", 0, 0.0, "fake", states, inputs,
                    evaluate_costs(game, method.solver.potential, states, inputs, spec.goals),
                    0.0, 0.0, min_distances(game, states), np.zeros(0))
    rec, pos = evaluate(game, method, liar, spec.x0, spec.goals,
                        EquilibriumCertifier(game, spec.solver), JointResiduals(game), Tolerances())
    assert rec["raw_success"] and not rec["feasible"] and not rec["success"]
    assert rec["min_distance"] < 0.3 and pos is None


def test_method_names_are_validated():
    assert parse_methods("potential:ipopt, algames,ibr") == ["potential:ipopt", "algames", "ibr"]
    for bad in ("potential:snopt", "algames:ipopt", "newton", "ibr,ibr", ""):
        with pytest.raises(BenchError):
            parse_methods(bad)


def test_the_preset_resolves_paths_relative_to_itself():
    preset = load_preset(REPO / "config" / "benchmarks" / "four_unicycles_200.yaml")
    assert Path(preset["scenario"]) == SCENARIO
    assert preset["samples"] == 200 and preset["seed"] == 0
    assert preset["methods"] == ["potential:ipopt", "potential:fatrop", "potential:altro",
                                 "certified:fatrop", "algames", "ibr"]
    assert Path(preset["plot"]).parent == REPO / "docs" / "img"


@pytest.mark.parametrize("preset", sorted((REPO / "config" / "benchmarks").glob("*.yaml")),
                         ids=lambda p: p.name)
def test_every_shipped_preset_loads_and_its_options_are_valid(preset):
    data = load_preset(preset)
    assert Path(data["scenario"]).is_file()
    for kind, opts in (data.get("options") or {}).items():
        build = {"algames": "potgame_planner.baselines.algames:AlgamesSettings",
                 "ibr": "potgame_planner.baselines.ibr:IBRSettings"}[kind]
        module, cls = build.split(":")
        getattr(__import__(module, fromlist=[cls]), cls)(**(opts or {})).validate()


# --------------------------------------------------------------------- CLI
@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """The 5-sample smoke run of the benchmark that CI runs (the 200-sample
    benchmark is not part of CI)."""
    out = tmp_path_factory.mktemp("bench") / "tmp.json"
    png = out.with_suffix(".png")
    import contextlib
    import io
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = cli.main(["bench", str(SCENARIO), "--samples", "5", "--methods",
                         "potential:ipopt,potential:fatrop,algames,ibr", "--json", str(out), "--plot", str(png)])
    return code, json.loads(out.read_text()), png, err.getvalue()


def test_bench_smoke_writes_every_key(smoke):
    code, data, png, err = smoke
    assert code == cli.EXIT_OK
    assert data["samples"] == 5 and data["seed"] == 0
    for key in ("cpu", "cores", "python", "casadi", "numpy"):
        assert data["machine"][key]
    assert set(data["methods"]) == {"potential:ipopt", "potential:fatrop", "algames", "ibr"}
    for name, s in data["methods"].items():
        assert SUMMARY_KEYS <= set(s), name
        assert 0 <= s["successes"] <= s["raw_successes"] <= 5
        # the summary is the records' statistics
        times = [r["methods"][name]["solve_time_s"] for r in data["records"]]
        assert s["median_s"] == pytest.approx(np.median(times))
        assert s["max_s"] == max(times) and s["mean_s"] == pytest.approx(np.mean(times))
        assert s["successes"] == sum(r["methods"][name]["success"] for r in data["records"])
    # every potential OCP solve of the smoke samples is a certified equilibrium
    # (docs/benchmarks.md: 200/200); the game solvers succeed on ~98 %
    for name in ("potential:ipopt", "potential:fatrop"):
        assert data["methods"][name]["successes"] == data["methods"][name]["certified"] == 5
    for name in ("algames", "ibr"):
        assert data["methods"][name]["successes"] >= 4, name
    assert len(data["records"]) == 5
    for r in data["records"]:
        for name, m in r["methods"].items():
            assert m["solve_time_s"] > 0
            assert m["success"] == (m["raw_success"] and m["feasible"] and m["certified"])
            if m["success"]:
                assert m["nash_gap"] <= 1e-4 and m["min_distance"] >= 0.3 - 1e-4
    methods = sorted(data["methods"], key=list(data["methods"]).index)
    assert set(data["agreement"]) == {f"{a} vs {b}" for i, a in enumerate(methods)
                                      for b in methods[i + 1:]}
    for pair, a in data["agreement"].items():
        # compared exactly where both methods succeeded, counted as reported
        x, y = pair.split(" vs ")
        both = [r["sample"] for r in data["records"]
                if r["methods"][x]["success"] and r["methods"][y]["success"]]
        assert [row["sample"] for row in a["samples"]] == both
        assert a["both_succeeded"] == len(both)
        assert a["same_equilibrium"] == sum(row["distance_m"] <= a["same_tol_m"]
                                            for row in a["samples"])
        for row in a["samples"]:
            assert row["nash_gap_a"] <= 1e-4 and row["nash_gap_b"] <= 1e-4
    assert set(data["speed_ratios"]) == {f"{b} / {p}" for b in ("algames", "ibr")
                                         for p in ("potential:ipopt", "potential:fatrop")}
    for pair, r in data["speed_ratios"].items():
        b, p = pair.split(" / ")
        assert r == pytest.approx(data["methods"][b]["mean_s"] / data["methods"][p]["mean_s"])
    assert png.stat().st_size > 1000
    assert "5/5" in err                               # the progress bar ran to the end


def _scenario_with(tmp_path, bench):
    data = yaml.safe_load(SCENARIO.read_text())
    data["bench"] = bench
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_bad_bench_section_fails_on_load_not_only_in_bench(tmp_path):
    # `potgame solve` of this file must reject it too: validated on load
    path = _scenario_with(tmp_path, {"samples": 2, "perturb": {"position": -1}})
    with pytest.raises(ScenarioError, match=r"bench\.perturb\.position"):
        load_scenario(path)


@pytest.mark.parametrize("argv_tail, needle", [
    (["--methods", "potential:snopt"], "unknown backend"),
    (["--samples", "0"], "--samples"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, argv_tail, needle):
    code = cli.main(["bench", str(SCENARIO)] + argv_tail)
    err = capsys.readouterr().err.strip()
    assert code == cli.EXIT_USAGE
    assert len(err.splitlines()) == 1 and needle in err


def test_bad_bench_spec_exits_2_with_one_line(tmp_path, capsys):
    path = _scenario_with(tmp_path, {"perturb": {"position": -0.3}})
    code = cli.main(["bench", str(path), "--samples", "1"])
    err = capsys.readouterr().err.strip()
    assert code == cli.EXIT_USAGE
    assert len(err.splitlines()) == 1
    assert "bench.perturb.position" in err and err.startswith("potgame: error:")


def test_bad_preset_exits_2(tmp_path, capsys):
    preset = tmp_path / "p.yaml"
    preset.write_text(f"scenario: {SCENARIO}\noptions: {{algames: {{rho0: -1}}}}\n")
    code = cli.main(["bench", "--preset", str(preset)])
    err = capsys.readouterr().err.strip()
    assert code == cli.EXIT_USAGE and "options.algames" in err and len(err.splitlines()) == 1


def test_certified_method_times_the_whole_procedure(tmp_path):
    out = tmp_path / "c.json"
    code = cli.main(["bench", str(SCENARIO), "--samples", "1", "--methods",
                     "potential:fatrop,certified:fatrop", "--json", str(out), "--quiet"])
    assert code == cli.EXIT_OK
    data = json.loads(out.read_text())
    rec = data["records"][0]["methods"]
    assert rec["certified:fatrop"]["success"]
    assert rec["certified:fatrop"]["stats"]["certificate_rounds"] >= 1
    # The certified method includes every best-response solve: it is slower.
    assert rec["certified:fatrop"]["solve_time_s"] > rec["potential:fatrop"]["solve_time_s"]


def test_joint_residuals_call_nan_trajectories_infeasible(four_unicycles):
    import numpy as np
    from potgame_planner.baselines import JointResiduals
    game = four_unicycles.game()
    T = game.horizon
    states = {a.name: np.tile(four_unicycles.x0[a.name], (T + 1, 1)) for a in game.agents}
    inputs = {a.name: np.zeros((T, a.dynamics.input_dim)) for a in game.agents}
    res = JointResiduals(game)
    assert np.isfinite(res.violation(states, inputs, four_unicycles.x0))
    inputs["a4"][7, 1] = np.nan        # a late part: Python's max() used to drop it
    assert res.violation(states, inputs, four_unicycles.x0) == np.inf


def test_agreement_handles_agents_with_different_position_sizes(rod_two_humans):
    # drones move in space, people in the plane: stacking them used to raise
    from potgame_planner import bench
    from potgame_planner.initial_guess import straight_bowed_guess
    game = rod_two_humans.game()
    states, _ = straight_bowed_guess(game, rod_two_humans.x0, rod_two_humans.goals, 0.1)
    pos = bench._positions(game, states)
    assert pos.shape == (len(game.agents), game.horizon + 1, 3)
    h = game.names.index("h1")
    assert np.allclose(pos[h, :, :2], states["h1"][:, :2]) and np.allclose(pos[h, :, 2], 0)
    moved = {n: v.copy() for n, v in states.items()}
    moved["cf1"][:, 2] += 0.25                      # one drone 25 cm higher
    rec = [{"sample": 0, "methods": {"a": {"nash_gap": 0.0}, "b": {"nash_gap": 0.0}}}]
    out = bench.agreement(["a", "b"], rec, {"a": {0: pos}, "b": {0: bench._positions(game, moved)}})
    assert out["a vs b"]["max_distance_m"] == pytest.approx(0.25)



def test_grouped_agents_share_one_position_offset(rod_two_humans):
    b = parse_bench(rod_two_humans)
    assert b.together == (("cf1", "cf2"),)
    for x0 in draw_initial_states(rod_two_humans, b, 0, 20):
        d1 = x0["cf1"][:3] - np.asarray(rod_two_humans.x0["cf1"])[:3]
        d2 = x0["cf2"][:3] - np.asarray(rod_two_humans.x0["cf2"])[:3]
        assert np.allclose(d1, d2) and np.all(np.abs(d1) <= b.position)
        assert np.linalg.norm(x0["cf1"][:3] - x0["cf2"][:3]) == pytest.approx(0.5)
        assert not np.allclose(x0["h1"][:2], rod_two_humans.x0["h1"][:2])   # others move


@pytest.mark.parametrize("together, fragment", [
    ([["cf1", "cf9"]], "unknown agent 'cf9'"),
    ([["cf1", "cf2"], ["cf2", "h1"]], "'cf2' is in two groups"),
    ([["cf1", "h1"]], "positions differ in size"),
    ("cf1", "expected a list of agent-name lists"),
])
def test_bad_groups_name_the_field(rod_two_humans, together, fragment):
    spec = copy.copy(rod_two_humans)
    spec.bench = {"perturb": {"position": 0.1, "together": together}}
    with pytest.raises(ScenarioError, match="bench.perturb.together") as e:
        parse_bench(spec)
    assert fragment in str(e.value)
