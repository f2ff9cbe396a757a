"""Fuzzing the planner node's parameters (:meth:`PlannerConfig.from_dict`).

Property: any mapping of parameter names to values gives either a
:class:`PlannerConfigError` whose ``field`` is the offending key (or one of
its elements, ``goals[3]``) with a one-line message, or a valid config that
holds exactly the values given (no silent default, no silent change).

Reproducible in CI: ``derandomize=True`` and no example database.
"""
import math
from dataclasses import fields

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from potgame_planner.receding.config import PlannerConfig, PlannerConfigError

FUZZ = settings(deadline=None, derandomize=True, database=None)
KIND = {f.name: f.metadata["kind"] for f in fields(PlannerConfig)}

_NUMBERS = st.one_of(
    st.integers(min_value=-5, max_value=100),
    st.sampled_from([10 ** 19, 10 ** 400, -10 ** 400]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1e-3, 0.25, 20.0, math.nan, math.inf, -math.inf, 1e308]),
    st.sampled_from([np.float64(0.5), np.int64(3), np.float32(1e-3)]),
)
_TEXT = st.one_of(st.sampled_from(["", "altro", "ipopt", "fatrop", "bounded", "game",
                                   "full_state", "position", "standard", "crazyswarm2",
                                   "cf1", "cf2", "h1", "1e-3", "true"]),
                  st.text(max_size=5))
_SCALARS = st.one_of(st.none(), st.booleans(), _NUMBERS, _TEXT)
VALUES = st.one_of(_SCALARS, st.lists(_SCALARS, max_size=9),
                   st.tuples(_NUMBERS, _NUMBERS, _NUMBERS, _NUMBERS),
                   st.lists(_TEXT, max_size=3), st.dictionaries(_TEXT, _SCALARS, max_size=2))


def _as_given(kind, value):
    """What a config must hold if ``value`` was accepted for a field of ``kind``."""
    if kind == "double":
        return float(value)
    if kind == "double_array":
        return [float(v) for v in value]
    if kind == "string_array":
        return list(value)
    if kind == "bool":
        return bool(value)
    return value


def _load(data):
    try:
        return PlannerConfig.from_dict(data, where="planner")
    except PlannerConfigError as e:
        msg = str(e)
        assert "\n" not in msg, msg
        assert msg.startswith(f"{e.field}: ") and e.detail.strip(), msg
        # an odd key (empty, with a newline) is shown as its repr, keeping one line
        assert any(e.field in (f"planner.{k}", f"planner.{k!r}")
                   or e.field.startswith(f"planner.{k}[") for k in data), (e.field, sorted(data))
        return None


@settings(FUZZ, max_examples=400)
@given(st.dictionaries(st.sampled_from(sorted(KIND)), VALUES, min_size=1, max_size=3))
def test_parameters_load_exactly_or_name_the_key(data):
    cfg = _load(data)
    if cfg is None:
        return
    for key, value in data.items():
        held = getattr(cfg, key)
        assert held == _as_given(KIND[key], value), (key, value, held)
        assert type(held) is type(_as_given(KIND[key], value)) or KIND[key] == "integer"
    # accepted numbers are finite real numbers
    for key, kind in KIND.items():
        v = getattr(cfg, key)
        if kind in ("double", "integer"):
            assert not isinstance(v, bool) and math.isfinite(v), (key, v)
        if kind == "double_array":
            assert all(math.isfinite(x) for x in v), (key, v)


@settings(FUZZ, max_examples=100)
@given(st.dictionaries(st.text(max_size=6), VALUES, min_size=1, max_size=2))
def test_unknown_keys_are_named(data):
    cfg = _load(data)
    if cfg is not None:
        assert set(data) <= set(KIND)


@settings(FUZZ, max_examples=100)
@given(st.sampled_from(sorted(KIND)), VALUES)
def test_round_trip_through_a_dict(key, value):
    """An accepted config rebuilds from its own values to an equal config."""
    cfg = _load({key: value})
    if cfg is None:
        return
    again = PlannerConfig.from_dict({f: getattr(cfg, f) for f in KIND})
    assert again == cfg
