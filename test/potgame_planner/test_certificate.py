"""The equilibrium certificate: ~0 at the solution, positive away from it."""
import copy
import dataclasses

import numpy as np
import pytest

from potgame_planner import PotentialOCP
from potgame_planner.certificate import STARTS, EquilibriumCertifier, solve_certified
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


# ------------------------------------------------ the candidate must be feasible
def test_a_candidate_whose_solve_failed_is_never_certified(solved, four_unicycles):
    """The equilibrium trajectories themselves, but their solve did not succeed."""
    game, ocp, certifier, sol = solved
    failed = copy.deepcopy(sol)
    failed.status = "max_iter"
    cert = certifier.certify(failed, four_unicycles.x0, four_unicycles.goals, ocp)
    assert not cert.certified
    assert "did not succeed" in cert.reason and "max_iter" in cert.reason


def test_an_infeasible_candidate_is_never_certified(solved, four_unicycles):
    """The equilibrium of the same swap at 0.2 m separation, which its own solver
    calls solved, violates the 0.3 m game: every agent's best response in the
    0.3 m game costs more than its cost there (a negative gap), so only the
    certificate's own feasibility check can refuse it."""
    game, ocp, certifier, sol = solved
    loose_spec = dataclasses.replace(four_unicycles, constraints=[
        dataclasses.replace(c, distance=0.2) for c in four_unicycles.constraints])
    loose_game = loose_spec.game()
    loose = PotentialOCP(loose_game, four_unicycles.solver).solve(four_unicycles.x0,
                                                                   four_unicycles.goals)
    assert loose.success and min(loose.min_distances.values()) < 0.3 - 1e-3
    cert = certifier.certify(loose, four_unicycles.x0, four_unicycles.goals)
    assert max(g for g in cert.nash_gap_per_agent.values()) < 0   # the gaps alone would pass
    assert not cert.certified
    assert "violates its constraints" in cert.reason


# -------------------------------------------- which start won, and why (issue 13)
def test_every_best_response_says_which_start_won(solved, four_unicycles):
    game, ocp, certifier, sol = solved
    cert = certifier.certify(sol, four_unicycles.x0, four_unicycles.goals, ocp)
    assert cert.certified and cert.reason == ""
    for n in game.names:
        assert [a.start for a in cert.attempts_per_agent[n]] == list(STARTS)
        won = cert.start_per_agent[n]
        kept = min((a for a in cert.attempts_per_agent[n] if a.success), key=lambda a: a.cost)
        assert won == kept.start and cert.best_response_cost_per_agent[n] == kept.cost
        assert cert.note_per_agent[n].startswith(f"{won} start kept")
    d = cert.to_dict()
    assert d["best_response_start_per_agent"] == cert.start_per_agent
    assert d["certificate_reason"] == "" and d["certification_time_s"] > 0


class _FailsFrom:
    """A best-response OCP whose solves from the named starts report failure
    (and whose candidate start, with ``drift``, ends that much higher)."""

    def __init__(self, br, fail_candidate: bool, fail_fresh: bool, name: str, candidate,
                 drift: float = 0.0):
        self.br, self.name, self.candidate, self.drift = br, name, candidate, drift
        self.fail = {"candidate": fail_candidate, "fresh": fail_fresh}

    def solve(self, x0, goals, initial=None, **kw):
        r = copy.copy(self.br.solve(x0, goals, initial=initial, **kw))
        start = ("candidate" if np.array_equal(initial[0][self.name], self.candidate)
                 else "fresh")
        if self.fail[start]:
            r.status = "restoration_failed"
        if start == "candidate":
            r.costs = {**r.costs, self.name: r.costs[self.name] + self.drift}
        return r

    def __getattr__(self, attr):
        return getattr(self.br, attr)


