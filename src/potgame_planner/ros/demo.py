"""The closed-loop demo: ``sim_node`` + ``planner_node`` as two processes over DDS.

``python -m potgame_planner.ros.demo`` (or :func:`run_demo`, which the tests
call) starts exactly what ``ros2 run potgame planner_node`` and ``ros2 run
potgame sim_node`` execute -- the console scripts ``<install>/lib/potgame/
planner_node`` and ``.../sim_node`` -- with the parameter files
``<install>/share/potgame/config/planner.yaml`` and ``sim.yaml``, the
planner on ``use_sim_time``, the simulator headless, on a fresh
``ROS_DOMAIN_ID`` with discovery limited to this machine.  Without an
install (a source checkout before ``colcon build``) it falls back to
``python -m potgame_sim.ros.sim_node`` / ``python -m
potgame_planner.ros.planner_node`` and ``config/*.yaml`` (development only).

Sequence: start the planner; wait until it has built its OCP and advertises
``/planner/status``; start the simulator, which holds its clock at t = 0
(``start_when_connected``) until it has discovered the planner's setpoint
publishers, so the humans start walking at t = 0 as the scenario says, with
the planner connected; record ``/planner/status``, ``/sim/monitor`` and all
poses with a private rclpy context; wait until the simulator exits (exit 0 =
the drones arrived) or the time limit; stop the planner with SIGINT; write
``<out>/summary.json`` and ``<out>/paths.png`` and print a summary.

``summary.json`` keys: ``arrived`` (bool), ``arrival_time_s``,
``min_clearance_m`` (smallest horizontal drone-centre to human-axis
distance, from the simulator's monitor), ``keepout_radius_m``,
``keepout_margin_m`` (the planner's inflation of it, from its status),
``max_rod_error_m`` (largest ``| |p1 - p2| - L |`` of the physical rod's
attachment points), ``rod_broke``, ``crashed``, ``solve_time_s`` {``p50``,
``p95``, ``max``} (over the planning cycles' solver calls), ``cycles``,
``deadline_misses``, ``deadline_met_fraction``, ``fallbacks``, ``modes``
(cycles per mode), ``planner_exit_code``, ``sim_exit_code``, plus
diagnostics (``recorded``: the same measures recomputed from the recorded
poses; ``sim_connect_wait_s``: wall time the simulator held t = 0 until the
planner's setpoint publishers were discovered; log file paths; the ROS
domain id).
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

from ..scenario import load_scenario

EXE = ("sim_node", "planner_node")


class DemoError(RuntimeError):
    """The demo could not run (missing install, a node failed to start)."""


# ----------------------------------------------------------------- locating
def find_install_prefix() -> Optional[Path]:
    """An install prefix holding ``lib/potgame/planner_node`` and ``sim_node``.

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
    """Executables, parameter files and extra environment for both nodes."""
    py = f"python{sys.version_info.major}.{sys.version_info.minor}"
    if source:
        cmds = {e: [sys.executable, "-m", f"potgame_{'sim' if e == 'sim_node' else 'planner'}"
                    f".ros.{e}"] for e in EXE}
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
    missing = [str(config / f) for f in ("sim.yaml", "planner.yaml")
               if not (config / f).is_file()]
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
class _Recorder:
    """Subscribes status, monitor and poses in a private rclpy context."""

    def __init__(self, domain_id: int, bodies: List[str]):
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import (HistoryPolicy, QoSProfile, ReliabilityPolicy,
                               qos_profile_sensor_data)
        from std_msgs.msg import String

        self._rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node("potgame_demo_recorder", context=self.ctx)
        reliable = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                              history=HistoryPolicy.KEEP_LAST, depth=200)
        self.status: List[dict] = []
        self.monitor: List[dict] = []
        self.poses: Dict[str, Dict[float, tuple]] = {b: {} for b in bodies}
        self._lock = threading.Lock()
        self._subs = [
            self.node.create_subscription(String, "/planner/status",
                                          lambda m: self._append_json(self.status, m), reliable),
            self.node.create_subscription(String, "/sim/monitor",
                                          lambda m: self._append_json(self.monitor, m), reliable)]
        for b in bodies:
            self._subs.append(self.node.create_subscription(
                PoseStamped, f"/{b}/pose", lambda m, n=b: self._on_pose(n, m),
                qos_profile_sensor_data))
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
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

    def _on_pose(self, name, msg):
        t = round(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, 4)
        p = msg.pose.position
        with self._lock:
            self.poses[name][t] = (p.x, p.y, p.z)

    def publishers(self, topic: str) -> int:
        return self.node.count_publishers(topic)

    def close(self):
        try:
            self.executor.shutdown(timeout_sec=2.0)
        except Exception:
            pass
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.ctx)
        self._thread.join(timeout=2.0)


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


