"""Receding-horizon planning with the potential OCP, and its fallbacks.

:class:`RecedingPlanner` is built once from a scenario (the game: drones,
humans, rod, keep-out cylinders, horizon) and a :class:`PlannerConfig`.  Each
planning cycle, :meth:`RecedingPlanner.update` takes the latest measured
poses, builds the joint initial state, solves the potential OCP (one
constrained OCP whose cost is the sum of all players' costs; its solution is
a generalized Nash equilibrium of the game) warm-started from the previous
plan shifted by the elapsed steps, and keeps the result as the *active plan*.
:meth:`RecedingPlanner.setpoint` samples the drones' part of the active plan
at any time (see :mod:`potgame_planner.setpoints`).  Nothing here imports ROS.

Players and what is executed
----------------------------
Drones and humans are all players of the game (the paper's assumption:
rational, yielding humans).  Only the drones' part of the equilibrium is
executed; the humans' part is a prediction.

- Drone initial state ``[px, py, pz, roll, pitch, yaw]`` from its pose (yaw
  unwrapped to within pi of the goal yaw).  Drone goals come from the
  scenario, from ``PlannerConfig.goals``, or at run time from
  :meth:`RecedingPlanner.set_goal`.
- Human initial state ``[px, py, r, theta]``: position from the pose, ``r``
  the scenario's constant body-centre height, ``theta`` the walking heading
  estimated from successive poses (:class:`~potgame_planner.estimation.HumanEstimator`).
  Human goals are the scenario's, as in the paper.

Human model and margins (``human_model``)
-----------------------------------------
Real (and simulated) people do not yield to drones.  If the planner lets the
predicted humans slow down or turn freely, the summed cost makes them yield
to the drones (their goal-tracking cost is cheap next to the drones'), the
drones plan into space the real humans are about to walk through, and the
next measurement makes the start infeasible.  Two models:

``"bounded"`` (default)
    The humans stay players with their scenario costs, but each solve bounds
    a human's inputs to what was just observed: speed between the estimated
    speed and ``human_speed_tol_mps`` above it (within the scenario's
    bounds), turn rate within ``human_turn_rate_max`` (default 0: straight
    on).  A predicted human therefore never yields by slowing down or
    turning; it keeps walking, so the prediction error over the first step
    is at most ``human_speed_tol_mps * dt`` plus the estimator's error.
``"game"``
    The paper's model: the scenario's input bounds, human weights
    ``human_Q``/``human_R``/``human_Qf`` (if given) or the scenario's.

Every keep-out cylinder is inflated by ``keepout_margin_m`` in the planner
(prediction error, tracking error of the onboard controller, the drones'
size); the physical radius is used for the infeasible-start check.

The paper's horizon (0.5 s) is too short against people who do not yield:
a myopic plan flies into the gap between two walking people and is trapped
when it closes.  :class:`LookaheadClearance` therefore sweeps each keep-out
``human_lookahead_s`` (default 4 s) ahead along the human's predicted walk,
assuming at least ``human_lookahead_min_speed_mps`` (a standing person may
start walking the way they face): the drones never plan to be where a
person will walk within the next seconds, and they wait or pass behind.
With ``human_lookahead_s = 0`` the constraints are the paper's.

Measured with the simulator library in the loop (rod_two_humans, people
walking straight at 0.5, 0.7, 1.0, 1.3, 1.5 m/s, starting after 0, 1, 3 s:
15 runs): with the defaults every run arrived (5.2-12.8 s) with a minimum
drone-human clearance of 0.728-0.779 m (radius 0.632 m) and one fallback
cycle in all; the paper's model without the sweep came
as close as 0.61 m (inside the cylinder) and the drones hit a person; the
sweep without the speed floor let the drones into the path of people who
had not started walking yet (0.56 m).

Fallbacks (``mode``)
--------------------
``plan``
    The last cycle produced a solved plan; setpoints follow it.
``tail``
    This cycle could not plan (solver failure, infeasible start, stale or
    invalid inputs, a result later than the horizon); setpoints follow the
    rest of the last good plan, time-indexed, while it lasts.
``hover``
    No usable plan covers the current time: every drone holds a fixed point
    (the end of the last plan = the last commanded position; without any
    plan, the last measured position) with zero velocity, yaw held.
``idle``
    No drone pose has been received yet; nothing is commanded.

Planning resumes by itself as soon as the inputs are good and a solve
succeeds.  The reason of the current fallback is reported with the mode.

Deadlines
---------
A cycle whose computation (input checks, solve, certificate, test delay)
takes longer than ``period_s`` of wall time is a *deadline miss* and is
counted.  A late but successful result is still used: it is newer than the
active plan, and because plans are time-indexed from the time of their
measurements, the part of it that has already elapsed is skipped.  A result
later than the whole horizon is discarded (a failure, ``too_late``).
"""
from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass, field, fields
from typing import Dict, Iterable, List, Mapping, Optional

import casadi as ca
import numpy as np

from .constraints import INPUT, Constraint
from .estimation import HumanEstimator, PoseSample, pose_problem, quaternion_to_euler, wrap_angle
from .initial_guess import hold_guess
from .game import Game
from .ocp import PotentialOCP
from .scenario import ScenarioSpec
from .settings import BACKENDS, SolverSettings
from .setpoints import Plan, Setpoint, sample

