"""Campaign episodes through the real ROS nodes, and their agreement with the lockstep.

Three episodes, each drawn by the campaign's own family generator from a
fixed preset and seed (``draw_episode``), are flown twice: in lockstep
(``run_episode``, what the campaign runs) and through ``sim_node`` +
``planner_node`` (+ ``guardian_node``) over DDS in real time, by the command
a user types, ``python -m potgame_campaign replay OUT/episodes.jsonl
--episode K --ros``, two at a time on two ROS domains (``ROS_DOMAIN_ID`` and
the one 10 above it, or below it near 101).

- **head-on**: a walker along the corridor toward the drones
  (``head_on`` with people.yaml's ranges);
- **standing**: a person who walks into the corridor and stands there
  before the drones get there (``standing``, people timed for drones at
  1.6 m/s: these fly at most 1.2 m/s, so the person is already standing);
- **overtaking**: a person from 3 m behind at 1.45 m/s, without delay,
  closing in on the drones until they arrive.

Planner: planner_node's defaults without the escape check's turn / speed-up
hypotheses and the checked, graded evasion (``PLANNER``) (no sweep, the evasive fallback with its
escape check, keep-out margin 0.25 m; with the old 0.15 m the in-corridor
standing draws of this preset (episodes 2-6 and 8) ended, in lockstep,
0.029-0.095 m outside the keep-out cylinder, which the drone's own 0.06 m
collision radius nearly fills: a collision in 4 of the 6).  Base scenario
``rod_two_humans_arena.yaml``; no gusts or pose noise (the recorded drone
poses are the measured ones); the lockstep with a fixed 10 ms latency (a
deterministic reference; the nodes solve in 3-10 ms).

Each ROS flight must arrive with no drone centre in a keep-out cylinder
(the person's physical radius), no overlapping bodies in the recorded poses
(drone cylinder, rod capsule, person cylinder: what any contact implies),
no crash, the rod whole and the guardian never needed.

**Agreement** (issue 9): arrived and collided the same, the minimum
clearance to every person within 5 cm.  Only for episodes that are not
borderline, chosen so beforehand and re-checked here on the lockstep run:
every cycle planned (no fallback: a discrete switch that timing can flip),
arrived before half the time limit, clearance margin >= 0.1 m (collision
cannot flip within the tolerance: contact begins at the drone's 0.06 m
radius), and -- measured when choosing -- the lockstep clearance moved by at
most 2 cm when the people's paths were shifted 0.3 s earlier or later (the
nodes' timing differs from the lockstep's by tenths of seconds on a loaded
machine: their drones arrived 0.3-0.8 s later there).  The overtaking
episode fails that last criterion (its clearance is taken at arrival, while
the person still closes in), so it is only flown, not compared.  After
the planner's defaults changed (escape check, stopping people), head-on
episode 0 and standing episode 17 replaced 1 and 2 (which now had refused-plan
cycles); they were chosen by the first three criteria only, the 0.3 s shift
check was not redone for them.  Measured since for standing episode 17: it
fails that check (lockstep clearance 0.933 m; the person 0.05 / 0.1 / 0.2 s
earlier: 0.905 / 0.884 / 0.691 m, the last a collision; 0.1 / 0.3 s later:
0.976 / 1.032 m), so its agreement holds only while the nodes keep the
lockstep's timing.  Two lags that grew with every cycle are gone:
``planner_node`` plans at its poses' measurement time and ``sim_node``
applies each setpoint at the next control step (before, the drones fell
0.19-0.46 m behind the lockstep run within 2.7 s, every solve near the
person was infeasible, and the flight collided in 3 of 5 runs; see those
modules' docstrings).  What is left is CPU starvation (``KNOWN_ROS_FAILURE``).
"""
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml

from potgame_campaign import adapter, cli
from potgame_campaign.episode import run_episode
from potgame_campaign.preset import load_preset
from potgame_campaign.ros.replay import body_overlaps, scenario_data
from potgame_planner.scenario import parse_scenario

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"
SEED = 9
# planner_node's defaults but the escape check's turn / speed-up hypotheses
# and the checked, graded evasion: with those every head-on flight of seed 9
# refuses plans and evades, and the agreement of the two execution paths is
# checked on planned flights (module docstring); the campaign measures them
PLANNER: dict = {"escape_turn_deg": 0.0, "escape_speed_mps": 0.0, "evasion_checked": False,
                 "evasion_graded_margin": False}