def _percentiles(values) -> dict:
    v = np.asarray([x for x in values if x is not None], float)
    if v.size == 0:
        return {"p50": None, "p95": None, "max": None, "n": 0}
    return {"p50": round(float(np.percentile(v, 50)), 5),
            "p95": round(float(np.percentile(v, 95)), 5),
            "max": round(float(v.max()), 5), "n": int(v.size)}


def _recorded_measures(poses, drones, humans, rod, rod_length):
    """Clearance and rod length error recomputed from the recorded poses."""
    out = {"min_clearance_m": None, "max_rod_error_m": None, "samples": 0}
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
    if rod and rod_length:
        err = np.abs(np.linalg.norm(P[rod[0]] - P[rod[1]], axis=1) - rod_length)
        out["max_rod_error_m"] = round(float(err.max()), 5)
    return out


def plot_paths(poses, drones, humans, rod, keepout, goals, path, title="",
               every_s: float = 0.5) -> Path:
    """Drone and human paths, the rod every ``every_s`` and keep-out circles (PNG)."""
    from ..plotting import pyplot, save_figure
    plt = pyplot()
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=(7.0, 6.5), dpi=120)
    colors = {"drone": ["tab:blue", "tab:cyan", "tab:purple", "tab:green"],
              "human": ["tab:red", "tab:orange", "tab:brown", "tab:pink"]}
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
        col = colors["human"][i % 4]
        if ts.size:
            ax.plot(X[:, 0], X[:, 1], "-", color=col, lw=1.5, label=f"{h} (human)")
            ax.plot(X[0, 0], X[0, 1], "o", color=col)
            for t in marks:
                p = at(ts, X, t)
                if p is not None and h in keepout:
                    ax.add_patch(Circle((p[0], p[1]), keepout[h], fill=False, ls="--", lw=0.8,
                                        color=cmap(t / max(t_end, 1e-9)), alpha=0.7))
    for i, d in enumerate(drones):
        ts, X = series(d)
        col = colors["drone"][i % 4]
        if ts.size:
            ax.plot(X[:, 0], X[:, 1], "-", color=col, lw=1.5, label=f"{d} (drone)")
            ax.plot(X[0, 0], X[0, 1], "o", color=col)
        if d in goals:
            ax.plot(goals[d][0], goals[d][1], "*", color=col, ms=13, mec="k", mew=0.5)
    if len(rod) == 2:
        (ta, A), (tb, B) = series(rod[0]), series(rod[1])
        for t in marks:
            a, b = at(ta, A, t), at(tb, B, t)
            if a is not None and b is not None:
                ax.plot([a[0], b[0]], [a[1], b[1]], "-", lw=2.5,
                        color=cmap(t / max(t_end, 1e-9)), alpha=0.9)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, max(t_end, 1e-9)))
    fig.colorbar(sm, ax=ax, label="time [s] (rod, keep-out circles)", shrink=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or "closed loop: drones carry a rod past walking humans")
    return save_figure(fig, path)


# ---------------------------------------------------------------------- run
@dataclass
class _World:
    """What the demo needs to know of the scenario (its roles, defined in scenario.py)."""

    path: str
    drones: List[str]
    humans: List[str]
    rod: tuple
    rod_length: Optional[float]
    keepout: Dict[str, float]
    goals: Dict[str, list]

    @classmethod
    def load(cls, path: str) -> "_World":
        spec = load_scenario(path)
        rod = spec.rods[0] if spec.rods else None
        keepout: Dict[str, float] = {}
        for c in spec.constraints:
            if c.type == "cylinder_clearance":
                for h in c.around:
                    keepout[h] = max(keepout.get(h, 0.0), float(c.radius))
        return cls(path, [a.name for a in spec.drones], [a.name for a in spec.people],
                   rod.drones if rod else (), rod.length if rod else None, keepout,
                   {a.name: a.goal for a in spec.agents})


