"""ALGAMES (the baseline game solver) on games whose equilibria are known.

1. Two decoupled single integrators whose shared min-distance constraint is
   inactive: the GNE is each agent's own equality-constrained QP solution,
   computed here independently from the KKT system with numpy.
2. Two single integrators whose straight paths would collide: the shared
   constraint is active; ALGAMES, the potential OCP and IBR must each return a
   certified equilibrium (best-response gap <= 1e-4) that keeps the distance.
"""
import numpy as np
import pytest

from potgame_planner import (Agent, Game, PotentialOCP, QuadraticCost, SolverSettings,
                             integrator, pairwise_min_distance)
from potgame_planner.baselines.algames import AlgamesSettings, AlgamesSolver
from potgame_planner.baselines.ibr import IterativeBestResponse
from potgame_planner.certificate import EquilibriumCertifier

DT, T = 0.1, 12
Q, R, QF = np.array([1.0, 1.0]), np.array([0.5, 0.5]), np.array([20.0, 20.0])


def _game(distance, u_max=None):
    agents = [Agent(n, integrator(2), QuadraticCost(Q, R, QF),
                    u_min=None if u_max is None else [-u_max] * 2,
                    u_max=None if u_max is None else [u_max] * 2) for n in ("a", "b")]
    return Game(agents, pairwise_min_distance(["a", "b"], distance), dt=DT, horizon=T)


def lq_solution(x0, goal):
    """Agent's own QP  min sum_k 1/2|x_k-g|_Q^2 + 1/2|u_k|_R^2 + 1/2|x_T-g|_Qf^2,
    x_{k+1} = x_k + dt u_k, solved from its KKT system (numpy only).

    Returns states (T+1, 2) and inputs (T, 2).
    """
    n = 2
    nx, nu = n * T, n * T                      # z = (x_1..x_T, u_0..u_{T-1})
    H = np.zeros((nx + nu, nx + nu))
    c = np.zeros(nx + nu)
    for k in range(1, T + 1):
        w = QF if k == T else Q
        sl = slice((k - 1) * n, k * n)
        H[sl, sl] = np.diag(w)
        c[sl] = -w * goal
    for k in range(T):
        sl = slice(nx + k * n, nx + (k + 1) * n)
        H[sl, sl] = np.diag(R)
    A = np.zeros((nx, nx + nu))                # x_{k+1} - x_k - dt u_k = 0
    b = np.zeros(nx)
    for k in range(T):
        A[k * n:(k + 1) * n, k * n:(k + 1) * n] = np.eye(n)
        if k > 0:
            A[k * n:(k + 1) * n, (k - 1) * n:k * n] = -np.eye(n)
        else:
            b[:n] = x0
        A[k * n:(k + 1) * n, nx + k * n:nx + (k + 1) * n] = -DT * np.eye(n)
    K = np.block([[H, A.T], [A, np.zeros((nx, nx))]])
    z = np.linalg.solve(K, np.concatenate([-c, b]))
    X = np.vstack([x0, z[:nx].reshape(T, n)])
    return X, z[nx:nx + nu].reshape(T, n)


def _sep(sol):
    return float(np.min(np.linalg.norm(sol.states["a"][1:] - sol.states["b"][1:], axis=1)))


@pytest.fixture(scope="module")
def crossing():
    """Two agents whose straight paths cross near the origin at mid-horizon.

    Slightly asymmetric: in the symmetric crossing ALGAMES can stop at a
    local equilibrium that both agents' best responses improve on (the
    certificate rejects it), which is not what this test is about.
    """
    game = _game(0.5, u_max=4.0)
    x0 = {"a": np.array([-1.0, 0.0]), "b": np.array([0.3, -1.2])}
    goals = {"a": np.array([1.0, 0.0]), "b": np.array([0.3, 1.2])}
    return game, x0, goals


