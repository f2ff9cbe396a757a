"""The lockstep runner keeps the node's timing; outcomes see contact and keep-out."""
import math
import time

import numpy as np
import pytest

from potgame_campaign import adapter
from potgame_campaign.episode import OutcomeRecorder, run_episode
from potgame_campaign.lockstep import Latency, effective_config, run_lockstep
from potgame_campaign.paths import walk
from potgame_sim import CommanderMode


def _crossing_person(base):
    # crosses the corridor 1.5 m ahead of the drones, well clear of them early on
    return [("h1", walk([[0.5, 4.0], [0.5, -4.0]], 0.8, 3.0))]


def _run(base, latency, time_limit=1.2, planner=None):
    people = _crossing_person(base)
    spec = adapter.episode_scenario(base, base.starts, base.goals, people)
    lat = Latency.parse(latency)
    cfg = effective_config(adapter.planner_config(planner or {}), lat)
    seen = {}

    def setup(sim):
        seen["sim"] = sim

    def on_step(rec):
        sim = seen["sim"]
        if "tracking" not in seen and all(sim.mode(n) is CommanderMode.STREAMING
                                          for n in sim.drone_names):
            seen["tracking"] = rec.t
    res = run_lockstep(spec, people, cfg, lat, time_limit, on_step=on_step, sim_setup=setup)
    return res, seen["tracking"], cfg


@pytest.mark.parametrize("latency", [0.02, 0.35])
def test_a_plan_takes_over_only_after_its_latency(base_scene, latency):
    res, first_tracking, cfg = _run(base_scene, f"fixed:{latency}")
    first = res.cycles[0]
    assert first["status"] == "solved" and first["t"] == pytest.approx(cfg.period_s, abs=0.005)
    adopted = first["t"] + latency
    stream = 1.0 / cfg.setpoint_rate_hz
    # the first setpoint is the first streaming tick at or after adoption (+ one control step)
    assert adopted - 1e-9 <= first_tracking <= math.ceil(adopted / stream - 1e-9) * stream \
        + 1.0 / 240 + 1e-9


def test_a_solve_longer_than_a_period_delays_the_next_cycle(base_scene):
    fast, _, cfg = _run(base_scene, "fixed:0.02")
    slow, _, _ = _run(base_scene, "fixed:0.35")
    dt = 1.0 / 240
    gaps_fast = np.diff([c["t"] for c in fast.cycles])
    gaps_slow = np.diff([c["t"] for c in slow.cycles if c["latency_s"] > 0])
    assert np.all(np.abs(gaps_fast - cfg.period_s) <= dt + 1e-9)
    assert len(gaps_slow) >= 1 and np.all(gaps_slow >= 0.35 - 1e-9)
    assert np.all(gaps_slow <= 0.35 + dt + 1e-9)       # followed at once, not a period later
    assert len(slow.cycles) < len(fast.cycles)


def test_fixed_latency_reruns_are_identical(smoke_preset):
    a = run_episode(smoke_preset, 0, 1)[0]
    b = run_episode(smoke_preset, 0, 1)[0]
    assert a == b and a["cycles"] > 10


def test_fixed_latency_outcome_does_not_depend_on_the_machine_speed(base_scene):
    # every solve 0.6 s of wall time (TEST HOOK solve_delay_s), longer than the
    # 0.5 s horizon: with fixed latency the cycles are judged by the latency, so
    # the flight is the same as on a fast machine (before: every plan "too_late",
    # the drones evading)
    fast, _, _ = _run(base_scene, "fixed:0.02", time_limit=0.8)
    slow, _, _ = _run(base_scene, "fixed:0.02", time_limit=0.8,
                      planner={"solve_delay_s": 0.6})
    assert [c["mode"] for c in slow.cycles] == ["plan"] * len(fast.cycles)
    key = [(c["t"], c["status"], c["mode"]) for c in fast.cycles]
    assert [(c["t"], c["status"], c["mode"]) for c in slow.cycles] == key
    assert slow.monitor["min_clearance_m"] == fast.monitor["min_clearance_m"]


def _hovering_drones_and(base, people):
    spec = adapter.episode_scenario(base, base.starts, base.goals, people)
    sim = adapter.make_simulation(spec, people)
    rec = OutcomeRecorder()
    rec.setup(sim)
    from potgame_campaign.lockstep import StepRecord
    try:
        for _ in range(int(4.0 * 240)):
            sim.step()
            d, h = adapter.true_positions(sim)
            rec(StepRecord(sim.time, d, h, adapter.contacts(sim)))
    finally:
        sim.close()
    return rec


def test_contact_counts_although_the_centre_stays_outside_the_keepout(base_scene):
    # a person whose axis passes 0.66 m from cf1's centre: the centre never enters the
    # 0.632 m cylinder, but the drone's 0.06 m body touches the person
    x, y = base_scene.starts["cf1"][:2]
    people = [("h1", walk([[x + 3.0, y - 0.66], [x - 3.0, y - 0.66]], 1.5, 0.0))]
    rec = _hovering_drones_and(base_scene, people)
    assert rec.min_clear["h1"] == pytest.approx(0.66, abs=0.03)
    assert rec.inside_keepout_t is None
    assert ("cf1", "h1") in rec.contacts


def test_a_person_walking_past_at_a_distance_is_no_collision(base_scene):
    x, y = base_scene.starts["cf1"][:2]
    people = [("h1", walk([[x + 3.0, y - 0.75], [x - 3.0, y - 0.75]], 1.5, 0.0))]
    rec = _hovering_drones_and(base_scene, people)
    assert rec.min_clear["h1"] == pytest.approx(0.75, abs=0.03)
    assert not rec.contacts and rec.inside_keepout_t is None


def test_measured_latency_counts_the_work_after_the_solve(base_scene, monkeypatch):
    # the escape check runs after the solve, before the plan is adopted: in
    # the node it delays the plan as much as a slower solve would
    from potgame_planner.receding import planner as planner_module
    check = planner_module.RecedingPlanner._refuse_without_escape
    pause_s = 0.15

    def slow_check(self, *args, **kwargs):
        time.sleep(pause_s)
        return check(self, *args, **kwargs)
    monkeypatch.setattr(planner_module.RecedingPlanner, "_refuse_without_escape", slow_check)
    res, first_tracking, cfg = _run(base_scene, "measured")
    first = res.cycles[0]
    assert first["status"] == "solved" and first["latency_s"] >= pause_s
    # the first plan streams only after the check (the old plan, none, until then)
    assert first_tracking >= first["t"] + pause_s - 1e-9
