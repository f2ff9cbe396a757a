"""The game the planner solves: :class:`PlanningProblem` and :func:`build_problem`."""
from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..backends import backend_spec
from ..constraints import ArenaBounds
from ..game import Game
from ..scenario import ScenarioSpec, is_person
from ..settings import SolverSettings
from .config import PlannerConfig, PlannerConfigError
from .lookahead import LookaheadClearance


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
    arena : (ndarray (3,), ndarray (3,)) or None
        The box every planned drone must stay in (intersection of the
        scenario's ``arena`` constraints on them), for the fallbacks.
    large_settings : SolverSettings or None
        With ``decompose_primary_max_agents``: the fallback backend's settings
        with the whole wall-time cap, for the components larger than it.
    primary_max_agents : int
        ``decompose_primary_max_agents`` (0 = no limit).
    start_input_bounds : dict name -> (lo, hi) or None
        With ``human_model: exogenous``: each person's inputs pinned as at
        the start of a flight (top speed, straight on), so that ``decompose``
        builds the start's component OCPs with people as fixed data (a
        person's reach, and so the groups, depend on that speed; the top
        speed gives the largest); else None (the agents' own boxes).
    """

    drones: tuple
    humans: tuple
    spec: ScenarioSpec
    game: Game
    settings: SolverSettings
    fallback_settings: Optional[SolverSettings] = None
    arena: Optional[tuple] = None
    start_input_bounds: Optional[dict] = None
    large_settings: Optional[SolverSettings] = None
    primary_max_agents: int = 0


def drone_arena(game: Game, drones) -> Optional[tuple]:
    """The box (lower, upper corner, m) all ``drones`` must stay in, or None.

    The intersection of the game's :class:`ArenaBounds` over ``x, y, z`` of
    the drones (components ``0, 1, 2``: a drone's position).
    """
    lo, hi = np.full(3, -np.inf), np.full(3, np.inf)
    found = False
    for c in game.constraints:
        if isinstance(c, ArenaBounds) and c.a in drones:
            for i, d in enumerate(c.dims):
                lo[d], hi[d] = max(lo[d], c.lower[i]), min(hi[d], c.upper[i])
            found = True
    return (lo, hi) if found else None


def build_problem(spec: ScenarioSpec, config: PlannerConfig) -> PlanningProblem:
    """Turn a scenario and a validated config into the :class:`PlanningProblem`.

    Raises
    ------
    PlannerConfigError
        Names that are not drones/humans of the scenario, agents the
        planner cannot measure, ...
    """
    cfg = config
    drones_all = [a.name for a in spec.drones]
    humans_all = [a.name for a in spec.people]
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
        if is_person(a):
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
            if cfg.human_model == "exogenous" and sum(n in humans for n in names) >= 2:
                # two people's predictions are data: a row between them is a
                # constant, and a violated constant (their straight-line paths
                # crossing) would make the whole OCP infeasible
                cons.extend(dataclasses.replace(c, agents=list(pair))
                            for pair in itertools.combinations(names, 2)
                            if not (pair[0] in humans and pair[1] in humans))
                continue
        elif not names:
            continue
        if c.type == "cylinder_clearance":
            if not around:
                continue
            c = dataclasses.replace(c, radius=float(c.radius) + cfg.keepout_margin_m)
        cons.append(dataclasses.replace(c, agents=names,
                                        around=around if c.around is not None else None))
    pspec = dataclasses.replace(spec, agents=agents, constraints=cons,
                                horizon=cfg.horizon_steps or spec.horizon)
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
    settings.max_wall_time_s = cfg.max_solve_time_s
    large = None
    if cfg.decompose_primary_max_agents:
        # validated: decompose with a fallback_backend other than backend
        large = _attempt(settings, "fallback_backend", backend=cfg.fallback_backend)
    fallback = None
    if cfg.fallback_backend and cfg.fallback_backend != settings.backend:
        # the cap covers the cycle: each attempt gets half of it
        settings.max_wall_time_s = cfg.max_solve_time_s / 2
        fallback = _attempt(settings, "fallback_backend", backend=cfg.fallback_backend)
    settings = _attempt(settings, "backend")
    start = None
    if cfg.human_model == "exogenous":
        start = {}
        for h in humans:
            lo, hi = (np.asarray(b, float) for b in game.agent(h).input_bounds())
            u = np.array([hi[0], min(max(0.0, lo[1]), hi[1])])    # [speed, turn rate]
            start[h] = (u, u.copy())
    return PlanningProblem(drones, humans, pspec, game, settings, fallback,
                           drone_arena(game, drones), start, large,
                           cfg.decompose_primary_max_agents)


def _attempt(settings: SolverSettings, key: str, **changes) -> SolverSettings:
    """One attempt's settings: ``settings`` with ``changes``, validated.

    A wall-time cap the attempt's backend cannot enforce is reported in the
    planner's terms (``max_solve_time_s``) before the solver settings refuse it.
    """
    backend = changes.get("backend", settings.backend)
    if settings.max_wall_time_s > 0 and not backend_spec(backend).enforces_wall_time:
        raise PlannerConfigError("max_solve_time_s", f"gives the {key} attempt solver."
                                 f"max_wall_time_s = {settings.max_wall_time_s:g} s, which the "
                                 f"{backend} backend cannot enforce (set max_solve_time_s: 0 "
                                 f"or another {key})")
    out = dataclasses.replace(settings, **changes)          # validates
    out.validate()
    return out