MODES = ("idle", "plan", "tail", "hover")
HUMAN_MODELS = ("bounded", "game")
COMMANDS = ("full_state", "position")


class PlannerConfigError(ValueError):
    """Invalid planner configuration; the message starts with the field name."""

    def __init__(self, field_name: str, message: str):
        super().__init__(f"{field_name}: {message}")
        self.field = field_name


def _doc(text: str, kind: str) -> dict:
    return {"doc": text, "kind": kind}


@dataclass
class PlannerConfig:
    """Parameters of the receding-horizon planner and of ``planner_node``.

    The defaults here are the one source of truth: ``planner_node`` declares
    one ROS parameter per field (same name, same default, the description
    below), ``config/planner.yaml`` overrides them, and :meth:`validate`
    checks them (errors name the field).  Lists left empty mean "take it
    from the scenario".

    Attributes
    ----------
    scenario : str
        Scenario YAML file; empty = the package's
        ``config/scenarios/rod_two_humans.yaml`` (resolved by the node).
    drones : list of str
        Drones to plan for (6-D integrator agents of the scenario); empty =
        all of them.
    humans : list of str
        Humans in the game; empty = every human agent of the scenario.
    rod : list of str
        The two drones carrying the rod (for markers and reports); empty =
        the scenario's ``fixed_distance`` pair of drones, if any.
    goals : list of float
        Initial drone goals, 4 numbers ``x, y, z, yaw`` (m, rad) per drone in
        ``drones`` order; empty = the scenario's goals.
    period_s : float
        Planning period (s); one solve per period.
    setpoint_rate_hz : float
        Rate (Hz) at which the node streams setpoints (>= 10 for Crazyflies).
    pose_timeout_s : float
        A pose older than this (s) is stale: the cycle falls back.
    keepout_margin_m : float
        Added to every keep-out cylinder radius in the planner (m).
    backend : str
        Solver backend; empty = the scenario's.  Default ``ipopt``.  FATROP
        is about twice as fast on this OCP (closed loop: 5 ms median / 11 ms
        p95 per solve against IPOPT's 10 / 25 ms) but on hard instances
        (people at 1.5 m/s closing in) it failed repeatedly, and its failing
        solves ran 1000 iterations (~0.5 s) regardless of ``max_iter``,
        where IPOPT solved every cycle.
    fallback_backend : str
        When a solve with ``backend`` fails, the same problem (same initial
        guess) is solved again with this backend before the cycle falls
        back; empty or equal to ``backend`` = no second attempt (e.g.
        ``backend: fatrop`` with ``fallback_backend: ipopt``).
    tol : float
        Solver convergence (KKT) tolerance of each receding-horizon solve;
        0 = the scenario's.  A plan is re-solved every period, so 1e-4 is
        ample; feasibility is still checked against the scenario's
        ``feasibility_tol`` before a plan counts as solved.
    max_iter : int
        Solver iteration cap per solve; 0 = the scenario's.
    max_solve_time_s : float
        Wall-time cap of one solver call (s; 0 = none), IPOPT only (FATROP
        is bounded by ``max_iter``).  A capped solve reports ``timeout`` and
        the planner falls back.
    warm_start : bool
        Warm-start each solve from the previous plan shifted by the elapsed
        steps (else from a standing-still guess).
    certify : bool
        Compute the equilibrium certificate (best-response Nash gap) of every
        solve; costly.
    certify_tol : float
        Relative Nash-gap tolerance of the certificate.
    human_model : str
        ``bounded`` (humans keep roughly their observed speed and heading) or
        ``game`` (the paper's yielding humans); see the module docstring.
    human_speed_tol_mps : float
        ``bounded``: a human's predicted speed lies between its estimated
        speed and this much more (m/s).
    human_turn_rate_max : float
        ``bounded``: largest predicted turn rate of a human (rad/s).
    human_lookahead_s : float
        Sweep each keep-out cylinder this far (s) ahead along the human's
        predicted walk, beyond every step of the horizon (0 = off); see
        :class:`LookaheadClearance`.
    human_lookahead_points : int
        Discs per sweep (evenly spaced over ``(0, human_lookahead_s]``).
    human_lookahead_min_speed_mps : float
        The sweep assumes at least this walking speed (m/s) along the
        heading, also for a person standing still (who may start walking).
    human_Q, human_R, human_Qf : list of float
        Overrides of the humans' cost diagonals (4, 2, 4 numbers); empty =
        the scenario's.
    human_filter_tau_s : float
        Time constant (s) of the humans' velocity low-pass filter.
    human_min_speed_mps : float
        Below this speed (m/s) a human counts as standing; its heading is held.
    max_setpoint_speed_mps : float
        Clip of the streamed velocity setpoint norm (m/s).
    max_setpoint_accel_mps2 : float
        Clip of the streamed acceleration feed-forward norm (m/s^2).
    solver_process : bool
        ``planner_node`` only: run the solver in a worker process (see
        :mod:`potgame_planner.ros.solver_worker` for the GIL measurement);
        false = in the node's planning thread.
    command : str
        Which setpoint topic the node streams: ``full_state``
        (``/<cf>/cmd_full_state``: position, velocity, acceleration, yaw) or
        ``position`` (``/<cf>/cmd_position``: position and yaw only).  One
        stream at a time: a receiver that takes the newest setpoint of
        either topic would otherwise alternate between them.
    solve_delay_s : float
        TEST HOOK: sleep this long (s) inside every solve, to test streaming
        and deadline handling while solves are slow.  Keep 0 in real use.
    """

    scenario: str = field(default="", metadata=_doc(
        "scenario YAML (empty: the package's config/scenarios/rod_two_humans.yaml)", "string"))
    drones: List[str] = field(default_factory=list, metadata=_doc(
        "drones to plan for (empty: every 6-D integrator agent of the scenario)", "string_array"))
    humans: List[str] = field(default_factory=list, metadata=_doc(
        "humans in the game (empty: every human agent of the scenario)", "string_array"))
    rod: List[str] = field(default_factory=list, metadata=_doc(
        "the two rod drones (empty: the scenario's fixed_distance drone pair)", "string_array"))
    goals: List[float] = field(default_factory=list, metadata=_doc(
        "initial drone goals, x y z yaw (m, rad) per drone (empty: scenario goals)",
        "double_array"))
    period_s: float = field(default=0.1, metadata=_doc("planning period (s)", "double"))
    setpoint_rate_hz: float = field(default=20.0, metadata=_doc(
        "setpoint streaming rate (Hz, >= 10)", "double"))
    pose_timeout_s: float = field(default=0.3, metadata=_doc(
        "a pose older than this (s) is stale", "double"))
    keepout_margin_m: float = field(default=0.15, metadata=_doc(
        "added to every keep-out cylinder radius in the planner (m)", "double"))
    backend: str = field(default="ipopt", metadata=_doc(
        "solver backend ipopt|fatrop (empty: the scenario's)", "string"))
    fallback_backend: str = field(default="", metadata=_doc(
        "re-solve with this backend when the first one fails (empty: none)", "string"))
    tol: float = field(default=1e-4, metadata=_doc(
        "solver KKT tolerance of the receding solves (0: the scenario's)", "double"))
    max_iter: int = field(default=0, metadata=_doc(
        "solver iteration cap (0: the scenario's)", "integer"))
    max_solve_time_s: float = field(default=0.25, metadata=_doc(
        "wall-time cap of one solver call (s, 0 = none)", "double"))
    warm_start: bool = field(default=True, metadata=_doc(
        "warm-start from the previous plan shifted by the elapsed steps", "bool"))
    certify: bool = field(default=False, metadata=_doc(
        "compute the best-response Nash gap of every solve (costly)", "bool"))
    certify_tol: float = field(default=1e-3, metadata=_doc(
        "relative Nash-gap tolerance of the certificate", "double"))
    human_model: str = field(default="bounded", metadata=_doc(
        "bounded (humans keep their observed speed/heading) | game (paper)", "string"))
    human_speed_tol_mps: float = field(default=0.1, metadata=_doc(
        "bounded: predicted human speed in [estimate, estimate + this] (m/s)", "double"))
    human_turn_rate_max: float = field(default=0.0, metadata=_doc(
        "bounded: largest predicted human turn rate (rad/s)", "double"))
    human_lookahead_s: float = field(default=4.0, metadata=_doc(
        "sweep each human keep-out this far (s) along its predicted walk (0 = off)", "double"))
    human_lookahead_points: int = field(default=8, metadata=_doc(
        "number of swept keep-out discs per human and step", "integer"))
    human_lookahead_min_speed_mps: float = field(default=1.0, metadata=_doc(
        "the swept keep-out assumes at least this human speed (m/s; standing people)",
        "double"))
    human_Q: List[float] = field(default_factory=list, metadata=_doc(
        "override of the humans' running state weights (4 numbers; empty: scenario)",
        "double_array"))
    human_R: List[float] = field(default_factory=list, metadata=_doc(
        "override of the humans' input weights (2 numbers; empty: scenario)", "double_array"))
    human_Qf: List[float] = field(default_factory=list, metadata=_doc(
        "override of the humans' terminal weights (4 numbers; empty: scenario)",
        "double_array"))
    human_filter_tau_s: float = field(default=0.15, metadata=_doc(
        "time constant of the humans' velocity filter (s)", "double"))
    human_min_speed_mps: float = field(default=0.15, metadata=_doc(
        "below this speed a human stands; its heading is held (m/s)", "double"))
    max_setpoint_speed_mps: float = field(default=1.2, metadata=_doc(
        "clip of the velocity setpoint norm (m/s)", "double"))
    max_setpoint_accel_mps2: float = field(default=3.0, metadata=_doc(
        "clip of the acceleration feed-forward norm (m/s^2)", "double"))
    solver_process: bool = field(default=True, metadata=_doc(
        "planner_node: solve in a worker process (CasADi re-acquires the GIL)", "bool"))
    command: str = field(default="full_state", metadata=_doc(
        "setpoint stream: full_state (cmd_full_state) | position (cmd_position)", "string"))
    solve_delay_s: float = field(default=0.0, metadata=_doc(
        "TEST HOOK: extra sleep in every solve (s); keep 0", "double"))

    # ------------------------------------------------------------ loading
    @classmethod
    def field_names(cls) -> List[str]:
        return [f.name for f in fields(cls)]

    @classmethod
    def from_dict(cls, data: Mapping, where: str = "") -> "PlannerConfig":
        """Build from a mapping (e.g. YAML ``ros__parameters``) and validate.

        Unknown keys are an error naming the key; ints are accepted for
        float fields and tuples for lists.
        """
        prefix = f"{where}." if where else ""
        if not isinstance(data, Mapping):
            raise PlannerConfigError(where or "config", "expected a mapping")
        known = {f.name: f for f in fields(cls)}
        values = {}
        for key, value in data.items():
            if key not in known:
                raise PlannerConfigError(f"{prefix}{key}", "unknown parameter (known: "
                                         f"{', '.join(known)})")
            values[key] = _coerce(f"{prefix}{key}", value, known[key].metadata["kind"])
        cfg = cls(**values)
        cfg.validate(where)
        return cfg

    def validate(self, where: str = "") -> "PlannerConfig":
        """Check every field; raise :class:`PlannerConfigError` naming the bad one."""
        prefix = f"{where}." if where else ""
        for f in fields(self):
            object.__setattr__(self, f.name, _coerce(f"{prefix}{f.name}",
                                                     getattr(self, f.name), f.metadata["kind"]))

        def positive(name):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise PlannerConfigError(f"{prefix}{name}", f"must be a positive number, got {v!r}")

        def nonneg(name):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise PlannerConfigError(f"{prefix}{name}", f"must be >= 0, got {v!r}")

        for name in ("period_s", "setpoint_rate_hz", "pose_timeout_s", "certify_tol",
                     "human_filter_tau_s", "max_setpoint_speed_mps", "max_setpoint_accel_mps2"):
            positive(name)
        for name in ("tol", "keepout_margin_m", "max_solve_time_s", "human_speed_tol_mps",
                     "human_turn_rate_max", "human_min_speed_mps", "solve_delay_s"):
            nonneg(name)
        if self.setpoint_rate_hz < 10.0:
            raise PlannerConfigError(f"{prefix}setpoint_rate_hz",
                                     f"must be >= 10 Hz (Crazyflie streaming minimum), "
                                     f"got {self.setpoint_rate_hz:g}")
        if self.human_lookahead_points < 1:
            raise PlannerConfigError(f"{prefix}human_lookahead_points",
                                     f"must be >= 1, got {self.human_lookahead_points}")
        nonneg("human_lookahead_s")
        nonneg("human_lookahead_min_speed_mps")
        if self.max_iter < 0:
            raise PlannerConfigError(f"{prefix}max_iter", f"must be >= 0, got {self.max_iter}")
        for name in ("backend", "fallback_backend"):
            v = getattr(self, name)
            if v not in ("",) + BACKENDS:
                raise PlannerConfigError(f"{prefix}{name}", f"must be empty or one of "
                                         f"{', '.join(BACKENDS)}, got {v!r}")
        if self.command not in COMMANDS:
            raise PlannerConfigError(f"{prefix}command", f"must be one of "
                                     f"{', '.join(COMMANDS)}, got {self.command!r}")
        if self.human_model not in HUMAN_MODELS:
            raise PlannerConfigError(f"{prefix}human_model", f"must be one of "
                                     f"{', '.join(HUMAN_MODELS)}, got {self.human_model!r}")
        for name, size in (("human_Q", 4), ("human_R", 2), ("human_Qf", 4)):
            v = getattr(self, name)
            if v and (len(v) != size or any(not (math.isfinite(x) and x >= 0) for x in v)):
                raise PlannerConfigError(f"{prefix}{name}", f"expected empty or {size} "
                                         f"non-negative numbers, got {v!r}")
        if any(not math.isfinite(x) for x in self.goals):
            raise PlannerConfigError(f"{prefix}goals", "must be finite")
        if self.goals and len(self.goals) % 4:
            raise PlannerConfigError(f"{prefix}goals", f"expected 4 numbers (x, y, z, yaw) per "
                                     f"drone, got {len(self.goals)}")
        if self.rod and (len(self.rod) != 2 or self.rod[0] == self.rod[1]):
            raise PlannerConfigError(f"{prefix}rod", f"expected two distinct drone names, "
                                     f"got {self.rod!r}")
        for name in ("drones", "humans"):
            v = getattr(self, name)
            if len(set(v)) != len(v):
                raise PlannerConfigError(f"{prefix}{name}", f"names an agent twice: {v!r}")
        return self