def _node_commands(cmds, config: Path, scenario: str, sim_summary_path: Path,
                   timeout_s: float, real_time_factor: float, sim_params, planner_params):
    """The planner's and the simulator's command lines (``--ros-args`` included)."""
    planner_cmd = cmds["planner_node"] + [
        "--ros-args", "--params-file", str(config / "planner.yaml"),
        "-p", "use_sim_time:=true", "-p", f"scenario:={scenario}"]
    for k, v in (planner_params or {}).items():
        planner_cmd += ["-p", f"{k}:={_param_text(v)}"]
    sim_cmd = cmds["sim_node"] + [
        "--ros-args", "--params-file", str(config / "sim.yaml"),
        "-p", "gui:=false", "-p", f"real_time_factor:={float(real_time_factor)}",
        "-p", f"timeout_s:={float(timeout_s)}", "-p", f"summary_path:={sim_summary_path}",
        "-p", f"scenario:={scenario}", "-p", "start_when_connected:=true"]
    for k, v in (sim_params or {}).items():
        sim_cmd += ["-p", f"{k}:={_param_text(v)}"]
    return planner_cmd, sim_cmd


def _wait_until_ready(planner: subprocess.Popen, recorder: "_Recorder", timeout_s: float,
                      log_path: Path) -> None:
    """Until the planner advertises ``/planner/status`` (it has built its OCP)."""
    deadline = time.monotonic() + timeout_s
    while recorder.publishers("/planner/status") < 1:
        if planner.poll() is not None:
            raise DemoError(f"planner_node exited with {planner.returncode} before it was "
                            f"ready:\n{_tail(log_path)}")
        if time.monotonic() > deadline:
            raise DemoError(f"planner_node not ready after {timeout_s:.0f} s:\n"
                            f"{_tail(log_path)}")
        time.sleep(0.1)


def _fly(planner_cmd, sim_cmd, env, out: Path, recorder: "_Recorder", wall_limit_s: float,
         ready_timeout_s: float, sim_nice: int, log) -> dict:
    """Start the planner, then (once it is ready) the simulator; wait for the flight; stop.

    Returns the exit codes (``sim``, ``planner``) and ``planner_alive`` (still
    running when the simulator ended).
    """
    planner = sim = None
    t0 = time.monotonic()
    with open(out / "planner.log", "w") as planner_log, open(out / "sim.log", "w") as sim_log:
        try:
            log(f"[demo] starting planner: {' '.join(planner_cmd)}")
            planner = subprocess.Popen(planner_cmd, env=env, stdout=planner_log,
                                       stderr=subprocess.STDOUT)
            _wait_until_ready(planner, recorder, ready_timeout_s, out / "planner.log")
            log(f"[demo] planner ready after {time.monotonic() - t0:.1f} s; starting sim: "
                f"{' '.join(sim_cmd)}")
            sim = subprocess.Popen(sim_cmd, env=env, stdout=sim_log, stderr=subprocess.STDOUT,
                                   preexec_fn=(lambda: os.nice(sim_nice)) if sim_nice else None)
            try:
                sim_code = sim.wait(timeout=wall_limit_s)
            except subprocess.TimeoutExpired:
                log(f"[demo] sim_node still running after {wall_limit_s:.0f} s wall; stopping it")
                sim_code = _stop(sim)
            time.sleep(0.3)          # the last status/monitor messages
            planner_alive = planner.poll() is None
            planner_code = _stop(planner)
        finally:
            for proc in (sim, planner):
                if proc is not None and proc.poll() is None:
                    _stop(proc)
    return {"sim": sim_code, "planner": planner_code, "planner_alive": planner_alive}


