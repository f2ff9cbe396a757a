"""The lockstep episode runner: simulator and planner in one process, the node's timing.

:func:`run_lockstep` advances a :class:`potgame_sim.Simulation` control step
by control step and runs a ROS-free
:class:`potgame_planner.receding.RecedingPlanner` with the timing of
``planner_node`` + ``sim_node`` (no DDS):

- **poses**: the simulator "publishes" drone (measured, noisy) and person
  poses at ``pose_rate_hz`` of sim time (100 Hz, ``sim_node``'s default),
  after the control step that reaches each publishing time; a planning cycle
  sees the latest of them;
- **planning cycles** (``planner_node._plan_loop``): the first is due one
  ``period_s`` after t = 0; each next one is due ``period_s`` after the
  previous one was due, but starts no earlier than the previous cycle's end
  (a cycle that overran is followed at once) and, if it began a period or
  more late, the schedule restarts from its start;
- **latency**: ``measured`` = the wall time of the whole planning cycle in
  this process (``RecedingPlanner.update``: the solve, both attempts, and the
  work after it -- the escape check, the evasion -- which delays the new
  plan in the node as much), or ``fixed:SECONDS`` = that constant for a
  cycle that solves (bit-identical reruns; a cycle that does not solve ends
  at once).  The simulation is paused while the planner computes, then
  advanced through the latency with the setpoints the node would have
  streamed meanwhile: during the solve they are sampled from the planner's
  state (after the warm start was read, before the new plan is adopted;
  :class:`LatencySolver`), exactly when the node's streaming timer would
  call ``planner.setpoint``; after it, from the plan flown before the cycle
  (``RecedingPlanner.frozen_stream``);
- **setpoints** stream at ``setpoint_rate_hz`` (20 Hz) at multiples of
  ``1 / setpoint_rate_hz`` of sim time; each is applied from the first
  control step at or after its time (DDS delay ~0); nothing is sent while the
  planner is ``idle``.

A slow solve therefore costs here what it costs in the node: the previous
plan (its tail, or a hover when it runs out) flies for the whole latency, a
solve longer than a period delays the next cycle, and a late result is
adopted with its elapsed part skipped (plans are time-indexed).

Fixed latency makes an episode a pure function of its inputs only if the
solver has no wall-clock cap: the runner then sets ``max_solve_time_s = 0``
(iteration caps only; see :func:`effective_config`), and the planner's own
"result later than the horizon" check uses the modelled latency, not wall
time (``RecedingPlanner.solve_latency``): before, a cycle slower than the
0.5 s horizon in wall time (the first solve in a process, a loaded machine)
was discarded as too late and the drones evaded, so the outcome depended on
the machine (seen: one cycle in the 200 old-defaults episodes of seed 2029,
and a ROS replay test whose lockstep reference evaded under load).
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

from . import adapter

_EPS = 1e-9


@dataclass(frozen=True)
class Latency:
    """How long a solve takes in sim time.

    Attributes
    ----------
    mode : str
        ``measured`` or ``fixed``.
    seconds : float
        The fixed latency (s), ``fixed`` only.
    """

    mode: str = "measured"
    seconds: float = 0.0

    @classmethod
    def parse(cls, text: str) -> "Latency":
        """``"measured"`` or ``"fixed:SECONDS"`` (SECONDS >= 0).

        Raises
        ------
        ValueError
            Anything else (the message says what is accepted).
        """
        if text == "measured":
            return cls()
        if isinstance(text, str) and text.startswith("fixed:"):
            try:
                s = float(text[6:])
            except ValueError:
                s = math.nan
            if math.isfinite(s) and s >= 0:
                return cls("fixed", s)
        raise ValueError(f"expected 'measured' or 'fixed:SECONDS' (SECONDS >= 0), got {text!r}")

    def __str__(self) -> str:
        return "measured" if self.mode == "measured" else f"fixed:{self.seconds:g}"


def effective_config(config, latency: Latency):
    """The planner configuration an episode runs with (no wall-time cap if fixed)."""
    if latency.mode == "fixed":
        return dataclasses.replace(config, max_solve_time_s=0.0)
    return config


class LatencySolver:
    """Wraps the planner's solver: measures the solve and streams meanwhile.

    ``on_solved(latency_s)`` is called inside ``solve``, after the real
    solve and before the planner adopts its result; the runner uses it to
    sample the setpoints of the latency window from the old plan.
    """

    def __init__(self, inner, latency: Latency):
        self.inner, self.latency = inner, latency
        self.build_time_s = getattr(inner, "build_time_s", 0.0)
        self.on_solved: Optional[Callable[[float], None]] = None
        self.wall_times: List[float] = []
        self.solved_this_cycle: Optional[float] = None

    def solve(self, req):
        t0 = time.perf_counter()
        out = self.inner.solve(req)
        wall = time.perf_counter() - t0
        self.wall_times.append(wall)
        lat = wall if self.latency.mode == "measured" else self.latency.seconds
        self.solved_this_cycle = lat
        if self.on_solved is not None:
            self.on_solved(lat)
        return out

    def certify(self, token: int) -> None:
        """Pass the planner's in-flight certification on to the real solver."""
        self.inner.certify(token)

    def certificates(self):
        """The real solver's certificate outcomes (see ``LocalSolver.certificates``)."""
        return self.inner.certificates()

    def close(self) -> None:
        """The inner solver is shared across episodes: nothing to release."""


