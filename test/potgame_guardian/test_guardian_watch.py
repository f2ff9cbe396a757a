"""The guardian's decision: hand a drone over once per silence, never before it streamed."""
import pytest

from potgame_guardian import GuardianConfig, SilenceWatch, watch
from potgame_guardian.watch import GuardianConfigError


def test_silent_stream_is_handed_over_once_and_rearmed_by_a_new_setpoint():
    w = SilenceWatch(["cf1", "cf2"], silence_timeout_s=0.3)
    assert w.due(10.0) == {}                      # nothing streamed yet: nothing to guard
    for k in range(10):
        w.saw_setpoint("cf1", 0.05 * k)
        w.saw_setpoint("cf2", 0.05 * k)
    assert w.due(0.45 + 0.3) == {}                # exactly at the timeout: not yet
    due = w.due(0.45 + 0.301)
    assert set(due) == {"cf1", "cf2"} and "no setpoint for 0.301 s" in due["cf1"]
    assert w.due(5.0) == {}                       # acted on once
    w.saw_setpoint("cf2", 6.0)                    # a restarted planner streams again
    assert w.due(6.2) == {} and set(w.due(6.31)) == {"cf2"}


def test_one_drone_silent_the_other_streaming():
    w = SilenceWatch(["cf1", "cf2"], silence_timeout_s=0.3)
    w.saw_setpoint("cf1", 0.0)
    w.saw_setpoint("cf2", 0.0)
    w.saw_setpoint("cf2", 0.3)
    assert set(w.due(0.35)) == {"cf1"}


def test_heartbeat_silence_hands_over_streaming_drones_once():
    w = SilenceWatch(["cf1"], silence_timeout_s=0.3, heartbeat_timeout_s=1.0)
    w.saw_heartbeat(0.0)
    for k in range(40):                           # setpoints keep coming, status stopped at 0
        t = 0.05 * k
        w.saw_setpoint("cf1", t)
        due = w.due(t)
        if t > 1.0 + 1e-9:
            break
        assert due == {}
    assert "no planner heartbeat" in due["cf1"]
    w.saw_setpoint("cf1", t + 0.05)
    assert w.due(t + 0.05) == {}                  # no repeat until the heartbeat returns
    w.saw_heartbeat(t + 0.1)
    w.saw_setpoint("cf1", t + 0.1)
    assert w.due(t + 0.15) == {}


def _stalled_guardian(check_period_s):
    """A setpoint every 0.1 s, checks at 50 Hz; the guardian stands still 0.34 s (no check, no
    message taken) while the planner streams on; the setpoint sent meanwhile is taken
    5 ms after the first check that follows, after a second check (rclpy runs timers
    first, and DDS delivered it late: both measured).  Returns the hand-overs of every
    check."""
    w = SilenceWatch(["cf1"], silence_timeout_s=0.3, heartbeat_timeout_s=1.0,
                     check_period_s=check_period_s)
    due, t = [], 0.0
    while t < 1.0 - 1e-9:                           # running normally
        if round(t / 0.02) % 5 == 0:
            w.saw_setpoint("cf1", t)
            w.saw_heartbeat(t)
        due.append(w.due(t))
        t = round(t + 0.02, 4)
    # the first checks after the stall, before the setpoint sent meanwhile arrives
    due += [w.due(1.34), w.due(1.3425)]           # (measured: 2.5 ms apart)
    w.saw_setpoint("cf1", 1.345)
    w.saw_heartbeat(1.345)
    for t in (1.36, 1.38, 1.40, 1.42, 1.44, 1.46):
        due.append(w.due(t))
    return w, due


def test_a_stall_of_the_guardian_itself_is_no_silence_of_the_stream(monkeypatch):
    w, due = _stalled_guardian(check_period_s=0.02)
    assert all(d == {} for d in due), due
    assert w.stalls == [(1.34, pytest.approx(0.36))]
    # without stall detection the same sequence hands the streaming drone over
    _, blind = _stalled_guardian(check_period_s=None)
    assert [d for d in blind if d] == [{"cf1": "no setpoint for 0.440 s"}]
    # settling one check only is not enough: the second check still sees the silence
    monkeypatch.setattr(watch, "SETTLE_S", 0.001)
    _, one_check = _stalled_guardian(check_period_s=0.02)
    assert [d for d in one_check if d] == [{"cf1": "no setpoint for 0.443 s"}]


def test_a_real_silence_is_handed_over_once_a_stall_has_settled():
    w = SilenceWatch(["cf1"], silence_timeout_s=0.3, check_period_s=0.02)
    w.saw_setpoint("cf1", 0.0)
    assert w.due(0.0) == {}
    assert w.due(0.5) == {}                       # after a stall: decides nothing ...
    assert w.due(0.52) == {}                      # ... while the queued messages arrive
    assert set(w.due(0.6)) == {"cf1"}             # none came: handed over
    # a guardian that is late at every check decides at every other one
    w.saw_setpoint("cf1", 1.0)
    assert w.due(1.0) == {}                       # 0.4 s after the last check: settles
    assert set(w.due(1.4)) == {"cf1"}             # late again: decides
    assert [t for t, _ in w.stalls] == [0.5, 1.0]


def test_heartbeat_watch_can_be_off():
    w = SilenceWatch(["cf1"], silence_timeout_s=0.3, heartbeat_timeout_s=0.0)
    w.saw_heartbeat(0.0)
    w.saw_setpoint("cf1", 100.0)
    assert w.due(100.1) == {}


@pytest.mark.parametrize("field,value,match", [
    ("silence_timeout_s", 0.6, "<= 0.5"),          # later than the firmware's level-off
    ("silence_timeout_s", 0.0, "> 0"),
    ("heartbeat_timeout_s", 1.5, "<= 1"),
    ("action", "panic", "hold, land"),
    ("drones", "cf1", "list of names"),
    ("land_duration_s", float("nan"), "NaN"),
    ("command_interface", "ros1", "standard, crazyswarm2"),
])
def test_bad_parameters_name_the_field(field, value, match):
    with pytest.raises(GuardianConfigError, match=match) as err:
        GuardianConfig(**{field: value}).validate()
    assert str(err.value).startswith(field)


def test_defaults_are_valid():
    cfg = GuardianConfig().validate()
    assert cfg.silence_timeout_s < 0.5 and cfg.action == "hold"


def test_parameter_file_lists_every_field_with_its_default():
    import dataclasses
    from pathlib import Path

    import yaml
    path = Path(__file__).resolve().parents[2] / "config" / "guardian.yaml"
    params = yaml.safe_load(path.read_text())["guardian_node"]["ros__parameters"]
    defaults = {f.name: (f.default if f.default is not dataclasses.MISSING
                         else f.default_factory()) for f in dataclasses.fields(GuardianConfig)}
    assert params == defaults


def test_a_drone_the_planner_handed_over_itself_is_left_alone_until_it_streams():
    w = SilenceWatch(["cf1", "cf2"], silence_timeout_s=0.3)
    w.saw_setpoint("cf1", 0.0)
    w.saw_setpoint("cf2", 0.0)
    w.handed_over("cf1")                          # the planner's own notify_setpoints_stop
    assert set(w.due(1.0)) == {"cf2"}
    w.saw_setpoint("cf1", 2.0)                    # streamed again: guarded again
    assert set(w.due(2.31)) == {"cf1"}
    w.handed_over("cf9")                          # unknown names are ignored
