"""scripts/scaling_benchmark.py: preset checks, scenes, the drop rule and the
smoke sweep's outputs (keys and files, never times)."""
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from potgame_planner.reachability import interaction_graph

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "config" / "bench" / "scaling_smoke.yaml"
FULL = ROOT / "config" / "bench" / "scaling.yaml"


def _load_script():
    spec = importlib.util.spec_from_file_location("scaling_benchmark",
                                                  ROOT / "scripts" / "scaling_benchmark.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod          # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


sb = _load_script()

POINT_KEYS = {"family", "n", "agents", "backend", "status", "note", "build_s", "warmup_s",
              "warmup_status", "repeats", "times_s", "solver_times_s", "statuses", "iterations",
              "median_s", "p95_s", "max_s", "solved", "certify_attempted", "certified",
              "cpu_times_s", "cpu_median_s", "cpu_p95_s",
              "nash_gaps", "certify_time_s", "codegen"}


def test_smoke_sweep_writes_every_key_and_the_plot(tmp_path):
    out_json, out_plot = tmp_path / "s.json", tmp_path / "s.png"
    assert sb.main(["--preset", str(SMOKE), "--json", str(out_json), "--plot", str(out_plot),
                    "--quiet"]) == 0
    res = json.loads(out_json.read_text())
    assert set(res) == {"preset", "description", "settings", "machine", "points", "dropped",
                        "exponents", "exponents_cpu"}
    for key in ("cpu", "cores", "load_average_start", "load_average_end", "blas",
                "wall_time_s"):
        assert key in res["machine"]
    assert {"threadpoolctl", "environment"} <= set(res["machine"]["blas"])
    preset = sb.load_preset(SMOKE)
    expected = {(f.name, n, b) for f in preset.families for n in f.sizes
                for b in preset.backends}
    assert {(p["family"], p["n"], p["backend"]) for p in res["points"]} == expected
    for p in res["points"]:
        assert set(p) == POINT_KEYS
        assert p["status"] == "measured" and p["repeats"] == preset.repeats
        assert 0 <= p["solved"] <= p["repeats"]
        assert p["certify_attempted"] <= min(p["solved"], preset.certify_repeats)
        assert p["certified"] <= p["certify_attempted"]
        assert min(p["times_s"]) <= p["median_s"] <= p["p95_s"] <= p["max_s"]
    for f in preset.families:
        for b in preset.backends:
            assert res["exponents"][f.name][b] is not None     # >= 2 measured sizes
            assert res["exponents_cpu"][f.name][b] is not None
    assert out_plot.stat().st_size > 0
    assert out_plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_backend_over_the_limit_is_dropped_for_larger_sizes():
    preset = sb.parse_preset({
        "backends": ["ipopt"], "limit_s": 1e-6, "repeats": 2, "certify_repeats": 0,
        "families": [{"name": "u", "scene": "unicycles_circle", "horizon": 5,
                      "sizes": [2, 3, 4]}]})
    res = sb.run_sweep(preset)
    assert [(p["n"], p["status"]) for p in res["points"]] == [(2, "exceeded")]
    assert res["points"][0]["repeats"] == 0          # the warm-up already exceeded the limit
    assert res["dropped"] == [{"family": "u", "backend": "ipopt", "after_n": 2,
                               "skipped_sizes": [3, 4]}]
    assert res["exponents"]["u"]["ipopt"] is None


def test_skipped_sizes_are_listed_with_their_reason_and_not_run():
    preset = sb.parse_preset({
        "backends": ["ipopt"], "repeats": 1, "certify_repeats": 0,
        "families": [{"name": "u", "scene": "unicycles_circle", "horizon": 5, "sizes": [2, 3],
                      "skip": {"ipopt": {"from": 3, "reason": "too slow to build"}}}]})
    res = sb.run_sweep(preset)
    assert [(p["n"], p["status"]) for p in res["points"]] == [(2, "measured"), (3, "skipped")]
    skipped = res["points"][1]
    assert skipped["repeats"] == 0 and "too slow to build" in skipped["note"]
    assert skipped["agents"] == 3


def test_drone_scene_starts_feasible_and_couples_people_and_drones():
    for n in (4, 8, 16):
        game, x0, goals = sb.drones_with_people(n, horizon=5, rng=np.random.default_rng(n),
                                                perturb=0.05)
        drones = [a.name for a in game.agents if a.name.startswith("cf")]
        people = [a.name for a in game.agents if a.name.startswith("h")]
        assert len(drones) == n and len(people) == sb.people_count(n)
        for i, a in enumerate(drones):
            for b in drones[i + 1:]:
                assert np.linalg.norm(x0[a][:3] - x0[b][:3]) > 0.3
            for h in people:
                assert np.linalg.norm(x0[a][:2] - x0[h][:2]) > 0.6324555320
        graph = interaction_graph(game, x0)
        edges = set(graph.edges)
        # the people walk into the drones' reach within the 0.5 s horizon
        assert any((d, h) in edges or (h, d) in edges for d in drones for h in people)


def test_the_full_preset_loads():
    preset = sb.load_preset(FULL)
    assert set(preset.backends) == {"altro", "fatrop", "ipopt"}
    assert preset.limit_s == 10.0


@pytest.mark.parametrize("patch, field", [
    ({"backends": ["ipopt", "nosuch"]}, "backends[1]"),
    ({"backends": ["ipopt", "ipopt"]}, "backends[1]"),
    ({"limit_s": 0}, "limit_s"),
    ({"repeats": 0}, "repeats"),
    ({"repeats": True}, "repeats"),
    ({"certify_repeats": -1}, "certify_repeats"),
    ({"extra": 1}, "extra"),
    ({"families": [{"name": "u", "scene": "unicycles_circle", "horizon": 5, "sizes": [2],
                    "skip": {"altro": {"from": 2, "reason": "x"}}}]}, "families[0].skip.altro"),
    ({"families": [{"name": "u", "scene": "unicycles_circle", "horizon": 5, "sizes": [2],
                    "skip": {"ipopt": {"from": 2}}}]}, "families[0].skip.ipopt.reason"),
    ({"families": [{"name": "u", "scene": "boats", "horizon": 5, "sizes": [2]}]},
     "families[0].scene"),
    ({"families": [{"name": "u", "scene": "unicycles_circle", "horizon": 5, "sizes": [4, 2]}]},
     "families[0].sizes"),
    ({"families": [{"name": "u", "scene": "unicycles_circle", "horizon": 5, "sizes": [1]}]},
     "families[0].sizes[0]"),
    ({"families": [{"name": "u", "scene": "unicycles_circle", "sizes": [2]}]},
     "families[0].horizon"),
    ({"families": [{"name": "u", "scene": "unicycles_circle", "horizon": 5, "sizes": [2],
                    "perturb": 0.5}]}, "families[0].perturb"),
])
def test_bad_preset_field_is_one_line_naming_it(patch, field):
    data = {"backends": ["ipopt"],
            "families": [{"name": "u", "scene": "unicycles_circle", "horizon": 5,
                          "sizes": [2]}], **patch}
    with pytest.raises(sb.ScalingError) as e:
        sb.parse_preset(data, "p.yaml")
    msg = str(e.value)
    assert "\n" not in msg and field in msg and msg.startswith("p.yaml: ")


def test_bad_preset_file_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("backends: [ipopt]\nfamilies: []\n")
    assert sb.main(["--preset", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "families" in err
