"""Replay one campaign episode through the real ROS nodes over DDS.

``potgame campaign replay OUT/episodes.jsonl --episode K --ros`` (see
:mod:`potgame_campaign.cli`) draws episode ``K`` again from its seed (as the
lockstep replay does) and flies it with the closed-loop demo's runner,
:func:`potgame_planner.ros.demo.run_demo`: the installed ``sim_node``,
``planner_node`` and ``guardian_node`` as processes on a ROS domain of
their own, discovery limited to this machine, the planner on
``use_sim_time``, the simulator at real time, the drones starting hovering
and the run ending on arrival (the lockstep's end).  The episode reaches
the nodes as files and parameters, written to the run folder:

- ``scenario.yaml``: the episode's scenario (the base scenario's drones,
  moved by the episode's offsets, its constraints, the episode's people:
  :func:`potgame_campaign.adapter.episode_scenario`), read by every node;
- ``human_paths.json``: every person's time-stamped walk, the simulator's
  ``human_paths_file`` (:func:`potgame_sim.node_config.load_human_paths`);
- the preset's ``planner:`` overrides as ``planner_node`` parameters, the
  episode's ``disturbance.*`` and the preset's ``time_limit_s``
  (``timeout_s``) as ``sim_node`` parameters.

The outcome is measured from the recording (``demo.mcap``: every body's
``/<name>/pose`` at the simulator's 100 Hz of sim time) with the lockstep's
own :class:`potgame_campaign.episode.OutcomeRecorder`: clearance per person
(horizontal, while the drone is below the person's height) and its margin,
a drone centre inside a keep-out cylinder, the arena.  PyBullet's contact
points do not cross the wire; in their place the recorded poses are checked
for overlapping bodies (:func:`body_overlaps`: a drone's collision cylinder
or the rod's capsule reaching into a person's cylinder, two drones'
cylinders overlapping), which every physical contact implies.  Crash, rod
break and arrival come from the simulator's own summary.

The drone poses are the *measured* ones (with the episode's pose noise, if
any): an episode with pose noise is measured with that noise.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
import yaml

from potgame_planner.ros.demo import DemoError, find_install_prefix, run_demo
from potgame_shared.animation import load_recording
from potgame_sim import world_config_from_scenario
from potgame_sim.crazyflie import CrazyflieParams
from potgame_sim.config import RodConfig

from .. import adapter
from ..episode import OutcomeRecorder, _sig, draw_episode
from ..lockstep import StepRecord
from ..preset import Preset

__all__ = ["DemoError", "body_overlaps", "measure_recording", "replay_ros", "scenario_data"]

DRONE_RADIUS_M = CrazyflieParams().collision_radius
"""Radius of a drone's collision cylinder in the simulator (m)."""
ROD_RADIUS_M = RodConfig().radius
"""Radius of the rod's collision capsule in the simulator (m)."""

_AGENT_KEYS = ("name", "dynamics", "dim", "height", "x0", "goal", "Q", "R", "Qf",
               "u_min", "u_max", "x_min", "x_max")
_CONSTRAINT_KEYS = {"lower": "min", "upper": "max"}     # ConstraintSpec field -> YAML key


