"""An independent best-response check, and the random swarm games it is run on.

Test helper (not collected by pytest), also used by
``scripts/certificate_swarm_benchmark.py``.  The check shares nothing with
:mod:`potgame_planner.certificate` or :mod:`potgame_planner.ocp` beyond the
game's own definitions (each agent's dynamics, cost and bounds, the
constraints' expressions): for every agent it writes that agent's own OCP
from scratch (the others' trajectories as numbers), evaluates the candidate's
cost and feasibility itself, and solves the OCP with IPOPT warm-started at the
candidate.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Mapping

import casadi as ca
import numpy as np

from potgame_planner import Game
from potgame_planner.constraints import INPUT, STATE
from potgame_planner.costs import StageView
from potgame_planner.examples import circle_swap
from potgame_planner.scenario import parse_scenario


@dataclass
class IndependentVerdict:
    """Outcome of :func:`independent_check`.

    Attributes
    ----------
    certified : bool
        The candidate is feasible, every best response solved, and the largest
        relative gap is at most ``tol``.
    max_relative_gap : float
        ``max_i (J_i(candidate) - J_i(best response)) / max(1, |J_i|)``
        (``inf`` if a best response failed).
    violation : float
        The candidate's largest violation of dynamics, bounds, constraints.
    gaps, statuses : dict name -> float / str
    """

    certified: bool
    max_relative_gap: float
    violation: float
    gaps: Dict[str, float]
    statuses: Dict[str, str]


def _agent_problem(game: Game, me: str, x0, goals, states, inputs):
    """Agent ``me``'s own OCP with the others fixed: (z, cost, g, lbg, ubg, lbz, ubz)."""
    T, agent = game.horizon, game.agent(me)
    n, m = agent.dynamics.state_dim, agent.dynamics.input_dim
    X = ca.SX.sym("X", n, T + 1)
    U = ca.SX.sym("U", m, T)
    f = agent.dynamics.discrete(game.dt)
    goal = {a: ca.DM(np.asarray(goals[a], float)) for a in game.names}

    def stage_x(k):
        return {a: X[:, k] if a == me else ca.DM(np.asarray(states[a][k], float))
                for a in game.names}

    def stage_u(k):
        return {a: U[:, k] if a == me else ca.DM(np.asarray(inputs[a][k], float))
                for a in game.names}

    cost = sum(agent.cost.running(StageView(stage_x(k), stage_u(k), goal, me)) for k in range(T))
    cost += agent.cost.terminal(StageView(stage_x(T), None, goal, me))
    g, lbg, ubg = [X[:, 0] - np.asarray(x0[me], float)], [np.zeros(n)], [np.zeros(n)]
    for k in range(T):
        g.append(X[:, k + 1] - f(X[:, k], U[:, k]))
        lbg.append(np.zeros(n))
        ubg.append(np.zeros(n))
    for c in game.constraints:
        if me not in c.agents:
            continue
        steps = range(1, T + 1) if c.stage == STATE else range(T)
        for k in steps:
            e = ca.vec(c.expr(stage_x(k), stage_u(k) if c.stage == INPUT else None))
            g.append(e)
            lbg.append(np.zeros(e.numel()) if c.equality else np.full(e.numel(), -np.inf))
            ubg.append(np.zeros(e.numel()))
    xlo, xhi = agent.state_bounds()
    ulo, uhi = agent.input_bounds()
    lbz = np.concatenate([np.full(n, -np.inf), np.tile(xlo, T), np.tile(ulo, T)])
    ubz = np.concatenate([np.full(n, np.inf), np.tile(xhi, T), np.tile(uhi, T)])
    z = ca.vertcat(ca.vec(X), ca.vec(U))
    return z, cost, ca.vertcat(*g), np.concatenate(lbg), np.concatenate(ubg), lbz, ubz


def _own_point(states, inputs, me):
    return np.concatenate([np.asarray(states[me], float).ravel(),
                           np.asarray(inputs[me], float).ravel()])


def _violation(z, g, lbg, ubg, lbz, ubz) -> float:
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(g))):
        return float("inf")
    return float(np.max(np.r_[lbg - g, g - ubg, lbz - z, z - ubz, 0.0]))


def own_cost_and_violation(game: Game, x0, goals, states, inputs, me: str):
    """Agent ``me``'s cost and largest violation on joint trajectories: (float, float)."""
    z, cost, g, lbg, ubg, lbz, ubz = _agent_problem(game, me, x0, goals, states, inputs)
    z0 = _own_point(states, inputs, me)
    J, g0 = (np.asarray(v, float).ravel() for v in ca.Function("own", [z], [cost, g])(z0))
    return float(J[0]), _violation(z0, g0, lbg, ubg, lbz, ubz)