def test_lq_reference_solves_its_own_kkt_system():
    x0, g = np.array([0.0, 0.0]), np.array([1.0, -0.5])
    X, U = lq_solution(x0, g)
    assert np.allclose(X[1:], X[:-1] + DT * U)          # dynamics hold
    assert np.linalg.norm(X[-1] - g) < 0.5               # it moves towards the goal
    assert np.linalg.norm(X[-1] - g) > 1e-3              # ... with finite weights, not exactly


def test_algames_matches_the_decoupled_lq_equilibrium():
    game = _game(0.3)                                    # agents stay ~3 m apart: inactive
    x0 = {"a": np.array([0.0, 0.0]), "b": np.array([0.0, 3.0])}
    goals = {"a": np.array([1.0, 0.0]), "b": np.array([1.5, 3.5])}
    solver = AlgamesSolver(game)
    sol = solver.solve(x0, goals)
    assert sol.success, solver.last_stats
    for n in ("a", "b"):
        X, U = lq_solution(x0[n], goals[n])
        assert np.max(np.abs(sol.states[n] - X)) < 1e-6
        assert np.max(np.abs(sol.inputs[n] - U)) < 1e-6
    assert _sep(sol) > 2.0                               # the constraint is really inactive
    cert = EquilibriumCertifier(game, SolverSettings(tol=1e-10)).certify(sol, x0, goals)
    assert cert.certified and abs(cert.nash_gap) < 1e-6, cert.summary()


def test_algames_problem_sizes_follow_the_published_layout():
    game = _game(0.3, u_max=2.0)
    solver = AlgamesSolver(game)
    n, m, N = 4, 4, 2
    assert solver.sizes["multipliers"] == N * n * T       # own dynamics multipliers per player
    assert solver.sizes["unknowns"] == n * T + m * T + N * n * T
    # one distance constraint per step, plus lower/upper bounds on 4 inputs per step
    assert solver.sizes["constraints"] == T + 2 * m * T


def test_constraint_is_active_in_the_crossing_game(crossing):
    game, x0, goals = crossing
    Xa, _ = lq_solution(x0["a"], goals["a"])
    Xb, _ = lq_solution(x0["b"], goals["b"])
    assert np.min(np.linalg.norm(Xa[1:] - Xb[1:], axis=1)) < 0.3   # unconstrained paths collide


@pytest.mark.parametrize("method", ["potential", "algames", "ibr"])
def test_every_method_returns_a_certified_equilibrium_with_an_active_constraint(crossing, method):
    game, x0, goals = crossing
    settings = SolverSettings()
    if method == "potential":
        sol = PotentialOCP(game, settings).solve(x0, goals)
    elif method == "algames":
        sol = AlgamesSolver(game).solve(x0, goals)
    else:
        sol = IterativeBestResponse(game, settings).solve(x0, goals)
    assert sol.success, (method, sol.status, sol.solver_status)
    assert sol.max_violation <= 1e-5
    sep = _sep(sol)
    assert sep >= 0.5 - 1e-4
    assert sep <= 0.5 + 1e-3                             # active: it touches the boundary
    cert = EquilibriumCertifier(game, settings, tol=1e-4).certify(sol, x0, goals)
    assert cert.certified, (method, cert.summary())


def test_algames_stops_and_reports_failure_when_out_of_iterations(crossing):
    game, x0, goals = crossing
    solver = AlgamesSolver(game, AlgamesSettings(max_outer=1, max_inner=2))
    sol = solver.solve(x0, goals)
    assert not sol.success
    assert sol.status == "max_outer"
    assert solver.last_stats["outer_iterations"] == 1


def test_algames_settings_are_validated():
    with pytest.raises(ValueError, match="rho_growth"):
        AlgamesSettings(rho_growth=0.5).validate()
    with pytest.raises(ValueError, match="linear_solver"):
        AlgamesSettings(linear_solver="nope").validate()


