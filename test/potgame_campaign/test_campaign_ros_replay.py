"""Campaign episodes through the real ROS nodes, and their agreement with the lockstep.

Three episodes, each drawn by the campaign's own family generator from a
fixed preset and seed (``draw_episode``), are flown twice: in lockstep
(``run_episode``, what the campaign runs) and through ``sim_node`` +
``planner_node`` (+ ``guardian_node``) over DDS in real time, by the command
a user types, ``python -m potgame_campaign replay OUT/episodes.jsonl
--episode K --ros``, one flight at a time (two real-time flights at once,
about eight processes on the two cores, starved each other).  The runner
starts the nodes so that no DDS reader matches during a flight
(``demo._fly``): with the older order a fresh-clone CI run failed the
head-on agreement by 7.2 cm -- the recorder's readers matched the planner's
writers 1-2 s into the run, a planner ``publish`` blocked 0.33 s with the
GIL held, and the side-step came late (docs/scaling.md, "A reader that
matches during the flight stalls the planner").

- **head-on**: a walker along the corridor toward the drones
  (``head_on`` with people.yaml's ranges);
- **standing**: a person who steps 1 m into the corridor, 0.5-0.7 m beside
  its centre line, from the side the drones fly to, and stands there about
  3 s before the drones come (so the person is a standing obstacle by then,
  whatever the nodes' timing);
- **overtaking**: a person from 3 m behind at 1.45 m/s, without delay,
  closing in on the drones until they arrive.

Planner: planner_node's defaults without the escape check's turn / speed-up
hypotheses and the checked, graded evasion (``PLANNER``) (no sweep, the evasive fallback with its
escape check, keep-out margin 0.25 m).  Base scenario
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
radius), and -- measured when choosing -- the lockstep clearance moved by
about 2 cm at most when the people's paths were shifted 0.1-0.3 s earlier or
later (the nodes' timing differs from the lockstep's by tenths of seconds on
a loaded machine).  Measured 2026-12-21 with this module's presets: head-on
episode 0 moves by at most 2.1 cm, standing episode 0 by at most 1.1 cm
with the people's velocity filter of the time (0.15 s); with today's 0.05 s
by at most 1.7 cm within 0.2 s and 2.6 cm with the person 0.3 s early
(head-on unchanged).
The overtaking episode fails that last criterion (its clearance is taken at
arrival, while the person still closes in), so it is only flown, not
compared.  The standing stress case of earlier versions (a person arriving
from 3 m just before the drones, episode 17 of other ranges) failed the
shift check (0.933 m lockstep clearance; 0.691 m, a collision, with the
person 0.2 s earlier), so its agreement depended on the load; it was
replaced by the episode above, which measures what the test claims (the
nodes fly the lockstep's flight) rather than the machine's load.
"""
import json
import os
import subprocess
import sys
import time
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
    "standing": ("standing", {"stop_fraction": [0.6, 0.7], "stop_lateral_m": [0.5, 0.7],
                              "approach_deg": [0.0, 0.0], "approach_m": [1.0, 1.0],
                              "meet_offset_s": [-3.0, -3.0], "speed_mps": [1.5, 1.5]},
                 {}, 0),
    # 1.45 m/s: people now get up to speed at 2 m/s^2 (families.accelerate); at
    # 1.35 m/s the walker no longer caught up before the drones arrived
    "overtaking": ("overtaking", {"behind_m": [3.0, 3.0], "speed_mps": [1.45, 1.45],
                                  "start_delay_s": [0.0, 0.0]}, {}, 0),
}
AGREEMENT = ("head_on", "standing")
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
    domain = int(os.environ["ROS_DOMAIN_ID"])          # test/conftest.py sets one
    # one real-time flight at a time (module docstring)
    ros = {n: _replay_ros(campaigns[n][0], FLIGHTS[n][3], domain) for n in FLIGHTS}
    for n in FLIGHTS:
        print(n, "lockstep", json.dumps(campaigns[n][1]["clearance"]),
              "ros", json.dumps(ros[n]["replayed"]["clearance"]), f"{ros[n]['wall_s']} s wall")
    return {n: (campaigns[n][1], ros[n]) for n in FLIGHTS}


@pytest.mark.parametrize("name", FLIGHTS)
def test_flight_through_the_ros_nodes_arrives_without_collision(flights, name):
    lockstep, run = flights[name]
    r = run["replayed"]
    assert r["family"] == FLIGHTS[name][0]
    assert r["arrived"] and r["end"] == "arrived", run["log_tail"]
    assert run["ros"]["sim_exit_code"] == 0 and run["exit_code"] == 0, run["log_tail"]
    assert not r["collision"], r
    assert not r["crashed"] and not r["rod_broke"]
    assert run["ros"]["guardian_handovers"] == 0
    # every node was connected before the clock started (demo._fly): the recorder
    # had the planner's first cycles (the first plan is at 0.1 s); with the old
    # start order it often first heard the planner 1.0-1.8 s into the run
    assert run["ros"]["first_status_sim_time_s"] <= 0.5, run["ros"]
    for person, c in r["clearance"].items():
        assert c["margin_m"] > 0, (person, c)        # outside the physical cylinder
    # a real encounter: the person came within 0.6 m of the keep-out in the lockstep
    assert lockstep["min_clearance_margin_m"] < 0.6, lockstep["clearance"]


@pytest.mark.parametrize("name", AGREEMENT)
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
            (person, r["clearance"][person], c, r["modes"], r["deadline_misses"], run["ros"],
             f"{run['wall_s']} s wall", f"load {os.getloadavg()[0]:.1f}")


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
