"""A planner that dies or is stopped mid-flight, over the firmware-faithful simulator.

sim_node, planner_node (and guardian_node) run as processes from the colcon
install (the source modules without one), as ``potgame demo`` runs them, at
real time on a ROS domain of their own; this process only listens to
``/sim/monitor`` to pick the moment mid-flight and reads the simulator's run
summary (its phases, crash reason and the record of every high-level call,
with the steady wall time of its arrival) at the end.

- ``kill -9`` of the planner with the guardian running: the guardian hands
  both rod drones to their high-level commanders (``notify_setpoints_stop``,
  hold) before the firmware's 2 s motor cut; no drone falls, the rod holds.
  The time from the kill to the hand-over's arrival at the simulator is
  printed and must be below 2 s.
- The same without the guardian: the watchdog stops the motors and the
  drones fall (so the first test can fail).
- SIGINT to the planner (once, twice -- with the guardian running; and
  SIGTERM) after a take-off from the floor: ``notify_setpoints_stop``
  reaches the simulator while the stream is still live (mode ``streaming``,
  no watchdog stage before or after), the drones hold, the planner exits 130
  (SIGTERM: 0) without a traceback, and the guardian, told by the planner's
  status, does not hand the drones over a second time.
"""
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from potgame_planner.ros.demo import _child_env, _commands, _stop, find_install_prefix
from potgame_sim.commander import SHUTDOWN_TIMEOUT_S, STABILIZE_TIMEOUT_S

DOMAIN_ID = 120 + os.getpid() % 20        # 120..139: no other test's range
ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "scenarios" / "rod_two_humans.yaml"
ROD = ("cf1", "cf2")
STREAM_BEFORE_EVENT_S = 2.0     # sim s of planned flight before the kill / SIGINT
WATCH_AFTER_EVENT_S = 3.5       # sim s watched after it: past the 2 s cut plus a fall