def _coerce(name: str, value, kind: str):
    """Type-check one field value (ints for floats ok; tuples for lists ok)."""
    def bad(expected):
        raise PlannerConfigError(name, f"expected {expected}, got {value!r}")

    if kind == "string":
        if not isinstance(value, str):
            bad("a string")
        return value
    if kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            bad("true or false")
        return bool(value)
    if kind == "integer":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            bad("an integer")
        return int(value)
    if kind == "double":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
            bad("a number")
        v = float(value)
        if math.isnan(v):
            bad("a number, not NaN")
        return v
    if kind in ("string_array", "double_array"):
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)):
            bad("a list")
        out = []
        for i, v in enumerate(value):
            if kind == "string_array":
                if not isinstance(v, str) or not v:
                    raise PlannerConfigError(f"{name}[{i}]", f"expected a name, got {v!r}")
                out.append(v)
            else:
                if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.number)):
                    raise PlannerConfigError(f"{name}[{i}]", f"expected a number, got {v!r}")
                out.append(float(v))
        return out
    raise AssertionError(kind)


# ------------------------------------------------------ swept keep-out
@dataclass(frozen=True)
class LookaheadClearance(Constraint):
    """Keep drone ``a`` out of the keep-out cylinder swept ahead of human ``around``.

    The paper's horizon (0.5 s) is shorter than the time a walking person
    needs to cross a rod pair's path, so a planner that only keeps the
    cylinders apart at the horizon's steps flies into the space in front of a
    person that the person will occupy a moment after the horizon ends, and
    is trapped there at the next cycles.  This constraint looks further ahead
    along the human's predicted motion: for every step ``k = 0..T-1`` it
    keeps the drone's next position ``p_a,k+1`` at least ``radius`` away
    (horizontally) from the discs centred at

    ``c_j = p_h,k+1 + tau_j v_k (cos theta_k+1, sin theta_k+1)``,
    ``tau_j = j L / n`` for ``j = 1..n``,

    i.e. where the human would be ``tau_j`` seconds after step ``k+1`` if it
    kept its predicted speed ``v_k`` (at least ``min_speed``) and heading.
    The next states are formed from ``x_k, u_k`` with the agents' own
    dynamics, so this is an *input* stage constraint (steps ``0..T-1``) on
    states ``1..T``; it is shared by the drone and the human (with
    ``min_speed = 0`` a human could satisfy it by walking slower, which the
    ``bounded`` model rules out).
    Sign convention: each row is ``g = (r^2 - |p_a - c_j|^2) / (2 r) <= 0``.

    Attributes
    ----------
    a, around : str
        Drone and human names.
    radius : float
        Keep-out radius (m), margin included.
    lookahead_s : float
        Sweep length L (s).
    points : int
        Number of discs n.
    dt : float
        Step length (s) of the game.
    step_a, step_around : callable
        The agents' ``Dynamics.step`` functions.
    dims_a, dims_around : tuple of int
        Horizontal position components of the drone and the human.
    heading_index : int
        The human's heading component.
    speed_index : int
        The human's speed input component.
    min_speed : float
        The sweep assumes at least this speed (m/s), so that a person
        standing still keeps a swept keep-out along the direction they face
        (they may start walking at any moment); 0 = the predicted speed only.
    """

    a: str
    around: str
    radius: float
    lookahead_s: float
    points: int
    dt: float
    step_a: object
    step_around: object
    dims_a: tuple = (0, 1)
    dims_around: tuple = (0, 1)
    heading_index: int = 3
    speed_index: int = 0
    min_speed: float = 0.0
    equality: bool = False
    stage: str = INPUT

    @property
    def agents(self):
        return (self.a, self.around)

    def expr(self, x, u):
        xa = self.step_a(x[self.a], u[self.a], self.dt)
        xh = self.step_around(x[self.around], u[self.around], self.dt)
        pa = ca.vertcat(*[xa[i] for i in self.dims_a])
        ph = ca.vertcat(*[xh[i] for i in self.dims_around])
        th = xh[self.heading_index]
        v = u[self.around][self.speed_index]
        if self.min_speed > 0:
            v = ca.fmax(v, self.min_speed)
        direction = ca.vertcat(ca.cos(th), ca.sin(th))
        rows = []
        for j in range(1, self.points + 1):
            c = ph + (j * self.lookahead_s / self.points) * v * direction
            rows.append((self.radius ** 2 - ca.sumsqr(pa - c)) / (2 * self.radius))
        return ca.vertcat(*rows)

    def label(self):
        return (f"lookahead_clearance({self.a} around {self.around}, {self.lookahead_s:g} s) "
                f">= {self.radius:g} m")


