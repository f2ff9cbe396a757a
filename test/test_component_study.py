"""scripts/component_study.py: component partitions, merge/split counting,
the solve-time prediction and the smoke run's outputs."""
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load_script():
    spec = importlib.util.spec_from_file_location("component_study",
                                                  ROOT / "scripts" / "component_study.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod          # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


cs = _load_script()


def test_events_of_a_known_transition():
    old = [("a",), ("b",), ("c",), ("d", "e")]
    new = [("a", "b", "c"), ("d",), ("e",)]
    assert cs.count_events(old, new) == (2, 1)        # 3 -> 1 is two merges; d,e one split
    assert cs.count_events(new, old) == (1, 2)
    assert cs.count_events(old, old) == (0, 0)
    # a merge and a split in one step: {a,b},{c,d} -> {a,c},{b},{d}
    assert cs.count_events([("a", "b"), ("c", "d")], [("a", "c"), ("b",), ("d",)]) == (1, 2)


def _closed_form_components(pos, horizon):
    """Union-find on |p_a - p_b| <= 0.3 m + 1 mm + 2 T dt v (written independently)."""
    reach = 0.3 + 1e-3 + 2 * horizon * 0.1 * 1.2
    n = len(pos)
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if np.linalg.norm(pos[i] - pos[j]) <= reach:
                parent[root(j)] = root(i)
    groups = {}
    for i in range(n):
        groups.setdefault(root(i), set()).add(f"cf{i + 1}")
    return sorted(map(frozenset, groups.values()), key=sorted)


@pytest.mark.parametrize("horizon", [5, 10])
def test_components_are_the_reachability_rule(horizon):
    rng = np.random.default_rng(horizon)
    model = cs.InteractionModel(cs.drone_game(25, horizon))
    for pos in cs.simulate(25, (6.0, 6.0, 3.0), 1.0, rng)[::3]:
        got = sorted(map(frozenset, cs.partition(model, pos)), key=sorted)
        assert got == _closed_form_components(pos, horizon)


def test_simulation_keeps_speed_and_arena():
    traj = cs.simulate(10, (4.0, 5.0, 2.0), 5.0, np.random.default_rng(1))
    assert traj.shape == (51, 10, 3)
    step = np.linalg.norm(np.diff(traj, axis=0), axis=2)
    assert np.all(step <= cs.SPEED * cs.DT + 1e-12)
    assert np.all(traj >= 0) and np.all(traj <= np.array([4.0, 5.0, 2.0]))
    start = traj[0]
    d = np.linalg.norm(start[:, None] - start[None], axis=2)[np.triu_indices(10, 1)]
    assert np.all(d >= cs.SEPARATION)


def test_power_law_prediction_recovers_exponent_and_counts_misses():
    pts = [{"family": "d5", "backend": "altro", "status": "measured", "repeats": 3, "n": n,
            "cpu_median_s": 1e-3 * n ** 2, "median_s": 1e-2 / n} for n in (4, 8, 16)]
    scaling = {"settings": {"backends": ["altro"], "families": [
        {"name": "d5", "scene": "drones_people", "horizon": 5}]}, "points": pts}
    law = cs.power_laws(scaling, 5)["altro"]
    assert law["exponent"] == pytest.approx(2.0) and law["coef"] == pytest.approx(1e-3)
    assert cs.power_laws(scaling, 10) == {}
    wall = cs.power_laws(scaling, 5, "median_s")["altro"]       # decreasing: not a law
    assert wall["exponent"] == pytest.approx(-1.0)
    assert "rejected" in wall
    run = cs.Run((1, 1, 1), 5, [[4], [16, 1], [8, 8]], [0, 0], [1, 0], 0.0)
    pred = cs.predicted_times(run, {"altro": law})["altro"]
    assert pred["max_s"] == pytest.approx(0.256)
    assert pred["over_period"] == pytest.approx(1 / 3)         # only 16 drones: 0.256 s
    assert pred["extrapolated_steps"] == 0.0
    assert "rejected" in cs.predicted_times(run, {"altro": wall})["altro"]


def test_smoke_run_outputs(tmp_path):
    out_json, out_plot = tmp_path / "c.json", tmp_path / "c.png"
    n = 12
    assert cs.main(["--drones", str(n), "--arena", "4,4,2", "--horizons", "5,10",
                    "--duration", "3", "--json", str(out_json), "--plot", str(out_plot)]) == 0
    res = json.loads(out_json.read_text())
    assert len(res["runs"]) == 2
    for row, sizes, merges, splits in zip(res["runs"], res["sizes"], res["merges"],
                                          res["splits"]):
        assert len(sizes) == row["steps"] == 31
        assert all(sum(s) == n for s in sizes)
        assert len(merges) == len(splits) == len(sizes) - 1
        for k, (m, s) in enumerate(zip(merges, splits)):
            assert m >= 0 and s >= 0
            assert m - s == len(sizes[k]) - len(sizes[k + 1])
        assert row["merges"] == sum(merges) and row["splits"] == sum(splits)
        assert row["merges_per_s"] == pytest.approx(sum(merges) / 3)
        assert row["largest"]["max"] == max(s[0] for s in sizes) <= n
    # a longer horizon reaches farther: components can only grow (same traffic, same seed)
    for a, b in zip(res["sizes"][0], res["sizes"][1]):
        assert b[0] >= a[0] and len(b) <= len(a)
    assert out_plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # replaying the stored runs gives the same summaries without simulating
    again = tmp_path / "again.json"
    assert cs.main(["--from-json", str(out_json), "--json", str(again)]) == 0
    replay = json.loads(again.read_text())
    assert replay["runs"] == res["runs"] and replay["sizes"] == res["sizes"]


@pytest.mark.parametrize("argv, option", [
    (["--arena", "4,4"], "--arena"),
    (["--arena", "4,x,2"], "--arena"),
    (["--arena", "4,-1,2"], "--arena"),
    (["--drones", "1"], "--drones"),
    (["--horizons", "5,0"], "--horizons"),
    (["--duration", "0"], "--duration"),
    (["--from-json", "/nonexistent/study.json"], "--from-json"),
    (["--scaling", "/nonexistent/scaling.json"], "--scaling"),
    (["--drones", "50", "--arena", "0.5,0.5,0.5", "--duration", "0.1"], "--arena"),
])
def test_bad_input_is_one_line_naming_the_option(argv, option, capsys, tmp_path):
    assert cs.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and option in err
