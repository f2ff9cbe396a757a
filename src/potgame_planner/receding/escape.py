"""The escape check and the evasive last resort of :class:`~.planner.RecedingPlanner`.

:class:`EscapeMixin` holds the planner's methods that decide, after a
solve, whether a plan leaves the drones an escape from the people (the
escape check, with :func:`.safety_filter.person_hypotheses`), and that fly
the rigid evasion of :mod:`.safety_filter` instead (a refused plan, a
failed solve, a failed component).  The geometry (candidate velocities,
ramps, clearances) is in :mod:`.safety_filter`; this module knows the
planner's state: its configuration, the people's estimators, the last
setpoints and the arena.

The mixin needs these attributes of the planner: ``config``
(:class:`~.config.PlannerConfig`), ``drones``, ``humans`` (names),
``keepout`` (name -> keep-out radius, m), ``drone_gap_m`` (the smallest
distance between two drones, m; 0 = none), ``rods`` ((drones, length)
pairs: the rigid groups of ``evasion_per_group``), ``estimators`` (name ->
:class:`~potgame_planner.estimation.HumanEstimator`), ``goals`` (name ->
ndarray (6,), world), ``dt`` (s), ``horizon`` (steps), ``evasion_arena``
(the arena inset by :data:`WALL_OVERSHOOT_M` and the body radius, or
``None``), ``_last_setpoints`` (name -> Setpoint), ``counters``, and the
mode fields ``_active``, ``_hover``, ``_mode``, ``_reason``.
"""
from __future__ import annotations

import numpy as np

from ..setpoints import Plan, sample
from .safety_filter import (Evasion, Person, choose_evasion, evasion_paths, evasive_plan,
                            person_hypotheses)

WALL_OVERSHOOT_M = 0.1
"""How far (m) a drone may overshoot an evasion's stop at an arena wall (horizontal)."""


