"""The closed-loop demo: ``sim_node``, ``planner_node`` and ``guardian_node`` over DDS.

``python -m potgame_planner.ros.demo`` (or :func:`run_demo`, which the tests
call) starts exactly what ``ros2 run potgame planner_node`` / ``sim_node`` /
``guardian_node`` execute -- the console scripts ``<install>/lib/potgame/
<exe>`` -- with the parameter files ``<install>/share/potgame/config/
planner.yaml``, ``sim.yaml`` and ``guardian.yaml``, the planner on
``use_sim_time``, the simulator headless, on a fresh ``ROS_DOMAIN_ID`` with
discovery limited to this machine.  Without an install (a source checkout
before ``colcon build``) it falls back to ``python -m <module>`` (see
:data:`MODULES`) and ``config/*.yaml`` (development only).

Sequence: the demo's recorder node (a private rclpy context) starts first:
it keeps ``/planner/status``, ``/sim/monitor``, ``/guardian/status``,
``/clock`` and all poses for the summary, and records every topic of the
graph (``/clock``, poses, setpoints, plans, markers, status, monitor,
``/guardian/status``, ``/rosout``; not ``/parameter_events``) into
``<out>/demo.mcap`` (:class:`potgame_shared.ros.recorder.TopicRecorder`;
rosbag2-compatible MCAP, CDR, definitions embedded), the nodes' known topics
subscribed in advance so that each is recorded from its first message.
Start the guardian and wait until it advertises ``/guardian/status`` (it
watches the setpoint streams from their first message on); start the
planner and wait until it has built its OCP and the recorder receives its
topics; start the simulator, which holds its clock at t = 0
(``start_when_connected``, ``start_subscribers`` 2) until it has discovered
the planner's setpoint publishers and the planner and the recorder read
every pose and ``/clock``; then the clock starts and the humans walk at
t = 0 as the scenario says, with every node connected (no DDS matching
during the flight: :func:`_fly`).  Wait until the
simulator exits (exit 0 = the drones arrived) or the time limit; stop the
guardian, then the planner, with SIGINT; write ``<out>/summary.json``,
``<out>/paths.png`` and ``<out>/demo.gif`` (top and side view drawn from the
recording by :mod:`potgame_shared.animation`) and print a summary.

Any scenario: ``--scenario FILE`` (``make demo SCENARIO=FILE``) gives every
node that scenario; the summary, the plot (a colour and a label per drone,
every rod) and the planner's markers cover all of its drones and rods.
Planner settings: ``--planner-params FILE`` (``make demo PLANNER_PARAMS=FILE``)
adds a ROS parameter file after ``planner.yaml`` (its fields override
those, e.g. ``config/planner_swarm.yaml`` for a swarm: ``decompose``,
``human_model: exogenous``; repeatable, read in order, as the node's
``--params-file``: ``config/planner_swarm_altro.yaml`` after it),
``--planner-param NAME=VALUE`` (repeatable) one parameter; the command line
the log prints shows both.

Output folder: the files of :data:`OUTPUT_FILES` that a previous run left
there are removed before the run starts, and the log names them ("replacing
the previous run's ..."); nothing else in the folder is touched.

``summary.json`` keys: ``arrived`` (bool), ``arrival_time_s``,
``min_clearance_m`` (smallest horizontal drone-centre to human-axis
distance, from the simulator's monitor), ``keepout_radius_m``,
``keepout_margin_m`` (the planner's inflation of it, from its status),
``max_rod_error_m`` (largest ``| |p1 - p2| - L |`` of the physical rod's
attachment points), ``rod_broke``, ``crashed``, ``solve_time_s`` {``p50``,
``p95``, ``max``} (over the planning cycles' solver calls), ``cycles``,
``deadline_misses``, ``deadline_met_fraction``, ``fallbacks``, ``modes``
(cycles per mode), ``certified_fraction`` and ``certification``
(:func:`~potgame_planner.ros.demo_report.certification_summary`: null and
"certification not reported by the planner" when its status carries no
certification counters), ``guardian``
(:func:`~potgame_planner.ros.demo_report.guardian_summary`: ``handovers``
in flight with the simulator's clock running -- 0 in a healthy run, else
the demo exits 1 --, ``handovers_sim_paused`` (the simulator stalled, and
the planner's sim-time stream with it), ``handovers_after_sim_end``,
``alive_at_end``, ``exit_code``),
``rods`` (the drones of every rod of the scenario), ``components`` (with
the planner's ``decompose: true``: the last cycle's component sizes, solve
time p50/p95 per component size, partial plans; else null),
``recording`` (``mcap`` path, ``topics``, ``messages``, per-topic
``counts``, ``skipped`` topics), ``gif``, ``planner_exit_code``,
``sim_exit_code``, plus diagnostics (``recorded``: the same measures
recomputed from the recorded poses, the rod errors per rod in
``rod_errors_m``; ``sim_connect_wait_s``: wall time the
simulator held t = 0 until the planner's setpoint publishers were
discovered, which includes the planner's start and OCP build; log file
paths; the ROS domain id).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

from potgame_shared.ros.share import SOURCE_ROOT, default_scenario_path

from ..scenario import ScenarioError, load_scenario
from .demo_report import (certification_summary, guardian_summary, lifecycle_summary,
                          percentiles)

EXE = ("sim_node", "planner_node", "guardian_node")
MODULES = {"sim_node": "potgame_sim.ros.sim_node",
           "planner_node": "potgame_planner.ros.planner_node",
           "guardian_node": "potgame_guardian.ros.guardian_node"}
"""Source-checkout fallback: the module each console script runs."""
CONFIG_FILES = {"sim_node": "sim.yaml", "planner_node": "planner.yaml",
                "guardian_node": "guardian.yaml"}
OUTPUT_FILES = ("summary.json", "paths.png", "demo.mcap", "demo.gif", "status.jsonl",
                "monitor.jsonl", "planner.log", "sim.log", "guardian.log", "sim_summary.json")
"""Every file a run writes into its output folder (a new run replaces them, saying so)."""


class DemoError(RuntimeError):
    """The demo could not run (missing install, a node failed to start)."""


# ----------------------------------------------------------------- locating
def find_install_prefix() -> Optional[Path]:
    """An install prefix holding ``lib/potgame/{planner,sim,guardian}_node``.

    Looks at ``AMENT_PREFIX_PATH`` (what ``source install/setup.bash`` sets),
    then ``<checkout>/install/potgame`` and ``<checkout>/install``.
    """
    candidates = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    candidates += [SOURCE_ROOT / "install" / "potgame", SOURCE_ROOT / "install"]
    for c in candidates:
        if all((c / "lib" / "potgame" / e).is_file() for e in EXE):
            return c
    return None


def _commands(install_prefix: Optional[Path], source: bool):
    """Executables, the parameter-file folder and extra environment of the nodes.

    Returns ``(cmds, config, env, kind)``: ``cmds`` maps each of :data:`EXE`
    to its command line (without ``--ros-args``), ``config`` is the folder
    holding :data:`CONFIG_FILES`, ``kind`` is ``"install"`` or ``"source"``.
    """
    py = f"python{sys.version_info.major}.{sys.version_info.minor}"
    if source:
        cmds = {e: [sys.executable, "-m", MODULES[e]] for e in EXE}
        config = SOURCE_ROOT / "config"
        env = {"PYTHONPATH": str(SOURCE_ROOT / "src")}
        return cmds, config, env, "source"
    prefix = Path(install_prefix)
    missing = [str(prefix / "lib" / "potgame" / e) for e in EXE
               if not (prefix / "lib" / "potgame" / e).is_file()]
    if missing:
        raise DemoError(f"not installed: {', '.join(missing)} (run `colcon build` / "
                        f"scripts/setup.sh first)")
    cmds = {e: [str(prefix / "lib" / "potgame" / e)] for e in EXE}
    config = prefix / "share" / "potgame" / "config"
    missing = [str(config / f) for f in CONFIG_FILES.values() if not (config / f).is_file()]
    if missing:
        raise DemoError(f"the install at {prefix} lacks {', '.join(missing)}: rebuild it "
                        f"(colcon build / make build) so that config/ is installed")
    # What `source install/setup.bash` adds for this package.
    env = {"PYTHONPATH": os.pathsep.join(str(p) for p in (
        prefix / "lib" / py / "site-packages", prefix / "local" / "lib" / py / "dist-packages")
        if p.is_dir()),
        "AMENT_PREFIX_PATH": str(prefix)}
    return cmds, config, env, "install"


def _child_env(extra: Dict[str, str], domain_id: int) -> Dict[str, str]:
    env = dict(os.environ)
    for key, value in extra.items():
        if value:
            env[key] = value + (os.pathsep + env[key] if env.get(key) else "")
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    env.pop("ROS_LOCALHOST_ONLY", None)
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("MPLBACKEND", "Agg")
    return env


def default_domain_id() -> int:
    """A domain id for this run: 60..99, derived from the PID."""
    return 60 + os.getpid() % 40


# ----------------------------------------------------------------- recorder
def _expected_topics(bodies: List[str], drones: List[str]):
    """``(topic, type, reliable, depth)`` the nodes will publish, as they publish them.

    Recorded from their first message (:meth:`TopicRecorder.expect`): the
    simulator's ``/clock``, poses (sensor-data QoS) and monitor, the
    planner's setpoints (either command), plans, markers and status, the
    guardian's status.  Anything else is found by discovery.
    """
    out = [("/clock", "rosgraph_msgs/msg/Clock", True, 10),
           ("/sim/monitor", "std_msgs/msg/String", True, 10),
           ("/planner/status", "std_msgs/msg/String", True, 10),
           ("/planner/markers", "visualization_msgs/msg/MarkerArray", True, 1),
           ("/guardian/status", "std_msgs/msg/String", True, 10)]
    out += [(f"/{b}/pose", "geometry_msgs/msg/PoseStamped", False, 5) for b in bodies]
    for d in drones:
        out += [(f"/{d}/cmd_full_state", "trajectory_msgs/msg/MultiDOFJointTrajectory",
                 True, 1),
                (f"/{d}/cmd_position", "geometry_msgs/msg/PoseStamped", True, 1),
                (f"/{d}/plan", "nav_msgs/msg/Path", True, 1)]
    return out


_RECORDER_NICE = 10
"""Niceness added to the recorder's spinning thread (see :class:`_Recorder`)."""


