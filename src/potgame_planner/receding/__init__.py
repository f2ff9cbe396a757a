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

The paper's horizon (0.5 s) is short against people who do not yield.  An
earlier default, :class:`LookaheadClearance` (``human_lookahead_s`` > 0),
swept each keep-out seconds ahead along the person's predicted walk; it was
tuned on one scene and, over randomized encounters (docs/safety.md), made
the first solve infeasible whenever someone walked toward the drones, who
then hovered and were walked into.  The defaults now keep the paper's
time-indexed keep-outs (``human_lookahead_s = 0``) and put the foresight in
the evasive layer (:mod:`.escape`, the planner's escape check and evasion,
on the geometry of :mod:`.safety_filter`): a plan that leaves the drones no
escape 0.3 s along it -- also if one person turns by up to 135 deg or
speeds up to 1.5 m/s -- is refused while evading still works, and a cycle
without a solved plan evades instead of hovering, flying a candidate that
passes the same check (docs/safety.md has the campaign numbers: 5
collisions in 1000 randomized episodes; 39 % of 200 with the sweep).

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
    people are present: each rigid group (a rod pair, or a drone alone;
    ``evasion_per_group``, else all drones together) flies one common
    velocity (a rigid translation: a rod keeps its length) chosen by
    :mod:`~potgame_planner.receding.safety_filter` to stay out of every
    person's predicted keep-out the longest, inside the arena, apart from
    the other drones, toward the goals when that is safe; it replaces
    ``tail``/``hover`` for such cycles.
``idle``
    No drone pose has been received yet; nothing is commanded.

Planning resumes by itself as soon as the inputs are good and a solve
succeeds.  The reason of the current fallback is reported with the mode.

