"""Fuzzing the simulator's configuration (:meth:`WorldConfig.validate`).

Property: a valid world (two drones carrying a rod, two humans) with one
field of one part replaced by anything gives either a :class:`ConfigError`
with a one-line message (naming the replaced field when the new value has
the wrong type), or passes validation holding only sane values: finite real
numbers where numbers belong, booleans for flags.  Never another exception.

Reproducible in CI: ``derandomize=True`` and no example database.
"""
import dataclasses
import math
import numbers
import sys

from hypothesis import given, settings
from hypothesis import strategies as st

from potgame_sim.config import (ArenaConfig, ConfigError, DisturbanceConfig, DroneConfig,
                                HumanConfig, MonitorConfig, RatesConfig, RodConfig, WorldConfig)

FUZZ = settings(deadline=None, derandomize=True, database=None)

_SCALARS = st.one_of(
    st.none(), st.booleans(),
    st.integers(min_value=-5, max_value=1000),
    st.sampled_from([10 ** 400, -10 ** 400, 10 ** 19]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 0.01, 0.5, 1.0, 240.0, math.nan, math.inf, -math.inf, 1e308]),
    st.sampled_from(["", "cf1", "cf2", "h1", "1e-3", "0.5", "x y"]),
    st.text(max_size=4),
)
VALUES = st.one_of(_SCALARS, st.lists(_SCALARS, max_size=4),
                   st.tuples(_SCALARS, _SCALARS), st.tuples(_SCALARS, _SCALARS, _SCALARS),
                   st.lists(st.tuples(_SCALARS, _SCALARS), max_size=2),
                   st.dictionaries(st.text(max_size=3), _SCALARS, max_size=2))


def _world() -> WorldConfig:
    return WorldConfig(
        drones=[DroneConfig("cf1", (-2.0, -0.25, 1.0), goal=(2.0, -0.25, 1.0)),
                DroneConfig("cf2", (-2.0, 0.25, 1.0), goal=(2.0, 0.25, 1.0))],
        humans=[HumanConfig("h1", (0.3, -2.2), (0.3, 2.5), waypoints=((0.3, 0.0),)),
                HumanConfig("h2", (-0.9, 2.4), (-0.9, -2.5), speed_mps=1.5)],
        rods=[RodConfig(("cf1", "cf2"), length=0.5)],
        arenas=[ArenaConfig(("cf1", "cf2"), (-3.0, -2.5, 0.3), (3.0, 2.5, 2.2))],
        disturbance=DisturbanceConfig(wind_force_n=(0.01, 0.0, 0.0), gust_std_n=0.01, seed=3))


def _parts(world):
    """(dotted prefix, object) of every dataclass in ``world`` (the world included)."""
    yield "", world
    for k, d in enumerate(world.drones):
        yield f"drones[{k}].", d
    for k, h in enumerate(world.humans):
        yield f"humans[{k}].", h
    for k, r in enumerate(world.rods):
        yield f"rods[{k}].", r
    for k, a in enumerate(world.arenas):
        yield f"arenas[{k}].", a
    for name in ("rates", "monitor", "disturbance"):
        yield f"{name}.", getattr(world, name)


# the leaves: replacing a whole part (``rates``, a list of parts) by junk is a
# programming error, not an input
FIELDS = [(prefix, f.name) for prefix, part in _parts(_world())
          for f in dataclasses.fields(part)
          if not dataclasses.is_dataclass(getattr(part, f.name))
          and f.name not in ("drones", "humans", "rods", "arenas")]


def _wrong_type(default, value) -> bool:
    """``value`` cannot stand for a field whose valid value is ``default``."""
    if isinstance(default, bool):
        return not isinstance(value, bool)
    if isinstance(default, numbers.Real):
        return isinstance(value, bool) or not isinstance(value, numbers.Real)
    if isinstance(default, str):
        return not isinstance(value, str)
    if isinstance(default, tuple) and default and isinstance(default[0], numbers.Real):
        return not isinstance(value, (tuple, list)) or any(
            isinstance(v, bool) or not isinstance(v, numbers.Real) for v in value)
    return False