def test_a_failed_fresh_start_is_reported_and_the_candidate_start_kept(four_unicycles, solved):
    game, ocp, _, sol = solved
    certifier = EquilibriumCertifier(game, four_unicycles.solver, tol=1e-4)
    certifier.best_response["a2"] = _FailsFrom(certifier.best_response["a2"], False, True,
                                               "a2", sol.states["a2"])
    cert = certifier.certify(sol, four_unicycles.x0, four_unicycles.goals, ocp)
    assert cert.certified, cert.summary()
    assert cert.start_per_agent["a2"] == "candidate"
    assert "fresh start failed: restoration_failed" in cert.note_per_agent["a2"]
    assert "a2: " + cert.note_per_agent["a2"] in cert.summary()


def test_a_best_response_that_only_ends_worse_is_inconclusive(four_unicycles, solved):
    """Issue 13's case: the candidate start failed and the fresh start succeeded
    at a worse local point (on this swap every fresh start ends ~6 above the
    equilibrium cost): a negative gap, which must not certify."""
    game, ocp, _, sol = solved
    certifier = EquilibriumCertifier(game, four_unicycles.solver, tol=1e-4)
    certifier.best_response["a4"] = _FailsFrom(certifier.best_response["a4"], True, False,
                                               "a4", sol.states["a4"])
    cert = certifier.certify(sol, four_unicycles.x0, four_unicycles.goals, ocp)
    assert cert.start_per_agent["a4"] == "fresh"
    assert cert.nash_gap_per_agent["a4"] < -1e-4 * sol.costs["a4"]
    assert not cert.certified
    assert cert.reason == "best response of a4 inconclusive: the candidate start failed " \
                          "and the others ended above the candidate's cost"
    note = cert.note_per_agent["a4"]
    assert "candidate start failed: restoration_failed" in note and "inconclusive" in note
    assert "a4: " + note in cert.summary()


def test_a_candidate_start_that_converges_higher_found_no_improvement(four_unicycles, solved):
    """An interior-point solve from the candidate can drift to a worse local point
    (bound push); it started at the candidate and found nothing better, so the
    negative gap does not block the certificate, and the note says why."""
    game, ocp, _, sol = solved
    certifier = EquilibriumCertifier(game, four_unicycles.solver, tol=1e-4)
    certifier.best_response["a1"] = _FailsFrom(certifier.best_response["a1"], False, True,
                                               "a1", sol.states["a1"], drift=0.5)
    cert = certifier.certify(sol, four_unicycles.x0, four_unicycles.goals, ocp)
    assert cert.nash_gap_per_agent["a1"] == pytest.approx(-0.5, abs=1e-6)
    assert cert.certified, cert.summary()
    assert "no improvement found from the candidate" in cert.note_per_agent["a1"]
    assert "a1: " + cert.note_per_agent["a1"] in cert.summary()


def test_a_best_response_failing_from_every_start_gives_a_reason(four_unicycles, solved):
    game, ocp, _, sol = solved
    certifier = EquilibriumCertifier(game, four_unicycles.solver, tol=1e-4)
    certifier.best_response["a3"] = _FailsFrom(certifier.best_response["a3"], True, True,
                                               "a3", sol.states["a3"])
    cert = certifier.certify(sol, four_unicycles.x0, four_unicycles.goals, ocp)
    assert not cert.certified and not np.isfinite(cert.nash_gap)
    assert cert.nash_gap_per_agent["a3"] is None and cert.start_per_agent["a3"] is None
    assert cert.reason == "best response of a3 failed from every start"
    assert "a3: best response failed from every start" in cert.summary()
    assert cert.to_dict()["nash_gap"] is None


def test_best_responses_use_ipopt_whatever_the_joint_backend(four_unicycles):
    """altro's penalty loop from the candidate (a point on the constraint
    boundary) failed on 16 unicycles where IPOPT did not (issue 13)."""
    settings = dataclasses.replace(four_unicycles.solver, backend="altro")
    certifier = EquilibriumCertifier(four_unicycles.game(), settings)
    for br in certifier.best_response.values():
        assert br.settings.backend == "ipopt" and br.settings.tol <= 1e-8
        assert br.settings.max_iter == settings.max_iter

