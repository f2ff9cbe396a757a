"""Fuzzing scenario files: the shipped scenarios, mutated field by field.

Property: whatever a field is changed to (wrong type, NaN, inf, negative,
huge, empty, ``'1e-3'`` text, nested junk, a typo'd key, deleted), loading
gives either a valid :class:`ScenarioSpec` whose game builds, or a
:class:`ScenarioError` whose message is one line, starts with the file and
names a field.  Any other exception fails the test (that is the point).

Reproducible in CI: ``derandomize=True`` (examples derived from the test
itself) and no example database.
"""
import copy
import math
import tempfile
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from potgame_planner.scenario import ScenarioError, ScenarioSpec, load_scenario, \
    parse_bench, parse_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "config" / "scenarios"
SHIPPED = {p.name: yaml.safe_load(p.read_text()) for p in sorted(SCENARIOS.glob("*.yaml"))}

FUZZ = settings(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])

# What a YAML value can be, and then some: numbers at the edges, numeric text
# (YAML 1.1 reads 1e-3 as a string), containers of junk.
_LEAVES = st.one_of(
    st.none(), st.booleans(),
    st.integers(min_value=-10, max_value=10),
    st.sampled_from([0, -1, 10 ** 6, 10 ** 19, 10 ** 400, -10 ** 400]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -0.0, 5e-324]),
    st.sampled_from(["", "1e-3", "0.1", "all", "cf1", "h1", "a1", "ipopt", "world", "\n", "a b"]),
    st.text(max_size=4),
)
JUNK = st.recursive(_LEAVES, lambda inner: st.one_of(
    st.lists(inner, max_size=7),
    st.dictionaries(st.one_of(st.text(max_size=4), st.sampled_from(["type", "agents", "x0"])),
                    inner, max_size=3)), max_leaves=8)


def _paths(node, prefix=()):
    """Every key/index path into a parsed YAML tree (containers included)."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


PATHS = [(name, path) for name, data in SHIPPED.items() for path in _paths(data) if path]


@st.composite
def mutated(draw):
    """(scenario data, what was done): one field replaced, deleted, or a key added."""
    name, path = draw(st.sampled_from(PATHS))
    data = copy.deepcopy(SHIPPED[name])
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add_key"]))
    if op == "replace":
        parent[path[-1]] = draw(JUNK)
    elif op == "delete":
        del parent[path[-1]]
    else:
        target = parent[path[-1]]
        container = target if isinstance(target, dict) else parent
        if isinstance(container, dict):
            container[draw(st.sampled_from(["gaol", "dims", "height", "bench", "Q", "1e-3"]))] = \
                draw(JUNK)
        else:
            container.append(draw(JUNK))
    return data, (name, op, path)


def _silently_retyped(data, how) -> bool:
    """A section or list replaced by a scalar: accepting it would be a silent default."""
    name, op, path = how
    if op != "replace" or path[-1] in ("agents", "around"):   # 'agents: cf1' is one name
        return False
    original = SHIPPED[name]
    for key in path:
        original = original[key]
    new = data
    for key in path:
        new = new[key]
    return isinstance(original, (list, dict)) and new is not None \
        and not isinstance(new, (list, dict))


def _check(load, source):
    """Run ``load()``: a spec whose game (and bench section) builds, or a good error."""
    try:
        spec = load()
    except ScenarioError as e:
        msg = str(e)
        assert "\n" not in msg and "\r" not in msg, msg
        assert msg.startswith(f"{source}: "), msg
        field, sep, detail = msg[len(source) + 2:].partition(": ")
        assert sep and field.strip() and detail.strip(), msg
        return None
    assert isinstance(spec, ScenarioSpec)
    game = spec.game()
    assert game.horizon == spec.horizon and game.dt == spec.dt
    assert math.isfinite(spec.dt) and spec.dt > 0 and spec.horizon >= 1
    for a in spec.agents:
        # names become ROS namespaces and error-message parts
        assert a.name.isprintable() and not any(c.isspace() or c == "/" for c in a.name)
        for v in (a.x0, a.goal, a.Q, a.R, a.Qf):
            assert all(math.isfinite(x) for x in v), (a.name, v)
        # an infinite bound only on its open side (else no value is admissible)
        for lo, hi in ((a.u_min, a.u_max), (a.x_min, a.x_max)):
            assert all(x < math.inf for x in lo or ()) and all(x > -math.inf for x in hi or ())
    if spec.bench:
        parse_bench(spec)
    return spec


@settings(FUZZ, max_examples=400)
@given(mutated())
def test_mutated_scenario_loads_or_names_the_field(case):
    data, how = case
    spec = _check(lambda: parse_scenario(data, source="fuzz.yaml"), "fuzz.yaml")
    assert spec is None or not _silently_retyped(data, how), how
    name, op, path = how
    # Accepted: what was written is what the spec holds (no silent default).
    if spec is not None and op == "replace" and path in (("dt",), ("horizon",)):
        assert getattr(spec, path[0]) == data[path[0]]


@settings(FUZZ, max_examples=40)
@given(mutated())
def test_mutated_scenario_file_loads_or_names_the_file(case):
    data, _ = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.yaml"
        path.write_text(yaml.safe_dump(data))
        _check(lambda: load_scenario(path), str(path))


@settings(FUZZ, max_examples=80)
@given(st.binary(max_size=60) | st.text(max_size=60).map(str.encode))
def test_any_bytes_load_or_name_the_file(content):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "raw.yaml"
        path.write_bytes(content)
        _check(lambda: load_scenario(path), str(path))


@settings(FUZZ, max_examples=60)
@given(st.sampled_from(sorted(SHIPPED)), st.integers(min_value=0, max_value=10),
       st.floats(min_value=-1e6, max_value=1e6))
def test_accepted_numbers_are_kept(name, index, value):
    """A valid replacement of an agent's goal component is loaded as written."""
    data = copy.deepcopy(SHIPPED[name])
    agent = data["agents"][index % len(data["agents"])]
    goal = agent["goal"]
    i = index % len(goal)
    goal[i] = value
    try:
        spec = parse_scenario(data, source="fuzz.yaml")
    except ScenarioError as e:
        # only a human's height may refuse a new value (r is constant)
        assert agent["dynamics"] == "human" and i == 2, str(e)
        return
    loaded = spec.agent(agent["name"]).goal
    # a human's goal may omit r: [px, py, theta] is stored as [px, py, r, theta]
    j = i + 1 if agent["dynamics"] == "human" and len(goal) == 3 and i == 2 else i
    assert loaded[j] == value


NASTY = [None, "", [], {}, 0, -1, math.nan, math.inf, 10 ** 400, "1e-3", [[1.0]], {"x": 1},
         True]


def test_every_field_refuses_or_keeps_each_nasty_value():
    """Deterministic sweep: every field of every shipped scenario x each value of NASTY."""
    for name, path in PATHS:
        for value in NASTY:
            data = copy.deepcopy(SHIPPED[name])
            parent = data
            for key in path[:-1]:
                parent = parent[key]
            parent[path[-1]] = copy.deepcopy(value)
            how = (name, "replace", path)
            spec = _check(lambda: parse_scenario(data, source="fuzz.yaml"), "fuzz.yaml")
            assert spec is None or not _silently_retyped(data, how), how