def _summarise(world: _World, status: List[dict], poses, sim_summary: dict, codes: dict) -> dict:
    """The summary's measures (see the module docstring) from what was recorded."""
    last = status[-1] if status else {}
    cycles = last.get("cycles", 0)
    misses = last.get("deadline_misses", 0)
    modes: Dict[str, int] = {}
    for s in status:
        modes[s.get("mode", "?")] = modes.get(s.get("mode", "?"), 0) + 1
    keepout = world.keepout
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
        "crashed": sim_summary.get("crashed"),
        "solve_time_s": _percentiles(s.get("solve_time_s") for s in status),
        "cycle_time_s": _percentiles(s.get("cycle_time_s") for s in status),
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
        "planner_alive_at_end": codes["planner_alive"],
        "planner_exit_code": codes["planner"],
        "sim_exit_code": codes["sim"],
        "sim_result": sim_summary.get("result"),
        "watchdog_trips": sim_summary.get("watchdog_trips"),
        "sim_speed_x_real_time": sim_summary.get("speed_x_real_time"),
        "recorded": _recorded_measures(poses, world.drones, world.humans, world.rod,
                                       world.rod_length),
    }


def _write_outputs(summary: dict, world: _World, recorder: "_Recorder", out: Path,
                   plot: bool) -> None:
    """``paths.png`` (if asked), ``status.jsonl``, ``monitor.jsonl``, ``summary.json``."""
    if plot:
        at = summary["arrival_time_s"]
        title = (f"{'arrived' if summary['arrived'] else 'NOT arrived'}"
                 f"{'' if at is None else f' at {at:.1f} s'}"
                 f", min clearance {_fmt(summary['min_clearance_m'])} m "
                 f"(keep-out {_fmt(summary['keepout_radius_m'])} m)")
        summary["paths_png"] = str(plot_paths(recorder.poses, world.drones, world.humans,
                                              world.rod, world.keepout, world.goals,
                                              out / "paths.png", title))
    for name, records in (("status", recorder.status), ("monitor", recorder.monitor)):
        with open(out / f"{name}.jsonl", "w") as f:
            for d in records:
                f.write(json.dumps(d) + "\n")
        summary["logs"][name] = str(out / f"{name}.jsonl")
    path = out / "summary.json"
    path.write_text(json.dumps(summary, indent=2) + "\n")
    summary["summary_json"] = str(path)