def _executor(context):
    """rclpy's ``EventsExecutor`` (C++ event queue) if this rclpy has one, else the
    ``SingleThreadedExecutor``: the demo's recorder only subscribes and runs a
    steady-time discovery timer, which both executors serve alike."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def _lower_thread_priority(nice: int) -> None:
    """Raise the calling thread's niceness by ``nice`` (Linux: per thread; a no-op
    where that is not possible)."""
    try:
        tid = threading.get_native_id()
        os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid) + nice)
    except (AttributeError, OSError):
        pass


class _Recorder:
    """The demo's recorder node, in a private rclpy context.

    Keeps what the summary needs (status, monitor, poses, the guardian's
    hand-overs, each ``/clock`` with its arrival time) and, with
    ``mcap_path``, records every topic of the graph into that MCAP file
    (:class:`~potgame_shared.ros.recorder.TopicRecorder` writing to a
    :class:`~potgame_shared.recording.McapRecorder`; the topics of
    :func:`_expected_topics` subscribed in advance).

    CPU: the recorder shares the two cores with the nodes it records.  With
    a recording, the summary's topics are read from the recording's raw
    subscriptions (``TopicRecorder(taps=...)``: one DDS reader per topic,
    not two), and the executor is rclpy's ``EventsExecutor`` when there is
    one (measured in a ``swarm_eight`` flight, docs/scaling.md: the
    recorder with a second subscription per topic and the Python
    ``SingleThreadedExecutor`` took ~60 % of a core, ~280 us per message);
    its spinning thread runs at ``nice`` +``_RECORDER_NICE`` (Linux: per
    thread) so that it yields to the simulator and the planner.
    """

    def __init__(self, domain_id: int, bodies: List[str], mcap_path: Optional[Path] = None,
                 drones: List[str] = ()):
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from rclpy.qos import (HistoryPolicy, QoSProfile, ReliabilityPolicy,
                               qos_profile_sensor_data)
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import String

        from potgame_shared.recording import McapRecorder
        from potgame_shared.ros.recorder import TopicRecorder

        self._rclpy = rclpy
        self.drones = list(drones)
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node("potgame_demo_recorder", context=self.ctx)
        reliable = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                              history=HistoryPolicy.KEEP_LAST, depth=200)
        self.status: List[dict] = []
        self.monitor: List[dict] = []
        self.guardian: List[dict] = []
        self.poses: Dict[str, Dict[float, tuple]] = {b: {} for b in bodies}
        self.clock: List[tuple] = []      # (time.monotonic(), sim time) of every /clock
        self._lock = threading.Lock()
        # what the summary reads: topic -> (message class, handler)
        wanted = {"/planner/status": (String, lambda m: self._append_json(self.status, m)),
                  "/sim/monitor": (String, lambda m: self._append_json(self.monitor, m)),
                  "/guardian/status": (String, lambda m: self._append_json(self.guardian, m)),
                  "/clock": (Clock, self._on_clock)}
        for b in bodies:
            wanted[f"/{b}/pose"] = (PoseStamped, lambda m, n=b: self._on_pose(n, m))
        self._subs: Dict[str, object] = {}     # without a recording: topic -> subscription
        self.mcap = self.topics = None
        if mcap_path is not None:
            self.mcap = McapRecorder(mcap_path)
            try:
                self.topics = TopicRecorder(self.node, self.mcap, taps=wanted)
                for topic, type_name, rel, depth in _expected_topics(bodies, drones):
                    self.topics.expect(topic, type_name, rel, depth)
            except Exception:
                self.mcap.abort()           # no half-written file
                raise
        else:
            for topic, (cls, handler) in wanted.items():
                qos = (qos_profile_sensor_data if topic.endswith("/pose")
                       else 10 if topic == "/clock" else reliable)
                self._subs[topic] = self.node.create_subscription(cls, topic, handler, qos)
        self.executor = _executor(self.ctx)
        self.executor.add_node(self.node)
        self._spinning = True
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        _lower_thread_priority(_RECORDER_NICE)
        try:
            while self._spinning and self.ctx.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except Exception:       # context shut down
            pass

    def _append_json(self, target: list, msg) -> None:
        """Parse a JSON ``std_msgs/String`` into ``target`` (malformed ones are skipped)."""
        try:
            d = json.loads(msg.data)
        except ValueError:
            return
        with self._lock:
            target.append(d)

    def _on_clock(self, msg) -> None:
        self.clock.append((time.monotonic(), msg.clock.sec + 1e-9 * msg.clock.nanosec))

    def _on_pose(self, name, msg):
        t = round(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, 4)
        p = msg.pose.position
        with self._lock:
            self.poses[name][t] = (p.x, p.y, p.z)

    def publishers(self, topic: str) -> int:
        return self.node.count_publishers(topic)

    def planner_unmatched(self) -> List[str]:
        """The planner's topics this recorder does not receive yet: its status,
        markers and plans, and per drone a setpoint topic (either command)."""
        late = self.unmatched(["/planner/status", "/planner/markers"]
                              + [f"/{d}/plan" for d in self.drones])
        for d in self.drones:
            cmds = [f"/{d}/cmd_full_state", f"/{d}/cmd_position"]
            if len(self.unmatched(cmds)) == len(cmds):
                late.append(f"/{d}/cmd_*")
        return late

    def unmatched(self, topics) -> List[str]:
        """Those of ``topics`` this recorder subscribes that no publisher is matched to yet
        (a matched reader receives; one in the graph alone may not yet)."""
        subs = dict(self._subs)
        if self.topics is not None:
            subs.update(self.topics.subscriptions)
        return [t for t in topics if t in subs and subs[t].get_publisher_count() == 0]

    @property
    def handovers(self) -> List[dict]:
        """The guardian's hand-over records (each of its messages holds them all)."""
        with self._lock:
            lists = [g.get("handovers", []) for g in self.guardian if isinstance(g, dict)]
        return max(lists, key=len, default=[])

    @property
    def guardian_stalls(self) -> dict:
        """``stall_count`` and ``longest_stall_s`` of the guardian's own stalls (the
        largest each of its messages reported)."""
        with self._lock:
            msgs = [g for g in self.guardian if isinstance(g, dict)]
        return {k: max((g.get(k) or 0 for g in msgs), default=0)
                for k in ("stall_count", "longest_stall_s")}

    def close(self) -> Optional[dict]:
        """Stop; finish the MCAP file.  Returns what was recorded (None without a file)."""
        if self.topics is not None:
            self.topics.stop()
        self._spinning = False
        self._thread.join(timeout=2.0)
        try:
            self.executor.shutdown(timeout_sec=2.0)
        except Exception:
            pass
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.ctx)
        self._thread.join(timeout=2.0)
        if self.mcap is None:
            return None
        path = self.mcap.close()
        return {"mcap": str(path), "topics": self.topics.topics,
                "messages": int(sum(self.mcap.counts.values())),
                "counts": dict(sorted(self.mcap.counts.items())),
                "skipped": dict(self.topics.skipped)}