def _sane(prefix, part):
    """Every numeric field finite and real, every flag a bool, every vector finite."""
    for f in dataclasses.fields(part):
        v = getattr(part, f.name)
        where = f"{prefix}{f.name}"
        if isinstance(f.default, bool):
            assert isinstance(v, bool), (where, v)
        elif isinstance(f.default, numbers.Integral):      # the seed: any size
            assert not isinstance(v, bool) and isinstance(v, numbers.Integral), (where, v)
        elif isinstance(f.default, numbers.Real):
            assert _finite(v), (where, v)
        elif f.name in ("start", "goal", "wind_force_n", "lower", "upper") and v is not None:
            assert all(_finite(x) for x in v), (where, v)


def _finite(x) -> bool:
    # a float, or an int within float range (10**400 would become inf)
    return (not isinstance(x, bool) and isinstance(x, numbers.Real)
            and -sys.float_info.max <= x <= sys.float_info.max)


@settings(FUZZ, max_examples=500)
@given(st.sampled_from(FIELDS), VALUES)
def test_one_bad_field_is_named_or_the_world_is_sane(field, value):
    prefix, name = field
    world = _world()
    part = dict(_parts(world))[prefix]
    default = getattr(part, name)
    setattr(part, name, value)
    try:
        world.validate()
    except ConfigError as e:
        msg = str(e)
        assert "\n" not in msg and msg.startswith(f"{e.field}: ") and e.detail.strip(), msg
        if _wrong_type(default, value):
            # a vector element is named precisely (start[0])
            assert e.field == f"{prefix}{name}" or e.field.startswith(f"{prefix}{name}["), \
                (e.field, msg)
        return
    assert getattr(part, name) is value          # validation changes nothing
    for p, obj in _parts(world):
        _sane(p, obj)


@settings(FUZZ, max_examples=100)
@given(st.lists(st.tuples(st.sampled_from(["cf1", "cf2", "cf3", "h1"]),
                          st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-1, 3))),
                min_size=0, max_size=4),
       st.lists(st.tuples(st.sampled_from(["cf1", "cf2", "cf3"]),
                          st.sampled_from(["cf1", "cf2", "cf3", "h1"])), max_size=2))
def test_any_fleet_is_valid_or_named(drones, rods):
    """Random drone lists and rod pairs: duplicates, unknown drones, bad starts are named."""
    world = WorldConfig(drones=[DroneConfig(n, p) for n, p in drones],
                        humans=[HumanConfig("h1", (4.0, 4.0), (4.0, -4.0))],
                        rods=[RodConfig(r) for r in rods])
    try:
        world.validate()
    except ConfigError as e:
        assert "\n" not in str(e) and e.field
        return
    names = [d.name for d in world.drones]
    assert names and len(set(names)) == len(names)
    assert all(d.start[2] > 0.05 for d in world.drones)
    carried = [n for r in rods for n in r]
    assert len(set(carried)) == len(carried) and set(carried) <= set(names)
    for rod in world.rods:
        a, b = (world.drone(n).start for n in rod.drones)
        assert abs(math.dist(a, b) - rod.length) <= world.rod_start_tolerance_m


NASTY = [None, "x", [], 0, -1, math.nan, math.inf, 10 ** 400, True, (1.0,), {"a": 1}]


def test_every_field_refuses_or_keeps_each_nasty_value():
    """Deterministic sweep: every leaf field x each value of NASTY; lists every failure."""
    failures = []
    for prefix, name in FIELDS:
        for value in NASTY:
            world = _world()
            part = dict(_parts(world))[prefix]
            default = getattr(part, name)
            setattr(part, name, value)
            try:
                world.validate()
            except ConfigError as e:
                if "\n" in str(e) or (_wrong_type(default, value)
                                      and e.field != f"{prefix}{name}"):
                    failures.append(f"{prefix}{name}={value!r}: {e}")
                continue
            except Exception as e:          # noqa: BLE001 -- the finding is the type
                failures.append(f"{prefix}{name}={value!r}: {type(e).__name__}: {e}")
                continue
            try:
                for p, obj in _parts(world):
                    _sane(p, obj)
            except AssertionError as e:
                failures.append(f"{prefix}{name}={value!r}: accepted, {e}")
    assert not failures, "\n".join(failures)