CLEARANCE_TOL_M = 0.05
# name -> (family, its ranges (people.yaml's elsewhere), preset fields, episode index)
FLIGHTS = {
    "head_on": ("head_on", {}, {}, 0),
    "standing": ("standing", {"stop_fraction": [0.6, 0.75], "stop_lateral_m": [-0.1, 0.1],
                              "approach_m": [3.0, 3.0], "meet_offset_s": [-1.0, -1.0],
                              "speed_mps": [1.5, 1.5]},
                 {"nominal_drone_speed_mps": 1.6}, 17),
    # 1.45 m/s: people now get up to speed at 2 m/s^2 (families.accelerate); at
    # 1.35 m/s the walker no longer caught up before the drones arrived
    "overtaking": ("overtaking", {"behind_m": [3.0, 3.0], "speed_mps": [1.45, 1.45],
                                  "start_delay_s": [0.0, 0.0]}, {}, 0),
}
AGREEMENT = ("head_on", "standing")
# A known, load-dependent failure (issue 9, open): standing episode 17 fails
# the 0.3 s shift check (module docstring), so any lag of the nodes behind
# the lockstep's timeline shows.  Two systematic lags are fixed (planning at
# the poses' time, setpoints taken every control step; before, at load 4-12:
# 3 of 6 flights collided, the clearance 0.14-0.30 m below the lockstep's in
# the 5 measured).  Since (2026-12-15, 20:39-20:57 UTC, load 7.5-16 on the 2
# cores): no collision in 13 of 14 standing flights, agreement within 5 cm
# in 8 (2 of 2 at load 7.5-8); the misses at load 8.5-15, where the
# planner process is starved for tenths of seconds (its first solve 0.09 s
# instead of 0.01-0.02 s, guardian hand-overs after 0.3-0.5 s without a
# setpoint in other flights of the same runs).  Not strict, because the
# outcome depends on the load; the pytest summary shows XFAIL / XPASS.
KNOWN_ROS_FAILURE = pytest.mark.xfail(
    strict=False, reason="issue 9: the standing flight (episode 17, timing-sensitive) lags "
                         "the lockstep under CPU starvation (load 8.5-15 measured)")


def _cases(names):
    return [pytest.param(n, marks=KNOWN_ROS_FAILURE) if n == "standing" else n for n in names]


def _domains():
    base = int(os.environ["ROS_DOMAIN_ID"])          # test/conftest.py sets one
    return base, base + 10 if base + 10 <= 101 else base - 10


def _preset_file(tmp: Path, name: str) -> Path:
    family, ranges, top, _ = FLIGHTS[name]
    data = yaml.safe_load((ROOT / "config" / "campaigns" / "people.yaml").read_text())
    data.update(top, base_scenario=str(ROOT / "config" / "scenarios" /
                                       "rod_two_humans_arena.yaml"),
                seed=SEED, latency="fixed:0.01", planner=dict(PLANNER))
    data["disturbance"]["probability"] = 0.0
    data["families"] = {family: dict(data["families"][family], weight=1, **ranges)}
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _campaign(tmp: Path, name: str) -> tuple:
    """A campaign folder holding the lockstep record of the flight's episode."""
    preset_path = _preset_file(tmp, name)
    preset = load_preset(preset_path)
    index = FLIGHTS[name][3]
    record, _, _ = run_episode(preset, SEED, index)
    out = tmp / f"campaign_{name}"
    out.mkdir()
    (out / "campaign.json").write_text(json.dumps(
        {"preset_file": str(preset_path), "seed": SEED, "episodes": index + 1,
         "preset": preset.data}))
    (out / "episodes.jsonl").write_text(json.dumps(record) + "\n")
    return out / "episodes.jsonl", record


def _replay_ros(jsonl: Path, index: int, domain: int) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        filter(None, [str(SRC), os.environ.get("PYTHONPATH")])), MPLBACKEND="Agg")
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "potgame_campaign", "replay", str(jsonl),
                           "--episode", str(index), "--ros", "--domain-id", str(domain),
                           "--plot", str(jsonl.parent / "ros.png")],
                          env=env, capture_output=True, text=True, timeout=300)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    assert lines, f"exit {proc.returncode}:\n{proc.stdout}\n{proc.stderr[-3000:]}"
    out = json.loads(lines[-1])
    out.update(exit_code=proc.returncode, wall_s=round(time.monotonic() - t0, 1),
               log_tail=proc.stderr[-2000:])
    return out


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ros_replay")
    campaigns = {name: _campaign(tmp, name) for name in FLIGHTS}
    domains = _domains()
    with ThreadPoolExecutor(max_workers=len(domains)) as pool:
        names = list(FLIGHTS)
        futures = {n: pool.submit(_replay_ros, campaigns[n][0], FLIGHTS[n][3],
                                  domains[k % len(domains)]) for k, n in enumerate(names)}
        ros = {n: f.result() for n, f in futures.items()}
    for n in FLIGHTS:
        print(n, "lockstep", json.dumps(campaigns[n][1]["clearance"]),
              "ros", json.dumps(ros[n]["replayed"]["clearance"]), f"{ros[n]['wall_s']} s wall")
    return {n: (campaigns[n][1], ros[n]) for n in FLIGHTS}