# ------------------------------------------------------------------ helpers
def _stop(proc: subprocess.Popen, grace_s: float = 15.0) -> int:
    """SIGINT, then SIGTERM, then SIGKILL this one process; its exit code."""
    if proc.poll() is None:
        for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 5.0),
                          (signal.SIGKILL, 5.0)):
            try:
                proc.send_signal(sig)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout=wait)
                break
            except subprocess.TimeoutExpired:
                continue
    return proc.wait()


def _tail(path: Path, lines: int = 25) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def _recorded_measures(poses, drones, humans, rods):
    """Clearance and rod length errors recomputed from the recorded poses.

    ``rods``: ``((drone_a, drone_b), length)`` per rod; ``max_rod_error_m`` is
    the largest over all rods, ``rod_errors_m`` per rod (``"a-b"``).
    """
    out = {"min_clearance_m": None, "max_rod_error_m": None, "rod_errors_m": {},
           "samples": 0}
    common = None
    for b in drones + humans:
        keys = set(poses[b])
        common = keys if common is None else common & keys
    common = sorted(common or [])
    out["samples"] = len(common)
    if not common:
        return out
    P = {b: np.array([poses[b][t] for t in common]) for b in drones + humans}
    if humans:
        d = min(float(np.min(np.hypot(*(P[a][:, :2] - P[h][:, :2]).T)))
                for a in drones for h in humans)
        out["min_clearance_m"] = round(d, 4)
    for (a, b), length in rods:
        if length:
            err = np.abs(np.linalg.norm(P[a] - P[b], axis=1) - length)
            out["rod_errors_m"][f"{a}-{b}"] = round(float(err.max()), 5)
    if out["rod_errors_m"]:
        out["max_rod_error_m"] = max(out["rod_errors_m"].values())
    return out