# ---------------------------------------------------------------- results
@dataclass
class PlanResult:
    """Outcome of one planning cycle.

    Attributes
    ----------
    stamp : float
        The cycle's time ``now`` (s).
    mode : str
        One of :data:`MODES` right after the cycle.
    reason : str
        Why the cycle fell back (empty in ``plan`` mode).
    status : str
        The solver's status (``solved``, ``infeasible``, ``timeout``, ...),
        or ``skipped`` when no solve was attempted (bad inputs).
    solved : bool
        A new plan was adopted.
    solve_time_s : float or None
        Wall time of the solver call (s).
    cycle_time_s : float
        Wall time of the whole cycle (s).
    iterations : int or None
    deadline_miss : bool
        ``cycle_time_s > period_s``.
    stale : list of str
        Bodies whose pose was missing or older than ``pose_timeout_s``.
    invalid : dict name -> str
        Bodies whose latest pose was rejected, and why.
    plan : Plan or None
        The active plan after the cycle (possibly an older one in ``tail``).
    nash_gap : float or None
        Certificate's relative Nash gap (``certify`` only).
    certified : bool or None
    """

    stamp: float
    mode: str
    reason: str
    status: str
    solved: bool
    solve_time_s: Optional[float]
    cycle_time_s: float
    iterations: Optional[int]
    deadline_miss: bool
    stale: List[str] = field(default_factory=list)
    invalid: Dict[str, str] = field(default_factory=dict)
    plan: Optional[Plan] = None
    nash_gap: Optional[float] = None
    certified: Optional[bool] = None