@pytest.mark.parametrize("name", _cases(FLIGHTS))
def test_flight_through_the_ros_nodes_arrives_without_collision(flights, name):
    lockstep, run = flights[name]
    r = run["replayed"]
    assert r["family"] == FLIGHTS[name][0]
    assert r["arrived"] and r["end"] == "arrived", run["log_tail"]
    assert run["ros"]["sim_exit_code"] == 0 and run["exit_code"] == 0, run["log_tail"]
    assert not r["collision"], r
    assert not r["crashed"] and not r["rod_broke"]
    assert run["ros"]["guardian_handovers"] == 0
    for person, c in r["clearance"].items():
        assert c["margin_m"] > 0, (person, c)        # outside the physical cylinder
    # a real encounter: the person came within 0.6 m of the keep-out in the lockstep
    assert lockstep["min_clearance_margin_m"] < 0.6, lockstep["clearance"]


@pytest.mark.parametrize("name", _cases(AGREEMENT))
def test_ros_replay_agrees_with_the_lockstep(flights, name):
    lockstep, run = flights[name]
    # not borderline (module docstring): checked on this lockstep run
    assert set(lockstep["modes"]) == {"plan"}, lockstep["modes"]
    assert lockstep["arrival_time_s"] <= 0.5 * 20.0
    assert lockstep["min_clearance_margin_m"] >= 0.1
    r = run["replayed"]
    assert run["stored"]["clearance"] == lockstep["clearance"]
    assert (r["arrived"], r["collision"]) == (lockstep["arrived"], lockstep["collision"])
    assert set(r["clearance"]) == set(lockstep["clearance"])
    for person, c in lockstep["clearance"].items():
        assert abs(r["clearance"][person]["min_m"] - c["min_m"]) <= CLEARANCE_TOL_M, \
            (person, r["clearance"][person], c)


# ------------------------------------------------------------------ fast parts
def test_episode_scenario_round_trips_through_the_file(people_preset, base_scene):
    from potgame_campaign.episode import draw_episode
    draw = draw_episode(people_preset, base_scene, 3, 5)
    spec = adapter.episode_scenario(base_scene, draw.starts, draw.goals, draw.named_people)
    again = parse_scenario(yaml.safe_load(yaml.safe_dump(scenario_data(spec))))
    assert again.agents == spec.agents and again.constraints == spec.constraints
    assert (again.name, again.dt, again.horizon, again.solver) == \
        (spec.name, spec.dt, spec.horizon, spec.solver)


def test_overlapping_bodies_are_found():
    import numpy as np
    geometry = {"h1": (0.6, 2.0)}
    rod = ("cf1", "cf2")
    far = {"cf1": np.array([0.0, -0.5, 1.0]), "cf2": np.array([0.0, 0.5, 1.0])}
    assert body_overlaps(far, {"h1": np.array([2.0, 0.0, 1.0])}, geometry, rod) == []
    # the rod's middle reaches the cylinder (0.6 m < 0.6 + 0.005), the drones stay out
    mid = {"h1": np.array([0.6, 0.0, 1.0])}
    assert body_overlaps(far, mid, geometry, rod) == [("rod", "h1")]
    # a drone body touching the cylinder: its centre 0.65 m from the axis (< 0.6 + 0.06)
    near = {"h1": np.array([0.65, -0.5, 1.0])}
    assert body_overlaps(far, near, geometry, rod) == [("cf1", "h1")]
    # above the person: nothing touches
    high = {n: p + [0.0, 0.0, 1.5] for n, p in far.items()}
    assert body_overlaps(high, near, geometry, rod) == []
    # two drones whose bodies overlap
    close = {"cf1": np.array([0.0, 0.0, 1.0]), "cf2": np.array([0.1, 0.0, 1.0])}
    assert ("cf1", "cf2") in body_overlaps(close, {}, {}, ())


def test_replay_bad_ros_options_are_one_line(tmp_path, capsys):
    jsonl = tmp_path / "episodes.jsonl"
    jsonl.write_text(json.dumps({"index": 0, "seed": 0}) + "\n")
    (tmp_path / "campaign.json").write_text(json.dumps(
        {"preset": load_preset(ROOT / "config" / "campaigns" / "smoke.yaml").data}))
    code = cli.main(["replay", str(jsonl), "--episode", "0", "--ros", "--domain-id", "300"])
    err = capsys.readouterr().err
    assert code == 2
    assert err == "potgame campaign: --domain-id: must be in 0..101, got 300\n"
    code = cli.main(["replay", str(jsonl), "--episode", "0", "--domain-id", "42"])
    assert code == 2
    assert capsys.readouterr().err == ("potgame campaign: --ros-out/--domain-id: only with "
                                       "--ros\n")
