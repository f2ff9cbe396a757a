"""Receding-horizon planning with the potential OCP, and its fallbacks.

:class:`RecedingPlanner` is built once from a scenario (the game: drones,
humans, rod, keep-out cylinders, horizon) and a :class:`PlannerConfig`.  Each
planning cycle, :meth:`RecedingPlanner.update` takes the latest measured
poses, builds the joint initial state, solves the potential OCP (one
constrained OCP whose cost is the sum of all players' costs; its solution is
a generalized Nash equilibrium of the game) warm-started from the previous
plan shifted by the elapsed steps, and keeps the result as the *active plan*.
:meth:`RecedingPlanner.setpoint` samples the drones' part of the active plan
at any time (see :mod:`potgame_planner.setpoints`).  The solve runs in this
process (:class:`LocalSolver`) or in a child process (:class:`WorkerSolver`,
what ``planner_node`` uses).  Nothing here imports ROS.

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
``"exogenous"``
    People as predicted obstacles: each person's inputs are pinned to the
    estimated speed and zero turn rate, so the game's person states are the
    time-indexed constant-velocity prediction ``p + k dt v`` and nobody can
    yield to make a plan feasible (issue 9; docs/safety.md).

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
``evade``
    (``evasive_fallback``) This cycle had fresh inputs but no solved plan and
    people are present: all drones fly one common velocity (a rigid
    translation: a rod keeps its length) chosen by
    :mod:`~potgame_planner.receding.safety_filter` to stay out of every
    person's predicted keep-out the longest, inside the arena, toward the
    goals when that is safe; it replaces ``tail``/``hover`` for such cycles.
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

from .config import (COMMAND_INTERFACES, COMMANDS, HUMAN_MODELS, PlannerConfig,
                     PlannerConfigError)
from .lookahead import LookaheadClearance
from .planner import RecedingPlanner
from .problem import PlanningProblem, build_problem
from .result import MODES, PlanResult
from .solver import LocalSolver, SolveOutcome, SolveRequest
from .worker import WorkerSolver

__all__ = [
    "COMMAND_INTERFACES", "COMMANDS", "HUMAN_MODELS", "MODES",
    "PlannerConfig", "PlannerConfigError",
    "LookaheadClearance",
    "PlanningProblem", "build_problem",
    "LocalSolver", "SolveOutcome", "SolveRequest", "WorkerSolver",
    "PlanResult", "RecedingPlanner",
]