def _fmt(x: float) -> float:
    return float(f"{x:.6g}")


# ----------------------------------------------------- problem + solver
def _drone_names(spec: ScenarioSpec) -> List[str]:
    return [a.name for a in spec.agents if a.dynamics == "integrator" and a.dim == 6]


def _human_names(spec: ScenarioSpec) -> List[str]:
    return [a.name for a in spec.agents if a.dynamics == "human"]


@dataclass
class PlanningProblem:
    """The game the planner solves, derived from a scenario and a config.

    Attributes
    ----------
    drones, humans : tuple of str
        Planned drones and the humans in the game, in scenario order.
    spec : ScenarioSpec
        The scenario restricted to those agents, keep-out radii inflated by
        the margin, human weight overrides applied.
    game : Game
        ``spec.game()`` plus the swept keep-outs (:class:`LookaheadClearance`).
    settings : SolverSettings
        The scenario's solver settings with the config's overrides.
    fallback_settings : SolverSettings or None
        The same with ``fallback_backend``, if a second attempt is configured.
    """

    drones: tuple
    humans: tuple
    spec: ScenarioSpec
    game: Game
    settings: SolverSettings
    fallback_settings: Optional[SolverSettings] = None


def build_problem(spec: ScenarioSpec, config: PlannerConfig) -> PlanningProblem:
    """Turn a scenario and a validated config into the :class:`PlanningProblem`.

    Raises
    ------
    PlannerConfigError
        Names that are not drones/humans of the scenario, agents the
        planner cannot measure, ...
    """
    cfg = config
    drones_all, humans_all = _drone_names(spec), _human_names(spec)
    drones = tuple(cfg.drones or drones_all)
    humans = tuple(cfg.humans or humans_all)
    for key, names, kind in (("drones", drones, drones_all), ("humans", humans, humans_all)):
        for i, n in enumerate(names):
            if n not in kind:
                raise PlannerConfigError(f"{key}[{i}]", f"{n!r} is not a {key[:-1]} of "
                                         f"scenario {spec.name!r} ({key}: "
                                         f"{', '.join(kind) or 'none'})")
    if not drones:
        raise PlannerConfigError("drones", f"scenario {spec.name!r} has no drone "
                                 f"(6-D integrator agent)")
    keep = set(drones) | set(humans)
    others = [a.name for a in spec.agents
              if a.name not in drones_all and a.name not in humans_all]
    if others:
        raise PlannerConfigError("scenario", f"agents {', '.join(others)} of {spec.name!r} are "
                                 f"neither drones (6-D integrators) nor humans; the planner "
                                 f"cannot measure their states")
    agents = []
    for a in spec.agents:
        if a.name not in keep:
            continue
        if a.dynamics == "human":
            a = dataclasses.replace(a, Q=list(cfg.human_Q or a.Q), R=list(cfg.human_R or a.R),
                                    Qf=list(cfg.human_Qf or a.Qf))
        agents.append(a)
    cons = []
    for c in spec.constraints:
        names = [n for n in c.agents if n in keep]
        around = [n for n in (c.around or []) if n in keep]
        if c.type in ("min_distance", "fixed_distance"):
            if len(names) < 2 or (c.type == "fixed_distance" and len(names) != 2):
                continue
        elif not names:
            continue
        if c.type == "cylinder_clearance":
            if not around:
                continue
            c = dataclasses.replace(c, radius=float(c.radius) + cfg.keepout_margin_m)
        cons.append(dataclasses.replace(c, agents=names,
                                        around=around if c.around is not None else None))
    pspec = dataclasses.replace(spec, agents=agents, constraints=cons)
    game = pspec.game()
    if cfg.human_lookahead_s > 0:
        extra = []
        for c in pspec.constraints:
            if c.type != "cylinder_clearance":
                continue
            for d in c.agents:
                for h in c.around:
                    if d not in drones or h not in humans:
                        continue
                    ad, ah = game.agent(d), game.agent(h)
                    extra.append(LookaheadClearance(
                        d, h, float(c.radius), cfg.human_lookahead_s,
                        cfg.human_lookahead_points, game.dt, ad.dynamics.step,
                        ah.dynamics.step, tuple(ad.dynamics.position_indices[:2]),
                        tuple(ah.dynamics.position_indices[:2]), ah.dynamics.heading_index, 0,
                        cfg.human_lookahead_min_speed_mps))
        game = Game(game.agents, tuple(game.constraints) + tuple(extra), dt=game.dt,
                    horizon=game.horizon)
    settings = dataclasses.replace(spec.solver)
    if cfg.backend:
        settings.backend = cfg.backend
    if cfg.tol:
        settings.tol = cfg.tol
    if cfg.max_iter:
        settings.max_iter = cfg.max_iter
    settings.max_cpu_time = cfg.max_solve_time_s
    settings.validate()
    fallback = None
    if cfg.fallback_backend and cfg.fallback_backend != settings.backend:
        fallback = dataclasses.replace(settings, backend=cfg.fallback_backend)
        fallback.validate()
    return PlanningProblem(drones, humans, pspec, game, settings, fallback)