Components (``decompose``)
--------------------------
With ``decompose: true`` each cycle's solve is split into the
reachable-interaction components of the cycle's initial states
(:mod:`~potgame_planner.receding.components`: agents that can come within a
shared constraint's distance during the horizon at their speed bounds --
drones' input boxes and ``max_speed``, people's per-solve boxes, the swept
keep-out's sweep -- share a component; a rod pair always does).  Each
component is its own OCP, built once per group of agents and cached (it
holds every row among its agents, also those pruned this cycle: the pruned
set changes almost every cycle, the groups recur), solved one after another
in the solver's process; their solutions together
are the joint plan (exact: ``docs/scaling.md``), and pairs that cannot
interact get no constraint rows.  A component whose solve fails is solved
again with ``fallback_backend``; if it still fails, **that component alone
falls back** and the plan of the others is adopted (a *partial plan*, mode
``plan``): its drones fly the rigid evasion computed for them alone
(``evasive_fallback`` and people present: one common velocity, so a rod pair
moves rigidly) or else stop (decelerate to standstill), its people are
predicted at constant velocity.  Both stay within ``max_setpoint_speed_mps``
(by default the drones' 1.2 m/s), the speed bound under which no other
component can meet them within the horizon.  A partial plan is not an
equilibrium of the whole game and is reported not certified (saying why).
Only when no component with a drone solved does the cycle fall back as
above (as a whole).  Components are solved smallest first, each capped by
``max_solve_time_s``; once the cycle has spent ``max_solve_time_s`` no
further component starts (status ``skipped``: it falls back as above), so a
cycle's solves take at most twice the cap.  A group met for the first time
is built inside
its first solve (IPOPT: 0.1-4 s; the groups of the scenario's start are
built before the solver reports ready); with the altro backend a new group
compiles C code (~55 s for 9 agents per issue 10; more than 10 min for
the 20 of swarm_sixteen, measured under load), so use IPOPT or FATROP with
``decompose`` until altro's code is shared across sizes (issue 10).  The
status adds ``decompose``, ``component_sizes`` and ``components`` (agents,
status, solve time, iterations of each), ``pruned_rows``,
``component_ocps_built``,
``component_solve_time_s`` (p50/p95 per component size), ``partial_plan``
(why, in a cycle that adopted one) and the counters ``partial_plans`` and
``component_fallbacks``.

Deadlines
---------
A cycle whose computation (input checks, solve, test delay) takes longer than ``period_s`` of wall time is a *deadline miss* and is
counted.  A late but successful result is still used: it is newer than the
active plan, and because plans are time-indexed from the time of their
measurements, the part of it that has already elapsed is skipped.  A result
later than the whole horizon is discarded (a failure, ``too_late``).

Certificates in flight (``certify``, default on)
------------------------------------------------
Every adopted plan is certified after the cycle that adopted it, never
delaying it: the cycle only asks (``solver.certify(token)``, a pipe message
to the worker process), and the best responses of the plan's agents (the
drones only with the bounded human model: the humans' per-solve boxes are not
their scenario problems) run in the solver's process while it waits for the
next request, one agent at a time, never during a solve
(:class:`~potgame_planner.receding.solver.Certification`).  A best response
starts only if it is expected to end before the next solve is due; a solve
that arrives meanwhile waits for the one running, so it is delayed by at
most one that overran.  A plan superseded by a newer adopted plan before its
certificate finished is skipped (the newest plan is certified) and counted.
Outcomes come back with or before the next solve's outcome and are taken at
the start and the end of each cycle.  The best responses start from the
plan only (``certify_fresh_start`` adds the fresh start: ~10x the time).

Measured on the 2-core development machine at load 9-16 (other jobs), the
default scenario, poses of a lockstep episode replayed at the node's pace
through :class:`WorkerSolver` (what ``planner_node`` runs), with and
without certification interleaved, four runs of 126-189 cycles each way:
deadline misses 11 of 630 with, 23 of 630 without (load spikes either way);
cycle time p50 17-22 vs 18-20 ms, p95 38-78 vs 36-89 ms.  Certified 40-80 %
of the adopted plans per run (the rest skipped: superseded while the
machine was loaded; 2 of 630 not certified: a best response that failed),
certification latency p50 36-42 ms, p95 62-148 ms.  (Before a best
response waited for the time left to the next solve: 4 of 126 misses with,
0 without.)  With the fresh start as well, each certificate took
170-360 ms (more than a period) and almost every plan was skipped.  In one
process (``solver_process: false``, the campaign's lockstep runner) the
certification thread shares the GIL with the caller's other threads: 6 of
625 lockstep cycles over the period with it, 0 of 630 without, and 14-34 %
of the plans certified; set ``certify: false`` there.

:meth:`RecedingPlanner.status` carries ``certificate`` (the newest plan whose
certificate came back: ``plan_stamp`` (s, the plan's cycle time),
``certified`` (``None``: no verdict), ``nash_gap``, ``latency_s`` (adoption
to certificate, wall time) and ``reason``), the counters ``plans_adopted``,
``plans_certified``, ``plans_not_certified`` (a verdict "no", or no verdict:
the certifier raised, the worker died), ``certification_skipped``,
``certification_pending`` (they add up to ``plans_adopted``) and the latency
p50/p95.
"""
from __future__ import annotations

from .config import (COMMAND_INTERFACES, COMMANDS, HUMAN_MODELS, PlannerConfig,
                     PlannerConfigError)
from .lookahead import LookaheadClearance
from .planner import RecedingPlanner
from .problem import PlanningProblem, build_problem
from .result import MODES, PlanResult
from .solver import CertificateOutcome, Certification, LocalSolver, SolveOutcome, SolveRequest
from .worker import WorkerSolver

__all__ = [
    "COMMAND_INTERFACES", "COMMANDS", "HUMAN_MODELS", "MODES",
    "PlannerConfig", "PlannerConfigError",
    "LookaheadClearance",
    "PlanningProblem", "build_problem",
    "CertificateOutcome", "Certification",
    "LocalSolver", "SolveOutcome", "SolveRequest", "WorkerSolver",
    "PlanResult", "RecedingPlanner",
]