def plot_paths(poses, drones, humans, rods, keepout, goals, path, title="",
               every_s: float = 0.5) -> Path:
    """Drone and human paths, every rod every ``every_s`` and keep-out circles (PNG).

    ``rods``: the two drones of each rod.  Readable with a swarm: every drone
    has its own colour (a qualitative palette of 20; people in reds, dashed)
    and its name at its start, and the legend sits beside the axes, in
    columns when there are many bodies.
    """
    from ..plotting import pyplot, save_figure
    plt = pyplot()
    from matplotlib.patches import Circle

    many = len(drones) + len(humans) > 8
    fig, ax = plt.subplots(figsize=(10.0, 6.5) if many else (7.0, 6.5), dpi=120)
    palette = plt.get_cmap("tab20").colors
    # 20 distinct drone colours, pairs of light/dark interleaved so neighbours differ
    drone_colors = [palette[i] for i in list(range(0, 20, 2)) + list(range(1, 20, 2))]
    human_colors = ["tab:red", "darkred", "tab:orange", "crimson", "tab:brown", "tab:pink"]
    t_all = sorted(set().union(*[set(poses[b]) for b in drones + humans])) if poses else []
    t_end = t_all[-1] if t_all else 0.0
    marks = np.arange(0.0, t_end + 1e-9, every_s)

    def series(b):
        ts = np.array(sorted(poses[b]))
        return ts, (np.array([poses[b][t] for t in ts]) if ts.size else np.zeros((0, 3)))

    def at(ts, X, t):
        if ts.size == 0:
            return None
        i = int(np.clip(np.searchsorted(ts, t), 0, ts.size - 1))
        return X[i] if abs(ts[i] - t) < 0.06 else None

    cmap = plt.get_cmap("viridis")
    for i, h in enumerate(humans):
        ts, X = series(h)
        col = human_colors[i % len(human_colors)]
        if ts.size:
            ax.plot(X[:, 0], X[:, 1], "--", color=col, lw=1.5, label=f"{h} (person)")
            ax.plot(X[0, 0], X[0, 1], "o", color=col)
            for t in marks:
                p = at(ts, X, t)
                if p is not None and h in keepout:
                    ax.add_patch(Circle((p[0], p[1]), keepout[h], fill=False, ls="--", lw=0.8,
                                        color=cmap(t / max(t_end, 1e-9)), alpha=0.7))
    for i, d in enumerate(drones):
        ts, X = series(d)
        col = drone_colors[i % len(drone_colors)]
        if ts.size:
            ax.plot(X[:, 0], X[:, 1], "-", color=col, lw=1.5, label=f"{d} (drone)")
            ax.plot(X[0, 0], X[0, 1], "o", color=col)
            if many:
                ax.annotate(d, (X[0, 0], X[0, 1]), xytext=(3, 3), textcoords="offset points",
                            fontsize=6, color=col)
        if d in goals:
            ax.plot(goals[d][0], goals[d][1], "*", color=col, ms=13 if not many else 9,
                    mec="k", mew=0.5)
    for rod in rods:
        (ta, A), (tb, B) = series(rod[0]), series(rod[1])
        for t in marks:
            a, b = at(ta, A, t), at(tb, B, t)
            if a is not None and b is not None:
                ax.plot([a[0], b[0]], [a[1], b[1]], "-", lw=2.5,
                        color=cmap(t / max(t_end, 1e-9)), alpha=0.9)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, max(t_end, 1e-9)))
    fig.colorbar(sm, ax=ax, label="time [s] (rods, keep-out circles)", shrink=0.8,
                 pad=0.02)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    if many:
        ax.legend(loc="upper left", bbox_to_anchor=(1.22, 1.0), fontsize=7,
                  ncol=2 if len(drones) + len(humans) > 14 else 1, frameon=False)
    else:
        ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or ("closed loop: drones carry rods past walking people" if len(rods) > 1
                           else "closed loop: drones carry a rod past walking humans"))
    return save_figure(fig, path)


# ---------------------------------------------------------------------- run
@dataclass
class _World:
    """What the demo needs to know of the scenario (its roles, defined in scenario.py)."""

    path: str
    drones: List[str]
    humans: List[str]
    rods: List[tuple]          # ((drone_a, drone_b), length) per rod
    keepout: Dict[str, float]
    goals: Dict[str, list]

    @classmethod
    def load(cls, path: str) -> "_World":
        spec = load_scenario(path)
        keepout: Dict[str, float] = {}
        for c in spec.constraints:
            if c.type == "cylinder_clearance":
                for h in c.around:
                    keepout[h] = max(keepout.get(h, 0.0), float(c.radius))
        return cls(str(Path(path).resolve()), [a.name for a in spec.drones],
                   [a.name for a in spec.people], [(r.drones, r.length) for r in spec.rods],
                   keepout, {a.name: a.goal for a in spec.agents})


def _node_commands(cmds, config: Path, scenario: str, sim_summary_path: Path,
                   timeout_s: float, real_time_factor: float, sim_params, planner_params,
                   connect_timeout_s: float = 30.0, planner_params_file=None):
    """The planner's and the simulator's command lines (``--ros-args`` included).

    ``connect_timeout_s``: wall time the simulator holds t = 0 waiting for the
    planner's setpoint publishers and its two readers of every pose and
    ``/clock`` (the planner and the recorder, :func:`_fly`);
    ``planner_params_file``: a parameter file, or a list of them, read after
    ``planner.yaml`` in order (a later file's fields win).
    """
    planner_cmd = cmds["planner_node"] + [
        "--ros-args", "--params-file", str(config / "planner.yaml")]
    for path in _param_files(planner_params_file):
        planner_cmd += ["--params-file", str(path)]
    planner_cmd += ["-p", "use_sim_time:=true", "-p", f"scenario:={scenario}"]
    for k, v in (planner_params or {}).items():
        planner_cmd += ["-p", f"{k}:={_param_text(v)}"]
    sim_cmd = cmds["sim_node"] + [
        "--ros-args", "--params-file", str(config / "sim.yaml"),
        "-p", "gui:=false", "-p", f"real_time_factor:={float(real_time_factor)}",
        "-p", f"timeout_s:={float(timeout_s)}", "-p", f"summary_path:={sim_summary_path}",
        "-p", f"scenario:={scenario}", "-p", "start_when_connected:=true",
        # the planner and the recorder read every pose and /clock, the planner and
        # the guardian call the high-level services (_fly)
        "-p", "start_subscribers:=2", "-p", "start_service_clients:=2",
        "-p", f"connect_timeout_s:={float(connect_timeout_s)}"]
    for k, v in (sim_params or {}).items():
        sim_cmd += ["-p", f"{k}:={_param_text(v)}"]
    return planner_cmd, sim_cmd