def run_demo(install_prefix=None, out_dir="out/demo", timeout_s: float = 60.0,
             real_time_factor: float = 1.0, domain_id: Optional[int] = None,
             source: Optional[bool] = None, sim_params: Optional[dict] = None,
             planner_params: Optional[dict] = None, scenario: Optional[str] = None,
             sim_nice: int = 5, plot: bool = True,
             ready_timeout_s: float = 90.0, log=print) -> dict:
    """Run the closed loop once and summarise it.

    Parameters
    ----------
    install_prefix : path, optional
        The ``install/potgame`` prefix; default: :func:`find_install_prefix`.
    out_dir : path
        Where ``summary.json``, ``paths.png`` and the node logs go.
    timeout_s : float
        Sim-time limit of the run (the simulator's ``timeout_s``).
    real_time_factor : float
        Simulator pacing (sim s per wall s); the planner needs 1.0.
    domain_id : int, optional
        ROS domain of the run; default :func:`default_domain_id`.
    source : bool, optional
        Force (True) or forbid (False) the source-checkout fallback; default:
        use the install when one is found.
    sim_params, planner_params : dict, optional
        Extra ``-p name:=value`` overrides per node.
    scenario : str, optional
        Scenario file for both nodes (default: their default scenario).
    sim_nice : int
        Niceness increment of the simulator process (0 = none).  The
        simulator stands in for the physical world, which on hardware does
        not compete with the planner for CPU; on a shared 2-core machine the
        planner gets the CPU first.  The simulator still keeps real time
        (its summary reports ``speed_x_real_time``, copied to
        ``sim_speed_x_real_time``).
    plot : bool
        Write ``paths.png``.
    ready_timeout_s : float
        Wall time allowed for the planner to start (import, build the OCP).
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

    sim_summary_path = out / "sim_summary.json"
    if sim_summary_path.exists():
        sim_summary_path.unlink()
    planner_cmd, sim_cmd = _node_commands(cmds, config, world.path, sim_summary_path,
                                          timeout_s, real_time_factor, sim_params,
                                          planner_params)

    log(f"[demo] {kind} nodes, ROS_DOMAIN_ID={domain}, discovery LOCALHOST; logs in {out}/")
    t_wall0 = time.monotonic()
    recorder = _Recorder(domain, world.drones + world.humans)
    try:
        codes = _fly(planner_cmd, sim_cmd, env, out, recorder,
                     timeout_s / max(real_time_factor, 1e-3) + 60.0, ready_timeout_s,
                     sim_nice, log)
    finally:
        recorder.close()
    try:
        sim_summary = json.loads(sim_summary_path.read_text())
    except (OSError, ValueError):
        sim_summary = {}
    summary = _summarise(world, recorder.status, recorder.poses, sim_summary, codes)
    summary.update({
        "wall_time_s": round(time.monotonic() - t_wall0, 2),
        "nodes": kind,
        "ros_domain_id": domain,
        "real_time_factor": real_time_factor,
        "logs": {"planner": str(out / "planner.log"), "sim": str(out / "sim.log")},
    })
    _write_outputs(summary, world, recorder, out, plot)
    return summary


def _param_text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_param_text(x) for x in v) + "]"
    return str(v)


def _fmt(v, digits=3) -> str:
    return "n/a" if v is None else f"{v:.{digits}f}"


def format_summary(s: dict) -> str:
    """Human-readable lines of a summary."""
    st = s["solve_time_s"]
    lines = [
        f"arrived:           {s['arrived']} (arrival time {_fmt(s['arrival_time_s'], 2)} s sim)",
        f"min clearance:     {_fmt(s['min_clearance_m'])} m (keep-out radius "
        f"{_fmt(s['keepout_radius_m'])} m)",
        f"max rod error:     {_fmt(s['max_rod_error_m'], 4)} m (rod broke: {s['rod_broke']})",
        f"solve time:        p50 {_fmt(st['p50'], 4)} s, p95 {_fmt(st['p95'], 4)} s, "
        f"max {_fmt(st['max'], 4)} s",
        f"planning cycles:   {s['cycles']}, deadline misses {s['deadline_misses']}, "
        f"fallbacks {s['fallbacks']}, modes {s['modes']}",
        f"exit codes:        sim {s['sim_exit_code']}, planner {s['planner_exit_code']}",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    """Command line: run the demo, print the summary; exit 0 iff the drones arrived safely."""
    p = argparse.ArgumentParser(prog="python -m potgame_planner.ros.demo", description=(
        "Closed-loop demo: sim_node and planner_node as two ROS 2 processes; writes "
        "summary.json and paths.png."))
    p.add_argument("--install", metavar="PREFIX", help="install prefix (default: found "
                   "from AMENT_PREFIX_PATH or ./install/potgame)")
    p.add_argument("--source", action="store_true",
                   help="run the nodes from the source tree (development fallback)")
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--timeout", type=float, default=60.0, help="sim-time limit (s)")
    p.add_argument("--rtf", type=float, default=1.0, help="sim real-time factor (default 1)")
    p.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default 60 + pid %% 40)")
    args = p.parse_args(argv)
    if not args.timeout > 0 or not args.rtf > 0:
        print("demo: error: --timeout and --rtf must be positive", file=sys.stderr)
        return 2
    if args.domain_id is not None and not 0 <= args.domain_id <= 101:
        print("demo: error: --domain-id must be in 0..101", file=sys.stderr)
        return 2
    try:
        s = run_demo(args.install, args.out, timeout_s=args.timeout,
                     real_time_factor=args.rtf, domain_id=args.domain_id,
                     source=True if args.source else None)
    except DemoError as e:
        print(f"demo: error: {e}", file=sys.stderr)
        return 1
    print(format_summary(s))
    print(f"[demo] wrote {s['summary_json']}")
    if s.get("paths_png"):
        print(f"[demo] wrote {s['paths_png']}")
    safe = (s["arrived"] and not s["rod_broke"] and not s["crashed"]
            and s["min_clearance_m"] is not None and s["keepout_radius_m"] is not None
            and s["min_clearance_m"] >= s["keepout_radius_m"])
    return 0 if safe else 1


if __name__ == "__main__":
    sys.exit(main())
