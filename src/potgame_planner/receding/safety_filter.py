"""The evasive last resort: a rigid translation away from people who do not yield.

When a cycle has no solved plan (infeasible, timeout, too late, a drone
already inside a keep-out), hovering in place is the wrong answer to a
person walking toward the drones: people do not yield, so a hovering drone
is walked into.  :func:`choose_evasion` instead picks one horizontal
velocity for all the drones it is given (so a rod pair moves as one rigid
body; the planner asks once per rigid group, each later group kept apart
from the paths chosen before, ``obstacles``), among a fan of directions
and speeds plus standing still, by predicting every person at constant velocity over
``window_s`` and every drone along an acceleration-limited ramp from its
current velocity to the candidate:

1. a candidate that reaches the arena's wall (if there is an arena) stops
   there: from the first time any drone would leave the box, the whole
   group holds its last position inside (rigidly), so a long window never
   "escapes" through a wall and a drone parked against a wall is still
   checked against the people walking toward it;
2. among candidates that keep every drone out of every (inflated) keep-out
   over the whole window, the one that ends closest to the goals wins, so
   the evasion keeps making progress when it can;
3. if none does, the one that enters a keep-out latest wins (it buys the
   most time for the next cycles' solves), ties broken by the least total
   penetration into the keep-outs over the window (the quickest way out
   when the drones are inside one already: every candidate then "enters"
   at once, and the worst-case clearance, set by the present, ties them
   all).

Three refinements (issue 9, session 4): ``relax`` (no candidate clear of
the margin-inflated keep-outs -> the same choice with smaller radii, down
to physical contact, before the latest-entry rule: once the drones are
inside the margin, every candidate "enters at once"); ``hypotheses``
(other predictions of one person each, :func:`person_hypotheses`: turns,
speeding up; :attr:`Evasion.escapable` says whether each has an escape of
its own, which the planner's escape check requires); ``accept`` (the
planner asks whether a candidate still leaves that escape once flown).

Scoring by the window's minimum clearance alone (the first version) let
the drones run ahead of a group walking slightly faster than they fly:
the gap closes slowly, so the worst clearance over the window looked
acceptable while stepping out of the group's way was the only escape.

:func:`evasive_plan` turns the choice into a :class:`~potgame_planner.setpoints.Plan`
over the planner's horizon (drones on the ramp, people on their
constant-velocity prediction), which the planner streams and warm-starts
from like a solved plan.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..setpoints import Plan


@dataclass(frozen=True)
class Person:
    """A person as the evasion predicts them (constant velocity).

    Attributes
    ----------
    position : ndarray (2,)
        Horizontal position (m, world).
    velocity : ndarray (2,)
        Horizontal velocity (m/s, world).
    radius : float
        Keep-out radius the drones' centres must stay outside (m, margin included).
    """

    position: np.ndarray
    velocity: np.ndarray
    radius: float


@dataclass(frozen=True)
class Evasion:
    """The chosen rigid velocity and how it scored.

    Attributes
    ----------
    velocity : ndarray (3,)
        Common target velocity of every drone (m/s, world; ``z`` component 0).
    clearance_m : float
        Smallest predicted drone-centre to keep-out distance over the window
        (m; < 0 = inside a keep-out at some time).
    safe : bool
        ``clearance_m >= 0``.
    violation_s : float
        When (s from now) the chosen motion first enters a keep-out
        (``inf`` if never within the window).
    escapable : bool
        Every hypothesis given to :func:`choose_evasion` has some candidate
        of its own that stays out of every keep-out over the window (``True``
        without hypotheses).
    relaxed_m : float
        By how much (m) every keep-out radius was reduced for the scores
        above (0 = the radii given; see ``relax`` of :func:`choose_evasion`).
    """

    velocity: np.ndarray
    clearance_m: float
    safe: bool
    violation_s: float = math.inf
    escapable: bool = True
    relaxed_m: float = 0.0


def ramp(v0: np.ndarray, v: np.ndarray, times: np.ndarray, accel: float) -> np.ndarray:
    """Displacement (m) of a point whose velocity ramps linearly from ``v0`` to ``v``.

    Parameters
    ----------
    v0, v : ndarray (..., d)
        Start and target velocity (m/s); leading dimensions broadcast.
    times : ndarray (J,)
        Times (s, >= 0) since the start.
    accel : float
        Acceleration bound (m/s^2) of the ramp (``inf`` = a jump).

    Returns
    -------
    ndarray (..., J, d)
    """
    v0, v = np.asarray(v0, float), np.asarray(v, float)
    dv = v - v0
    t_r = np.linalg.norm(dv, axis=-1, keepdims=True) / accel if math.isfinite(accel) \
        else np.zeros(dv.shape[:-1] + (1,))
    t = np.asarray(times, float)[:, None]                       # (J, 1)
    t_r = t_r[..., None, :]                                     # (..., 1, 1)
    v0e, dve, ve = v0[..., None, :], dv[..., None, :], v[..., None, :]
    in_ramp = t <= t_r
    safe_tr = np.where(t_r > 0, t_r, 1.0)
    during = v0e * t + 0.5 * dve * t ** 2 / safe_tr
    after = (v0e + 0.5 * dve) * t_r + ve * (t - t_r)
    return np.where(in_ramp, during, after)


def rigid_paths(positions: np.ndarray, velocities: np.ndarray, targets: np.ndarray,
                times: np.ndarray, accel: float,
                arena: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> np.ndarray:
    """Positions of the drones ramping to each candidate velocity, stopped at the arena.

    Parameters
    ----------
    positions, velocities : ndarray (D, 3)
        Each drone's position (m) and current velocity (m/s), world frame.
    targets : ndarray (C, 3)
        Candidate common velocities (m/s).
    times : ndarray (J,)
        Times (s) from now, increasing, ``times[0] = 0``.
    accel : float
        Ramp acceleration bound (m/s^2).
    arena : (ndarray (3,), ndarray (3,)), optional
        Lower and upper corner of the box (m).  From the first time any drone
        of a candidate would be outside, all of them hold the positions of
        the step before (a rigid stop at the wall).  "Outside" is judged by
        where the drone would come to rest braking at ``accel`` from that
        step (``x + v |v| / (2 accel)`` per axis), not by where it is: a
        drone flying at 1.2 m/s needs 0.24 m (3 m/s^2) to stop, and a hold
        planned closer to the wall than that was flown through it (two
        campaign episodes: a body crossed the wall 0.1 m beyond the
        evasion's stop).  A drone that would already come to rest outside
        at ``times[0]`` is not moved back, and may move anywhere that takes
        that rest point no further out (its box is widened to it; else every
        candidate would stop at once and the drone could not evade at all).

    Returns
    -------
    ndarray (C, D, J, 3)
    """
    p, v0 = np.asarray(positions, float), np.asarray(velocities, float)
    cand = np.asarray(targets, float)
    disp = ramp(v0[None, :, :], np.broadcast_to(cand[:, None, :], (len(cand),) + v0.shape),
                times, accel)
    pos = p[None, :, None, :] + disp
    if arena is not None:
        lo, hi = (np.asarray(b, float) for b in arena)
        # where each drone would come to rest braking at ``accel`` from each step
        rest = pos
        if math.isfinite(accel):
            dv = cand[:, None, :] - v0[None, :, :]                          # (C, D, 3)
            t_r = np.linalg.norm(dv, axis=-1, keepdims=True) / accel        # (C, D, 1)
            frac = np.clip(np.asarray(times, float)[None, None, :, None]
                           / np.where(t_r > 0, t_r, 1.0)[:, :, None, :], 0.0, 1.0)
            vel = v0[None, :, None, :] + dv[:, :, None, :] * frac           # (C, D, J, 3)
            rest = pos + vel * np.abs(vel) / (2.0 * accel)
        lo = np.minimum(lo, rest[:, :, :1, :])                          # (C, D, 1, 3)
        hi = np.maximum(hi, rest[:, :, :1, :])
        inside = np.all((rest >= lo) & (rest <= hi), axis=(1, 3))       # (C, J)
        inside[:, 0] = True
        out = ~inside
        first_out = np.where(out.any(axis=1), np.argmax(out, axis=1), len(times))
        for c in np.flatnonzero(first_out < len(times)):
            j = first_out[c]
            pos[c, :, j:, :] = pos[c, :, j - 1:j, :]
    return pos


def person_hypotheses(velocity: np.ndarray, turn_deg: float, speed_mps: float,
                      min_speed_mps: float, heading: Optional[float] = None,
                      standing_turn_deg: Optional[float] = None) -> list:
    """Other velocities a person may switch to now (m/s, world), shape (2,) each.

    A person who walks (estimated speed at least ``min_speed_mps``) may
    turn by up to ``turn_deg`` either way (in steps of at most 45 deg), and
    may walk at up to ``speed_mps`` (the velocity estimate lags a person
    who speeds up or starts walking), in every one of those headings.  The
    constant-velocity estimate itself is not in the list.  A standing person
    has hypotheses only if their ``heading`` is given (the way they face, or
    last walked): they may start walking at ``speed_mps`` in every heading
    within ``standing_turn_deg`` (default ``turn_deg``) of it (people who
    stopped walk on; where else a standing person would go is not
    observable).

    Parameters
    ----------
    velocity : ndarray (2,)
        The estimated velocity (m/s).
    turn_deg : float
        Largest turn (deg, >= 0; 0 = none).
    speed_mps : float
        Largest speed (m/s; at most the estimate = no speed-up).
    min_speed_mps : float
        Below this estimated speed the person stands.
    heading : float, optional
        A standing person's heading (rad, world); None = no hypotheses for
        a standing person.
    standing_turn_deg : float, optional
        A standing person's largest turn (deg, >= 0); None = ``turn_deg``.

    Returns
    -------
    list of ndarray (2,)
    """
    v = np.asarray(velocity, float)
    s = float(np.hypot(*v))
    standing = s < min_speed_mps or s == 0.0
    if standing and (heading is None or speed_mps <= 0.0):
        return []
    base = heading if standing else math.atan2(v[1], v[0])
    if standing and standing_turn_deg is not None:
        turn_deg = standing_turn_deg
    steps = int(math.ceil(turn_deg / 45.0 - 1e-9)) if turn_deg > 0 else 0
    turns = [0.0] + [sign * turn_deg * k / steps for k in range(1, steps + 1)
                     for sign in (1.0, -1.0)]
    speeds = [speed_mps] if standing else [s] + ([speed_mps] if speed_mps > s else [])
    out = []
    for a in turns:
        for sp in speeds:
            if not standing and a == 0.0 and sp == s:
                continue                    # the estimate itself
            th = base + math.radians(a)
            out.append(np.array([sp * math.cos(th), sp * math.sin(th)]))
    return out


def candidate_velocities(speed: float, directions: int = 16,
                         fractions: Sequence[float] = (1.0, 0.5)) -> np.ndarray:
    """Standing still plus ``directions`` headings at each speed fraction, shape (C, 3)."""
    out = [np.zeros(3)]
    for f in fractions:
        for j in range(directions):
            a = 2 * math.pi * j / directions
            out.append(np.array([f * speed * math.cos(a), f * speed * math.sin(a), 0.0]))
    return np.array(out)


def choose_evasion(drones: Mapping[str, np.ndarray], velocities: Mapping[str, np.ndarray],
                   goals: Mapping[str, np.ndarray], people: Sequence[Person], speed: float,
                   accel: float, window_s: float, dt: float,
                   arena: Optional[Tuple[np.ndarray, np.ndarray]] = None,
                   hypotheses: Sequence[Tuple[int, Person]] = (),
                   relax: Sequence[float] = (),
                   accept: Optional[Callable[[np.ndarray], bool]] = None,
                   tries: int = 8, robust: bool = False, drone_gap: float = 0.0,
                   obstacles: Optional[np.ndarray] = None) -> Evasion:
    """Choose the common evasive velocity of the drones (see the module docstring).

    Parameters
    ----------
    drones, velocities, goals : mapping name -> ndarray (3,)
        Each drone's position (m), current velocity (m/s) and goal position (m).
    people : sequence of Person
    speed : float
        Largest candidate speed (m/s).
    accel : float
        Acceleration bound of the ramp to the candidate velocity (m/s^2).
    window_s, dt : float
        Prediction window and its time step (s).
    arena : (ndarray (3,), ndarray (3,)), optional
        Lower and upper corner of the box every drone must stay in (m).
    hypotheses : sequence of (int, Person)
        Other predictions: ``(i, q)`` = ``people`` with entry ``i`` replaced
        by ``q`` (e.g. that person turns).  :attr:`Evasion.escapable` says
        whether each has a safe candidate.
    relax : sequence of float
        Radius reductions (m, increasing) tried in turn while no candidate
        is safe: already inside the margin of a keep-out, every candidate
        "enters at once" and the full radii no longer tell a candidate that
        keeps most of the margin from one that touches the person; the
        first reduction with a safe candidate decides (``relaxed_m``).  If
        none has one, the choice is made with the full radii.
    accept : callable, optional
        ``accept(velocity) -> bool``, asked of the safe candidates in order of
        their progress to the goals (at most ``tries`` of them): the first
        accepted one wins (the planner asks whether the drones still have an
        escape once they fly it); if none is, the closest to the goals.
    tries : int
        At most this many candidates are asked.
    robust : bool
        With ``accept`` and ``hypotheses``: if no candidate asked is
        accepted (the drones are trapped: no flight leaves an escape under
        every hypothesis), the safe candidate with the largest worst
        clearance over the window under the predictions and every
        hypothesis wins, instead of the closest to the goals (which, near a
        person walking faster than the drones fly, leads toward where a
        turn catches them).
    drone_gap : float
        Smallest distance (m) between two drones' centres (0 = not checked).
        Every drone ramps from its own velocity to the common one, so drones
        that fly apart or toward each other keep doing so during the ramps:
        two drones flying at each other at 1.2 m/s, ramping at 3 m/s^2 to a
        common velocity across their line, close 0.68 m before their ramps
        end.  With a gap, a candidate that brings a pair
        closer than the gap (or closer than it is now, less 2 cm, if it is
        already closer) counts as entering a keep-out there.
    obstacles : ndarray (K, J, 3), optional
        Paths of other drones (m, world) at the window's times
        (:func:`evasion_times`; e.g. groups whose evasion is already chosen,
        :func:`evasion_paths`): with ``drone_gap``, every drone keeps that
        gap from each of them as from the others of its group.

    Returns
    -------
    Evasion
    """
    if accept is not None:
        # the relaxation levels ask about the same candidates again, and the
        # answer does not depend on the radii: ask each once
        asked: Dict[tuple, bool] = {}
        ask = accept

        def accept(v):
            key = tuple(np.round(v, 12))
            if key not in asked:
                asked[key] = bool(ask(v))
            return asked[key]
    full = _choose(drones, velocities, goals, people, speed, accel, window_s, dt, arena,
                   hypotheses, accept, tries, robust, drone_gap, obstacles)
    for r in ([] if full.safe else relax):
        ev = _choose(drones, velocities, goals, [_shrunk(q, r) for q in people], speed, accel,
                     window_s, dt, arena, [(i, _shrunk(q, r)) for i, q in hypotheses],
                     accept, tries, robust, drone_gap, obstacles)
        if ev.safe:
            return dataclasses.replace(ev, relaxed_m=float(r))
    return full


def _shrunk(person: Person, by: float) -> Person:
    return Person(person.position, person.velocity, person.radius - by)


def _choose(drones, velocities, goals, people, speed, accel, window_s, dt, arena, hypotheses,
            accept, tries, robust=False, drone_gap=0.0, obstacles=None) -> Evasion:
    """:func:`choose_evasion` with the radii given (no relaxation)."""
    names = list(drones)
    p = np.array([drones[n] for n in names], float)                 # (D, 3)
    v0 = np.array([velocities[n] for n in names], float)            # (D, 3)
    g = np.array([goals[n] for n in names], float)                  # (D, 3)
    cand = candidate_velocities(speed)                              # (C, 3)
    times = evasion_times(window_s, dt)                             # (J,)
    # every drone ramps to the same candidate velocity: (C, D, J, 3)
    pos = rigid_paths(p, v0, cand, times, accel, arena)
    # one distance table for every person entry, nominal and hypothetical
    per = _entry_clearance(pos, list(people) + [q for _, q in hypotheses], times)  # (C, J, E)
    n = len(people)
    clear = per[:, :, :n].min(axis=2) if n else np.full(per.shape[:2], np.inf)
    if drone_gap > 0 and len(names) > 1:
        clear = np.minimum(clear, _pair_clearance(pos, drone_gap))
    if drone_gap > 0 and obstacles is not None and len(obstacles):
        clear = np.minimum(clear, _obstacle_clearance(pos, np.asarray(obstacles, float),
                                                      drone_gap))
    escapable = True
    if hypotheses:
        # per hypothesis: the window's worst clearance of the others (each replaced
        # entry once) and of the hypothetical person, per candidate
        worst = per.min(axis=1)                                      # (C, E)
        others = {i: np.delete(worst[:, :n], i, axis=1).min(axis=1, initial=np.inf)
                  for i in {i for i, _ in hypotheses}}
        rows = np.array([i for i, _ in hypotheses])
        own = worst[:, n:]                                           # (C, K)
        # the worst over the window of min(a, b) is min(worst a, worst b)
        per_hyp = np.minimum(np.stack([others[i] for i in rows], axis=1), own)   # (C, K)
        escapable = bool(np.all((per_hyp >= 0).any(axis=0)))
    clearance = clear.min(axis=1)
    first_bad = _first_entry(clear)
    progress = np.linalg.norm(pos[:, :, -1, :] - g[None], axis=-1).sum(axis=1)
    safe = clearance >= 0
    if safe.any():
        idx = np.flatnonzero(safe)
        order = idx[np.argsort(progress[idx], kind="stable")]
        best = int(order[0])
        if accept is not None:
            chosen = next((int(j) for j in order[:tries] if accept(cand[j].copy())), None)
            if chosen is not None:
                best = chosen
            elif robust and hypotheses:
                worst = np.minimum(per_hyp.min(axis=1), clearance)           # (C,)
                best = int(idx[np.argmax(worst[idx])])
    else:
        # the latest entry buys the next solves the most time; among equally late
        # ones (e.g. all at once: the drones are inside already) the least total
        # penetration over the window, i.e. the quickest way out
        latest = np.flatnonzero(first_bad == first_bad.max())
        penetration = np.clip(-clear[latest], 0.0, None).sum(axis=1)
        best = int(latest[np.argmin(penetration)])
    c = float(clearance[best])
    when = math.inf if first_bad[best] >= len(times) else float(times[first_bad[best]])
    return Evasion(cand[best].copy(), c, c >= 0, when, escapable)


def _entry_clearance(pos: np.ndarray, people: Sequence[Person], times: np.ndarray) -> np.ndarray:
    """Smallest drone-centre to keep-out distance per candidate, time and person, (C, J, H).

    ``pos`` (C, D, J, 3): the candidates' drone paths.
    """
    if not people:
        return np.zeros(pos.shape[:1] + pos.shape[2:3] + (0,))
    hp = np.array([h.position for h in people], float)              # (H, 2)
    hv = np.array([h.velocity for h in people], float)
    hr = np.array([h.radius for h in people], float)
    hpos = hp[None, :, :] + times[:, None, None] * hv[None, :, :]   # (J, H, 2)
    hx, hy = hpos[None, None, :, :, 0], hpos[None, None, :, :, 1]   # (1, 1, J, H)
    C, D, J = pos.shape[:3]
    out = np.empty((C, J, len(people)))
    # the nearest drone by squared distance, then one sqrt (sqrt is monotone, so
    # this equals the smallest distance exactly); a few candidates at a time, so
    # the (c, D, J, H) temporaries stay small: whole-table temporaries of a swarm
    # (8 drones, 60 person entries: 4 MB each) cost more in page faults than in
    # arithmetic
    step = max(1, _CHUNK_ELEMENTS // max(1, D * J * len(people)))
    for a in range(0, C, step):
        block = pos[a:a + step]
        dx = block[:, :, :, None, 0] - hx                              # (c, D, J, H)
        dy = block[:, :, :, None, 1] - hy
        dx *= dx
        dy *= dy
        dx += dy
        dx.min(axis=1, out=out[a:a + step])
    np.sqrt(out, out=out)
    out -= hr
    return out


_CHUNK_ELEMENTS = 16384
"""Elements (float64) of one block of :func:`_entry_clearance`'s temporaries (128 kB)."""


PAIR_SLACK_M = 0.02
"""How much closer (m) than now a pair already inside the drone gap may come (noise)."""


def _pair_clearance(pos: np.ndarray, gap: float) -> np.ndarray:
    """Per candidate and time, the smallest drone-pair distance less its allowance, (C, J).

    ``pos`` (C, D, J, 3).  A pair's allowance is ``gap``, or its distance now
    less :data:`PAIR_SLACK_M` if that is smaller (a pair already closer than
    the gap must not close further, else every candidate "enters at once").
    """
    i, j = np.triu_indices(pos.shape[1], 1)
    return _gap_deficit(pos[:, i] - pos[:, j], gap)                # pairs: (C, P, J, 3)


def _obstacle_clearance(pos: np.ndarray, others: np.ndarray, gap: float) -> np.ndarray:
    """:func:`_pair_clearance` between every drone of ``pos`` (C, D, J, 3) and every
    path of ``others`` (K, J, 3), shape (C, J)."""
    diff = pos[:, :, None] - others[None, None]                       # (C, D, K, J, 3)
    return _gap_deficit(diff.reshape(len(pos), -1, *diff.shape[3:]), gap)


def _gap_deficit(diff: np.ndarray, gap: float) -> np.ndarray:
    """``diff`` (C, P, J, 3): per candidate and time, the smallest distance of the P
    pairs less each one's allowance (:func:`_pair_clearance`), shape (C, J)."""
    d = np.sqrt(np.einsum("cpjk,cpjk->cpj", diff, diff))            # (C, P, J)
    return (d - np.minimum(gap, d[:, :, :1] - PAIR_SLACK_M)).min(axis=1)


def evasion_times(window_s: float, dt: float) -> np.ndarray:
    """The evasion's prediction times (s from now), ``0, dt, ..., window_s``, shape (J,)."""
    return np.arange(0.0, window_s + 1e-9, dt)


def evasion_paths(positions: np.ndarray, velocities: np.ndarray, velocity: np.ndarray,
                  accel: float, window_s: float, dt: float,
                  arena: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> np.ndarray:
    """The drones' paths (m) flying the evasion ``velocity``, shape (D, J, 3).

    ``positions``, ``velocities`` (D, 3); the times of :func:`evasion_times`;
    the same ramps and wall stop as the evasion's prediction
    (:func:`rigid_paths`), e.g. as ``obstacles`` of another group's choice.
    """
    return rigid_paths(positions, velocities, np.asarray(velocity, float)[None, :],
                       evasion_times(window_s, dt), accel, arena)[0]


def _first_entry(clear: np.ndarray) -> np.ndarray:
    """Index of the first time step inside a keep-out per candidate (J = never), shape (C,)."""
    bad = clear < 0
    return np.where(bad.any(axis=1), np.argmax(bad, axis=1), clear.shape[1])


def evasive_plan(t0: float, dt: float, steps: int, drones: Mapping[str, np.ndarray],
                 velocities: Mapping[str, np.ndarray], velocity: np.ndarray, accel: float,
                 humans: Mapping[str, np.ndarray], human_speeds: Mapping[str, float],
                 arena: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> Plan:
    """The evasion as a plan over ``steps`` steps (same layout as a solved plan).

    Parameters
    ----------
    t0, dt : float
        Time of state 0 and step length (s).
    steps : int
        Number of steps T.
    drones : mapping name -> ndarray (6,)
        Drone states ``[px, py, pz, roll, pitch, yaw]`` now; attitude held.
    velocities : mapping name -> ndarray (3,)
        Current drone velocities (m/s), start of the ramp.
    velocity : ndarray (3,)
        The common target velocity (:attr:`Evasion.velocity`).
    accel : float
        Ramp acceleration bound (m/s^2).
    humans : mapping name -> ndarray (4,)
        Human states ``[px, py, r, theta]`` now; predicted straight on.
    human_speeds : mapping name -> float
        Their speeds (m/s).
    arena : (ndarray (3,), ndarray (3,)), optional
        The box the drones stop at (:func:`rigid_paths`).

    Returns
    -------
    Plan
        Drone inputs are the step-average velocities (the integrator's
        inputs), so the plan's states follow from its inputs exactly.
    """
    times = dt * np.arange(steps + 1)
    states: Dict[str, np.ndarray] = {}
    inputs: Dict[str, np.ndarray] = {}
    names = list(drones)
    paths = rigid_paths(np.array([np.asarray(drones[n], float)[:3] for n in names]),
                        np.array([velocities[n] for n in names], float),
                        np.asarray(velocity, float)[None, :], times, accel,
                        arena)[0] if names else None
    for i, n in enumerate(names):
        x = np.asarray(drones[n], float)
        X = np.repeat(x[None, :], steps + 1, axis=0)
        X[:, :3] = paths[i]
        U = np.zeros((steps, x.size))
        U[:, :3] = np.diff(X[:, :3], axis=0) / dt
        states[n], inputs[n] = X, U
    for h, x in humans.items():
        x = np.asarray(x, float)
        v = float(human_speeds[h])
        X = np.repeat(x[None, :], steps + 1, axis=0)
        X[:, 0] += v * math.cos(x[3]) * times
        X[:, 1] += v * math.sin(x[3]) * times
        U = np.zeros((steps, 2))
        U[:, 0] = v
        states[h], inputs[h] = X, U
    return Plan(t0, dt, states, inputs)