def _guardian_command(cmds, config: Path, scenario: str, guardian_params=None):
    """The guardian's command line: ``guardian.yaml`` and the flight's scenario."""
    cmd = cmds["guardian_node"] + [
        "--ros-args", "--params-file", str(config / CONFIG_FILES["guardian_node"]),
        "-p", f"scenario:={scenario}"]
    for k, v in (guardian_params or {}).items():
        cmd += ["-p", f"{k}:={_param_text(v)}"]
    return cmd


def _wait_for(ready, proc: subprocess.Popen, name: str, what: str, timeout_s: float,
              log_path: Path) -> None:
    """Poll ``ready()`` every 0.1 s until true; a ``DemoError`` if ``proc`` exits first
    or after ``timeout_s`` (the message says ``what`` was awaited, with the log's tail)."""
    deadline = time.monotonic() + timeout_s
    while not ready():
        if proc.poll() is not None:
            raise DemoError(f"{name} exited with {proc.returncode} before {what}:\n"
                            f"{_tail(log_path)}")
        if time.monotonic() > deadline:
            raise DemoError(f"{name}: no {what} after {timeout_s:.0f} s:\n{_tail(log_path)}")
        time.sleep(0.1)


def _fly(planner_cmd, sim_cmd, guardian_cmd, env, out: Path, recorder: "_Recorder",
         wall_limit_s: float, ready_timeout_s: float, sim_nice: int, log) -> dict:
    """Start the guardian, the planner, then the simulator; wait for the flight; stop.

    The order makes the recording whole, the guardian watchful from the first
    setpoint on, and keeps DDS matching out of the flight: the guardian arms
    a drone at its first setpoint, so it starts first; the planner starts
    next, and the simulator only once the recorder receives every planner
    topic (matched readers, not just the graph); the simulator holds its
    clock at 0 until the planner's setpoint publishers appear and every pose
    topic and ``/clock`` has two matched readers (``start_subscribers``: the
    planner and the recorder).  Measured before this order (simulator
    before planner, the clock started on the setpoint publishers alone): in
    5 of 47 flights a ``publish`` of the planner took 0.33-0.39 s -- rclpy
    keeps the GIL in ``publish``, so planning and the setpoint stream
    stopped for as long -- each traced one in a flight whose recorder matched
    the planner's writers 1-2 s into the run (docs/scaling.md).  The
    guardian's readers are not checked (it starts first, so they match
    while the planner starts, before the simulator exists); its and the
    planner's high-level service clients match the simulator's services
    before its clock starts (``start_service_clients``): matched in flight
    (0.7-0.8 s into it, in 3 of 14 ROS replay flights), the guardian got no
    setpoint for 0.3 s and handed streaming drones over.  After the
    flight the guardian is stopped before the planner: a planner stopped on
    purpose is no fault.

    Returns the exit codes (``sim``, ``planner``, ``guardian``) and
    ``planner_alive`` / ``guardian_alive`` (still running when the
    simulator ended).
    """
    procs: Dict[str, subprocess.Popen] = {}
    t0 = time.monotonic()
    logs = {n: open(out / f"{n.split('_')[0]}.log", "w") for n in EXE}
    try:
        log(f"[demo] starting guardian: {' '.join(guardian_cmd)}")
        procs["guardian"] = subprocess.Popen(guardian_cmd, env=env,
                                             stdout=logs["guardian_node"],
                                             stderr=subprocess.STDOUT)
        _wait_for(lambda: recorder.publishers("/guardian/status") > 0, procs["guardian"],
                  "guardian_node", "/guardian/status advertised", ready_timeout_s,
                  out / "guardian.log")
        log(f"[demo] guardian ready after {time.monotonic() - t0:.1f} s; starting planner: "
            f"{' '.join(planner_cmd)}")
        procs["planner"] = subprocess.Popen(planner_cmd, env=env, stdout=logs["planner_node"],
                                            stderr=subprocess.STDOUT)
        # the planner advertises its topics once it has built its OCP
        _wait_for(lambda: not recorder.planner_unmatched(), procs["planner"], "planner_node",
                  "planner topics received by the recorder", ready_timeout_s,
                  out / "planner.log")
        log(f"[demo] planner ready after {time.monotonic() - t0:.1f} s; starting sim: "
            f"{' '.join(sim_cmd)}")
        procs["sim"] = sim = subprocess.Popen(
            sim_cmd, env=env, stdout=logs["sim_node"], stderr=subprocess.STDOUT,
            preexec_fn=(lambda: os.nice(sim_nice)) if sim_nice else None)
        # the recorder hears the held world: a /clock and every body's pose
        _wait_for(lambda: recorder.clock and all(recorder.poses.values()), sim, "sim_node",
                  "/clock and every pose heard by the recorder", ready_timeout_s,
                  out / "sim.log")
        log(f"[demo] sim heard after {time.monotonic() - t0:.1f} s; flying")
        try:
            sim_code = sim.wait(timeout=wall_limit_s)
        except subprocess.TimeoutExpired:
            log(f"[demo] sim_node still running after {wall_limit_s:.0f} s wall; stopping it")
            sim_code = _stop(sim)
        planner_alive = procs["planner"].poll() is None
        guardian_alive = procs["guardian"].poll() is None
        time.sleep(0.3)          # the last status/monitor messages
        guardian_code = _stop(procs["guardian"])
        planner_code = _stop(procs["planner"])
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                _stop(proc)
        for f in logs.values():
            f.close()
    return {"sim": sim_code, "planner": planner_code, "guardian": guardian_code,
            "planner_alive": planner_alive, "guardian_alive": guardian_alive}


