"""Campaign presets: YAML -> validated :class:`Preset`.

Schema (``config/campaigns/people.yaml`` is the documented example)::

    base_scenario: ../scenarios/rod_two_humans.yaml   # relative to this file
    episodes: 1000             # default --episodes
    seed: 0                    # default --seed
    time_limit_s: 20.0         # sim time per episode
    latency: measured          # or fixed:SECONDS
    nominal_drone_speed_mps: 0.8   # for the people's meeting times
    min_start_distance_m: 3.0  # people start this far from every drone
    gallery: 6                 # worst episodes drawn in OUT/gallery/
    planner: {}                # PlannerConfig fields (default: planner_node's)
    drones: {start_xy_m: 0.2, start_z_m: 0.1, goal_xy_m: 0.2, goal_z_m: 0.1}
    disturbance: {probability: 0.2, gust_std_n: [0, 0.02], gust_tau_s: 0.5,
                  pose_noise_std_m: [0, 0.005], yaw_noise_std_rad: [0, 0.01]}
    families:                  # at least one; weights >= 0, summing to > 0
      crossing: {weight: 1, speed_mps: [0.3, 1.5], ...}   # see potgame_campaign.families
      mixed: {weight: 1, count: [0, 4], members: [crossing, head_on]}

Drone perturbations are uniform in ``[-x, x]`` per component, one offset
per rigid group (the rod's two drones move together).  With probability
``disturbance.probability`` an episode gets gusts and pose noise drawn
uniformly from the given ranges (the simulator's ``disturbance.*``).

Every error is a :class:`PresetError` whose one-line message starts with
the dotted field name (``families.crossing.speed_mps[0]: must be > 0, ...``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Mapping


from potgame_shared import fields as F
from potgame_shared.yaml_file import YamlFileError, read_yaml

from .families import DEFAULTS, INTEGER_PARAMS, MAX_SPEED_MPS, SINGLE
from .lockstep import Latency

TOP_KEYS = {"base_scenario", "episodes", "seed", "time_limit_s", "latency",
            "nominal_drone_speed_mps", "min_start_distance_m", "gallery", "planner", "drones",
            "disturbance", "families", "description"}
DRONE_KEYS = {"start_xy_m": 0.0, "start_z_m": 0.0, "goal_xy_m": 0.0, "goal_z_m": 0.0}
DISTURBANCE_RANGES = ("gust_std_n", "pose_noise_std_m", "yaw_noise_std_rad")
_FRACTIONS = {"crossing_fraction", "stop_fraction"}
_NONNEG = {"approach_m", "distance_m", "behind_m", "start_delay_s", "pause_s",
           "turn_before_m", "after_m", "spacing_m"}
_INT_LIMITS = {"pauses": (0, 10), "size": (1, 4), "count": (0, 8)}


class PresetError(F.FieldError):
    """A campaign preset is invalid; the message starts with the field name."""


@dataclass(frozen=True)
class Preset:
    """A validated preset (see the module docstring).

    Attributes
    ----------
    data : dict
        The preset as plain JSON-ready values, defaults filled in, with
        ``base_scenario`` absolute and its text in ``base_scenario_text`` (so
        a worker on another machine needs no shared file system).
    latency : Latency
    weights : dict family -> float
        Normalised to sum 1, families of weight 0 left out.
    ranges : dict family -> dict param -> (low, high)
        Every family's ranges (the preset's, defaults elsewhere).
    """

    data: dict
    latency: Latency
    weights: dict
    ranges: dict

    @property
    def members(self) -> tuple:
        return tuple(self.data["families"].get("mixed", {}).get("members", SINGLE))


def _range(field: str, value: Any, param: str) -> tuple:
    if param in INTEGER_PARAMS:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise PresetError(field, f"expected [low, high] (integers), got {value!r}")
        lo, hi = (F.integer(f"{field}[{i}]", v, minimum=_INT_LIMITS[param][0], error=PresetError)
                  for i, v in enumerate(value))
        if hi > _INT_LIMITS[param][1]:
            raise PresetError(f"{field}[1]", f"must be <= {_INT_LIMITS[param][1]}, got {hi}")
    else:
        vals = F.vector(field, value, 2, error=PresetError)
        lo, hi = vals
        if param == "speed_mps":
            F.number(f"{field}[0]", lo, above=0.0, error=PresetError)
            F.number(f"{field}[1]", hi, maximum=MAX_SPEED_MPS, error=PresetError)
        elif param in _FRACTIONS:
            F.number(f"{field}[0]", lo, minimum=0.0, error=PresetError)
            F.number(f"{field}[1]", hi, maximum=1.0, error=PresetError)
        elif param in _NONNEG:
            F.number(f"{field}[0]", lo, minimum=0.0, error=PresetError)
    if lo > hi:
        raise PresetError(field, f"low {lo:g} is above high {hi:g}")
    return (lo, hi)


def _families(raw: Any) -> tuple[dict, dict, dict]:
    if not isinstance(raw, Mapping) or not raw:
        raise PresetError("families", "must name at least one family "
                                      f"({', '.join(DEFAULTS)})")
    F.unknown_keys("families", raw, DEFAULTS, error=PresetError)
    clean, weights = {}, {}
    ranges = {f: dict(r) for f, r in DEFAULTS.items()}
    # every family's ranges first: mixed draws its members with them
    for fam, spec in raw.items():
        where = f"families.{fam}"
        if not isinstance(spec, Mapping):
            raise PresetError(where, f"expected a mapping with weight and ranges, got {spec!r}")
        allowed = set(DEFAULTS[fam]) | {"weight"} | ({"members"} if fam == "mixed" else set())
        F.unknown_keys(where, spec, allowed, error=PresetError)
        if "weight" not in spec:
            raise PresetError(f"{where}.weight", "is required")
        weights[fam] = F.number(f"{where}.weight", spec["weight"], minimum=0.0,
                                error=PresetError)
        entry = {"weight": weights[fam]}
        for param, value in spec.items():
            if param in DEFAULTS[fam]:
                ranges[fam][param] = _range(f"{where}.{param}", value, param)
                entry[param] = list(ranges[fam][param])
        if fam == "mixed":
            members = spec.get("members", list(SINGLE))
            if not isinstance(members, list) or not members:
                raise PresetError(f"{where}.members", f"expected a non-empty list of "
                                                      f"{', '.join(SINGLE)}")
            for i, m in enumerate(members):
                F.choice(f"{where}.members[{i}]", m, SINGLE, error=PresetError)
            entry["members"] = list(members)
        clean[fam] = entry
    total = sum(weights.values())
    if not total > 0:
        raise PresetError("families", f"the weights must sum to a positive number, "
                                      f"got {total:g}")
    return clean, {f: w / total for f, w in weights.items() if w > 0}, ranges


def parse_preset(raw: Any, source: Path, base_text: str | None = None) -> Preset:
    """Validate a parsed preset mapping; ``source`` resolves relative paths.

    ``base_text``: the base scenario's YAML text, if already known (then the
    file is not read).

    Raises
    ------
    PresetError
    """
    from . import adapter     # the planner and simulator are imported only here
    if not isinstance(raw, Mapping):
        raise PresetError("top level", "expected a mapping (see potgame_campaign.preset)")
    F.unknown_keys("top level", raw, TOP_KEYS, error=PresetError)
    if "base_scenario" not in raw:
        raise PresetError("base_scenario", "is required")
    base = Path(F.text("base_scenario", raw["base_scenario"], nonempty=True, error=PresetError))
    if not base.is_absolute():
        base = (source.parent / base).resolve()
    if base_text is None:
        try:
            base_text = base.read_text()
        except OSError as e:
            raise PresetError("base_scenario",
                              f"cannot read {base}: {e.strerror or e}") from None
    try:
        adapter.parse_base_scenario(base_text, str(base))
    except ValueError as e:          # ScenarioError is a ValueError
        raise PresetError("base_scenario", str(e)) from None
    data: Dict[str, Any] = {
        "base_scenario": str(base), "base_scenario_text": base_text,
        "episodes": F.integer("episodes", raw.get("episodes", 100), minimum=1,
                              error=PresetError),
        "seed": F.integer("seed", raw.get("seed", 0), minimum=0, error=PresetError),
        "time_limit_s": F.number("time_limit_s", raw.get("time_limit_s", 20.0), above=0.0,
                                 error=PresetError),
        "nominal_drone_speed_mps": F.number("nominal_drone_speed_mps",
                                            raw.get("nominal_drone_speed_mps", 0.8),
                                            above=0.0, error=PresetError),
        "min_start_distance_m": F.number("min_start_distance_m",
                                         raw.get("min_start_distance_m", 3.0), minimum=0.0,
                                         error=PresetError),
        "gallery": F.integer("gallery", raw.get("gallery", 6), minimum=0, error=PresetError),
        "description": F.text("description", raw.get("description", ""), error=PresetError),
    }
    lat = F.text("latency", raw.get("latency", "measured"), error=PresetError)
    try:
        latency = Latency.parse(lat)
    except ValueError as e:
        raise PresetError("latency", str(e)) from None
    data["latency"] = str(latency)
    planner = raw.get("planner", {}) or {}
    if not isinstance(planner, Mapping):
        raise PresetError("planner", f"expected a mapping of planner_node parameters, "
                                     f"got {planner!r}")
    try:
        adapter.planner_config(planner)
    except ValueError as e:          # PlannerConfigError names the field
        field = getattr(e, "field", "")
        raise PresetError(f"planner.{field}" if field else "planner",
                          getattr(e, "detail", str(e))) from None
    data["planner"] = dict(planner)
    drones = raw.get("drones", {}) or {}
    if not isinstance(drones, Mapping):
        raise PresetError("drones", f"expected a mapping, got {drones!r}")
    F.unknown_keys("drones", drones, DRONE_KEYS, error=PresetError)
    data["drones"] = {k: F.number(f"drones.{k}", drones.get(k, d), minimum=0.0,
                                  error=PresetError) for k, d in DRONE_KEYS.items()}
    dist = raw.get("disturbance", {}) or {}
    if not isinstance(dist, Mapping):
        raise PresetError("disturbance", f"expected a mapping, got {dist!r}")
    F.unknown_keys("disturbance", dist, set(DISTURBANCE_RANGES) | {"probability",
                                                                     "gust_tau_s"},
                   error=PresetError)
    d = {"probability": F.number("disturbance.probability", dist.get("probability", 0.0),
                                 minimum=0.0, maximum=1.0, error=PresetError),
         "gust_tau_s": F.number("disturbance.gust_tau_s", dist.get("gust_tau_s", 0.5),
                                above=0.0, error=PresetError)}
    for k in DISTURBANCE_RANGES:
        lo, hi = F.vector(f"disturbance.{k}", dist.get(k, [0.0, 0.0]), 2, minimum=0.0,
                          error=PresetError)
        if lo > hi:
            raise PresetError(f"disturbance.{k}", f"low {lo:g} is above high {hi:g}")
        d[k] = [lo, hi]
    data["disturbance"] = d
    data["families"], weights, ranges = _families(raw.get("families"))
    return Preset(data, latency, weights, ranges)


def load_preset(path) -> Preset:
    """Read and validate a preset file.

    Raises
    ------
    PresetError
        Unreadable file, bad YAML or a bad field (one line, naming it).
    """
    path = Path(path)
    try:
        raw = read_yaml(path)
    except YamlFileError as e:
        raise PresetError(str(path), str(e)) from None
    return parse_preset(raw, path.resolve())


def preset_from_data(data: Mapping) -> Preset:
    """Rebuild a :class:`Preset` from its :attr:`Preset.data` (workers, replay)."""
    raw = {k: v for k, v in data.items() if k != "base_scenario_text"}
    return parse_preset(raw, Path(data["base_scenario"]), data["base_scenario_text"])