class EscapeMixin:
    """The escape check and the evasion (methods of :class:`~.planner.RecedingPlanner`)."""

    def _evade(self, now: float, reason: str, x0) -> None:
        """Fly the rigid evasion of :mod:`.safety_filter` (all drones, one velocity)."""
        self._active, ev = self._evasion(now, x0)
        self._hover = None
        self._mode = "evade"
        self._reason = (f"{reason}; evading at {np.linalg.norm(ev.velocity):.2f} m/s, "
                        f"predicted clearance {ev.clearance_m:+.3f} m")

    def _refuse_without_escape(self, now: float, plan: Plan, x0) -> bool:
        """Evade instead of adopting ``plan`` if it leaves the drones no escape.

        Where the plan has the drones ``escape_check_s`` from now, some
        evasion candidate must keep them out of every keep-out of the
        people's constant-velocity predictions (from that time on, over
        ``evasion_window_s``).  If none does but evading now does, the
        planner evades now (call with the lock held).  If evading now is not
        safe either, it still evades when that enters a keep-out later than
        the plan's best escape does (time bought for the next cycles to find
        a way out); otherwise it keeps the solved plan.  Returns whether it
        evaded.
        """
        cfg = self.config
        if not (cfg.evasive_fallback and cfg.escape_check_s > 0 and self.humans):
            return False
        ok, later, t = self._escapable_along(plan, now, x0, detail=True)
        if ok:
            return False
        evasion, ev = self._evasion(now, x0)
        if not ev.safe and not ev.violation_s > (t - now) + later.violation_s:
            self.counters["no_escape_kept"] += 1     # the plan holds out at least as long
            return False
        self.counters["no_escape_refused"] += 1
        self._active, self._hover, self._mode = evasion, None, "evade"
        self._reason = (f"plan refused: no escape {t - now:.2f} s along it (keep-out entered "
                        f"after {later.violation_s:.2f} s at best); evading at "
                        f"{np.linalg.norm(ev.velocity):.2f} m/s"
                        + ("" if ev.safe else f" (keep-out entered after "
                                              f"{ev.violation_s:.2f} s)"))
        return True

    def _escapable_along(self, plan: Plan, now: float, x0, detail: bool = False):
        """Whether the drones, ``escape_check_s`` along ``plan``, still have an escape.

        Returns the verdict, or with ``detail`` ``(verdict, Evasion, time)``.
        """
        t = min(now + self.config.escape_check_s, plan.end)
        ahead = {d: sample(plan, d, t) for d in self.drones}
        later = self._escape_later(x0, t - now, ahead)
        ok = later.safe and later.escapable
        return (ok, later, t) if detail else ok

    def _escape_later(self, x0, ahead_s: float, ahead) -> Evasion:
        """The best escape from the plan's setpoints ``ahead`` (``ahead_s`` from now).

        Checked against the constant-velocity people and, with
        ``escape_turn_deg`` / ``escape_speed_mps``, against every
        hypothesis of :func:`.safety_filter.person_hypotheses` of one
        person at a time (that person switches now; the others walk on):
        the next cycles re-plan once a switch is seen, so each hypothesis
        needs an escape of its own.  Returns the constant-velocity
        :class:`Evasion` (``escapable``: every hypothesis has an escape).
        """
        cfg = self.config
        pos = {d: sp.position for d, sp in ahead.items()}
        vel = {d: sp.velocity for d, sp in ahead.items()}
        # half the margin: a plan may touch its keep-outs (to solver tolerance),
        # and from the boundary of the full margin no escape is ever "strictly" clear
        margin = 0.5 * cfg.keepout_margin_m
        people, hypotheses = self._predictions(x0, ahead_s, margin, hypotheses=True)
        groups = self._rigid_groups(list(pos)) if cfg.evasion_per_group else []
        if len(groups) > 1:         # each group needs an escape, as it would evade
            return _combined([ev for _, ev in self._choose_per_group(groups, pos, vel, people,
                                                                     hypotheses)])
        return self._choose_evasion(pos, vel, people, hypotheses)

    def _people(self, x0, ahead_s: float = 0.0, margin: float | None = None) -> list:
        """Every person as the evasion predicts them, ``ahead_s`` (s) from the poses ``x0``.

        ``margin`` (m) is added to each keep-out radius (default ``keepout_margin_m``).
        """
        return self._predictions(x0, ahead_s, margin)[0]

    def _predictions(self, x0, ahead_s: float = 0.0, margin: float | None = None,
                     hypotheses: bool = False):
        """:meth:`_people`, and with ``hypotheses`` the escape check's other predictions.

        Returns
        -------
        people : list of Person
            Per person: walking on at the estimate, then (``evade_stopping_people``,
            walking) stopped where they are.
        others : list of (int, Person)
            Each hypothesis of :func:`.safety_filter.person_hypotheses` with the
            index in ``people`` of the walking-on entry it replaces (the others
            walk on); empty without ``hypotheses`` or when ``escape_turn_deg``
            and ``escape_speed_mps`` are off.
        """
        cfg = self.config
        margin = cfg.keepout_margin_m if margin is None else margin
        people, others = [], []
        for h in self.humans:
            p, v = np.asarray(x0[h][:2], float), self.estimators[h].velocity.copy()
            r = self.keepout.get(h, 0.0) + margin
            walking_on = len(people)
            people.append(Person(p + ahead_s * v, v, r))
            if cfg.evade_stopping_people and float(np.linalg.norm(v)) > 0.0:
                people.append(Person(p, np.zeros(2), r))    # ... or stops where they are
            if hypotheses:
                heading = self.estimators[h].heading if cfg.escape_standing_people else None
                for w in person_hypotheses(v, cfg.escape_turn_deg, cfg.escape_speed_mps,
                                           cfg.human_min_speed_mps, heading,
                                           cfg.escape_standing_turn_deg):
                    others.append((walking_on, Person(p + ahead_s * w, w, r)))
        return people, others

    def _choose_evasion(self, positions, velocities, people, hypotheses=(), relax=(),
                        accept=None, robust=False, drone_gap=0.0, obstacles=None):
        cfg = self.config
        goals = {d: self.goals[d][:3] for d in positions}
        return choose_evasion(positions, velocities, goals, people, cfg.max_setpoint_speed_mps,
                              cfg.max_setpoint_accel_mps2, cfg.evasion_window_s, self.dt,
                              self.evasion_arena, hypotheses, relax, accept, robust=robust,
                              drone_gap=drone_gap, obstacles=obstacles)

    def _evasion_relax(self) -> tuple:
        """The evasion's radius reductions (m, :func:`.safety_filter.choose_evasion`).

        With ``evasion_graded_margin``: down to the escape check's half
        margin, then to the drones' body radius (contact), so a drone already
        inside the full margin still keeps as much as it can.
        """
        cfg = self.config
        if not cfg.evasion_graded_margin:
            return ()
        m = cfg.keepout_margin_m
        return tuple(sorted({m - 0.5 * m, m - min(cfg.drone_radius_m, m)} - {0.0}))

    def _evasion(self, now: float, x0, drones=None, humans=None, stop: bool = False):
        """The evasive plan from the initial states ``x0`` and its :class:`Evasion`.

        ``drones``, ``humans``: the agents it moves and predicts (default
        all; the evasion keeps out of *every* person's keep-out either way);
        ``stop``: velocity zero instead of the evasion's choice.
        """
        cfg = self.config
        drones = self.drones if drones is None else drones
        humans = self.humans if humans is None else humans
        vel = {d: (self._last_setpoints[d].velocity if d in self._last_setpoints
                   else np.zeros(3)) for d in drones}
        pos = {d: np.asarray(x0[d][:3], float) for d in drones}
        groups = self._rigid_groups(drones) if cfg.evasion_per_group and not stop else []
        if len(groups) > 1:
            return self._group_evasion(now, x0, groups, humans, pos, vel)
        accept = None
        if cfg.evasion_checked and cfg.escape_check_s > 0 and set(drones) == set(self.drones):
            def accept(v):      # the evasion must leave the escape check's escape itself
                return self._escapable_along(evasive_plan(
                    now, self.dt, self.horizon, {d: x0[d] for d in drones}, vel, v,
                    cfg.max_setpoint_accel_mps2, {}, {}, self.evasion_arena), now, x0)
        hyps = ()
        if accept is not None and cfg.evasion_trapped_robust:
            people, hyps = self._predictions(x0, hypotheses=True)
        else:
            people = self._people(x0)
        # the evasion (not the escape check: a plan keeps its drones apart itself)
        # also keeps the drones apart during their ramps to the common velocity
        ev = None if stop or not drones else self._choose_evasion(
            pos, vel, people, hyps, relax=self._evasion_relax(), accept=accept,
            robust=cfg.evasion_trapped_robust, drone_gap=self.drone_gap_m)
        speeds = {h: self.estimators[h].speed for h in humans}
        plan = evasive_plan(now, self.dt, self.horizon, {d: x0[d] for d in drones},
                            vel, np.zeros(3) if ev is None else ev.velocity,
                            cfg.max_setpoint_accel_mps2, {h: x0[h] for h in humans}, speeds,
                            self.evasion_arena)
        return plan, ev

    def _rigid_groups(self, drones) -> list:
        """``drones`` split into rigid groups: joined by rods (``rods``), else alone."""
        group = {d: {d} for d in drones}
        for pair, _ in self.rods:
            a, b = pair
            if a in group and b in group and group[a] is not group[b]:
                merged = group[a] | group[b]
                for d in merged:
                    group[d] = merged
        out, seen = [], set()
        for d in drones:                    # in the planner's drone order
            if d not in seen:
                members = [n for n in drones if n in group[d]]
                seen.update(members)
                out.append(members)
        return out

    def _choose_per_group(self, groups, pos, vel, people, hypotheses=(), relax=()) -> list:
        """Each rigid group's evasion (``evasion_per_group``), as ``[(group, Evasion)]``.

        The group closest to a keep-out now chooses first; each later one keeps
        ``drone_gap_m`` from the paths of those chosen before it (which in turn
        ignored it: the later group's choice is what keeps the pair apart).
        """
        cfg = self.config

        def danger(g):
            return min((float(np.linalg.norm(pos[d][:2] - q.position)) - q.radius
                        for d in g for q in people), default=np.inf)

        chosen, paths = [], []
        for g in sorted(groups, key=danger):
            gpos, gvel = {d: pos[d] for d in g}, {d: vel[d] for d in g}
            ev = self._choose_evasion(gpos, gvel, people, hypotheses, relax=relax,
                                      drone_gap=self.drone_gap_m,
                                      obstacles=np.concatenate(paths) if paths else None)
            paths.append(evasion_paths(np.array(list(gpos.values())),
                                       np.array(list(gvel.values())), ev.velocity,
                                       cfg.max_setpoint_accel_mps2, cfg.evasion_window_s,
                                       self.dt, self.evasion_arena))
            chosen.append((g, ev))
        return chosen

    def _group_evasion(self, now: float, x0, groups, humans, pos, vel):
        """:meth:`_evasion` with a velocity per rigid group (:meth:`_choose_per_group`).

        Returns the merged plan and the groups' :func:`_combined` Evasion.
        """
        cfg = self.config
        chosen = self._choose_per_group(groups, pos, vel, self._people(x0),
                                        relax=self._evasion_relax())
        speeds = {h: self.estimators[h].speed for h in humans}
        states, inputs = {}, {}
        for k, (g, ev) in enumerate(chosen):
            part = evasive_plan(now, self.dt, self.horizon, {d: x0[d] for d in g},
                                {d: vel[d] for d in g}, ev.velocity,
                                cfg.max_setpoint_accel_mps2,
                                {h: x0[h] for h in humans} if k == 0 else {},
                                speeds if k == 0 else {}, self.evasion_arena)
            states.update(part.states)
            inputs.update(part.inputs)
        names = [d for d in self.drones if d in states] + list(humans)   # the planner's order
        plan = Plan(now, self.dt, {n: states[n] for n in names}, {n: inputs[n] for n in names})
        return plan, _combined([ev for _, ev in chosen])


def _combined(evs) -> Evasion:
    """Several groups' evasions as one: safe (escapable) only if every one is; the
    smallest clearance, the earliest entry, the largest relaxation; the velocity
    of the first (the most endangered group's)."""
    return Evasion(evs[0].velocity, min(e.clearance_m for e in evs), all(e.safe for e in evs),
                   min(e.violation_s for e in evs), all(e.escapable for e in evs),
                   max(e.relaxed_m for e in evs))