@dataclass
class SolveRequest:
    """One solve of the potential OCP (picklable: it may cross to a worker process).

    Attributes
    ----------
    x0, goals : dict name -> ndarray (n_i,)
        Every agent's initial state and goal.
    initial : (states, inputs)
        Initial guess, dicts name -> (T+1, n_i) and (T, m_i).
    input_bounds : dict name -> (lo, hi) or None
        Per-solve input boxes (the bounded human model).
    """

    x0: Dict[str, np.ndarray]
    goals: Dict[str, np.ndarray]
    initial: tuple
    input_bounds: Optional[Dict[str, tuple]] = None


@dataclass
class SolveOutcome:
    """What a solve returns (picklable).

    Attributes
    ----------
    status : str
        ``solved`` or a failure word (``infeasible``, ``timeout``,
        ``max_iter``, ``error``, ``worker_died``, ...).
    solver_status : str
    iterations : int
    solve_time_s : float
        Wall time of the solve (s): both attempts and the test delay.
    max_violation : float
    states, inputs : dict or None
        Trajectories (None without a solver result).
    nash_gap : float or None
        Relative best-response gap (``certify`` only).
    certified : bool or None
    backend : str
        The backend whose result this is.
    attempts : int
        1, or 2 when the fallback backend solved again.
    """

    status: str
    solver_status: str = ""
    iterations: int = -1
    solve_time_s: float = 0.0
    max_violation: float = math.inf
    states: Optional[Dict[str, np.ndarray]] = None
    inputs: Optional[Dict[str, np.ndarray]] = None
    nash_gap: Optional[float] = None
    certified: Optional[bool] = None
    backend: str = ""
    attempts: int = 1


