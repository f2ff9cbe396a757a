"""The demo summary's certification and guardian measures, on synthetic message lists."""
import pytest

from potgame_planner.ros.demo import format_summary
from potgame_planner.ros.demo_report import (NOT_REPORTED, certification_summary,
                                             guardian_summary)


def _status(k, adopted, certified, not_certified, pending, cert=None):
    """One /planner/status message of cycle ``k`` with the certification counters."""
    s = {"cycles": k, "mode": "plan", "plans_adopted": adopted,
         "plans_certified": certified, "plans_not_certified": not_certified,
         "certification_pending": pending}
    if cert is not None:
        s["certificate"] = cert
    return s


def _cert(stamp, ok, latency, reason="", gap=0.0):
    return {"plan_stamp": stamp, "certified": ok, "nash_gap": gap, "latency_s": latency,
            "reason": reason}


def test_not_reported_without_the_counters():
    # today's planner: no counters, no certificate key -> null and the sentence
    status = [{"cycles": k, "mode": "plan", "nash_gap": None, "certified": None}
              for k in range(1, 6)]
    c = certification_summary(status)
    assert c == {"reported": False, "certified_fraction": None, "note": NOT_REPORTED}
    assert certification_summary([])["certified_fraction"] is None


def test_fraction_latency_and_reasons():
    status = [
        _status(1, 1, 0, 0, 1),                                   # first plan pending
        _status(2, 2, 1, 0, 1, _cert(0.1, True, 0.04)),
        _status(3, 3, 1, 0, 2, _cert(0.1, True, 0.04)),           # same verdict repeated
        _status(4, 4, 2, 1, 1, _cert(0.2, False, 0.08, "gap 2.1e-03 > tol", 2.1e-3)),
        _status(5, 5, 3, 1, 1, _cert(0.3, True, 0.06)),
        _status(6, 6, 3, 2, 1, _cert(0.4, None, None, "best response failed", None)),
        _status(7, 7, 4, 2, 1, _cert(0.5, True, 0.02)),
    ]
    c = certification_summary(status)
    assert c["reported"] is True
    assert c["certified_fraction"] == pytest.approx(4 / 7, abs=1e-4)
    assert (c["plans_adopted"], c["plans_certified"], c["plans_not_certified"],
            c["certification_pending"]) == (7, 4, 2, 1)
    assert c["verdicts_seen"] == 5                 # one per plan stamp, not per message
    lat = c["latency_s"]                           # 0.02, 0.04, 0.06, 0.08 (None left out)
    assert lat["n"] == 4 and lat["p50"] == pytest.approx(0.05)
    assert lat["p95"] == pytest.approx(0.077) and lat["max"] == pytest.approx(0.08)
    assert [(f["plan_stamp"], f["certified"], f["reason"]) for f in c["not_certified"]] == [
        (0.2, False, "gap 2.1e-03 > tol"), (0.4, None, "best response failed")]
    assert c["not_certified_reasons"] == {"gap 2.1e-03 > tol": 1, "best response failed": 1}


def test_newest_counters_and_newest_word_on_a_plan():
    # a verdict revised for the same plan stamp keeps the newest; the counters come from
    # the newest message that has them (a later message without them changes nothing)
    status = [_status(1, 2, 0, 1, 1, _cert(0.1, False, 0.03, "timeout")),
              _status(2, 2, 1, 1, 0, _cert(0.1, True, 0.05)),
              {"cycles": 3, "mode": "hold"}]
    c = certification_summary(status)
    assert c["certified_fraction"] == 0.5 and c["certification_pending"] == 0
    assert c["not_certified"] == [] and c["latency_s"]["max"] == pytest.approx(0.05)


def test_nothing_adopted_is_no_fraction():
    c = certification_summary([_status(1, 0, 0, 0, 0)])
    assert c["reported"] is True and c["certified_fraction"] is None
    assert c["latency_s"]["n"] == 0 and c["not_certified"] == []


def _clock(t0, t1, sim0, rate=1.0, dt=1 / 240):
    """/clock arrivals ``(monotonic, sim time)`` from ``t0`` to ``t1`` (s), sim advancing at
    ``rate`` sim s per wall s."""
    n = int(round((t1 - t0) / dt))
    return [(t0 + k * dt, sim0 + rate * k * dt) for k in range(n + 1)]