def _summarise(world: _World, status: List[dict], poses, sim_summary: dict, codes: dict,
               handovers: List[dict], clock: List[tuple], stalls: dict) -> dict:
    """The summary's measures (see the module docstring) from what was recorded."""
    last = status[-1] if status else {}
    cycles = last.get("cycles", 0)
    misses = last.get("deadline_misses", 0)
    modes: Dict[str, int] = {}
    for s in status:
        modes[s.get("mode", "?")] = modes.get(s.get("mode", "?"), 0) + 1
    keepout = world.keepout
    certification = certification_summary(status)
    return {
        "arrived": bool(codes["sim"] == 0 and sim_summary.get("arrived", False)),
        "arrival_time_s": sim_summary.get("arrival_time_s"),
        "min_clearance_m": sim_summary.get("min_clearance_m"),
        "keepout_radius_m": min(keepout.values()) if keepout else None,
        "min_clearance_margin_m": sim_summary.get("min_clearance_margin_m"),
        "keepout_margin_m": last.get("keepout_margin_m"),
        "clearance_violated": sim_summary.get("clearance_violated"),
        "max_rod_error_m": sim_summary.get("max_rod_error_m"),
        "rod_broke": sim_summary.get("rod_broke"),
        "max_rod_force_n": sim_summary.get("max_rod_force_n"),
        "max_rod_force_flight_n": sim_summary.get("max_rod_force_flight_n"),
        "crashed": sim_summary.get("crashed"),
        "solve_time_s": percentiles(s.get("solve_time_s") for s in status),
        "cycle_time_s": percentiles(s.get("cycle_time_s") for s in status),
        "first_cycle_sim_time_s": status[0].get("time") if status else None,
        "sim_connect_wait_s": sim_summary.get("connect_wait_s"),
        "cycles": cycles,
        "deadline_misses": misses,
        "deadline_met_fraction": round(1.0 - misses / cycles, 4) if cycles else None,
        "fallbacks": last.get("fallbacks", 0),
        "modes": modes,
        "failures_by_status": last.get("failures_by_status", {}),
        "rejected_messages": last.get("rejected", {}),
        "internal_errors": last.get("internal_errors"),
        "status_messages": len(status),
        "certified_fraction": certification["certified_fraction"],
        "certification": certification,
        "guardian": guardian_summary(handovers, clock, codes["guardian_alive"],
                                     codes["guardian"], stalls),
        "planner_alive_at_end": codes["planner_alive"],
        "planner_exit_code": codes["planner"],
        "sim_exit_code": codes["sim"],
        "sim_result": sim_summary.get("result"),
        "watchdog_trips": sim_summary.get("watchdog_trips"),
        "sim_speed_x_real_time": sim_summary.get("speed_x_real_time"),
        "rods": [list(d) for d, _ in world.rods],
        "components": None if "component_solve_time_s" not in last else {
            "last_sizes": last.get("component_sizes"),
            "solve_time_s": last["component_solve_time_s"],
            "partial_plans": last.get("partial_plans", 0),
            "component_fallbacks": last.get("component_fallbacks", 0)},
        "recorded": _recorded_measures(poses, world.drones, world.humans, world.rods),
    }


GIF_FPS = 10.0
"""Frames per second of sim time in ``demo.gif``."""


def _write_outputs(summary: dict, world: _World, recorder: "_Recorder", out: Path,
                   plot: bool, gif: bool, log) -> None:
    """``paths.png`` (if asked), ``demo.gif`` (if asked and recorded), ``status.jsonl``,
    ``monitor.jsonl``, ``summary.json``."""
    if plot:
        at = summary["arrival_time_s"]
        title = (f"{'arrived' if summary['arrived'] else 'NOT arrived'}"
                 f"{'' if at is None else f' at {at:.1f} s'}"
                 f", min clearance {_fmt(summary['min_clearance_m'])} m "
                 f"(keep-out {_fmt(summary['keepout_radius_m'])} m)")
        summary["paths_png"] = str(plot_paths(recorder.poses, world.drones, world.humans,
                                              [d for d, _ in world.rods], world.keepout,
                                              world.goals,
                                              out / "paths.png", title))
    summary["gif"] = None
    recording = summary.get("recording")
    if gif and recording:
        from potgame_shared.animation import AnimationError, animate, load_recording
        t = time.monotonic()
        try:
            rec = load_recording(recording["mcap"])
            summary["gif"] = str(animate(rec, out / "demo.gif", fps=GIF_FPS, side_view=True))
            log(f"[demo] drew {summary['gif']} in {time.monotonic() - t:.1f} s")
        except AnimationError as err:      # e.g. no pose was recorded: say so, no GIF
            log(f"[demo] no GIF: {err}")
    for name, records in (("status", recorder.status), ("monitor", recorder.monitor)):
        with open(out / f"{name}.jsonl", "w") as f:
            for d in records:
                f.write(json.dumps(d) + "\n")
        summary["logs"][name] = str(out / f"{name}.jsonl")
    path = out / "summary.json"
    path.write_text(json.dumps(summary, indent=2) + "\n")
    summary["summary_json"] = str(path)


def _clear_previous(out: Path, log) -> List[str]:
    """Remove the files of :data:`OUTPUT_FILES` a previous run left in ``out``, saying so.

    Only those names: anything else in the folder is left alone.
    """
    old = [f for f in OUTPUT_FILES if (out / f).exists()]
    if old:
        log(f"[demo] replacing the previous run's {', '.join(old)} in {out}/")
        for f in old:
            (out / f).unlink()
    return old