class LocalSolver:
    """Builds the potential OCP (and the certifier) once; solves in this process.

    Parameters
    ----------
    problem : PlanningProblem
    config : PlannerConfig
        For ``certify``, ``certify_tol``, ``human_model`` and ``solve_delay_s``.
    """

    def __init__(self, problem: PlanningProblem, config: PlannerConfig):
        self.config = config
        t0 = time.perf_counter()
        self.ocp = PotentialOCP(problem.game, problem.settings)
        self.fallback_ocp = (PotentialOCP(problem.game, problem.fallback_settings)
                             if problem.fallback_settings is not None else None)
        self.second_attempts = 0
        self.certifier = None
        if config.certify:
            from .certificate import EquilibriumCertifier
            # Best responses with IPOPT (robust at the certificate's tight
            # tolerance), whatever backend the joint solve uses.
            br_settings = dataclasses.replace(problem.settings, backend="ipopt")
            self.certifier = EquilibriumCertifier(problem.game, br_settings,
                                                  tol=config.certify_tol)
            if config.human_model == "bounded":
                # The humans' per-solve boxes are not part of their scenario
                # problems, so only the drones' best responses are meaningful.
                self.certifier.best_response = {n: br for n, br in
                                                self.certifier.best_response.items()
                                                if n in problem.drones}
        self.build_time_s = time.perf_counter() - t0

    @classmethod
    def from_spec(cls, spec: ScenarioSpec, config: PlannerConfig) -> "LocalSolver":
        """Build from the scenario (what a worker process does)."""
        return cls(build_problem(spec, config), config)

    def solve(self, req: SolveRequest) -> SolveOutcome:
        t0 = time.perf_counter()
        if self.config.solve_delay_s > 0:
            time.sleep(self.config.solve_delay_s)
        try:
            sol = self.ocp.solve(req.x0, req.goals, initial=req.initial,
                                 input_bounds=req.input_bounds)
            first = sol
            if not sol.success and self.fallback_ocp is not None:
                self.second_attempts += 1
                sol = self.fallback_ocp.solve(req.x0, req.goals, initial=req.initial,
                                              input_bounds=req.input_bounds)
        except (ValueError, RuntimeError) as e:     # e.g. non-finite parameters
            return SolveOutcome("error", solver_status=str(e),
                                solve_time_s=time.perf_counter() - t0)
        solver_status = sol.solver_status
        iterations = sol.iterations
        if sol is not first:
            solver_status = (f"{first.backend} {first.status} ({first.solver_status}, "
                             f"{first.iterations} it.), then {sol.backend}: {sol.solver_status}")
            iterations = first.iterations + sol.iterations
        out = SolveOutcome(sol.status, solver_status, iterations,
                           time.perf_counter() - t0, sol.max_violation, sol.states, sol.inputs,
                           backend=sol.backend, attempts=1 if sol is first else 2)
        if sol.success and self.certifier is not None:
            cert = self.certifier.certify(sol, req.x0, req.goals, self.ocp)
            out.nash_gap = cert.nash_gap if math.isfinite(cert.nash_gap) else None
            out.certified = cert.certified
        return out

    def close(self) -> None:
        """Nothing to release in-process."""


