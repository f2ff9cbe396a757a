"""Iterative best response on small two-agent games with known answers."""
import numpy as np
import pytest

from potgame_planner import (Agent, Game, QuadraticCost, SolverSettings, integrator,
                             pairwise_min_distance)
from potgame_planner.baselines.ibr import IBRSettings, IterativeBestResponse
from potgame_planner.certificate import EquilibriumCertifier

DT, T = 0.1, 12
Q, R, QF = np.array([1.0, 1.0]), np.array([0.5, 0.5]), np.array([20.0, 20.0])


def _game(distance, u_max):
    agents = [Agent(n, integrator(2), QuadraticCost(Q, R, QF), u_min=[-u_max] * 2,
                    u_max=[u_max] * 2) for n in ("a", "b")]
    return Game(agents, pairwise_min_distance(["a", "b"], distance), dt=DT, horizon=T)


def lq_solution(x0, goal):
    """The agent's own unconstrained LQ trajectory, from its QP's KKT system (numpy).

    Decision vector ``z = (x_1..x_T, u_0..u_{T-1})``; dynamics
    ``x_{k+1} = x_k + dt u_k`` as equality constraints.
    """
    n, nx = 2, 2 * T
    H = np.zeros((2 * nx, 2 * nx))
    c = np.zeros(2 * nx)
    A = np.zeros((nx, 2 * nx))
    b = np.zeros(nx)
    for k in range(T):
        w = QF if k == T - 1 else Q                  # weight on x_{k+1}
        H[k * n:(k + 1) * n, k * n:(k + 1) * n] = np.diag(w)
        c[k * n:(k + 1) * n] = -w * goal
        H[nx + k * n:nx + (k + 1) * n, nx + k * n:nx + (k + 1) * n] = np.diag(R)
        A[k * n:(k + 1) * n, k * n:(k + 1) * n] = np.eye(n)
        A[k * n:(k + 1) * n, nx + k * n:nx + (k + 1) * n] = -DT * np.eye(n)
        if k:
            A[k * n:(k + 1) * n, (k - 1) * n:k * n] = -np.eye(n)
    b[:n] = x0
    z = np.linalg.solve(np.block([[H, A.T], [A, np.zeros((nx, nx))]]),
                        np.concatenate([-c, b]))
    return np.vstack([x0, z[:nx].reshape(T, n)]), z[nx:2 * nx].reshape(T, n)


def _sep(sol):
    return float(np.min(np.linalg.norm(sol.states["a"][1:] - sol.states["b"][1:], axis=1)))


def test_ibr_matches_the_decoupled_lq_equilibrium():
    game = _game(0.3, u_max=10.0)                    # far apart, bounds never reached
    x0 = {"a": np.array([0.0, 0.0]), "b": np.array([0.0, 3.0])}
    goals = {"a": np.array([1.0, 0.0]), "b": np.array([1.5, 3.5])}
    ibr = IterativeBestResponse(game, SolverSettings(tol=1e-10))
    sol = ibr.solve(x0, goals)
    assert sol.success, ibr.last_stats
    # Decoupled: sweep 1 finds each agent's optimum, sweep 2 confirms it.
    assert sol.iterations == 2
    for n in ("a", "b"):
        X, U = lq_solution(x0[n], goals[n])
        assert np.max(np.abs(sol.states[n] - X)) < 1e-6
        assert np.max(np.abs(sol.inputs[n] - U)) < 1e-6
    cert = EquilibriumCertifier(game, SolverSettings(tol=1e-10)).certify(sol, x0, goals)
    assert cert.certified and abs(cert.nash_gap) < 1e-6, cert.summary()


@pytest.fixture(scope="module")
def blocked():
    """Agent b's initial guess parks on a's start, so a's first best response is
    infeasible (a can move at most 0.1 m per step, less than the 0.5 m distance)."""
    game = _game(0.5, u_max=1.0)
    x0 = {"a": np.array([0.0, 0.0]), "b": np.array([0.0, 1.5])}
    goals = {"a": np.array([1.0, 0.0]), "b": np.array([-1.0, 1.5])}
    states = {"a": np.tile(x0["a"], (T + 1, 1)), "b": np.tile(x0["a"], (T + 1, 1))}
    states["b"][0] = x0["b"]
    inputs = {n: np.zeros((T, 2)) for n in ("a", "b")}
    return game, x0, goals, (states, inputs)


def test_an_infeasible_best_response_is_counted_and_recovered_from(blocked):
    game, x0, goals, initial = blocked
    ibr = IterativeBestResponse(game, SolverSettings())
    sol = ibr.solve(x0, goals, initial=initial)
    assert ibr.last_stats["best_response_failures"]["a"] >= 1
    assert ibr.last_stats["best_response_failures"]["b"] == 0
    assert sol.success, ibr.last_stats
    assert _sep(sol) >= 0.5 - 1e-4 and sol.max_violation <= 1e-5
    cert = EquilibriumCertifier(game, SolverSettings(), tol=1e-4).certify(sol, x0, goals)
    assert cert.certified, cert.summary()


def test_iteration_cap_is_a_failure_not_a_success(blocked):
    game, x0, goals, initial = blocked
    ibr = IterativeBestResponse(game, SolverSettings(), IBRSettings(max_sweeps=1))
    sol = ibr.solve(x0, goals, initial=initial)
    assert not sol.success
    assert sol.status == "max_sweeps"
    assert ibr.last_stats["sweeps"] == 1


def test_ibr_settings_are_validated():
    with pytest.raises(ValueError, match="max_sweeps"):
        IBRSettings(max_sweeps=0).validate()
    with pytest.raises(ValueError, match="tol"):
        IBRSettings(tol=0.0).validate()