def test_guardian_hand_overs_in_flight_paused_and_after_the_end():
    # wall 100..104 s: the clock runs; 104..104.5: the simulator stalls (sim time stands);
    # 104.5..106: runs again; the last /clock arrives at 106.0
    clock = _clock(100.0, 104.0, 0.0) + _clock(104.5, 106.0, 4.0)
    rec = lambda drone, t: {"drone": drone, "reason": "no setpoint", "t": t, "silence_s": 0.32}
    records = [rec("cf1", 102.0),      # the planner went silent with the clock running
               rec("cf1", 104.4),      # silence 104.08..104.4 inside the stall
               rec("cf2", 106.3),      # after the clock's end: the wind-down
               rec("cf1", 106.32)]
    g = guardian_summary(records, clock, alive_at_end=True, exit_code=0)
    assert g["handovers"] == 1 and g["details"][0]["t"] == 102.0
    assert g["details"][0]["sim_advance_s"] == pytest.approx(0.32, abs=0.01)
    assert g["handovers_sim_paused"] == 1 and g["paused_details"][0]["t"] == 104.4
    assert g["paused_details"][0]["sim_advance_s"] < 0.01
    assert g["handovers_after_sim_end"] == 2 and g["alive_at_end"] and g["exit_code"] == 0
    # a silence that saw sim time pass, even slowly, is the planner's: counted in flight
    slow = _clock(100.0, 103.0, 0.0, rate=0.5)
    assert guardian_summary([rec("cf1", 102.0)], slow, True, 0)["handovers"] == 1
    # no clock ever received, or a record without a time: counted as in flight
    assert guardian_summary(records, [], True, 0)["handovers"] == 4
    assert guardian_summary([{"drone": "cf1", "reason": "x"}], clock, True, 0)["handovers"] == 1
    assert guardian_summary([], clock, False, 1)["alive_at_end"] is False
    # the guardian's own stalls (it settled before judging) are reported, not counted
    own = guardian_summary([], clock, True, 0, {"stall_count": 2, "longest_stall_s": 0.33})
    assert (own["own_stalls"], own["longest_own_stall_s"], own["handovers"]) == (2, 0.33, 0)
    assert g["own_stalls"] == 0 and g["longest_own_stall_s"] is None


def _summary(certification, handovers=0):
    return {"arrived": True, "arrival_time_s": 6.0, "min_clearance_m": 0.78,
            "keepout_radius_m": 0.632, "max_rod_error_m": 0.0, "rod_broke": False,
            "solve_time_s": {"p50": 0.01, "p95": 0.02, "max": 0.03}, "cycles": 60,
            "deadline_misses": 0, "fallbacks": 0, "modes": {"plan": 60},
            "certification": certification,
            "guardian": guardian_summary([{"drone": "cf2", "reason": "no setpoint", "t": 1.0}]
                                         * handovers, [], True, 0),
            "recording": {"messages": 10, "topics": ["/clock"]},
            "sim_exit_code": 0, "planner_exit_code": 130}


def test_printed_summary_says_what_was_certified():
    text = format_summary(_summary(certification_summary([])))
    assert f"n/a ({NOT_REPORTED})" in text and "0 hand-overs in flight" in text
    assert "0 stalls of its own (longest n/a s)" in text
    status = [_status(1, 2, 1, 1, 0, _cert(0.2, False, 0.08, "gap too large", 1e-2))]
    text = format_summary(_summary(certification_summary(status), handovers=1))
    assert "50.0 % (1 of 2 adopted plans" in text and "1 x gap too large" in text
    assert "1 hand-overs in flight (cf2: no setpoint)" in text


@pytest.mark.parametrize("handovers, alive, code", [(0, True, 0), (1, True, 1), (0, False, 1)])
def test_demo_fails_when_the_guardian_had_to_act_or_was_gone(monkeypatch, capsys, handovers,
                                                            alive, code):
    from potgame_planner.ros import demo

    s = _summary(certification_summary([]), handovers)
    s["guardian"]["alive_at_end"] = alive
    s.update({"crashed": False, "summary_json": "out/summary.json",
              "logs": {"guardian": "out/guardian.log"}})
    s["recording"]["mcap"] = "out/demo.mcap"
    monkeypatch.setattr(demo, "run_demo", lambda *a, **k: s)
    assert demo.main(["--out", "unused"]) == code
    err = capsys.readouterr().err
    assert ("handed 1 drone(s) over" in err) == bool(handovers)


def test_lifecycle_is_confirmed_only_in_order_and_complete():
    from potgame_planner.ros.demo_report import lifecycle_summary
    good = [{"phase": p, "t": t} for p, t in (("on_ground", 0.0), ("taking_off", 0.1),
                                              ("streaming", 2.8), ("landing", 7.4),
                                              ("landed", 10.4))]
    s = lifecycle_summary({"cf1": good, "cf2": good}, from_floor=True)
    assert s["confirmed"] and s["drones"]["cf1"]["phases"]["landed"] == 10.4
    never_landed = good[:-1]
    assert lifecycle_summary({"cf1": good, "cf2": never_landed}, True)["confirmed"] is False
    swapped = [good[0], {"phase": "streaming", "t": 0.05}, *good[1:]]   # streamed first
    assert lifecycle_summary({"cf1": swapped}, True)["confirmed"] is False
    assert lifecycle_summary({"cf1": good[2:3]}, from_floor=False)["confirmed"] is True
    assert lifecycle_summary({}, True)["confirmed"] is None