# ---------------------------------------------------------------- planner
class RecedingPlanner:
    """Receding-horizon potential-game planner with fallbacks (no ROS).

    Parameters
    ----------
    spec : ScenarioSpec
        The scenario (game, horizon ``T`` and step ``dt``, solver settings).
    config : PlannerConfig, optional
    solver : object, optional
        Anything with ``solve(SolveRequest) -> SolveOutcome``,
        ``build_time_s`` and ``close()``; default a :class:`LocalSolver`
        (in this process).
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
        self.dt, self.horizon = self.game.dt, self.game.horizon
        self.rod = tuple(cfg.rod) or self._scenario_rod()
        for i, n in enumerate(self.rod):
            if n not in self.drones:
                raise PlannerConfigError(f"rod[{i}]", f"{n!r} is not one of the drones "
                                         f"{', '.join(self.drones)}")
        self.rod_length = self._rod_length()
        # The physical keep-out radius per human (without margin), for checks.
        self.keepout = {}
        for c in spec.constraints:
            if c.type == "cylinder_clearance":
                for h in c.around or []:
                    if h in self.humans:
                        self.keepout[h] = max(self.keepout.get(h, 0.0), float(c.radius))
        self.human_height = {h: float(agents[h].height or agents[h].x0[2]) for h in self.humans}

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
        self.counters = {"cycles": 0, "solves": 0, "solved": 0, "failed_solves": 0,
                         "fallbacks": 0, "deadline_misses": 0, "stale_cycles": 0,
                         "invalid_cycles": 0, "infeasible_starts": 0, "too_late": 0,
                         "second_attempts": 0}
        self.failures_by_status: Dict[str, int] = {}
        self.solve_times: List[float] = []

    def close(self) -> None:
        """Release the solver (stops a worker process)."""
        self.solver.close()

    def _scenario_rod(self):
        for c in self.spec.constraints:
            if c.type == "fixed_distance" and all(n in self.drones for n in c.agents):
                return tuple(c.agents)
        return ()

    def _rod_length(self):
        for c in self.spec.constraints:
            if c.type == "fixed_distance" and set(c.agents) == set(self.rod):
                return float(c.distance)
        return None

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
        status, sol, reason = "skipped", None, ""
        nash_gap = certified = None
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
                sol, status, reason = self._solve(now, x0, goals, t_start)
                nash_gap, certified = sol.nash_gap, sol.certified
        cycle_time = time.perf_counter() - t_start
        miss = cycle_time > cfg.period_s
        if miss:
            self.counters["deadline_misses"] += 1
        with self._lock:
            if sol is not None and status == "solved":
                self._active = Plan(now, self.dt, sol.states, sol.inputs)
                self._hover = None
                self._mode, self._reason = "plan", ""
            else:
                self.counters["fallbacks"] += 1
                self._fallback(now, reason)
            result = PlanResult(
                stamp=now, mode=self._mode, reason=self._reason, status=status,
                solved=sol is not None and status == "solved",
                solve_time_s=None if sol is None else sol.solve_time_s,
                cycle_time_s=cycle_time, iterations=None if sol is None else sol.iterations,
                deadline_miss=miss, stale=stale, invalid=invalid, plan=self._active,
                nash_gap=nash_gap, certified=certified)
            self.last_result = result
        return result

    def _solve(self, now, x0, goals, t_start):
        cfg = self.config
        with self._lock:
            active = self._active
        if cfg.warm_start and active is not None:
            steps = int(round((now - active.t0) / self.dt))
            initial = active.shifted(steps, x0)
        else:
            initial = hold_guess(self.game, x0)
        bounds = self._human_input_bounds() if cfg.human_model == "bounded" else None
        self.counters["solves"] += 1
        out = self.solver.solve(SolveRequest(x0, goals, initial, bounds))
        if out.attempts > 1:
            self.counters["second_attempts"] += 1
        if out.states is not None:
            self.solve_times.append(out.solve_time_s)
            del self.solve_times[:-5000]
        status, reason = out.status, ""
        if status == "solved" and time.perf_counter() - t_start >= self.horizon * self.dt:
            status = "too_late"
            self.counters["too_late"] += 1
        if status != "solved":
            self.counters["failed_solves"] += 1
            self.failures_by_status[status] = self.failures_by_status.get(status, 0) + 1
            reason = (f"solver: {status} ({out.solver_status}, {out.iterations} iterations, "
                      f"max violation {out.max_violation:.2e})")
        else:
            self.counters["solved"] += 1
        return out, status, reason

    def _fallback(self, now: float, reason: str) -> None:
        """Keep the last good plan's tail, or hover (call with the lock held)."""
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

        Solve-time statistics cover the last 5000 solver calls.
        """
        r = self.last_result
        ts = np.asarray(self.solve_times, float)
        out = {
            "mode": self._mode,
            "reason": self._reason,
            "cycles": self.counters["cycles"],
            **{k: v for k, v in self.counters.items() if k != "cycles"},
            "failures_by_status": dict(self.failures_by_status),
            "solve_time_p50_s": _fmt(float(np.percentile(ts, 50))) if ts.size else None,
            "solve_time_p95_s": _fmt(float(np.percentile(ts, 95))) if ts.size else None,
            "solve_time_max_s": _fmt(float(ts.max())) if ts.size else None,
            "human_model": self.config.human_model,
            "keepout_margin_m": self.config.keepout_margin_m,
        }
        if r is not None:
            out.update({
                "stamp": _fmt(r.stamp),
                "solver_status": r.status,
                "solve_time_s": None if r.solve_time_s is None else _fmt(r.solve_time_s),
                "cycle_time_s": _fmt(r.cycle_time_s),
                "iterations": r.iterations,
                "deadline_miss": r.deadline_miss,
                "stale": list(r.stale),
                "invalid": dict(r.invalid),
                "nash_gap": None if r.nash_gap is None else _fmt(r.nash_gap),
                "certified": r.certified,
            })
        out["human_estimates"] = {
            h: {"speed_mps": _fmt(e.speed),
                "heading_rad": None if e.heading is None else _fmt(e.heading)}
            for h, e in self.estimators.items()}
        return out
