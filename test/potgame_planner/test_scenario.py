"""Scenario files: valid ones load; every bad input gets an error naming the field."""
import math

import pytest
import yaml

from potgame_planner.constraints import CylinderClearance, FixedDistance, MaxSpeed, MinDistance
from potgame_planner.scenario import ScenarioError, load_scenario, parse_scenario


def _base():
    return {
        "name": "t", "dt": 0.1, "horizon": 5,
        "agents": [
            {"name": "a", "dynamics": "unicycle", "x0": [0, 0, 0], "goal": [1, 0, 0]},
            {"name": "b", "dynamics": "unicycle", "x0": [1, 1, 0], "goal": [0, 1, 0]},
        ],
        "constraints": [{"type": "min_distance", "agents": "all", "distance": 0.3}],
    }


def test_shipped_scenarios_load_and_build(four_unicycles, rod_two_humans):
    g4 = four_unicycles.game()
    assert g4.horizon == 50 and g4.dt == pytest.approx(0.1)
    assert sum(isinstance(c, MinDistance) for c in g4.constraints) == 6   # every pair
    g2 = rod_two_humans.game()
    assert g2.horizon == 5
    kinds = {type(c) for c in g2.constraints}
    assert {FixedDistance, CylinderClearance, MinDistance, MaxSpeed} <= kinds
    assert sum(isinstance(c, CylinderClearance) for c in g2.constraints) == 4   # 2 x 2
    assert rod_two_humans.agent("h1").x0[2] == 1.0


def test_defaults_fill_weights():
    spec = parse_scenario(_base())
    a = spec.agent("a")
    assert a.Q == [1.0, 1.0, 0.0] and a.R == [1.0, 1.0] and a.Qf == [100.0, 100.0, 0.0]
    assert spec.solver.backend == "ipopt"


def test_human_state_may_omit_height():
    data = _base()
    data["agents"][0] = {"name": "h", "dynamics": "human", "height": 1.2,
                         "x0": [0, 0, 0.5], "goal": [1, 0, 0.5]}
    spec = parse_scenario(data)
    assert spec.agent("h").x0 == [0.0, 0.0, 1.2, 0.5]


def _mutate(fn):
    data = _base()
    fn(data)
    return data


BAD = [
    ("unknown dynamics", lambda d: d["agents"][0].update(dynamics="rocket"),
     r"agents\[0\] \(a\)\.dynamics: must be one of unicycle, integrator, human, got 'rocket'"),
    ("unknown constraint type", lambda d: d["constraints"].append({"type": "tether", "agents": "all"}),
     r"constraints\[1\]\.type: must be one of min_distance, .*, got 'tether'"),
    ("unknown agent in constraint",
     lambda d: d["constraints"].append({"type": "min_distance", "agents": ["a", "zz"], "distance": 1}),
     r"constraints\[1\] \(min_distance\)\.agents\[1\]: unknown agent 'zz'"),
    ("wrong vector length", lambda d: d["agents"][1].update(x0=[1, 1]),
     r"agents\[1\] \(b\)\.x0: expected 3 numbers, got 2"),
    ("wrong weight length", lambda d: d["agents"][0].update(R=[1, 1, 1]),
     r"agents\[0\] \(a\)\.R: expected 2 numbers, got 3"),
    ("negative distance", lambda d: d["constraints"][0].update(distance=-0.3),
     r"constraints\[0\] \(min_distance\)\.distance: must be > 0, got -0\.3"),
    ("NaN", lambda d: d["agents"][0].update(goal=[1, math.nan, 0]),
     r"agents\[0\] \(a\)\.goal\[1\]: is NaN"),
    ("missing field", lambda d: d["agents"][0].pop("x0"), r"agents\[0\] \(a\)\.x0: is missing"),
    ("missing agents", lambda d: d.pop("agents"), r"agents: is missing"),
    ("string for number", lambda d: d.update(dt="fast"), r"dt: expected a number, got 'fast'"),
    ("negative weight", lambda d: d["agents"][0].update(Q=[1, -1, 0]),
     r"agents\[0\] \(a\)\.Q\[1\]: must be >= 0, got -1"),
    ("bounds crossed", lambda d: d["agents"][0].update(u_min=[1, -1], u_max=[0, 1]),
     r"agents\[0\] \(a\)\.u_min\[0\]: 1 exceeds u_max\[0\] = 0"),
    ("typo in field", lambda d: d["agents"][0].update(gaol=[1, 0, 0]),
     r"agents\[0\] \(a\): unknown field\(s\) gaol"),
    ("duplicate agent", lambda d: d["agents"][1].update(name="a"), r"agents\[1\]\.name: 'a' is used twice"),
    ("dims out of range",
     lambda d: d["constraints"][0].update(dims=[0, 5]), r"index 5 out of range for agent 'a'"),
    ("integrator without dim", lambda d: d["agents"][0].update(dynamics="integrator"),
     r"agents\[0\] \(a\)\.dim: is missing"),
    ("bad solver option", lambda d: d.update(solver={"backend": "snopt"}),
     r"solver: solver\.backend must be one of ipopt, fatrop"),
    ("unknown solver option", lambda d: d.update(solver={"tolerance": 1e-3}),
     r"solver: unknown field\(s\) tolerance"),
    ("horizon zero", lambda d: d.update(horizon=0), r"horizon: must be >= 1"),
    ("rod with three agents",
     lambda d: d["constraints"].append({"type": "fixed_distance", "agents": "all", "distance": 0.5})
     or d["agents"].append({"name": "c", "dynamics": "unicycle", "x0": [2, 2, 0], "goal": [2, 2, 0]}),
     r"a fixed distance joins exactly two agents"),
    ("nested agent list",
     lambda d: d["constraints"].append({"type": "min_distance", "agents": [["a"], "b"],
                                        "distance": 1}),
     r"constraints\[1\] \(min_distance\)\.agents\[0\]: unknown agent \['a'\]"),
    ("mixed-type unknown keys", lambda d: d.update({1: "x", None: "y"}),
     r"top level: unknown field\(s\) 1, None"),
    ("huge integer", lambda d: d.update(dt=10 ** 400), r"dt: is too large"),
    ("exponent without a dot", lambda d: d.update(dt="1e-1"), r"write 1\.0e-3"),
    ("repeated dims", lambda d: d["constraints"][0].update(dims=[0, 0]), r"repeats a component"),
    ("sphere on a heading",
     lambda d: d["constraints"].append({"type": "sphere_obstacle", "agents": ["a"],
                                        "center": [0.5, 0.5, 0.0], "radius": 0.2}),
     r"sphere_obstacle\)\.dims: \[0, 1, 2\] are not all position components of agent 'a'"),
    ("human height changes",
     lambda d: d["agents"].append({"name": "h", "dynamics": "human", "x0": [0, 0, 2.5, 0],
                                   "goal": [1, 0, 0.5, 0]}),
     r"agents\[2\] \(h\)\.goal\[2\]: r = 0.5 differs from x0's r = 2.5"),
]


