"""The receding-horizon planner's cycle and fallbacks (:class:`RecedingPlanner`).

See :mod:`potgame_planner.receding` for the human model, the fallbacks and
the deadlines.
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import threading
import time
from typing import Callable, Dict, Iterable, List, Mapping, Optional

import numpy as np

from ..estimation import HumanEstimator, PoseSample, pose_problem, quaternion_to_euler, wrap_angle
from ..initial_guess import hold_guess
from ..scenario import ScenarioSpec
from ..setpoints import Plan, Setpoint, sample
from .components import failed_agents
from .config import PlannerConfig, PlannerConfigError
from .problem import build_problem
from .result import PlanResult
from .escape import WALL_OVERSHOOT_M, EscapeMixin
from .solver import CertificateOutcome, LocalSolver, SolveRequest

__all__ = ["RecedingPlanner", "WALL_OVERSHOOT_M"]

# Solve tokens, unique in this process: one LocalSolver may serve several
# planners one after another (the campaign), and certificates name the token.
_TOKENS = itertools.count(1)


def _fmt(x: float) -> float:
    """A duration or ratio for the status, to 6 significant digits (never a time stamp)."""
    return float(f"{x:.6g}")


class RecedingPlanner(EscapeMixin):
    """Receding-horizon potential-game planner with fallbacks (no ROS).

    Parameters
    ----------
    spec : ScenarioSpec
        The scenario (game, horizon ``T`` and step ``dt``, solver settings).
    config : PlannerConfig, optional
    solver : object, optional
        Anything with ``solve(SolveRequest) -> SolveOutcome``,
        ``build_time_s`` and ``close()``, and for in-flight certificates
        ``certify(token)`` and ``certificates()`` (without them, every
        adopted plan is reported not certified, saying why); default a
        :class:`LocalSolver` (in this process).
    solver_factory : callable, optional
        Called without arguments, after the configuration has been checked,
        to make the solver (``planner_node`` starts a worker process so).

    Raises
    ------
    PlannerConfigError
        If the configuration does not fit the scenario (unknown names, goals
        of the wrong length, ...); the message names the field.
    """

    def __init__(self, spec: ScenarioSpec, config: PlannerConfig | None = None, solver=None,
                 solver_factory=None):
        self.config = cfg = (config or PlannerConfig()).validate()
        problem = build_problem(spec, cfg)
        agents = {a.name: a for a in spec.agents}
        self.drones, self.humans = problem.drones, problem.humans
        self.spec, self.game, self.settings = problem.spec, problem.game, problem.settings
        self.arena = problem.arena
        # the evasion stops the drones' centres at its box's walls, at once: the box
        # shrunk by the body radius and the tracking's overshoot of such a stop
        # (a few cm) keeps the bodies inside (the monitor's test)
        inset = np.array([1.0, 1.0, 0.0]) * (cfg.drone_radius_m + WALL_OVERSHOOT_M)
        self.evasion_arena = None if self.arena is None else (self.arena[0] + inset,
                                                              self.arena[1] - inset)
        self.dt, self.horizon = self.game.dt, self.game.horizon
        # the warm start's new tail is rolled out through each agent's model
        self._step_functions = {a.name: a.dynamics.discrete(self.dt) for a in self.game.agents}
        rods = self.spec.rods        # the planned drones' rods (problem.spec)
        self.rod = tuple(cfg.rod) or (rods[0].drones if rods else ())
        for i, n in enumerate(self.rod):
            if n not in self.drones:
                raise PlannerConfigError(f"rod[{i}]", f"{n!r} is not one of the drones "
                                         f"{', '.join(self.drones)}")
        self.rod_length = next((r.length for r in rods if set(r.drones) == set(self.rod)),
                               None)
        # every rod of the planned drones (markers, reports); ``rod`` is one of them
        self.rods = tuple((r.drones, r.length) for r in rods)
        if self.rod and not any(set(d) == set(self.rod) for d, _ in self.rods):
            self.rods += ((self.rod, None),)
        # The physical keep-out radius per human (without margin), for checks.
        self.keepout = {}
        for c in spec.constraints:
            if c.type == "cylinder_clearance":
                for h in c.around or []:
                    if h in self.humans:
                        self.keepout[h] = max(self.keepout.get(h, 0.0), float(c.radius))
        self.human_height = {h: float(agents[h].height or agents[h].x0[2]) for h in self.humans}
        # the evasion keeps the drones' centres this far apart (m): the closest any
        # min_distance row between two planned drones allows
        self.drone_gap_m = min((float(c.distance) for c in spec.constraints
                                if c.type == "min_distance"
                                and sum(n in self.drones for n in c.agents) >= 2), default=0.0)

        self.goals: Dict[str, np.ndarray] = {n: np.asarray(agents[n].goal, float)
                                             for n in self.drones + self.humans}
        if cfg.goals:
            if len(cfg.goals) != 4 * len(self.drones):
                raise PlannerConfigError("goals", f"expected 4 numbers per drone "
                                         f"({4 * len(self.drones)} for "
                                         f"{', '.join(self.drones)}), got {len(cfg.goals)}")
            for i, n in enumerate(self.drones):
                x, y, z, yaw = cfg.goals[4 * i:4 * i + 4]
                self.goals[n] = np.array([x, y, z, 0.0, 0.0, yaw])
        self.human_bounds_scenario = {h: self.game.agent(h).input_bounds() for h in self.humans}
        if solver is None:
            solver = solver_factory() if solver_factory is not None \
                else LocalSolver(problem, cfg)
        self.solver = solver

        self.estimators = {h: HumanEstimator(cfg.human_filter_tau_s, cfg.human_min_speed_mps)
                           for h in self.humans}
        self._lock = threading.Lock()
        self._active: Optional[Plan] = None
        self._hover: Optional[Dict[str, Setpoint]] = None
        self._mode = "idle"
        self._reason = "waiting for drone poses"
        self._last_measured: Dict[str, PoseSample] = {}
        self._last_setpoints: Dict[str, Setpoint] = {}
        self.last_result: Optional[PlanResult] = None
        self.backend_path: Optional[str] = None     # the last solve's (SolveOutcome)
        self.counters = {"cycles": 0, "solves": 0, "solved": 0, "failed_solves": 0,
                         "fallbacks": 0, "deadline_misses": 0, "stale_cycles": 0,
                         "invalid_cycles": 0, "infeasible_starts": 0, "too_late": 0,
                         "second_attempts": 0, "evasive_guesses": 0, "plans_adopted": 0,
                         "no_escape_refused": 0, "no_escape_kept": 0,
                         "plans_certified": 0, "plans_not_certified": 0,
                         "certification_skipped": 0, "partial_plans": 0,
                         "component_fallbacks": 0}
        self.failures_by_status: Dict[str, int] = {}
        # why the primary backend failed in the cycles the fallback backend re-solved
        self.first_attempt_failures: Dict[str, int] = {}
        self.solve_times: List[float] = []
        # What a solved plan's lateness is judged by (s): None = the cycle's wall
        # time (the node); a runner that models the solve's latency (the
        # campaign's fixed latency) sets a callable returning this cycle's, so
        # its outcome does not depend on how fast this machine happens to be.
        self.solve_latency: Optional[Callable[[], float]] = None
        # token -> (plan stamp, time.monotonic() at adoption), certificate not back yet
        self._certifying: Dict[int, tuple] = {}
        self.certificate: Optional[dict] = None   # the newest plan's certificate that came back
        self.certification_latencies: List[float] = []
        # decompose: the last solve's components, and solve times per component size
        self.last_components: Optional[list] = None
        self.last_pruned_rows = 0
        self.component_ocps_built = 0
        self.component_times: Dict[int, List[float]] = {}
        self._partial = ""       # this cycle's plan has fallen-back components (why)

    def close(self) -> None:
        """Release the solver (stops a worker process)."""
        self.solver.close()

    # ------------------------------------------------------------ goals
    def set_goal(self, name: str, xyz, yaw: float = 0.0) -> None:
        """Set drone ``name``'s goal position (m, world) and yaw (rad) from now on.

        Raises
        ------
        ValueError
            Unknown drone or non-finite values (the goal is not changed).
        """
        if name not in self.drones:
            raise ValueError(f"set_goal: {name!r} is not a planned drone "
                             f"({', '.join(self.drones)})")
        p = np.asarray(xyz, float).reshape(-1)
        if p.size != 3 or not np.all(np.isfinite(p)) or not math.isfinite(yaw):
            raise ValueError(f"set_goal({name}): need 3 finite coordinates and a finite yaw")
        with self._lock:
            self.goals[name] = np.array([p[0], p[1], p[2], 0.0, 0.0, float(yaw)])

    # ------------------------------------------------------------ inputs
    def _check_inputs(self, now, drone_poses, human_poses, rejected):
        stale, invalid = [], {}
        for name in self.drones + self.humans:
            poses = drone_poses if name in self.drones else human_poses
            s = poses.get(name) if poses else None
            if name in rejected:
                invalid[name] = str(rejected[name]) if isinstance(rejected, Mapping) \
                    else "latest message rejected"
                continue
            if s is None:
                stale.append(name)
                continue
            problem = pose_problem(s.position, s.orientation, s.stamp)
            if problem is not None:
                invalid[name] = problem
                continue
            if s.stamp > now + self.config.pose_timeout_s:
                invalid[name] = f"stamp {s.stamp - now:.3f} s in the future"
                continue
            if now - s.stamp > self.config.pose_timeout_s:
                stale.append(name)
        return stale, invalid

    def _drone_state(self, name: str, s: PoseSample) -> np.ndarray:
        roll, pitch, yaw = quaternion_to_euler(s.orientation)
        gyaw = float(self.goals[name][5])
        yaw = gyaw + wrap_angle(yaw - gyaw)
        return np.array([*s.position, roll, pitch, yaw])

    def _human_input_bounds(self):
        cfg = self.config
        out = {}
        for h in self.humans:
            lo, hi = (np.array(b, float) for b in self.human_bounds_scenario[h])
            est = self.estimators[h]
            v = min(max(est.speed, lo[0]), hi[0])
            lo_v = v
            hi_v = min(hi[0], v + cfg.human_speed_tol_mps)
            lo_w = max(lo[1], -cfg.human_turn_rate_max)
            hi_w = min(hi[1], cfg.human_turn_rate_max)
            if cfg.human_model == "exogenous":     # a constant-velocity obstacle
                hi_v, lo_w, hi_w = v, 0.0, 0.0
            if lo_w > hi_w:
                lo_w = hi_w = min(max(0.0, lo[1]), hi[1])
            out[h] = (np.array([lo_v, lo_w]), np.array([hi_v, hi_w]))
        return out

    def _infeasible_start(self, x0) -> str:
        for d in self.drones:
            for h in self.humans:
                r = self.keepout.get(h)
                if r is None:
                    continue
                dist = float(np.hypot(*(x0[d][:2] - x0[h][:2])))
                if dist < r:
                    return (f"infeasible start: {d} is {dist:.3f} m from {h}, inside its "
                            f"{r:.3f} m keep-out cylinder")
        return ""

    # ------------------------------------------------------------ cycle
    def update(self, now: float, drone_poses: Mapping[str, PoseSample],
               human_poses: Mapping[str, PoseSample],
               rejected: Mapping[str, str] | Iterable[str] = ()) -> PlanResult:
        """Run one planning cycle at time ``now`` (s).

        Parameters
        ----------
        now : float
            Current time (s, the clock of the pose stamps).
        drone_poses, human_poses : mapping name -> PoseSample
            The latest pose of each body (missing = never received).
        rejected : mapping name -> reason, or iterable of names
            Bodies whose most recent message was rejected by the caller
            (e.g. NaN); they count as invalid inputs this cycle.

        Returns
        -------
        PlanResult
        """
        t_start = time.perf_counter()
        cfg = self.config
        self.collect_certificates()
        rejected = dict(rejected) if isinstance(rejected, Mapping) else \
            {n: "latest message rejected" for n in rejected}
        stale, invalid = self._check_inputs(now, drone_poses, human_poses, rejected)
        for name in self.drones:
            s = (drone_poses or {}).get(name)
            if s is not None and name not in invalid and name not in stale:
                self._last_measured[name] = s
        for h in self.humans:
            s = (human_poses or {}).get(h)
            if s is not None and h not in invalid and h not in stale:
                self.estimators[h].update(s)
        self.counters["cycles"] += 1
        status, sol, reason, token, x0 = "skipped", None, "", 0, None
        self._partial = ""
        if stale or invalid:
            parts = []
            if stale:
                parts.append("stale or missing pose: " + ", ".join(stale))
                self.counters["stale_cycles"] += 1
            if invalid:
                parts.append("invalid pose: " + ", ".join(f"{n} ({r})" for n, r in invalid.items()))
                self.counters["invalid_cycles"] += 1
            reason = "; ".join(parts)
        else:
            x0 = {d: self._drone_state(d, drone_poses[d]) for d in self.drones}
            x0.update({h: self.estimators[h].state(self.human_height[h]) for h in self.humans})
            with self._lock:
                goals = {n: g.copy() for n, g in self.goals.items()}
            for h in self.humans:   # unwrap the heading goal toward the heading
                goals[h][3] = x0[h][3] + wrap_angle(goals[h][3] - x0[h][3])
            reason = self._infeasible_start(x0)
            if reason:
                self.counters["infeasible_starts"] += 1
                status = "infeasible_start"
            else:
                sol, status, reason, token = self._solve(now, x0, goals, t_start)
        with self._lock:
            plan = None if sol is None or status != "solved" else \
                Plan(now, self.dt, sol.states, sol.inputs)
            refused = plan is not None and self._refuse_without_escape(now, plan, x0)
            if refused:
                pass                    # evading (see _refuse_without_escape)
            elif plan is not None:
                self._active = plan
                self._hover = None
                self._mode, self._reason = "plan", ""
                self.counters["plans_adopted"] += 1
                if cfg.certify and self._partial:
                    # not an equilibrium of the whole game: nothing to certify
                    self._record(now, time.monotonic(), CertificateOutcome(
                        token, None, None, f"partial plan: {self._partial}"))
                elif cfg.certify:
                    self._request_certificate(token, now)
            else:
                self.counters["fallbacks"] += 1
                self._fallback(now, reason, x0)
            # the whole cycle: the escape check and the evasion delay the plan too
            cycle_time = time.perf_counter() - t_start
            miss = cycle_time > cfg.period_s
            if miss:
                self.counters["deadline_misses"] += 1
            result = PlanResult(
                stamp=now, mode=self._mode, reason=self._reason, status=status,
                solved=sol is not None and status == "solved",
                solve_time_s=None if sol is None else sol.solve_time_s,
                cycle_time_s=cycle_time, iterations=None if sol is None else sol.iterations,
                deadline_miss=miss, stale=stale, invalid=invalid, plan=self._active)
            self.last_result = result
        self.collect_certificates()     # those that came back during the solve
        result.certificate = None if self.certificate is None else dict(self.certificate)
        return result

    # ------------------------------------------------------------ certificates
    def _request_certificate(self, token: int, stamp: float) -> None:
        """Ask the solver to certify the plan just adopted (returns at once)."""
        adopted_at = time.monotonic()
        certify = getattr(self.solver, "certify", None)
        if certify is None:
            self._record(stamp, adopted_at, CertificateOutcome(
                token, None, None, f"the solver ({type(self.solver).__name__}) cannot certify"))
            return
        self._certifying[token] = (stamp, adopted_at)
        certify(token)

    def collect_certificates(self) -> None:
        """Take the certificates that came back (non-blocking).

        :meth:`update` calls it at its start and end; call it from the same
        thread (the worker's pipe is not shared).
        """
        get = getattr(self.solver, "certificates", None)
        for out in get() if get is not None else ():
            entry = self._certifying.pop(out.token, None)
            if entry is not None:        # else another planner's (a shared solver)
                self._record(*entry, out)

    def _record(self, stamp: float, adopted_at: float, out: CertificateOutcome) -> None:
        if out.skipped:
            self.counters["certification_skipped"] += 1
        elif out.certified:
            self.counters["plans_certified"] += 1
        else:
            self.counters["plans_not_certified"] += 1
        latency = None if out.skipped else max(0.0, out.finished_at - adopted_at)
        if latency is not None and out.certified is not None:
            self.certification_latencies.append(latency)
            del self.certification_latencies[:-5000]
        if self.certificate is None or stamp >= self.certificate["plan_stamp"]:
            self.certificate = {
                "plan_stamp": float(stamp), "certified": out.certified,
                "nash_gap": None if out.nash_gap is None else _fmt(out.nash_gap),
                "latency_s": None if latency is None else _fmt(latency),
                "reason": out.reason}

    def _solve(self, now, x0, goals, t_start):
        cfg = self.config
        with self._lock:
            active = self._active
        if cfg.warm_start and active is not None:
            steps = int(round((now - active.t0) / self.dt))
            initial = active.shifted(steps, x0, self._step_functions)
        else:
            initial = hold_guess(self.game, x0)
        bounds = self._human_input_bounds() if cfg.human_model != "game" else None
        self.counters["solves"] += 1
        token = next(_TOKENS)
        out = self.solver.solve(SolveRequest(x0, goals, initial, bounds, token))
        self.backend_path = out.backend_path or self.backend_path
        if out.status != "solved" and cfg.evasive_guess and self.humans:
            # a topologically different start: the evasion's side of the people
            with self._lock:
                guess, _ = self._evasion(now, x0)
            self.counters["evasive_guesses"] += 1
            retry_token = next(_TOKENS)
            retry = self.solver.solve(SolveRequest(x0, goals, (guess.states, guess.inputs),
                                                   bounds, retry_token))
            if retry.status == "solved":
                out, token = retry, retry_token
        if out.attempts > 1:
            self.counters["second_attempts"] += 1
            key = out.first_status or "unknown"
            self.first_attempt_failures[key] = self.first_attempt_failures.get(key, 0) + 1
        if out.states is not None:
            self.solve_times.append(out.solve_time_s)
            del self.solve_times[:-5000]
        if out.components is not None:
            self._note_components(out)
            if out.status != "solved" and out.states is not None:
                out = self._fill_failed_components(now, x0, out)
        status, reason = out.status, ""
        elapsed = (time.perf_counter() - t_start if self.solve_latency is None
                   else self.solve_latency())
        if status == "solved" and elapsed >= self.horizon * self.dt:
            status = "too_late"
            self.counters["too_late"] += 1
        if status != "solved":
            self.counters["failed_solves"] += 1
            self.failures_by_status[status] = self.failures_by_status.get(status, 0) + 1
            reason = (f"solver: {status} ({out.solver_status}, {out.iterations} iterations, "
                      f"max violation {out.max_violation:.2e})")
        else:
            self.counters["solved"] += 1
        return out, status, reason, token

    # ------------------------------------------------------------ components
    def _note_components(self, out) -> None:
        """Keep the decomposed solve's components and their solve times per size."""
        self.last_components = list(out.components)
        self.last_pruned_rows = out.pruned_rows
        self.component_ocps_built = out.ocps_built
        for r in out.components:
            if r.status == "skipped":           # not solved: no solve time to count
                continue
            times = self.component_times.setdefault(len(r.agents), [])
            times.append(r.solve_time_s)
            del times[:-5000]

    def _fill_failed_components(self, now: float, x0, out):
        """The plan of the solved components, each failed one in its fallback.

        A failed component's drones fly the rigid evasion of
        :mod:`.safety_filter` computed for them alone (``evasive_fallback``
        and people present: one common velocity, so a rod pair moves
        rigidly), else they stop (decelerate to standstill at
        ``max_setpoint_accel_mps2``); its people are predicted at constant
        velocity.  Both stay within the drones' speed bound
        (``max_setpoint_speed_mps``; the default is the scenario's 1.2 m/s),
        the bound under which the other components cannot meet them within
        the horizon.  Returns ``out`` unchanged (a failed cycle, which falls
        back as a whole) unless some component with a drone solved.
        """
        failed = failed_agents(out.components)
        solved_drones = [n for r in out.components if r.status == "solved"
                         for n in r.agents if n in self.drones]
        if not failed or not solved_drones:
            return out
        states, inputs = dict(out.states), dict(out.inputs)
        notes = []
        for agents in failed:
            drones = [n for n in agents if n in self.drones]
            humans = [n for n in agents if n in self.humans]
            evade = bool(drones) and self.config.evasive_fallback and bool(self.humans)
            with self._lock:
                plan, ev = self._evasion(now, x0, drones, humans, stop=not evade)
            states.update(plan.states)
            inputs.update(plan.inputs)
            if drones:
                notes.append(f"{', '.join(drones)} "
                             f"{'evade' if evade else 'stop'}")
        self.counters["partial_plans"] += 1
        self.counters["component_fallbacks"] += len(failed)
        bad = [r for r in out.components if r.status != "solved"]
        self._partial = (f"{len(failed)} of {len(out.components)} components failed "
                         f"({', '.join(sorted({r.status for r in bad}))}): "
                         + ("; ".join(notes) or "people only"))
        return dataclasses.replace(out, status="solved", states=states, inputs=inputs)

    def _fallback(self, now: float, reason: str, x0=None) -> None:
        """Evade, keep the last good plan's tail, or hover (call with the lock held).

        ``x0`` (the cycle's fresh initial states, None when the inputs were
        stale or invalid) enables the evasive fallback.
        """
        if x0 is not None and self.config.evasive_fallback and self.humans:
            self._evade(now, reason, x0)
            return
        if self._active is not None and self._active.covers(now):
            self._mode, self._reason = "tail", reason
            return
        self._enter_hover(now, reason)

    def _enter_hover(self, now: float, reason: str) -> None:
        if self._hover is None:
            hover = {}
            for d in self.drones:
                if self._active is not None:
                    sp = sample(self._active, d, self._active.end)
                    hover[d] = Setpoint.hold(sp.position, sp.yaw)
                elif d in self._last_setpoints:
                    sp = self._last_setpoints[d]
                    hover[d] = Setpoint.hold(sp.position, sp.yaw)
                elif d in self._last_measured:
                    s = self._last_measured[d]
                    hover[d] = Setpoint.hold(s.position, s.yaw)
            if len(hover) < len(self.drones):
                self._mode, self._reason = "idle", reason or "waiting for drone poses"
                return
            self._hover = hover
            self._active = None
        self._mode = "hover"
        self._reason = reason or self._reason or "plan exhausted"

    # ------------------------------------------------------------ output
    def frozen_stream(self):
        """The setpoint stream of what is flown now, unaffected by later cycles.

        What a node keeps streaming while a cycle still computes (the solve,
        then the escape check and the evasion): the lockstep campaign samples
        it for the whole of a cycle's latency.  Unlike :meth:`setpoint` it
        changes no state: past the active plan's end it holds its last
        position.

        Returns
        -------
        callable ``t (s) -> dict name -> Setpoint``
        """
        cfg = self.config
        with self._lock:
            active, hover = self._active, dict(self._hover or {})
        if active is None:
            return lambda t: dict(hover)
        end = {d: sample(active, d, active.end) for d in self.drones}

        def at(t: float) -> Dict[str, Setpoint]:
            if active.covers(t):
                return {d: sample(active, d, t, cfg.max_setpoint_speed_mps,
                                  cfg.max_setpoint_accel_mps2) for d in self.drones}
            return {d: Setpoint.hold(sp.position, sp.yaw) for d, sp in end.items()}
        return at

    def setpoint(self, now: float) -> Dict[str, Setpoint]:
        """Per-drone setpoints at time ``now`` (s); empty while ``idle``.

        Follows the active plan while it covers ``now`` (modes ``plan`` and
        ``tail``); once it is exhausted, switches to ``hover`` at its end.

        Returns
        -------
        dict name -> Setpoint
            Position (m), velocity (m/s), acceleration (m/s^2), yaw (rad),
            world frame.
        """
        cfg = self.config
        with self._lock:
            if self._active is not None and not self._active.covers(now):
                self._enter_hover(now, self._reason if self._mode == "tail"
                                  else "plan exhausted (no new plan)")
            if self._active is not None:
                out = {d: sample(self._active, d, now, cfg.max_setpoint_speed_mps,
                                 cfg.max_setpoint_accel_mps2) for d in self.drones}
            elif self._hover is not None:
                out = dict(self._hover)
            else:
                out = {}
            self._last_setpoints.update(out)
            return out

    @property
    def mode(self) -> str:
        """Current mode (one of :data:`MODES`)."""
        return self._mode

    @property
    def reason(self) -> str:
        """Why the planner is in a fallback mode (empty in ``plan``)."""
        return self._reason

    @property
    def active_plan(self) -> Optional[Plan]:
        return self._active

    def status(self) -> dict:
        """JSON-ready status of the last cycle and the counters (``/planner/status``).

        Solve-time statistics cover the last 5000 solver calls, certification
        latencies the last 5000 certificates with a verdict.  ``certificate``
        is the newest plan's certificate that came back (``None`` before the
        first); ``backend_path`` how the primary backend ran the last solve
        (:attr:`SolveOutcome.backend_path`, e.g. ``ipopt-while-compiling``
        until altro's compiled code is ready; ``None`` before it); with
        ``certify``, ``plans_adopted`` = ``plans_certified`` +
        ``plans_not_certified`` + ``certification_skipped`` +
        ``certification_pending``.
        """
        r = self.last_result
        ts = np.asarray(self.solve_times, float)
        lat = np.asarray(self.certification_latencies, float)
        out = {
            "mode": self._mode,
            "reason": self._reason,
            "cycles": self.counters["cycles"],
            **{k: v for k, v in self.counters.items() if k != "cycles"},
            "failures_by_status": dict(self.failures_by_status),
            "first_attempt_failures": dict(self.first_attempt_failures),
            "solve_time_p50_s": _fmt(float(np.percentile(ts, 50))) if ts.size else None,
            "solve_time_p95_s": _fmt(float(np.percentile(ts, 95))) if ts.size else None,
            "solve_time_max_s": _fmt(float(ts.max())) if ts.size else None,
            "certify": self.config.certify,
            "certification_pending": len(self._certifying),
            "certificate": None if self.certificate is None else dict(self.certificate),
            "certification_latency_p50_s": _fmt(float(np.percentile(lat, 50))) if lat.size
            else None,
            "certification_latency_p95_s": _fmt(float(np.percentile(lat, 95))) if lat.size
            else None,
            "backend_path": self.backend_path,
            "human_model": self.config.human_model,
            "keepout_margin_m": self.config.keepout_margin_m,
            "decompose": self.config.decompose,
            "rods": [list(d) for d, _ in self.rods],
        }
        if self.last_components is not None:
            out["component_sizes"] = [len(c.agents) for c in self.last_components]
            out["components"] = [{"agents": list(c.agents), "status": c.status,
                                  "solve_time_s": _fmt(c.solve_time_s),
                                  "iterations": c.iterations, "backend": c.backend,
                                  "attempts": c.attempts} for c in self.last_components]
            out["pruned_rows"] = self.last_pruned_rows
            out["component_ocps_built"] = self.component_ocps_built
            out["component_solve_time_s"] = {
                str(n): {"n": len(t), "p50": _fmt(float(np.percentile(t, 50))),
                         "p95": _fmt(float(np.percentile(t, 95)))}
                for n, t in sorted(self.component_times.items())}
        if self._partial:
            out["partial_plan"] = self._partial
        if r is not None:
            out.update({
                # a time (s) needs every digit: on wall clock 6 significant
                # digits would round 1797341005.43 to 1797340000.0
                "stamp": float(r.stamp),
                "solver_status": r.status,
                "solve_time_s": None if r.solve_time_s is None else _fmt(r.solve_time_s),
                "cycle_time_s": _fmt(r.cycle_time_s),
                "iterations": r.iterations,
                "deadline_miss": r.deadline_miss,
                "stale": list(r.stale),
                "invalid": dict(r.invalid),
            })
        out["human_estimates"] = {
            h: {"speed_mps": _fmt(e.speed),
                "heading_rad": None if e.heading is None else _fmt(e.heading)}
            for h, e in self.estimators.items()}
        return out