def run_demo(install_prefix=None, out_dir="out/demo", timeout_s: float = 60.0,
             real_time_factor: float = 1.0, domain_id: Optional[int] = None,
             source: Optional[bool] = None, sim_params: Optional[dict] = None,
             planner_params: Optional[dict] = None, scenario: Optional[str] = None,
             sim_nice: int = 5, plot: bool = True, record: bool = True, gif: bool = True,
             guardian_params: Optional[dict] = None, from_floor: bool = True,
             ready_timeout_s: float = 90.0, planner_params_file=None, log=print) -> dict:
    """Run the closed loop once and summarise it.

    Parameters
    ----------
    install_prefix : path, optional
        The ``install/potgame`` prefix; default: :func:`find_install_prefix`.
    out_dir : path
        Where the run's files (:data:`OUTPUT_FILES`) go.  Those a previous
        run left there are removed first, and the log says which.
    timeout_s : float
        Sim-time limit of the run (the simulator's ``timeout_s``).
    real_time_factor : float
        Simulator pacing (sim s per wall s); the planner needs 1.0.
    domain_id : int, optional
        ROS domain of the run; default :func:`default_domain_id`.
    source : bool, optional
        Force (True) or forbid (False) the source-checkout fallback; default:
        use the install when one is found.
    sim_params, planner_params, guardian_params : dict, optional
        Extra ``-p name:=value`` overrides per node.
    planner_params_file : path or list of paths, optional
        ROS parameter files for the planner read after ``planner.yaml``, in
        order (a later file's fields win; ``planner_params`` win over all),
        e.g. ``config/planner_swarm.yaml`` then
        ``config/planner_swarm_altro.yaml``.
    scenario : str, optional
        Scenario file for the nodes (default: their default scenario).
    sim_nice : int
        Niceness increment of the simulator process (0 = none).  The
        simulator stands in for the physical world, which on hardware does
        not compete with the planner for CPU; on a shared 2-core machine the
        planner gets the CPU first.  The simulator still keeps real time
        (its summary reports ``speed_x_real_time``, copied to
        ``sim_speed_x_real_time``).
    plot : bool
        Write ``paths.png``.
    record : bool
        Record every topic into ``demo.mcap``.
    gif : bool
        Draw ``demo.gif`` from the recording (needs ``record``).
    from_floor : bool
        Fly floor to floor (default): the drones start on the floor
        (``start_on_ground``), the planner takes off through the high-level
        commander, plans, and lands on arrival (``on_arrival: land``); the
        run ends when they have landed (``exit_when_landed``).  ``False``:
        they start hovering and the run ends on arrival.  ``sim_params`` /
        ``planner_params`` override these.
    ready_timeout_s : float
        Wall time allowed for the planner and the guardian to start.
    log : callable
        Progress printer.

    Returns
    -------
    dict
        The summary written to ``summary.json`` (see the module docstring).

    Raises
    ------
    DemoError
        A node is missing or failed to start.
    """
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"   # the recorder's DDS
    os.environ.pop("ROS_STATIC_PEERS", None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    prefix = None if install_prefix is None else Path(install_prefix)
    if prefix is None and source is not True:
        prefix = find_install_prefix()
    use_source = source is True or (prefix is None and source is None)
    if prefix is None and not use_source:
        raise DemoError("no install found (lib/potgame/planner_node); run colcon build first")
    cmds, config, extra_env, kind = _commands(prefix, use_source)
    domain = default_domain_id() if domain_id is None else int(domain_id)
    env = _child_env(extra_env, domain)
    world = _World.load(scenario or str(default_scenario_path(config)))

    _clear_previous(out, log)
    if from_floor:
        sim_params = {"start_on_ground": True, "exit_when_landed": True, **(sim_params or {})}
        planner_params = {"on_arrival": "land", **(planner_params or {})}
    sim_summary_path = out / "sim_summary.json"
    # the simulator waits while the recorder hears it and the planner builds its OCP
    planner_cmd, sim_cmd = _node_commands(cmds, config, world.path, sim_summary_path,
                                          timeout_s, real_time_factor, sim_params,
                                          planner_params, 2.0 * ready_timeout_s + 10.0,
                                          planner_params_file)
    guardian_cmd = _guardian_command(cmds, config, world.path, guardian_params)

    log(f"[demo] {kind} nodes, ROS_DOMAIN_ID={domain}, discovery LOCALHOST; logs in {out}/")
    t_wall0 = time.monotonic()
    recorder = _Recorder(domain, world.drones + world.humans,
                         out / "demo.mcap" if record else None, world.drones)
    try:
        codes = _fly(planner_cmd, sim_cmd, guardian_cmd, env, out, recorder,
                     timeout_s / max(real_time_factor, 1e-3) + 60.0, ready_timeout_s,
                     sim_nice, log)
    finally:
        recording = recorder.close()
    try:
        sim_summary = json.loads(sim_summary_path.read_text())
    except (OSError, ValueError):
        sim_summary = {}
    summary = _summarise(world, recorder.status, recorder.poses, sim_summary, codes,
                         recorder.handovers, recorder.clock, recorder.guardian_stalls)
    summary["lifecycle"] = lifecycle_summary(sim_summary.get("phase_log"), from_floor)
    summary.update({
        "wall_time_s": round(time.monotonic() - t_wall0, 2),
        "nodes": kind,
        "ros_domain_id": domain,
        "real_time_factor": real_time_factor,
        "recording": recording,
        "logs": {n.split("_")[0]: str(out / f"{n.split('_')[0]}.log") for n in EXE},
    })
    _write_outputs(summary, world, recorder, out, plot, gif and record, log)
    return summary


def _param_files(files) -> list:
    """``planner_params_file`` as a list: None, one path, or a sequence of paths."""
    if not files:
        return []
    if isinstance(files, (str, os.PathLike)):
        return [files]
    return list(files)


def planner_params_problem(path) -> str:
    """Why ``path`` is not a planner parameter file (one line), or ``""``.

    It must be YAML with a ``planner_node: {ros__parameters: {...}}``
    mapping (:func:`~potgame_planner.receding.config.read_params_file`); the
    node itself refuses unknown parameter names and bad values.
    """
    from ..receding.config import PlannerConfigError, read_params_file
    try:
        read_params_file(path)
    except PlannerConfigError as e:
        return str(e)
    return ""


def _param_text(v) -> str:
    if isinstance(v, str) and not v.strip():
        return "''"                 # YAML's empty string (rcl refuses "name:=")
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_param_text(x) for x in v) + "]"
    return str(v)


def _fmt(v, digits=3) -> str:
    return "n/a" if v is None else f"{v:.{digits}f}"


def _certification_lines(c: dict) -> List[str]:
    if not c["reported"]:
        return [f"certified:         n/a ({c['note']})"]
    lat = c["latency_s"]
    frac = c["certified_fraction"]
    lines = [f"certified:         {'n/a' if frac is None else f'{100 * frac:.1f} %'} "
             f"({c['plans_certified']} of {c['plans_adopted']} adopted plans; "
             f"{c['plans_not_certified']} not certified, {c['certification_pending']} "
             f"pending), latency p50 {_fmt(lat['p50'], 4)} s, p95 {_fmt(lat['p95'], 4)} s"]
    for reason, n in c["not_certified_reasons"].items():
        lines.append(f"  not certified:   {n} x {reason or '(no reason given)'}")
    return lines


def _handover_text(g: dict) -> str:
    return "".join(f" ({h.get('drone')}: {h.get('reason')})" for h in g["details"])


def _lifecycle_line(life: Optional[dict]) -> str:
    if not life or life["confirmed"] is None:
        return "lifecycle:         n/a (no phase log from the simulator)"
    first = next(iter(life["drones"].values()))["phases"]
    steps = " -> ".join(f"{p} {_fmt(first[p], 2)} s" for p in life["expected"])
    return (f"lifecycle:         {'confirmed' if life['confirmed'] else 'NOT confirmed'} "
            f"by the sim monitor for {len(life['drones'])} drones ({steps})")


def _swarm_lines(s: dict) -> List[str]:
    """Per-rod errors (recorded poses) with several rods; the planner's components."""
    lines = []
    errors = (s.get("recorded") or {}).get("rod_errors_m") or {}
    if len(errors) > 1:
        lines.append("rod errors:        " + ", ".join(f"{k} {_fmt(v, 4)} m"
                                                      for k, v in errors.items())
                     + " (recorded poses; a rod the simulator does not carry is not held)")
    comp = s.get("components")
    if comp:
        times = ", ".join(f"size {n}: p50 {_fmt(v['p50'], 4)} s p95 {_fmt(v['p95'], 4)} s "
                          f"(n {v['n']})" for n, v in comp["solve_time_s"].items())
        lines.append(f"components:        last {comp['last_sizes']}, partial plans "
                     f"{comp['partial_plans']}; {times}")
    return lines