@pytest.mark.parametrize("label, mutate, pattern", BAD, ids=[b[0] for b in BAD])
def test_bad_input_names_the_field(label, mutate, pattern):
    with pytest.raises(ScenarioError, match=pattern) as err:
        parse_scenario(_mutate(mutate), source="x.yaml")
    assert str(err.value).startswith("x.yaml: ")
    assert "\n" not in str(err.value)


def test_file_that_is_not_yaml(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("name: [unclosed\n  agents: {\n")
    with pytest.raises(ScenarioError, match=r"broken\.yaml: not valid YAML at line"):
        load_scenario(p)


def test_yaml_that_is_not_a_mapping(tmp_path):
    p = tmp_path / "list.yaml"
    p.write_text(yaml.safe_dump([1, 2, 3]))
    with pytest.raises(ScenarioError, match="top level: expected a mapping"):
        load_scenario(p)


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "nope.yaml")


# Inputs the fuzzing (test_fuzz_scenario.py) turned up; each once gave a
# traceback or was accepted as something else than what was written.
MORE_BAD = [
    ("constraints as a number", lambda d: d.update(constraints=0),
     r"constraints: expected a list, got 0"),
    ("solver as false", lambda d: d.update(solver=False), r"solver: expected a mapping, got False"),
    ("bench as a string", lambda d: d.update(bench="x"), r"bench: expected a mapping, got 'x'"),
    ("name with a newline", lambda d: d["agents"][0].update(name="a\nb"),
     r"agents\[0\]\.name: expected a name without spaces"),
    ("lower bound +inf", lambda d: d["agents"][0].update(x_min=[math.inf, 0, 0]),
     r"agents\[0\] \(a\)\.x_min\[0\]: inf admits no value"),
    ("upper bound -inf", lambda d: d["agents"][0].update(u_max=[-math.inf, 1]),
     r"agents\[0\] \(a\)\.u_max\[0\]: -inf admits no value"),
    ("huge integrator dim", lambda d: d["agents"][0].update(dynamics="integrator", dim=10 ** 12,
                                                            x0=[0, 0], goal=[0, 0]),
     r"agents\[0\] \(a\)\.x0: expected 1000000000000 numbers, got 2"),
    ("huge solver integer", lambda d: d.update(solver={"tol": 10 ** 400}),
     r"solver: .*too large"),
    ("description not text", lambda d: d.update(description=[1]),
     r"description: expected a string, got \[1\]"),
    ("vector as a set", lambda d: d["agents"][0].update(x0={0, 1, 2}),
     r"agents\[0\] \(a\)\.x0: expected a list of numbers"),
    ("nested name in a bench group",
     lambda d: d.update(bench={"perturb": {"together": [[["a"]]]}}),
     r"bench\.perturb\.together\[0\]: unknown agent \['a'\]"),
]


@pytest.mark.parametrize("label, mutate, pattern", MORE_BAD, ids=[b[0] for b in MORE_BAD])
def test_more_bad_input_names_the_field(label, mutate, pattern):
    with pytest.raises(ScenarioError, match=pattern) as err:
        parse_scenario(_mutate(mutate), source="x.yaml")
    assert str(err.value).startswith("x.yaml: ")
    assert "\n" not in str(err.value)


def test_empty_sections_are_absent():
    data = _base()
    data.update(constraints=None, solver=None, bench=None)
    spec = parse_scenario(data)
    assert spec.constraints == [] and spec.bench == {} and spec.solver.backend == "ipopt"


@pytest.mark.parametrize("content, pattern", [
    (b"name: t\n\xff\xfe\n", r"bad\.yaml: cannot read: not UTF-8 text"),
    (b"name: t\x07\n", r"bad\.yaml: not valid YAML: unacceptable character"),
])
def test_unreadable_text_is_one_line(tmp_path, content, pattern):
    p = tmp_path / "bad.yaml"
    p.write_bytes(content)
    with pytest.raises(ScenarioError, match=pattern) as err:
        load_scenario(p)
    assert "\n" not in str(err.value)