def scenario_data(spec) -> dict:
    """A :class:`~potgame_planner.scenario.ScenarioSpec` as scenario-file data.

    ``parse_scenario(scenario_data(spec))`` gives ``spec`` back (its
    ``bench`` section and ``source`` aside): what the nodes read is what
    the lockstep planned with.
    """
    agents = [{k: getattr(a, k) for k in _AGENT_KEYS if getattr(a, k) is not None}
              for a in spec.agents]
    constraints = []
    for c in spec.constraints:
        entry = {"type": c.type}
        for key, value in vars(c).items():
            if key != "type" and value is not None:
                entry[_CONSTRAINT_KEYS.get(key, key)] = value
        constraints.append(entry)
    solver = {k: getattr(spec.solver, k) for k in type(spec.solver).field_names()}
    return {"name": spec.name, "dt": spec.dt, "horizon": spec.horizon, "agents": agents,
            "constraints": constraints, "solver": solver}


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance (m) from point ``p`` to the segment ``a``-``b`` (2-D)."""
    d = b - a
    s = float(np.clip(np.dot(p - a, d) / max(float(np.dot(d, d)), 1e-12), 0.0, 1.0))
    return float(np.hypot(*(p - (a + s * d))))


def body_overlaps(drones: Dict[str, np.ndarray], people: Dict[str, np.ndarray],
                  geometry: Dict[str, tuple], rod: tuple = ()) -> List[tuple]:
    """Pairs whose simulator bodies overlap at these positions (a superset of contacts).

    Parameters
    ----------
    drones, people : dict name -> ndarray (3,)
        Drone centres and person body centres (m, world).
    geometry : dict person -> (radius, height)
        The person cylinders (m), standing on the floor.
    rod : tuple of str
        The two drones carrying the rod (its capsule joins their centres), or ``()``.

    Returns
    -------
    list of (str, str)
        ``(drone or "rod", person)`` and ``(drone, drone)`` pairs, as
        :func:`potgame_campaign.adapter.contacts` names them.
    """
    out = []
    names = list(drones)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if float(np.linalg.norm(drones[a] - drones[b])) < 2 * DRONE_RADIUS_M:
                out.append((a, b))
    for person, (radius, height) in geometry.items():
        axis = people[person][:2]
        for d in names:
            p = drones[d]
            if p[2] < height + DRONE_RADIUS_M and \
                    float(np.hypot(*(p[:2] - axis))) < radius + DRONE_RADIUS_M:
                out.append((d, person))
        if rod:
            a, b = drones[rod[0]], drones[rod[1]]
            if min(a[2], b[2]) < height + ROD_RADIUS_M and \
                    _segment_distance(axis, a[:2], b[:2]) < radius + ROD_RADIUS_M:
                out.append(("rod", person))
    return out


def measure_recording(mcap_path, drones: List[str], geometry: Dict[str, tuple],
                      rod: tuple = ()) -> OutcomeRecorder:
    """Feed the recorded poses to the lockstep's :class:`OutcomeRecorder`.

    Every drone pose stamp is one step: the people's positions interpolated
    to it (they are published with the same stamps), overlapping bodies
    (:func:`body_overlaps`) standing in for contacts.
    """
    rec = load_recording(mcap_path)
    missing = [n for n in list(drones) + list(geometry) if n not in rec.tracks]
    if missing:
        raise ValueError(f"{mcap_path}: no poses recorded for {', '.join(missing)}")
    out = OutcomeRecorder()
    out.geometry = dict(geometry)
    out.min_clear = {n: math.inf for n in geometry}
    stamps = rec.tracks[drones[0]][0]
    for t in stamps:
        d = {n: rec.position(n, t) for n in drones}
        h = {n: rec.position(n, t) for n in geometry}
        out(StepRecord(float(t), d, h, body_overlaps(d, h, geometry, rod)))
    return out


def replay_ros(preset: Preset, seed: int, index: int, out_dir, domain_id: Optional[int] = None,
               plot: Optional[Path] = None, log=print) -> dict:
    """Fly episode ``index`` of the campaign ``(preset, seed)`` through the ROS nodes.

    Parameters
    ----------
    out_dir : path
        The run folder: ``scenario.yaml``, ``human_paths.json`` and the
        demo runner's files (logs, ``demo.mcap``, ``summary.json``).
    domain_id : int, optional
        ROS domain of the run (default: the demo runner's).
    plot : path, optional
        Write the top view (the lockstep replay's drawing) to this PNG.

    Returns
    -------
    dict
        The outcome fields of a lockstep record (``family``, ``arrived``,
        ``arrival_time_s``, ``end``, ``clearance``,
        ``min_clearance_margin_m``, ``collision``, ``collision_time_s``,
        ``inside_keepout``, ``contacts`` (overlapping bodies), ``crashed``,
        ``crash_reason``, ``rod_broke``, ``left_arena``, ``deadline_misses``,
        ``cycles``, ``fallbacks``, ``modes``) plus ``ros``: the nodes' exit
        codes, the guardian's hand-overs, the run folder.

    Raises
    ------
    potgame_planner.ros.demo.DemoError
        A node is missing or failed to start, or the recording holds no poses.
    """
    data = preset.data
    base = adapter.parse_base_scenario(data["base_scenario_text"], data["base_scenario"])
    draw = draw_episode(preset, base, seed, index)
    people = draw.named_people
    spec = adapter.episode_scenario(base, draw.starts, draw.goals, people)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenario = out / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(scenario_data(spec), sort_keys=False))
    paths = out / "human_paths.json"
    paths.write_text(json.dumps({name: path.to_list() for name, path in people}) + "\n")
    sim_params = {"human_paths_file": str(paths),
                  **{f"disturbance.{k}": v for k, v in draw.disturbance.items()}}
    prefix = find_install_prefix()
    summary = run_demo(prefix, out, timeout_s=float(data["time_limit_s"]),
                       source=prefix is None, domain_id=domain_id, scenario=str(scenario),
                       sim_params=sim_params, planner_params=dict(data["planner"]),
                       from_floor=False, plot=False, record=True, gif=False, log=log)
    world = world_config_from_scenario(spec)
    geometry = {h.name: (float(h.radius), float(h.height)) for h in world.humans}
    rod = tuple(spec.rods[0].drones) if spec.rods else ()
    try:
        rec = measure_recording(summary["recording"]["mcap"], [a.name for a in spec.drones],
                                geometry, rod)
    except ValueError as err:           # AnimationError included: nothing to measure
        raise DemoError(f"no outcome: {err} (logs in {out}/)") from None
    sim_file = out / "sim_summary.json"
    monitor = json.loads(sim_file.read_text()) if sim_file.exists() else {}
    for a, b, t in monitor.get("contacts") or ():      # the simulator's own contacts
        rec.contacts.setdefault((a, b), float(t))
    outcome = _outcome(draw.family, summary, rec, monitor.get("left_arena"))
    if plot is not None:
        from ..report import episode_paths
        episode_paths(rec.track(), dict(outcome, index=index), Path(plot))
    return outcome


def _outcome(family: str, s: dict, rec: OutcomeRecorder, left_arena=None) -> dict:
    clearance = {n: {"min_m": _sig(d), "margin_m": _sig(d - rec.geometry[n][0])}
                 for n, d in rec.min_clear.items()}
    finite = [d - rec.geometry[n][0] for n, d in rec.min_clear.items() if math.isfinite(d)]
    contacts = [[a, b, _sig(t)] for (a, b), t in sorted(rec.contacts.items(),
                                                        key=lambda kv: (kv[1], kv[0]))]
    inside = rec.inside_keepout_t is not None or bool(s.get("clearance_violated"))
    times = [t for t in [rec.inside_keepout_t] + [c[2] for c in contacts] if t is not None]
    result = s.get("sim_result") or ""
    end = ("arrived" if s["arrived"] else "crashed" if s.get("crashed")
           else "time_limit" if result == "timeout" else result or "no result")
    return {
        "family": family,
        "arrived": bool(s["arrived"]),
        "arrival_time_s": _sig(s.get("arrival_time_s")),
        "end": end,
        "clearance": clearance,
        "min_clearance_margin_m": _sig(min(finite)) if finite else None,
        "collision": inside or bool(contacts),
        "collision_time_s": _sig(min(times)) if times else None,
        "inside_keepout": inside,
        "contacts": contacts,
        "crashed": bool(s.get("crashed")),
        "crash_reason": result[len("crash: "):] if result.startswith("crash: ") else None,
        "rod_broke": bool(s.get("rod_broke")),
        "left_arena": left_arena,
        "cycles": s.get("cycles"), "deadline_misses": s.get("deadline_misses"),
        "fallbacks": s.get("fallbacks"), "modes": s.get("modes"),
        "ros": {"sim_exit_code": s.get("sim_exit_code"),
                "planner_exit_code": s.get("planner_exit_code"),
                "guardian_handovers": s["guardian"]["handovers"],
                "sim_result": s.get("sim_result"), "wall_time_s": s.get("wall_time_s"),
                # sim time of the first planner status the recorder received
                "first_status_sim_time_s": s.get("first_cycle_sim_time_s"),
                "run_folder": str(Path(s["summary_json"]).parent)},
    }
