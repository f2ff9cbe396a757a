"""Configuration of the receding-horizon planner (and of ``planner_node``).

:class:`PlannerConfig` (the defaults are the one source of truth) and its
error :class:`PlannerConfigError`.  Every field is checked with
:mod:`potgame_shared.fields` (the project's one field-checking helper),
whether it comes from YAML, ROS parameters or Python.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import List, Mapping

import numpy as np

from potgame_shared import fields as check
from potgame_shared.fields import FieldError

from ..backends import backend_names

HUMAN_MODELS = ("bounded", "game", "exogenous")
COMMANDS = ("full_state", "position")
COMMAND_INTERFACES = ("standard", "crazyswarm2")
HANDOVER_ACTIONS = ("hold", "land")


class PlannerConfigError(FieldError):
    """Invalid planner configuration; the message starts with the field name.

    A :class:`potgame_shared.fields.FieldError` (so a ``ValueError``) with
    ``field`` and ``detail``; picklable (the solver worker may return one).
    """


def read_params_file(path) -> dict:
    """The ``planner_node: {ros__parameters: {...}}`` mapping of a planner
    parameter file (e.g. ``config/planner_swarm.yaml``), not yet validated.

    Raises
    ------
    PlannerConfigError
        Named by ``path``: unreadable, not YAML, or without that mapping.
    """
    from potgame_shared.yaml_file import YamlFileError, read_yaml
    try:
        data = read_yaml(path)
    except YamlFileError as e:
        raise PlannerConfigError(str(path), str(e)) from None
    node = data.get("planner_node") if isinstance(data, dict) else None
    params = node.get("ros__parameters") if isinstance(node, dict) else None
    if not isinstance(params, dict):
        raise PlannerConfigError(str(path), "expected planner_node.ros__parameters, a "
                                            "mapping of parameters")
    return params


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
        Added to every keep-out cylinder radius in the planner (m).  0.25:
        the keep-out radius is the person's body, the drone's own body
        (0.06 m) and its tracking error come off the margin; with 0.15 the
        drones grazed people in the safety campaign (docs/safety.md).
    backend : str
        Solver backend; empty = the scenario's.  Default ``altro`` (the
        paper's AL-iLQR method, :mod:`potgame_planner.altro`) with
        ``fallback_backend: ipopt``.  Measured in the ROS closed loop on
        the 2-core test machine (docs/benchmarks.md), rod scenario (its
        ``altro_penalty_init: 1000``), four runs, two with gusts and pose
        noise: solve time p50 5-6 ms / p95 11-14 ms, altro failed in 2 of
        258 cycles and IPOPT re-solved each in the same cycle, 0 fallbacks,
        0 deadline misses (before the projection's rescue pass and that
        penalty, six runs: altro failed in 5-19 % of 399 cycles, p95
        22-49 ms).  IPOPT alone: p50 21-26 ms / p95 41-62 ms, 1 deadline
        miss in 283 cycles.  The first start of a problem structure on a
        machine compiles altro's functions with the C compiler in a
        background process (cached under ``~/.cache/potgame``) while IPOPT
        plans (the node reports ``backend_path``; the rod scene's first plan
        came 3-5 s after the start with an empty cache, docs/benchmarks.md);
        without a compiler they run in CasADi's virtual machine (~7x slower).  FATROP was about twice as fast as
        IPOPT, but on hard instances (people at 1.5 m/s closing in) its
        failing solves ran 1000 iterations (~0.5 s) regardless of
        ``max_iter``.
    fallback_backend : str
        When a solve with ``backend`` fails, the same problem (same initial
        guess) is solved again with this backend before the cycle falls
        back; empty or equal to ``backend`` = no second attempt.  Default
        ``ipopt``.
    tol : float
        Solver convergence (KKT) tolerance of each receding-horizon solve;
        0 = the scenario's.  A plan is re-solved every period, so 1e-4 is
        ample; feasibility is still checked against the scenario's
        ``feasibility_tol`` before a plan counts as solved.
    max_iter : int
        Solver iteration cap per solve; 0 = the scenario's.
    max_solve_time_s : float
        Wall-time cap of one cycle's solve (s; 0 = none), honoured by IPOPT
        and altro (FATROP is bounded by ``max_iter`` only).  With a
        ``fallback_backend`` each of the two attempts gets half of it, so
        both together stay within the cap.  A capped solve reports
        ``timeout`` and the planner falls back.  0.1 s (one period; it was
        0.25 s): among people a late plan is worse than evading now; in the
        safety campaign (seed 1, 200 episodes, measured latency) the cap cut
        deadline misses from 66 to 1 of ~9700 cycles and collisions from 1
        to 0 (docs/safety.md).
    warm_start : bool
        Warm-start each solve from the previous plan shifted by the elapsed
        steps (else from a standing-still guess).
    certify : bool
        Certify every adopted plan in flight: its best-response Nash gap is
        computed after the plan is adopted, in the solver's process, between
        solves (never during one); the status reports it per plan (see
        :mod:`potgame_planner.receding`, "Certificates in flight", for what
        it costs: through the worker process no deadline misses measured).
    certify_tol : float
        Relative Nash-gap tolerance of the certificate.
    certify_fresh_start : bool
        Also start every best response from the default initial guess, not
        only from the plan (catches improving deviations far from it); about
        ten times slower (90-113 IPOPT iterations instead of 12): longer
        than a period at T = 5, so most plans are then skipped.
    human_model : str
        ``bounded`` (humans keep roughly their observed speed and heading),
        ``game`` (the paper's yielding humans) or ``exogenous`` (each person
        is a predicted obstacle: constant velocity at the estimated speed and
        heading, inputs pinned, so the prediction at step ``k`` is exactly
        ``p + k dt v`` and no person can "yield" to make a plan feasible);
        see :mod:`potgame_planner.receding`.
    horizon_steps : int
        Planning horizon (steps of the scenario's ``dt``); 0 = the
        scenario's.  Theorem 2 holds for any horizon; a longer one lets the
        planner see a walker coming early enough to step aside.
    evasive_fallback : bool
        When a cycle has no solved plan and people are present, fly the
        :func:`~potgame_planner.receding.safety_filter.evasive_plan` (a rigid
        constant-velocity translation of all drones that keeps the most
        clearance from every person's constant-velocity prediction, inside
        the arena) instead of the old plan's tail or a hover.
    evasion_window_s : float
        How far ahead (s) the evasive fallback scores its candidates.
    escape_check_s : float
        With ``evasive_fallback``: a solved plan is adopted only if, at this
        time (s) along it, the drones still have an escape, i.e. some
        evasion candidate keeps every drone out of every (margin-inflated)
        keep-out of the people's constant-velocity predictions over
        ``evasion_window_s``; otherwise the planner evades now, while an
        escape exists (mode ``evade``; counted in ``no_escape_plans``).  0 =
        off.  Covers the next cycle's latency: a plan that walks the drones
        into a closing gap is refused before the gap closes.
    evade_stopping_people : bool
        The evasion and the escape check predict every walking person twice:
        walking on at constant velocity, and stopping where they are now
        (people stop abruptly, e.g. at a point of the corridor; the OCP's
        ``bounded`` prediction never slows down).
    escape_turn_deg : float
        The escape check also requires an escape if any one walking person
        turns now by up to this much (deg) either way, in steps of at most
        45 deg (people turn abruptly; 0 = not checked).
    escape_speed_mps : float
        ... and if any one walking person walks at up to this speed (m/s)
        in those headings (the velocity estimate lags a person who speeds
        up; 0 = not checked).
    escape_standing_people : bool
        ... and if any one standing person starts walking at
        ``escape_speed_mps`` in a heading within ``escape_standing_turn_deg``
        of the way they face or last walked (people who stopped walk on).
        Off by default: the OCP does not know these hypotheses, so near a
        standing person it keeps proposing the refused route and the drones
        can evade until the time limit (docs/safety.md, session 5).
    escape_standing_turn_deg : float
        The largest turn (deg) of a standing person's start.
    evasion_checked : bool
        With ``escape_check_s``: the evasion flies the safe candidate closest
        to the goals that passes the escape check itself (``escape_check_s``
        along it, every hypothesis still has an escape), trying up to 8 in
        order of progress; if none passes, the closest to the goals (as
        without it).  Else an evasion can lead the drones, each cycle, further
        into a place a turning person traps them.
    evasion_trapped_robust : bool
        With ``evasion_checked``: when no candidate tried passes the escape
        check (the drones are trapped: wherever they fly, some hypothesis
        of the check has no escape), fly the safe candidate with the largest
        worst clearance over the window under the people's predictions and
        every hypothesis of the check (at the full margin), instead of the
        one closest to the goals.  On by default since 2026-12-22: the
        three grazes of seed 2029's 1000 episodes were drones hovering or
        slowing next to a person (the closest-to-the-goals choice) who then
        turned or walked on into them; with it two of them keep 0.28 and
        0.37 m (the third, a walker resuming toward the path, still
        touches), and on 200 held-out episodes (seed 41) the smallest
        margin rose from 0.078 to 0.124 m, at a price in arrival time (p90
        6.9 -> 8.6 s; one of the 200 ran into the 20 s limit;
        docs/safety.md, fifth round).
    evasion_per_group : bool
        Drones joined by rods evade as one rigid group, every other drone
        alone: each group gets its own velocity (most endangered group
        first), kept apart from the groups already chosen by the drones'
        ``min_distance``.  Without it every drone takes one common velocity,
        which among a swarm spread over the room with people in several
        lanes has no safe choice at all (swarm_eight through the nodes: every
        candidate predicted 0.5-0.8 m inside a keep-out, and people walked
        into the hovering drones).  The escape check then asks the same of
        each group where the plan leaves it (an escape per group, kept apart
        likewise).  With one group (a rod pair) both are as without it.  The
        escape check of ``evasion_checked`` is asked only of a single group's
        candidates (it judges every drone's plan).
    evasion_graded_margin : bool
        When no evasion candidate stays clear of the keep-outs inflated by
        ``keepout_margin_m``, the evasion tries half that margin (the escape
        check's), then ``drone_radius_m`` (physical contact), before
        choosing the latest entry; without it a drone already inside the full
        margin scores every candidate as "inside".
    drone_radius_m : float
        The drones' horizontal body radius (m; a Crazyflie's rotors reach
        about 0.06 m from its centre): contact with a person begins at the
        keep-out radius plus this; the evasion keeps the centres this much
        plus ``escape.WALL_OVERSHOOT_M`` inside the arena's walls.
    evasive_guess : bool
        When the warm-started solve fails and people are present, solve once
        more from the evasive plan as the initial guess (the side of the
        people the evasion chose) before falling back.
    human_speed_tol_mps : float
        ``bounded``: a human's predicted speed lies between its estimated
        speed and this much more (m/s).
    human_turn_rate_max : float
        ``bounded``: largest predicted turn rate of a human (rad/s).
    human_lookahead_s : float
        Sweep each keep-out cylinder this far (s) ahead along the human's
        predicted walk, beyond every step of the horizon (0 = off); see
        :class:`~potgame_planner.receding.LookaheadClearance`.
    human_lookahead_points : int
        Discs per sweep (evenly spaced over ``(0, human_lookahead_s]``).
    human_lookahead_min_speed_mps : float
        The sweep assumes at least this walking speed (m/s) along the
        heading, also for a person standing still (who may start walking).
    human_Q, human_R, human_Qf : list of float
        Overrides of the humans' cost diagonals (4, 2, 4 numbers); empty =
        the scenario's.
    human_filter_tau_s : float
        Time constant (s) of the humans' velocity low-pass filter (fed once
        per cycle).  0.05 s: one cycle after a turn the estimate is within
        10 deg of the new heading (0.15 s, the default before issue 9's
        fourth round: 44 deg off after one cycle, 19 deg after two, a
        prediction 0.1-0.2 s late on top of the cycle and its latency).
    human_min_speed_mps : float
        Below this speed (m/s) a human counts as standing; its heading is held.
    max_setpoint_speed_mps : float
        Clip of the streamed velocity setpoint norm (m/s).
    max_setpoint_accel_mps2 : float
        Clip of the streamed acceleration feed-forward norm (m/s^2).
    solver_process : bool
        ``planner_node`` only: run the solver in a worker process (see
        :mod:`potgame_planner.receding.worker` for the GIL measurement);
        false = in the node's planning thread.
    command : str
        Which setpoint topic the node streams: ``full_state``
        (``/<cf>/cmd_full_state``: position, velocity, acceleration, yaw) or
        ``position`` (``/<cf>/cmd_position``: position and yaw only).  One
        stream at a time: a receiver that takes the newest setpoint of
        either topic would otherwise alternate between them.
    command_interface : str
        Message types of that stream (same topic names either way):
        ``standard`` = ``trajectory_msgs/MultiDOFJointTrajectory`` /
        ``geometry_msgs/PoseStamped`` (yaw as a quaternion), what this
        project's simulator subscribes; ``crazyswarm2`` =
        ``crazyflie_interfaces/FullState`` / ``crazyflie_interfaces/Position``
        (yaw in degrees), what the Crazyswarm2 server subscribes (needs a
        sourced Crazyswarm2 workspace); see
        :mod:`potgame_planner.ros.crazyswarm`.
    solve_delay_s : float
        TEST HOOK: sleep this long (s) inside every solve, to test streaming
        and deadline handling while solves are slow.  Keep 0 in real use.
    takeoff_below_m : float
        ``planner_node`` lifecycle: when the first poses show a drone below
        this height (m), the drones are on the floor: each takes off through
        the high-level commander (``/<cf>/takeoff``) to its scenario start
        height before any planning; 0 = never take off (drones hover already).
    takeoff_duration_s : float
        Duration (s) of that take-off.
    takeoff_tolerance_m : float
        The take-off is done (planning and streaming begin) when every drone
        is within this distance (m) of its start position, no earlier than
        ``takeoff_duration_s`` after the command.
    arrival_tolerance_m, arrival_dwell_s : float
        Arrival: every drone within ``arrival_tolerance_m`` (m) of its goal
        for ``arrival_dwell_s`` (s, node clock).
    on_arrival : str
        ``hold`` (default, the behaviour before the lifecycle): keep planning
        and streaming the goal, so the drones still keep out of the people's
        way; ``land``: ``notify_setpoints_stop``, then ``land`` every drone.
    on_shutdown : str
        On SIGINT/SIGTERM or an internal error the node stops streaming and
        calls ``notify_setpoints_stop`` for every streamed drone (the
        high-level commander then holds it); ``land`` also lands them.
    land_duration_s : float
        Descent time (s) of a ``land`` (``on_arrival`` / ``on_shutdown``).
    human_pose_topics : list of str
        Pose topic per person, ``"<person>=<topic>"`` (e.g.
        ``"h1=/mocap/h1/pose"``); a person not listed uses ``/<person>/pose``.
        Unknown persons and a person or topic given twice are errors.
    certify_delay_s : float
        TEST HOOK: sleep this long (s) before every agent's best responses
        (a slow certifier).  Keep 0 in real use.
    decompose : bool
        Solve each cycle's reachable-interaction components as separate
        OCPs (exact: their solutions together are the joint plan; pairs
        that cannot interact within the horizon get no constraint rows); a
        failed component falls back alone (see
        :mod:`potgame_planner.receding`, "Components").  False = one joint OCP.
        ``max_solve_time_s`` then caps each component's solve, and no
        component starts after the cycle has spent it (skipped: falls back);
        a group of agents met for the first time is built inside its first
        solve.
    decompose_primary_max_agents : int
        With ``decompose``: a component of more decision agents than this
        skips ``backend`` and is solved by ``fallback_backend`` alone, with
        the whole ``max_solve_time_s`` (0 = every component tries
        ``backend`` first).  For altro in a swarm: each component shape
        compiles a library of its own, in the background while IPOPT plans
        (seconds for 1-4 drones, 80 s for swarm_eight's eight, no reasonable
        time for sixteen), and a build queued behind a huge one waits for it.
    decompose_build_shapes : bool
        With ``decompose``: at start, build the component OCPs of every group
        shape (``potgame prebuild``'s shapes, of any size: the larger ones
        than ``decompose_primary_max_agents`` with the fallback backend
        they are solved with; the others with both backends) before the
        first plan.  Otherwise a shape's OCP is built in the
        first cycle that meets it: with altro's libraries cached that is
        still 0.1-0.5 s (the symbolic problem, the IPOPT stand-in and
        fallback), so that cycle is late.  Costs start-up time (measured
        in docs/scaling.md); the libraries themselves come from the cache
        (``potgame prebuild``) or compile in the background as usual.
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
    keepout_margin_m: float = field(default=0.25, metadata=_doc(
        "added to every keep-out cylinder radius in the planner (m)", "double"))
    backend: str = field(default="altro", metadata=_doc(
        "solver backend ipopt|fatrop|altro (empty: the scenario's)", "string"))
    fallback_backend: str = field(default="ipopt", metadata=_doc(
        "re-solve with this backend when the first one fails (empty: none)", "string"))
    tol: float = field(default=1e-4, metadata=_doc(
        "solver KKT tolerance of the receding solves (0: the scenario's)", "double"))
    max_iter: int = field(default=0, metadata=_doc(
        "solver iteration cap (0: the scenario's)", "integer"))
    max_solve_time_s: float = field(default=0.1, metadata=_doc(
        "wall-time cap of one cycle's solve, both attempts (s, 0 = none)", "double"))
    warm_start: bool = field(default=True, metadata=_doc(
        "warm-start from the previous plan shifted by the elapsed steps", "bool"))
    certify: bool = field(default=True, metadata=_doc(
        "certify every adopted plan in flight (best-response Nash gap, between solves)",
        "bool"))
    certify_tol: float = field(default=1e-3, metadata=_doc(
        "relative Nash-gap tolerance of the certificate", "double"))
    certify_fresh_start: bool = field(default=False, metadata=_doc(
        "certificate: best responses also from a fresh start, not only from the plan",
        "bool"))
    human_model: str = field(default="bounded", metadata=_doc(
        "bounded (humans keep their observed speed/heading) | game (paper) | exogenous "
        "(constant-velocity obstacles)", "string"))
    horizon_steps: int = field(default=0, metadata=_doc(
        "planning horizon in steps of the scenario's dt (0: the scenario's)", "integer"))
    evasive_fallback: bool = field(default=True, metadata=_doc(
        "no solved plan and people near: fly the clearance-keeping rigid evasion, not "
        "tail/hover", "bool"))
    evasion_window_s: float = field(default=3.0, metadata=_doc(
        "evasive fallback: how far ahead (s) candidates are scored", "double"))
    escape_check_s: float = field(default=0.3, metadata=_doc(
        "evasive fallback: refuse a plan that leaves no escape this far (s) along it "
        "(0 = off)", "double"))
    evade_stopping_people: bool = field(default=True, metadata=_doc(
        "evasion and escape check: every walking person may also stop where they are", "bool"))
    escape_turn_deg: float = field(default=135.0, metadata=_doc(
        "escape check: a walking person may also turn by up to this much (deg, 0 = no)",
        "double"))
    escape_speed_mps: float = field(default=1.5, metadata=_doc(
        "escape check: a walking person may also speed up to this (m/s, 0 = no)", "double"))
    escape_standing_people: bool = field(default=False, metadata=_doc(
        "escape check: a standing person may also start walking (escape_speed_mps, within "
        "escape_standing_turn_deg of their heading)", "bool"))
    escape_standing_turn_deg: float = field(default=45.0, metadata=_doc(
        "escape check: a standing person's start within this much (deg) of their heading",
        "double"))
    evasion_checked: bool = field(default=True, metadata=_doc(
        "evasion: prefer a safe candidate that passes the escape check itself", "bool"))
    evasion_trapped_robust: bool = field(default=True, metadata=_doc(
        "checked evasion: no candidate passes the escape check -> fly the one with the "
        "most clearance under every hypothesis", "bool"))
    evasion_per_group: bool = field(default=True, metadata=_doc(
        "evasion: each rigid group (drones joined by rods, or one drone) its own velocity",
        "bool"))
    evasion_graded_margin: bool = field(default=True, metadata=_doc(
        "evasion: no candidate clear by the full margin -> try half of it, then the "
        "drone radius", "bool"))
    drone_radius_m: float = field(default=0.06, metadata=_doc(
        "the drones' horizontal body radius (m): the evasion's last clearance", "double"))
    evasive_guess: bool = field(default=False, metadata=_doc(
        "a failed solve is retried once from the evasive plan as initial guess", "bool"))
    human_speed_tol_mps: float = field(default=0.1, metadata=_doc(
        "bounded: predicted human speed in [estimate, estimate + this] (m/s)", "double"))
    human_turn_rate_max: float = field(default=0.0, metadata=_doc(
        "bounded: largest predicted human turn rate (rad/s)", "double"))
    human_lookahead_s: float = field(default=0.0, metadata=_doc(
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
    human_filter_tau_s: float = field(default=0.05, metadata=_doc(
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
    command_interface: str = field(default="standard", metadata=_doc(
        "setpoint message types: standard (trajectory_msgs/geometry_msgs, this project's "
        "simulator) | crazyswarm2 (crazyflie_interfaces FullState/Position)", "string"))
    solve_delay_s: float = field(default=0.0, metadata=_doc(
        "TEST HOOK: extra sleep in every solve (s); keep 0", "double"))
    takeoff_below_m: float = field(default=0.1, metadata=_doc(
        "a drone measured below this height (m) starts on the floor: take off to the "
        "scenario start height first (0 = never)", "double"))
    takeoff_duration_s: float = field(default=2.5, metadata=_doc(
        "take-off duration (s)", "double"))
    takeoff_tolerance_m: float = field(default=0.1, metadata=_doc(
        "take-off done: every drone within this of its start position (m)", "double"))
    arrival_tolerance_m: float = field(default=0.1, metadata=_doc(
        "arrival: every drone within this of its goal (m) ...", "double"))
    arrival_dwell_s: float = field(default=0.5, metadata=_doc(
        "... for this long (s)", "double"))
    on_arrival: str = field(default="hold", metadata=_doc(
        "hold (keep planning and streaming the goal) | land (notify_setpoints_stop, land)",
        "string"))
    on_shutdown: str = field(default="hold", metadata=_doc(
        "SIGINT/SIGTERM/internal error: notify_setpoints_stop, then hold | land", "string"))
    land_duration_s: float = field(default=3.0, metadata=_doc(
        "descent time of a land (s)", "double"))
    human_pose_topics: List[str] = field(default_factory=list, metadata=_doc(
        "pose topic per person, \"<person>=<topic>\" (others: /<person>/pose)",
        "string_array"))
    certify_delay_s: float = field(default=0.0, metadata=_doc(
        "TEST HOOK: extra sleep before every agent's best responses (s); keep 0", "double"))
    decompose: bool = field(default=False, metadata=_doc(
        "solve the interaction components as separate OCPs (exact)", "bool"))
    decompose_primary_max_agents: int = field(default=0, metadata=_doc(
        "decompose: components of more agents than this are solved by fallback_backend "
        "alone (0 = no limit)", "integer"))
    decompose_build_shapes: bool = field(default=False, metadata=_doc(
        "decompose: build every group shape's component OCPs (both backends) before "
        "the first plan, not in the cycle a shape first appears", "bool"))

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
                # repr() for odd keys: the message must stay one line
                shown = key if isinstance(key, str) and key.isidentifier() else repr(key)
                raise PlannerConfigError(f"{prefix}{shown}", "unknown parameter (known: "
                                         f"{', '.join(known)})")
            values[key] = _check_kind(f"{prefix}{key}", value, known[key].metadata["kind"])
        cfg = cls(**values)
        cfg.validate(where)
        return cfg

    def validate(self, where: str = "") -> "PlannerConfig":
        """Check every field; raise :class:`PlannerConfigError` naming the bad one."""
        prefix = f"{where}." if where else ""
        for f in fields(self):
            name = f"{prefix}{f.name}"
            value = _check_kind(name, getattr(self, f.name), f.metadata["kind"])
            rule = _RULES.get(f.name)
            if rule is not None:
                value = rule(name, value)
            object.__setattr__(self, f.name, value)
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
        if self.decompose_build_shapes and not self.decompose:
            raise PlannerConfigError(f"{prefix}decompose_build_shapes",
                                     "needs decompose: true (shapes are the components' "
                                     "groups)")
        if self.decompose_primary_max_agents and not (
                self.decompose and self.fallback_backend
                and self.fallback_backend != self.backend):
            raise PlannerConfigError(f"{prefix}decompose_primary_max_agents",
                                     "needs decompose: true and a fallback_backend other "
                                     "than backend (it solves the larger components)")
        return self


_E = PlannerConfigError
#: A ROS 2 integer parameter is int64: the largest value one can hold.
INT64_MAX = 2 ** 63 - 1


def _names(name: str, value, error=_E) -> list:
    """A list of non-empty names (tuples and arrays too), as ``list`` of ``str``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)):
        raise error(name, f"expected a list of names, got {value!r}")
    return [check.text(f"{name}[{i}]", v, nonempty=True, error=error)
            for i, v in enumerate(value)]