@dataclass
class StepRecord:
    """What the runner reports after every control step (for the outcome recorder)."""

    t: float
    drones: Dict[str, object]
    people: Dict[str, object]
    contacts: list


@dataclass
class LockstepResult:
    """Timing facts of one episode.

    Attributes
    ----------
    end_reason : str
        ``arrived``, ``crashed`` or ``time_limit``.
    sim_time_s : float
    cycles : list of dict
        Per planning cycle: ``t`` (start, s), ``latency_s``, ``mode``,
        ``status``.
    wall_solve_times_s : list of float
        Wall time of every solve (s).
    planner_status : dict
        :meth:`RecedingPlanner.status` at the end.
    monitor : dict
        The simulator's :class:`~potgame_sim.MonitorSummary` at the end.
    """

    end_reason: str
    sim_time_s: float
    cycles: List[dict] = field(default_factory=list)
    wall_solve_times_s: List[float] = field(default_factory=list)
    planner_status: dict = field(default_factory=dict)
    monitor: dict = field(default_factory=dict)


def run_lockstep(spec, people, config, latency: Latency, time_limit_s: float,
                 disturbance=None, on_step: Optional[Callable[[StepRecord], None]] = None,
                 sim_setup: Optional[Callable] = None) -> LockstepResult:
    """Fly one episode.

    Parameters
    ----------
    spec : ScenarioSpec
        The episode's scenario (:func:`potgame_campaign.adapter.episode_scenario`).
    people : sequence of (name, TimedPath)
    config : PlannerConfig
        Already passed through :func:`effective_config`.
    latency : Latency
    time_limit_s : float
        Sim-time limit (s).
    disturbance : mapping, optional
        DisturbanceConfig fields for the simulator.
    on_step : callable, optional
        Called with a :class:`StepRecord` after every control step.
    sim_setup : callable, optional
        Called with the Simulation once it is built (e.g. to read geometry).
    """
    solver_box: Dict[str, LatencySolver] = {}

    def wrap(inner):
        solver_box["s"] = LatencySolver(inner, latency)
        return solver_box["s"]

    planner = adapter.make_planner(spec, config, wrap)
    solver = solver_box["s"]
    if latency.mode == "fixed":
        # a solve is as late as the latency says, not as this machine's wall clock
        planner.solve_latency = lambda: solver.solved_this_cycle or 0.0
    sim = adapter.make_simulation(spec, people, disturbance)
    if sim_setup is not None:
        sim_setup(sim)
    period = config.period_s
    stream_dt = 1.0 / config.setpoint_rate_hz
    pose_dt = 0.01                         # sim_node's pose_rate_hz default (100 Hz)
    names_d, names_h = list(planner.drones), list(planner.humans)
    # streaming ticks at k / setpoint_rate_hz (an integer count: no drift)
    state = {"tick": 1, "next_pose": pose_dt, "end": None}
    poses_d = {n: adapter.drone_pose(sim, n) for n in names_d}     # published at t = 0
    poses_h = {n: adapter.human_pose(sim, n) for n in names_h}
    pending: List[tuple] = []              # (tick, setpoints) streamed during a solve

    def on_solved(lat: float) -> None:
        # the node's streaming timer fires during the solve, on the old plan
        t_end = sim.time + lat
        k = state["tick"]
        while k * stream_dt < t_end - _EPS:
            pending.append((k, planner.setpoint(k * stream_dt)))
            k += 1
    solver.on_solved = on_solved

    def send(setpoints, t):
        for n, sp in setpoints.items():
            sim.set_setpoint(n, adapter.to_sim_setpoint(sp, t))

    def advance_to(t_target: float) -> bool:
        """Step until sim time >= t_target; False when the episode ended."""
        while sim.time < t_target - _EPS:
            now = sim.time
            k = state["tick"]
            if now >= k * stream_dt - _EPS:
                tk = k * stream_dt
                if pending and pending[0][0] == k:
                    send(pending.pop(0)[1], tk)
                else:
                    send(planner.setpoint(tk), tk)
                state["tick"] = k + 1
            sim.step()
            t = sim.time
            if t >= state["next_pose"] - _EPS:
                for n in names_d:
                    poses_d[n] = adapter.drone_pose(sim, n)
                for n in names_h:
                    poses_h[n] = adapter.human_pose(sim, n)
                state["next_pose"] += pose_dt * max(
                    1, math.floor((t - state["next_pose"]) / pose_dt) + 1)
            if on_step is not None:
                d, h = adapter.true_positions(sim)
                on_step(StepRecord(t, d, h, adapter.contacts(sim)))
            mon = sim.monitor
            if mon.crashed:
                state["end"] = "crashed"
            elif mon.arrived:
                state["end"] = "arrived"
            elif t >= time_limit_s - _EPS:
                state["end"] = "time_limit"
            if state["end"]:
                return False
        return True

    cycles: List[dict] = []
    try:
        due = period
        # a cycle starts when due, but never before the previous one ended (advance_to(finish))
        while advance_to(due):
            start = sim.time
            solver.solved_this_cycle = None
            pending.clear()
            frozen = planner.frozen_stream()
            t_wall = time.perf_counter()
            res = planner.update(start, dict(poses_d), dict(poses_h))
            lat = solver.solved_this_cycle or 0.0
            if latency.mode == "measured":
                # the whole cycle's wall time: the work around the solve (escape
                # check, evasion) delays the new plan in the node too, while
                # the old one streams on
                lat = max(lat, time.perf_counter() - t_wall)
                k = pending[-1][0] + 1 if pending else state["tick"]
                while k * stream_dt < start + lat - _EPS:
                    pending.append((k, frozen(k * stream_dt)))
                    k += 1
            cycles.append({"t": round(start, 6), "latency_s": lat, "mode": res.mode,
                           "status": res.status})
            finish = start + lat
            if not advance_to(finish):
                break
            due += period
            if due <= start + _EPS or due - start > 2 * period:
                due = start + period
        status = planner.status()
        monitor = sim.monitor.summary().to_dict()
    finally:
        planner.close()
        sim.close()
    return LockstepResult(state["end"], monitor["sim_time_s"],
                          cycles, list(solver.wall_times), status, monitor)
