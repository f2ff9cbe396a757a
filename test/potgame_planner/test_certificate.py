"""The equilibrium certificate: ~0 at the solution, positive away from it."""
import copy

import numpy as np
import pytest

from potgame_planner import PotentialOCP
from potgame_planner.certificate import EquilibriumCertifier, solve_certified
from potgame_planner.solution import evaluate_costs


@pytest.fixture(scope="module")
def solved(four_unicycles):
    game = four_unicycles.game()
    ocp = PotentialOCP(game, four_unicycles.solver)
    certifier = EquilibriumCertifier(game, four_unicycles.solver, tol=1e-4)
    sol = ocp.solve(four_unicycles.x0, four_unicycles.goals)
    return game, ocp, certifier, sol


def _dawdling(game, ocp, sol, goals):
    """``sol`` with agent a1 slowed to 80 % speed over steps 10..29 (re-rolled)."""
    bad = copy.deepcopy(sol)
    f = game.agent("a1").dynamics.discrete(game.dt)
    U = bad.inputs["a1"].copy()
    U[10:30, 0] *= 0.8
    X = [bad.states["a1"][0]]
    for k in range(game.horizon):
        X.append(np.asarray(f(X[-1], U[k])).ravel())
    bad.states["a1"], bad.inputs["a1"] = np.array(X), U
    bad.costs = evaluate_costs(game, ocp.potential, bad.states, bad.inputs, goals)
    return bad


def test_certificate_is_zero_at_the_potential_solution(solved, four_unicycles):
    game, ocp, certifier, sol = solved
    cert = certifier.certify(sol, four_unicycles.x0, four_unicycles.goals, ocp)
    assert cert.certified, cert.summary()
    assert cert.nash_gap <= 1e-4
    for n in game.names:
        assert abs(cert.nash_gap_per_agent[n]) <= 1e-4 * max(1.0, abs(sol.costs[n]))
        assert cert.best_response_cost_per_agent[n] == pytest.approx(sol.costs[n], rel=1e-4)
        # Theorem 2: each agent's own KKT residual with the shared multipliers.
        assert cert.kkt_residual_per_agent[n] < 1e-5


def test_certificate_finds_a_positive_gap_for_a_perturbed_agent(solved, four_unicycles):
    game, ocp, certifier, sol = solved
    bad = _dawdling(game, ocp, sol, four_unicycles.goals)
    assert bad.costs["a1"] > sol.costs["a1"]
    cert = certifier.certify(bad, four_unicycles.x0, four_unicycles.goals)
    assert not cert.certified
    assert cert.nash_gap_per_agent["a1"] > 1e-2
    assert cert.nash_gap_per_agent["a1"] == pytest.approx(
        bad.costs["a1"] - cert.best_response_cost_per_agent["a1"])
    # The best response of a1 is a feasible deviation: it keeps every
    # constraint that involves a1 with the others fixed.
    br = cert.best_responses["a1"]
    assert br.success and br.max_violation <= 1e-5


def test_solve_certified_reports_rounds_and_certificate(four_unicycles):
    game = four_unicycles.game()
    ocp = PotentialOCP(game, four_unicycles.solver)
    certifier = EquilibriumCertifier(game, four_unicycles.solver)
    sol = solve_certified(ocp, certifier, four_unicycles.x0, four_unicycles.goals)
    assert sol.certificate is not None and sol.certificate_rounds >= 1
    # The nominal four-unicycle start is a known certified case.
    assert sol.success and sol.certificate.certified and sol.certificate.nash_gap <= 1e-4
    d = sol.to_dict()
    for key in ("nash_gap", "nash_gap_per_agent", "best_response_cost_per_agent",
                "kkt_residual_per_agent", "certified"):
        assert key in d


def test_solve_certified_descends_from_an_improvable_point(solved, four_unicycles):
    """If the joint solve returns a point some agent can improve, the certified
    solve restarts from that agent's best response and ends certified with a
    lower potential."""
    game, ocp, certifier, sol = solved
    bad = _dawdling(game, ocp, sol, four_unicycles.goals)
    bad.status = "solved"   # pretend the solver accepted it

    class FirstCallReturns:
        def __init__(self):
            self.calls = []

        def solve(self, x0, goals, initial=None, **kw):
            self.calls.append(initial)
            if len(self.calls) == 1:
                return bad
            return ocp.solve(x0, goals, initial=initial, **kw)

        def __getattr__(self, name):
            return getattr(ocp, name)

    wrapped = FirstCallReturns()
    out = solve_certified(wrapped, certifier, four_unicycles.x0, four_unicycles.goals,
                          max_rounds=3)
    assert out.certificate_rounds >= 2
    # The restart was seeded with a1's best response, the others unchanged.
    seed_states, _ = wrapped.calls[1]
    assert not np.allclose(seed_states["a1"], bad.states["a1"])
    assert np.array_equal(seed_states["a2"], bad.states["a2"])
    assert out.certificate.certified
    assert sum(out.costs.values()) < sum(bad.costs.values())


def test_nan_trajectories_are_never_feasible_or_certified(solved, four_unicycles):
    game, ocp, certifier, sol = solved
    bad = copy.deepcopy(sol)
    bad.w = np.full_like(sol.w, np.nan)
    assert ocp.violation(bad.w, ocp.params(four_unicycles.x0, four_unicycles.goals)) == np.inf
    bad.states["a3"] = np.full_like(sol.states["a3"], np.nan)
    bad.costs = evaluate_costs(game, ocp.potential, bad.states, bad.inputs, four_unicycles.goals)
    cert = certifier.certify(bad, four_unicycles.x0, four_unicycles.goals)
    assert not cert.certified
    assert not np.isfinite(cert.nash_gap)