_KINDS = {
    "string": lambda n, v: check.text(n, v, error=_E),
    "bool": lambda n, v: check.boolean(n, v, error=_E),
    "integer": lambda n, v: check.integer(n, v, minimum=-INT64_MAX - 1, maximum=INT64_MAX,
                                          error=_E),
    "double": lambda n, v: check.number(n, v, error=_E),
    "string_array": _names,
    "double_array": lambda n, v: check.vector(n, v, error=_E),
}


def _check_kind(name: str, value, kind: str):
    """Type-check one field value (ints for floats ok; tuples for lists ok)."""
    return _KINDS[kind](name, value)


def _positive(n, v):
    return check.number(n, v, above=0, error=_E)


def _nonneg(n, v):
    return check.number(n, v, minimum=0, error=_E)


def _streaming_rate(n, v):
    def error(field_name, message):
        return _E(field_name, f"{message} (Crazyflie streaming minimum, Hz)")
    return check.number(n, v, minimum=10, error=error)


def _weights(size):
    def rule(n, v):
        return check.vector(n, v, size, minimum=0, error=_E) if v else v
    return rule


def _one_of(options):
    return lambda n, v: check.choice(n, v, options, error=_E)


def _backend(n, v):
    # the live registry, as SolverSettings checks it: a backend registered after
    # this module was imported is accepted here too
    return check.choice(n, v, ("",) + tuple(backend_names()), error=_E)