def independent_check(game: Game, x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
                      states: Mapping[str, np.ndarray], inputs: Mapping[str, np.ndarray],
                      tol: float = 1e-4, feasibility_tol: float = 1e-5) -> IndependentVerdict:
    """Is the candidate ``(states, inputs)`` a GNE by per-agent best responses?

    Parameters
    ----------
    states, inputs : mapping name -> ndarray (T+1, n_i) / (T, m_i)
        The candidate's trajectories.
    tol : float
        Relative gap tolerance.
    feasibility_tol : float
        Largest violation of the candidate still called feasible.
    """
    gaps, statuses, rel, violation = {}, {}, [], 0.0
    for me in game.names:
        z, cost, g, lbg, ubg, lbz, ubz = _agent_problem(game, me, x0, goals, states, inputs)
        # z stacks the columns of X (n, T+1) then of U (m, T): the rows of states, inputs.
        z0 = _own_point(states, inputs, me)
        fun = ca.Function("own", [z], [cost, g])
        J0, g0 = (np.asarray(v, float).ravel() for v in fun(z0))
        violation = max(violation, _violation(z0, g0, lbg, ubg, lbz, ubz))
        solver = ca.nlpsol("independent_br", "ipopt", {"x": z, "f": cost, "g": g},
                           {"print_time": False, "error_on_fail": False,
                            "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-9,
                                      "max_iter": 1000}})
        res = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=lbg, ubg=ubg)
        statuses[me] = solver.stats()["return_status"]
        Jbr, gbr = (np.asarray(v, float).ravel() for v in fun(res["x"]))
        br_viol = _violation(np.asarray(res["x"], float).ravel(), gbr, lbg, ubg, lbz, ubz)
        if solver.stats()["success"] and br_viol <= feasibility_tol:
            gaps[me] = float(J0[0] - Jbr[0])
            rel.append(gaps[me] / max(1.0, abs(float(J0[0]))))
        else:
            gaps[me] = float("nan")
            rel.append(np.inf)
    worst = float(max(rel))
    ok = bool(violation <= feasibility_tol and worst <= tol)
    return IndependentVerdict(ok, worst, violation, gaps, statuses)


# ------------------------------------------------------------------ games
def unicycle_circle(n_agents: int, rng: np.random.Generator, horizon: int = 50,
                    radius: float = 2.0, position: float = 0.1, heading: float = 0.1):
    """``n_agents`` unicycles on a circle swapping to the antipodes, starts perturbed.

    :func:`potgame_planner.examples.circle_swap` with ``rng`` (only the game is
    shared with the library; the checking code above is written separately).
    Returns ``(game, x0, goals)``.
    """
    return circle_swap(n_agents, horizon, radius, rng, position, heading)


def drones_with_people(rng: np.random.Generator, pairs: int = 4, horizon: int = 5):
    """``2 * pairs`` drones carrying rods (rod_two_humans-style) past two people.

    Each pair is cf1/cf2 of ``rod_two_humans.yaml`` (same weights, bounds,
    0.5 m rod, 1.2 m/s), the pairs in lanes 1.2 m apart, every drone keeping
    0.3 m from every other and out of both people's cylinders; starts drawn so
    the keep-out and separation constraints can be active within the horizon.
    Returns ``(game, x0, goals)``.
    """
    drone = {"dynamics": "integrator", "dim": 6, "Q": [1] * 6, "R": [1] * 6,
             "Qf": [100, 100, 100, 10, 10, 10], "u_min": [-1.2] * 3 + [-1.0] * 3,
             "u_max": [1.2] * 3 + [1.0] * 3}
    agents, drones, rods = [], [], []
    for p in range(pairs):
        lane = 1.2 * (p - (pairs - 1) / 2)
        start = np.array([-1.5, lane, 1.0]) + rng.uniform(-0.15, 0.15, 3)
        pair = []
        for side in (-0.25, 0.25):
            name = f"cf{len(drones) + 1}"
            pos = start + [0.0, side, 0.0]
            agents.append({"name": name, **drone, "x0": [*pos, 0, 0, 0],
                           "goal": [2.0, lane + side, 1.0, 0, 0, 0]})
            drones.append(name)
            pair.append(name)
        rods.append(pair)
    for name, x, y, heading in (("h1", -0.2, -1.3, np.pi / 2), ("h2", -0.5, 1.3, -np.pi / 2)):
        x, y = np.array([x, y]) + rng.uniform(-0.3, 0.3, 2)
        agents.append({"name": name, "dynamics": "human", "height": 1.0,
                       "x0": [x, y, 1.0, heading], "goal": [x, -2.5 * np.sign(y), 1.0, heading],
                       "Q": [0.1, 0.1, 0, 0], "R": [1, 1], "Qf": [1, 1, 0, 0],
                       "u_min": [0.0, -2.0], "u_max": [1.5, 2.0]})
    cons = [{"type": "fixed_distance", "agents": pair, "distance": 0.5, "dims": [0, 1, 2]}
            for pair in rods]
    cons += [{"type": "cylinder_clearance", "agents": drones, "around": ["h1", "h2"],
              "radius": 0.6324555320, "height": 2.0},
             {"type": "min_distance", "agents": drones, "distance": 0.3, "dims": [0, 1, 2]},
             {"type": "min_distance", "agents": ["h1", "h2"], "distance": 0.3, "dims": [0, 1]},
             {"type": "max_speed", "agents": drones, "speed": 1.2, "dims": [0, 1, 2]}]
    spec = parse_scenario({"name": "drones_with_people", "dt": 0.1, "horizon": horizon,
                           "agents": agents, "constraints": cons})
    return spec.game(), spec.x0, spec.goals