def format_summary(s: dict) -> str:
    """Human-readable lines of a summary."""
    st = s["solve_time_s"]
    g = s["guardian"]
    rec = s.get("recording")
    lines = [
        f"arrived:           {s['arrived']} (arrival time {_fmt(s['arrival_time_s'], 2)} s sim)",
        f"min clearance:     {_fmt(s['min_clearance_m'])} m (keep-out radius "
        f"{_fmt(s['keepout_radius_m'])} m)",
        f"max rod error:     {_fmt(s['max_rod_error_m'], 4)} m (rod broke: {s['rod_broke']})",
        f"solve time:        p50 {_fmt(st['p50'], 4)} s, p95 {_fmt(st['p95'], 4)} s, "
        f"max {_fmt(st['max'], 4)} s",
        f"planning cycles:   {s['cycles']}, deadline misses {s['deadline_misses']}, "
        f"fallbacks {s['fallbacks']}, modes {s['modes']}",
        *_swarm_lines(s),
        *_certification_lines(s["certification"]),
        _lifecycle_line(s.get("lifecycle")),
        f"guardian:          {g['handovers']} hand-overs in flight{_handover_text(g)}, "
        f"{g['handovers_sim_paused']} while the simulator paused, "
        f"{g['handovers_after_sim_end']} after the simulation ended; "
        f"{g['own_stalls']} stalls of its own (longest "
        f"{_fmt(g['longest_own_stall_s'], 3)} s); "
        f"{'running' if g['alive_at_end'] else 'NOT running'} at the end",
        "recording:         " + (f"{rec['messages']} messages on {len(rec['topics'])} topics"
                                  if rec else "off"),
        f"exit codes:        sim {s['sim_exit_code']}, planner {s['planner_exit_code']}, "
        f"guardian {g['exit_code']}",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    """Command line: run the demo, print the summary; exit 0 iff the flight was safe.

    Safe: the drones arrived, the rod held, nothing crashed, the clearance
    kept the keep-out radius, and the guardian ran all along without handing
    a drone over (in a healthy run it has no reason to).
    """
    p = argparse.ArgumentParser(prog="python -m potgame_planner.ros.demo", description=(
        "Closed-loop demo: sim_node, planner_node and guardian_node as ROS 2 processes; "
        "writes summary.json, paths.png, demo.mcap (every topic) and demo.gif, replacing "
        "those of a previous run in the output folder."))
    p.add_argument("--install", metavar="PREFIX", help="install prefix (default: found "
                   "from AMENT_PREFIX_PATH or ./install/potgame)")
    p.add_argument("--source", action="store_true",
                   help="run the nodes from the source tree (development fallback)")
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--timeout", type=float, default=60.0, help="sim-time limit (s)")
    p.add_argument("--rtf", type=float, default=1.0, help="sim real-time factor (default 1)")
    p.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default 60 + pid %% 40)")
    p.add_argument("--scenario", metavar="FILE",
                   help="scenario YAML every node uses (default: the nodes' default, "
                        "config/scenarios/rod_two_humans.yaml)")
    p.add_argument("--planner-params", metavar="FILE", action="append",
                   help="ROS parameter file for planner_node read after planner.yaml (e.g. "
                        "config/planner_swarm.yaml: decompose + exogenous people for swarms); "
                        "repeatable, read in order, a later file's fields win")
    p.add_argument("--planner-param", metavar="NAME=VALUE", action="append", default=[],
                   help="one planner_node parameter (repeatable; wins over the files)")
    p.add_argument("--hover-start", action="store_true",
                   help="start hovering and end on arrival (default: take off from the "
                        "floor, fly, land)")
    args = p.parse_args(argv)
    if not args.timeout > 0 or not args.rtf > 0:
        print("demo: error: --timeout and --rtf must be positive", file=sys.stderr)
        return 2
    if args.domain_id is not None and not 0 <= args.domain_id <= 101:
        print("demo: error: --domain-id must be in 0..101", file=sys.stderr)
        return 2
    if args.scenario is not None:
        try:
            load_scenario(args.scenario)       # a bad file: one line, before any node starts
        except ScenarioError as e:
            print(f"demo: error: --scenario: {e}", file=sys.stderr)
            return 2
    overrides = {}
    for item in args.planner_param:
        name, eq, value = item.partition("=")
        if not eq or not name.strip():
            print(f"demo: error: --planner-param: expected NAME=VALUE, got {item!r}",
                  file=sys.stderr)
            return 2
        overrides[name.strip()] = value.strip()
    for path in args.planner_params or []:
        problem = planner_params_problem(path)
        if problem:
            print(f"demo: error: --planner-params: {problem}", file=sys.stderr)
            return 2
    try:
        s = run_demo(args.install, args.out, timeout_s=args.timeout,
                     real_time_factor=args.rtf, domain_id=args.domain_id,
                     source=True if args.source else None, from_floor=not args.hover_start,
                     scenario=args.scenario, planner_params=overrides or None,
                     planner_params_file=[str(Path(f).resolve())
                                          for f in args.planner_params or []])
    except DemoError as e:
        print(f"demo: error: {e}", file=sys.stderr)
        return 1
    print(format_summary(s))
    print(f"[demo] wrote {s['summary_json']}")
    for key in ("paths_png", "gif"):
        if s.get(key):
            print(f"[demo] wrote {s[key]}")
    if s.get("recording"):
        print(f"[demo] wrote {s['recording']['mcap']}")
    g = s["guardian"]
    if g["handovers"]:
        print(f"demo: the guardian handed {g['handovers']} drone(s) over during a flight "
              f"that should not need it: see {s['logs']['guardian']}", file=sys.stderr)
    if g["handovers_sim_paused"]:
        print(f"demo: warning: the guardian handed {g['handovers_sim_paused']} drone(s) over "
              f"while the simulator paused (its clock, and the planner's setpoints with it, "
              f"stood still: the machine is too loaded for real time)", file=sys.stderr)
    safe = (s["arrived"] and not s["rod_broke"] and not s["crashed"]
            and s["min_clearance_m"] is not None and s["keepout_radius_m"] is not None
            and s["min_clearance_m"] >= s["keepout_radius_m"]
            and g["handovers"] == 0 and g["alive_at_end"]
            and (s.get("lifecycle") or {}).get("confirmed") is not False)
    return 0 if safe else 1


if __name__ == "__main__":
    sys.exit(main())