# Per-field value rules beyond the type (the kind in the field's metadata).
_RULES = {
    **{name: _positive for name in (
        "period_s", "pose_timeout_s", "certify_tol", "human_filter_tau_s", "evasion_window_s",
        "max_setpoint_speed_mps", "max_setpoint_accel_mps2")},
    **{name: _nonneg for name in (
        "tol", "keepout_margin_m", "max_solve_time_s", "human_speed_tol_mps",
        "human_turn_rate_max", "human_min_speed_mps", "solve_delay_s", "certify_delay_s",
        "human_lookahead_s", "escape_check_s", "escape_turn_deg", "escape_speed_mps",
        "escape_standing_turn_deg",
        "drone_radius_m",
        "human_lookahead_min_speed_mps")},
    "setpoint_rate_hz": _streaming_rate,
    # each disc is a constraint row per drone, person and step
    "human_lookahead_points": lambda n, v: check.integer(n, v, minimum=1, maximum=100,
                                                        error=_E),
    "max_iter": lambda n, v: check.integer(n, v, minimum=0, maximum=INT64_MAX, error=_E),
    # 1000 steps: a 100-s horizon at the 0.1-s step, far past any use
    "horizon_steps": lambda n, v: check.integer(n, v, minimum=0, maximum=1000, error=_E),
    "decompose_primary_max_agents": lambda n, v: check.integer(n, v, minimum=0,
                                                              maximum=INT64_MAX, error=_E),
    "backend": _backend,
    "fallback_backend": _backend,
    "command": _one_of(COMMANDS),
    "command_interface": _one_of(COMMAND_INTERFACES),
    "human_model": _one_of(HUMAN_MODELS),
    "human_Q": _weights(4),
    "human_R": _weights(2),
    "human_Qf": _weights(4),
    "takeoff_below_m": _nonneg,
    "arrival_dwell_s": _nonneg,
    **{name: _positive for name in ("takeoff_duration_s", "takeoff_tolerance_m",
                                    "arrival_tolerance_m", "land_duration_s")},
    "on_arrival": _one_of(HANDOVER_ACTIONS),
    "on_shutdown": _one_of(HANDOVER_ACTIONS),
}


def pose_topic_overrides(name: str, entries) -> dict:
    """``["h1=/mocap/h1/pose", ...]`` as ``{"h1": "/mocap/h1/pose"}``; errors name the entry.

    Checks the form only (a name, ``=``, an absolute topic; no name or topic
    twice); which names are persons is the scenario's to say.
    """
    out, topics = {}, set()
    for i, entry in enumerate(entries):
        where = f"{name}[{i}]"
        person, sep, topic = entry.partition("=")
        person, topic = person.strip(), topic.strip()
        if not sep or not person or not topic.startswith("/") or " " in topic:
            raise _E(where, f"expected \"<person>=/<topic>\", got {entry!r}")
        if person in out:
            raise _E(where, f"person {person!r} given twice")
        if topic in topics:
            raise _E(where, f"topic {topic!r} given twice")
        out[person] = topic
        topics.add(topic)
    return out


_RULES["human_pose_topics"] = lambda n, v: (pose_topic_overrides(n, v), v)[1]