class _Monitor:
    """The latest ``/sim/monitor`` message and ``/planner/status`` publishers, privately."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import String
        self._rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=DOMAIN_ID)
        self.node = rclpy.create_node("guardian_loop_listener", context=self.ctx)
        self.last = None
        self.streaming_since = None     # sim time every drone first streamed
        self._sub = self.node.create_subscription(String, "/sim/monitor", self._on, 10)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:       # context shut down
            pass

    def _on(self, msg):
        m = json.loads(msg.data)
        if (self.streaming_since is None and m["phases"]
                and all(m["phases"].get(n) == "streaming" for n in ROD)):
            self.streaming_since = m["t"]
        self.last = m

    def close(self):
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.ctx)
        self._thread.join(timeout=2.0)


def _wait(pred, limit_s, what, procs):
    t_end = time.monotonic() + limit_s
    while not pred():
        for name, proc in procs.items():
            assert proc.poll() is None or name == "sim", f"{name} exited {proc.returncode}"
        assert time.monotonic() < t_end, f"no {what} within {limit_s:.0f} s"
        time.sleep(0.02)


def _flight(out: Path, event: str, guardian: bool, on_ground: bool = False) -> dict:
    """Fly the default scenario (people standing), do ``event`` to the planner mid-flight, report.

    ``event``: ``kill`` (SIGKILL), ``sigterm``, ``sigint`` or ``sigint2`` (two
    SIGINTs 20 ms apart).  Returns the sim summary plus ``t_event`` (monotonic s),
    ``planner_code`` and the log texts.
    """
    prefix = find_install_prefix()
    cmds, config, extra_env, _how = _commands(prefix, source=prefix is None)
    env = _child_env(extra_env, DOMAIN_ID)
    guardian_exe = (prefix / "lib" / "potgame" / "guardian_node") if prefix else None
    guardian_cmd = ([str(guardian_exe)] if guardian_exe is not None and guardian_exe.is_file()
                    else [sys.executable, "-m", "potgame_guardian.ros.guardian_node"])
    summary_path = out / "sim_summary.json"
    cmd = {
        "planner": cmds["planner_node"] + [
            "--ros-args", "--params-file", str(config / "planner.yaml"),
            "-p", "use_sim_time:=true", "-p", f"scenario:={SCENARIO}"],
        "sim": cmds["sim_node"] + [
            "--ros-args", "--params-file", str(config / "sim.yaml"),
            "-p", f"scenario:={SCENARIO}", "-p", "timeout_s:=60.0",
            "-p", f"summary_path:={summary_path}", "-p", "exit_on_arrival:=false",
            # the people stand at their starts (2.2-2.4 m off the corridor): these
            # flights test what holds a drone up when the planner dies; a person
            # walking into a drone held in place is another hazard (issue 9)
            "-p", "human_start_delay_s:=600.0",
            "-p", f"start_on_ground:={'true' if on_ground else 'false'}"],
        "guardian": guardian_cmd + [
            "--ros-args", "--params-file", str(config / "guardian.yaml"),
            "-p", f"scenario:={SCENARIO}"],
    }
    order = ["planner"] + (["guardian"] if guardian else [])
    procs, logs = {}, {}
    monitor = _Monitor()
    t_event = None
    try:
        for name in order:
            logs[name] = out / f"{name}.log"
            procs[name] = subprocess.Popen(cmd[name], env=env, stdout=open(logs[name], "w"),
                                           stderr=subprocess.STDOUT, start_new_session=True)
        _wait(lambda: monitor.node.count_publishers("/planner/status") > 0, 90,
              "planner ready", procs)
        logs["sim"] = out / "sim.log"
        procs["sim"] = subprocess.Popen(cmd["sim"], env=env, stdout=open(logs["sim"], "w"),
                                        stderr=subprocess.STDOUT, start_new_session=True)
        _wait(lambda: monitor.streaming_since is not None and monitor.last["t"]
              >= monitor.streaming_since + STREAM_BEFORE_EVENT_S, 60, "planned flight", procs)
        t_sim_event = monitor.last["t"]
        planner = procs["planner"]
        t_event = time.monotonic()
        if event == "kill":
            planner.send_signal(signal.SIGKILL)
        elif event == "sigterm":
            planner.send_signal(signal.SIGTERM)
        else:
            planner.send_signal(signal.SIGINT)
            if event == "sigint2":
                time.sleep(0.02)
                planner.send_signal(signal.SIGINT)
        _wait(lambda: procs["sim"].poll() is not None or monitor.last["crashed"]
              or monitor.last["t"] >= t_sim_event + WATCH_AFTER_EVENT_S, 30,
              "end of the watch", {"sim": procs["sim"]})
        planner_code = planner.wait(timeout=30)
        _stop(procs["sim"])
    finally:
        for name, proc in procs.items():
            if proc.poll() is None:
                _stop(proc)
            try:                       # the planner's solver worker too (its own session)
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        monitor.close()
    summary = json.loads(summary_path.read_text())
    summary.update(t_event=t_event, planner_code=planner_code,
                   logs={n: p.read_text() for n, p in logs.items()})
    return summary


def _handovers(summary, t_event):
    """Per rod drone its first notify_setpoints_stop after the event (the sim's record)."""
    out = {}
    for c in summary["commands"]:
        if (c["command"] == "notify_setpoints_stop" and c["drone"] in ROD
                and c["drone"] not in out and c["wall_t"] >= t_event):
            out[c["drone"]] = dict(c, after_event_s=round(c["wall_t"] - t_event, 3))
    return out


def _report(summary, what):
    print(f"\n[{what}] crashed={summary['crashed']} reason={summary['crash_reason']} "
          f"phases={summary['phases']} watchdog levels={summary['watchdog_trips']} "
          f"shutdowns={summary['watchdog_shutdowns']} rod_broke={summary['rod_broke']} "
          f"max_rod_error={summary['max_rod_error_m']}")


def test_kill_9_with_the_guardian_no_drone_falls(tmp_path):
    s = _flight(tmp_path, "kill", guardian=True)
    _report(s, "kill -9, guardian")
    hand = _handovers(s, s["t_event"])
    for n, c in hand.items():
        print(f"  {n}: kill -> notify_setpoints_stop at the sim {c['after_event_s']:.3f} s "
              f"(stream silent {c['stream_silence_s']} s sim, mode {c['mode']}, "
              f"{'ok' if c['ok'] else c['reason']})")
    assert set(hand) == set(ROD), (s["commands"], s["logs"]["guardian"][-2000:])
    for n, c in hand.items():
        assert c["ok"] and c["service"] == f"/{n}/notify_setpoints_stop", c
        assert c["after_event_s"] < SHUTDOWN_TIMEOUT_S, c
        assert c["mode"] in ("streaming", "watchdog_level"), c
    assert not s["crashed"], s["crash_reason"]
    assert all(s["watchdog_shutdowns"][n] == 0 for n in ROD), s["watchdog_shutdowns"]
    assert all(s["phases"][n] == "hold" for n in ROD), s["phases"]
    assert not s["rod_broke"] and s["max_rod_error_m"] <= 0.03, s["max_rod_error_m"]
    assert s["planner_code"] == -signal.SIGKILL


def test_kill_9_without_the_guardian_the_drones_fall(tmp_path):
    s = _flight(tmp_path, "kill", guardian=False)
    _report(s, "kill -9, no guardian")
    assert not _handovers(s, s["t_event"])
    assert s["crashed"], s["phases"]
    assert "watchdog" in s["crash_reason"], s["crash_reason"]
    assert any(s["watchdog_shutdowns"][n] for n in ROD), s["watchdog_shutdowns"]


@pytest.mark.parametrize("event, code, guardian", [("sigint", 130, False),
                                                   ("sigint2", 130, True),
                                                   ("sigterm", 0, False)])
def test_sigint_hands_over_before_the_stream_stops(tmp_path, event, code, guardian):
    s = _flight(tmp_path, event, guardian=guardian, on_ground=True)
    _report(s, event)
    text = s["logs"]["planner"]
    assert s["planner_code"] == code, text[-3000:]
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text[-3000:]
    hand = _handovers(s, s["t_event"])
    assert set(hand) == set(ROD), s["commands"]
    for n, c in hand.items():
        print(f"  {n}: {event} -> notify_setpoints_stop at the sim {c['after_event_s']:.3f} s "
              f"(stream silent {c['stream_silence_s']} s sim, mode {c['mode']})")
        # the stream was still live when the hand-over arrived ...
        assert c["ok"] and c["mode"] == "streaming", c
        assert c["stream_silence_s"] < STABILIZE_TIMEOUT_S, c
    for n in ROD:
        phases = [e["phase"] for e in s["phase_log"][n]]
        # ... taken off from the floor, streamed, then held: no watchdog stage, and
        # no streamed setpoint after the hand-over (it would show as streaming again)
        assert phases == ["on_ground", "taking_off", "hold", "streaming", "hold"], phases
    assert s["watchdog_trips"] == {"cf1": 0, "cf2": 0}
    assert not s["crashed"] and not s["rod_broke"], s["crash_reason"]
    # one hand-over per drone: a running guardian saw the planner's own in its
    # status and did not add a second (refused) one
    after = [c for c in s["commands"] if c["wall_t"] >= s["t_event"]]
    assert sorted(c["drone"] for c in after) == list(ROD) and all(c["ok"] for c in after), \
        after