@pytest.mark.parametrize("kw", [dict(distance_homotopy=(), restart_bows=()),
                                dict(distance_homotopy=(1.25,), restart_bows=()),
                                dict(distance_homotopy=(0.5, 1.25), homotopy_outer=2)])
def test_algames_continuation_and_restarts_keep_a_certified_equilibrium(crossing, kw):
    """The radius continuation (stale stage multipliers must not count as
    converged) and the restart options return the same certified equilibrium."""
    game, x0, goals = crossing
    solver = AlgamesSolver(game, AlgamesSettings(**kw))
    sol = solver.solve(x0, goals)
    assert sol.success, (kw, sol.status, sol.solver_status)
    assert 0.5 - 1e-4 <= _sep(sol) <= 0.5 + 1e-3
    assert {h.get("scale") for h in solver.last_stats["history"]} >= set(
        kw.get("distance_homotopy", ())) | {1.0}
    cert = EquilibriumCertifier(game, SolverSettings(), tol=1e-4).certify(sol, x0, goals)
    assert cert.certified, (kw, cert.summary())


def test_algames_restarts_only_after_a_failed_attempt(crossing):
    game, x0, goals = crossing
    solver = AlgamesSolver(game, AlgamesSettings(max_outer=1, max_inner=2, distance_homotopy=(),
                                                 restart_bows=(0.1, 0.4)))
    sol = solver.solve(x0, goals)
    assert not sol.success and sol.status == "max_outer"   # every attempt failed: the first kept
    assert solver.last_stats["attempts"] == 3              # the first and both restarts
    assert solver.last_stats["outer_iterations"] == 1      # the first attempt's statistics
    # a first attempt that succeeds is not restarted
    ok = AlgamesSolver(game, AlgamesSettings(distance_homotopy=(), restart_bows=(0.1, 0.4)))
    assert ok.solve(x0, goals).success and ok.last_stats["attempts"] == 1


def test_algames_new_settings_are_validated():
    with pytest.raises(ValueError, match="restart_bows"):
        AlgamesSettings(restart_bows=(1.5,)).validate()
    with pytest.raises(ValueError, match="distance_homotopy"):
        AlgamesSettings(distance_homotopy=(-0.1,)).validate()
    with pytest.raises(ValueError, match="homotopy_outer"):
        AlgamesSettings(homotopy_outer=0).validate()


def test_box_bounds_implied_by_max_speed_are_left_out_and_still_hold():
    from potgame_planner.constraints import MaxSpeed
    agents = [Agent(n, integrator(2), QuadraticCost(Q, R, QF), u_min=[-1.0, -1.0],
                    u_max=[1.0, 1.0]) for n in ("a", "b")]
    with_speed = Game(agents, tuple(pairwise_min_distance(["a", "b"], 0.3))
                      + (MaxSpeed("a", 1.0, (0, 1)), MaxSpeed("b", 1.0, (0, 1))),
                      dt=DT, horizon=T)
    box_only = Game(agents, pairwise_min_distance(["a", "b"], 0.3), dt=DT, horizon=T)
    rows = AlgamesSolver(with_speed).sizes["constraints"]
    box_rows = AlgamesSolver(box_only).sizes["constraints"]
    # + one speed row per agent and step, - its four box rows per step (implied)
    assert rows == box_rows + 2 * T - 2 * 4 * T
    x0 = {"a": np.array([0.0, 0.0]), "b": np.array([0.0, 1.0])}
    goals = {"a": np.array([4.0, 0.0]), "b": np.array([4.0, 1.0])}      # too far: full speed
    sol = AlgamesSolver(with_speed).solve(x0, goals)
    assert sol.status == "solved"
    for n in ("a", "b"):
        speed = np.linalg.norm(sol.inputs[n], axis=1)
        assert speed.max() == pytest.approx(1.0, abs=1e-5)       # the norm bound is active
        assert np.all(np.abs(sol.inputs[n]) <= 1.0 + 1e-6)       # so the box holds too
