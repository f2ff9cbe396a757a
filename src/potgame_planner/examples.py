"""Runnable examples of the library API (the README shows them; tests run them).

``python -m potgame_planner.examples`` runs both and prints their summaries.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import (Agent, CustomCost, Game, PotentialOCP, QuadraticCost, SolverSettings, integrator,
               pairwise_min_distance, unicycle)
from .certificate import EquilibriumCertifier


def four_unicycles(backend: str = "ipopt"):
    """The paper's four-unicycle swap, written in code instead of YAML.

    Returns
    -------
    (Solution, Certificate)
    """
    corners = {"a1": (0, 0), "a2": (3, 0), "a3": (3, 3), "a4": (0, 3)}
    goals = {"a1": (3, 3), "a2": (0, 3), "a3": (0, 0), "a4": (3, 0)}
    agents = [Agent(name, unicycle(), QuadraticCost(Q=[1, 1, 0], R=[1, 1], Qf=[100, 100, 0]),
                    u_min=[-3, -3], u_max=[3, 3]) for name in corners]
    game = Game(agents, pairwise_min_distance(list(corners), 0.3), dt=0.1, horizon=50)
    x0 = {n: np.array([*p, np.arctan2(goals[n][1] - p[1], goals[n][0] - p[0])])
          for n, p in corners.items()}
    g = {n: np.array([*p, 0.0]) for n, p in goals.items()}

    ocp = PotentialOCP(game, SolverSettings(backend=backend))     # built once
    solution = ocp.solve(x0, g)                                   # solved many times
    certificate = EquilibriumCertifier(game).certify(solution, x0, g, ocp)
    return solution, certificate


def circle_swap(n_agents: int, horizon: int = 50, radius: float = 2.0, rng=None,
                position: float = 0.0, heading: float = 0.0):
    """``n_agents`` unicycles on a circle of ``radius`` (m) swapping to the antipodes.

    The four-unicycle weights and bounds, 0.3 m separation; agent ``i``
    starts at angle ``2 pi i / n`` facing the centre.  With ``rng``
    (``numpy.random.Generator``) each start is moved by U(-position,
    position) m per axis and its heading by U(-heading, heading) rad, drawn
    in agent order (position, then heading).

    Returns
    -------
    (Game, dict name -> x0 (3,), dict name -> goal (3,))
    """
    names = [f"a{i}" for i in range(n_agents)]
    agents = [Agent(n, unicycle(), QuadraticCost([1, 1, 0], [1, 1], [100, 100, 0]),
                    u_min=[-3, -3], u_max=[3, 3]) for n in names]
    game = Game(agents, pairwise_min_distance(names, 0.3), dt=0.1, horizon=horizon)
    x0, goals = {}, {}
    for i, n in enumerate(names):
        a = 2 * np.pi * i / n_agents
        p = radius * np.array([np.cos(a), np.sin(a)])
        goals[n] = np.array([-p[0], -p[1], 0.0])
        theta = a + np.pi
        if rng is not None:
            p = p + rng.uniform(-position, position, 2)
            theta += rng.uniform(-heading, heading)
        x0[n] = np.array([p[0], p[1], theta])
    return game, x0, goals


def custom_cost_crossing():
    """Two planar integrators with a custom (own-variable) cost crossing paths.

    Agent ``p`` pays for speed and for distance to its goal; agent ``q``
    additionally prefers to stay near the line y = 0.  Both costs read only
    the agent's own variables, so the game is a potential game.
    """
    def p_cost(view):
        return ca.sumsqr(view.u_own) + ca.sumsqr(view.x_own - view.goal_own)

    def q_cost(view):
        return ca.sumsqr(view.u_own) + 5 * view.x_own[1] ** 2

    def terminal(view):
        return 50 * ca.sumsqr(view.x_own - view.goal_own)

    agents = [Agent("p", integrator(2), CustomCost(p_cost, terminal), u_min=[-2, -2], u_max=[2, 2]),
              Agent("q", integrator(2), CustomCost(q_cost, terminal), u_min=[-2, -2], u_max=[2, 2])]
    game = Game(agents, pairwise_min_distance(["p", "q"], 0.4), dt=0.1, horizon=20)
    x0 = {"p": np.array([0.0, -0.05]), "q": np.array([1.0, 0.05])}
    goals = {"p": np.array([1.0, 0.0]), "q": np.array([0.0, 0.0])}
    ocp = PotentialOCP(game)
    solution = ocp.solve(x0, goals)
    return solution, EquilibriumCertifier(game).certify(solution, x0, goals, ocp)


def main() -> None:
    for name, fn in (("four_unicycles", four_unicycles), ("custom_cost_crossing",
                                                          custom_cost_crossing)):
        sol, cert = fn()
        print(f"== {name}\n{sol.summary()}\n{cert.summary()}")


if __name__ == "__main__":
    main()
