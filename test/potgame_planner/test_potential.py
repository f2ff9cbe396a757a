"""Theorem 2 structure: the potential's gradient is each agent's own cost gradient."""
import casadi as ca
import numpy as np
import pytest

from potgame_planner import (Agent, CustomCost, Game, NotAPotentialGameError, PotentialOCP,
                             QuadraticCost, build_potential, check_potential_structure,
                             human, integrator, pairwise_min_distance, unicycle)


def _mixed_game():
    agents = [
        Agent("a", unicycle(), QuadraticCost([1, 2, 0.5], [1, 3], [10, 10, 0])),
        Agent("b", integrator(6), QuadraticCost([1] * 6, [2] * 6, [5] * 6)),
        Agent("c", human(), QuadraticCost([0.3, 0.1, 0, 0], [1, 1], [1, 1, 0, 0])),
    ]
    return Game(agents, pairwise_min_distance(["a", "c"], 0.3), dt=0.1, horizon=4)


def test_potential_gradient_equals_own_cost_gradient_at_random_points():
    game = _mixed_game()
    pot = build_potential(game)
    x = ca.SX.sym("x", game.state_dim)
    u = ca.SX.sym("u", game.input_dim)
    g = ca.SX.sym("g", game.state_dim)
    xs, us = game.state_slices(), game.input_slices()
    rng = np.random.default_rng(0)
    for a in game.agents:
        n = a.name
        dP = ca.Function("dP", [x, u, g], [ca.gradient(pot.running(x, u, g), x)[xs[n]],
                                           ca.gradient(pot.running(x, u, g), u)[us[n]],
                                           ca.gradient(pot.terminal(x, g), x)[xs[n]]])
        dL = ca.Function("dL", [x, u, g], [ca.gradient(pot.agent_running[n](x, u, g), x)[xs[n]],
                                           ca.gradient(pot.agent_running[n](x, u, g), u)[us[n]],
                                           ca.gradient(pot.agent_terminal[n](x, g), x)[xs[n]]])
        for _ in range(5):
            args = (rng.normal(size=game.state_dim), rng.normal(size=game.input_dim),
                    rng.normal(size=game.state_dim))
            for lhs, rhs in zip(dP(*args), dL(*args)):
                assert np.allclose(np.asarray(lhs), np.asarray(rhs), atol=1e-12)
                assert np.any(np.asarray(rhs) != 0)   # not trivially zero


def test_potential_is_the_sum_of_costs():
    game = _mixed_game()
    pot = build_potential(game)
    rng = np.random.default_rng(1)
    x, u, g = (rng.normal(size=game.state_dim), rng.normal(size=game.input_dim),
               rng.normal(size=game.state_dim))
    total = sum(float(pot.agent_running[n](x, u, g)) for n in game.names)
    assert float(pot.running(x, u, g)) == pytest.approx(total, rel=1e-12)


def test_agent_costs_of_trajectories_are_each_agents_sum_over_the_horizon():
    game = _mixed_game()
    pot = build_potential(game)
    rng = np.random.default_rng(2)
    T = game.horizon
    X, U = rng.normal(size=(game.state_dim, T + 1)), rng.normal(size=(game.input_dim, T))
    g = rng.normal(size=game.state_dim)
    by_hand = [sum(float(pot.agent_running[n](X[:, k], U[:, k], g)) for k in range(T))
               + float(pot.agent_terminal[n](X[:, T], g)) for n in game.names]
    assert np.allclose(pot.agent_costs(X, U, g), by_hand, rtol=1e-12, atol=0.0)
    assert len(set(by_hand)) == len(game.names)         # distinct: the order is checked
    # another horizon length gets its own function (built on first use)
    assert np.allclose(pot.agent_costs(X[:, :3], U[:, :2], g),
                       [sum(float(pot.agent_running[n](X[:, k], U[:, k], g)) for k in range(2))
                        + float(pot.agent_terminal[n](X[:, 2], g)) for n in game.names],
                       rtol=1e-12, atol=0.0)


def _coupled_game():
    def coupled(view):
        # Agent a wants to stay close to agent b's x position: not own-only.
        return ca.sumsqr(view.u_own) + (view.x_own[0] - view.x["b"][1]) ** 2
    agents = [Agent("a", unicycle(), CustomCost(coupled)),
              Agent("b", unicycle(), QuadraticCost([1, 1, 0], [1, 1], [1, 1, 0]))]
    return Game(agents, (), dt=0.1, horizon=3)


def test_coupled_cost_rejected_naming_agent_and_variable():
    with pytest.raises(NotAPotentialGameError) as err:
        check_potential_structure(_coupled_game())
    msg = str(err.value)
    assert "'a'" in msg and "'b'" in msg and "state[1] (py)" in msg and "running" in msg


def test_coupled_terminal_and_input_dependencies_are_named():
    def term(view):
        return ca.sumsqr(view.x_own - view.x["b"])
    def run(view):
        return ca.sumsqr(view.u["b"])
    game = Game([Agent("a", integrator(2), CustomCost(lambda v: ca.sumsqr(v.u_own), term)),
                 Agent("b", integrator(2), CustomCost(run))], (), dt=0.1, horizon=2)
    with pytest.raises(NotAPotentialGameError) as err:
        check_potential_structure(game)
    assert "terminal" in str(err.value) and "'b'" in str(err.value)
    game2 = Game([Agent("a", integrator(2), CustomCost(lambda v: ca.sumsqr(v.u_own))),
                  Agent("b", integrator(2), CustomCost(lambda v: ca.sumsqr(v.u["a"])))],
                 (), dt=0.1, horizon=2)
    with pytest.raises(NotAPotentialGameError, match=r"agent 'b'.*agent 'a'.*input\[0\]"):
        check_potential_structure(game2)


def test_potential_ocp_refuses_non_potential_game():
    with pytest.raises(NotAPotentialGameError):
        PotentialOCP(_coupled_game())


def test_own_variable_custom_cost_is_accepted():
    game = Game([Agent("a", integrator(2), CustomCost(lambda v: ca.sumsqr(v.u_own)
                                                      + ca.sumsqr(v.x_own - v.goal_own)))],
                (), dt=0.1, horizon=3)
    check_potential_structure(game)
