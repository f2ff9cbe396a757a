"""The certificate against an independent best-response check on random 8-agent games.

Issue 13: at swarm size the certificate must not fail where the solution is
an equilibrium.  On random games (8 unicycles on a circle, T = 50; 8 rod-
carrying drones passing two people, T = 5), every converged joint solve that
the independent check (:mod:`independent_best_response`: each agent's own OCP
written from scratch, IPOPT warm-started at the candidate) certifies must be
certified by :class:`EquilibriumCertifier` too -- or the certifier must have
found an improving deviation (its fresh start can reach a better local best
response the warm start cannot), which the independent code then confirms:
feasible, and cheaper by the reported gap.  The 16-agent version is
``scripts/certificate_swarm_benchmark.py``.
"""
import numpy as np
import pytest

from independent_best_response import (drones_with_people, independent_check,
                                       own_cost_and_violation, unicycle_circle)
from potgame_planner import PotentialOCP, SolverSettings
from potgame_planner.certificate import EquilibriumCertifier

TOL = 1e-4
SEEDS = (0, 1, 2)
FAMILIES = {"unicycles": lambda rng: unicycle_circle(8, rng, horizon=50),
            "drones": lambda rng: drones_with_people(rng, pairs=4, horizon=5)}


@pytest.fixture(scope="module", params=sorted(FAMILIES))
def family(request):
    """(name, ocp, certifier): built once, the games of one family differ in x0 and goals."""
    game, _, _ = FAMILIES[request.param](np.random.default_rng(0))
    ocp = PotentialOCP(game, SolverSettings())
    return request.param, ocp, EquilibriumCertifier(game, ocp.settings, tol=TOL)


def test_every_independently_certified_solve_is_certified(family):
    name, ocp, certifier = family
    game = ocp.game
    both = 0
    for seed in SEEDS:
        _, x0, goals = FAMILIES[name](np.random.default_rng(seed))
        sol = ocp.solve(x0, goals)
        if not sol.success:
            continue
        indep = independent_check(game, x0, goals, sol.states, sol.inputs, tol=TOL)
        cert = certifier.certify(sol, x0, goals, ocp)
        if not indep.certified:
            continue
        if cert.certified:
            both += 1
            continue
        # Not a false negative only if the certifier found a real improvement.
        worst = max(cert.nash_gap_per_agent, key=lambda n: cert.nash_gap_per_agent[n] or -np.inf)
        assert cert.reason.startswith(f"{worst} improves"), (seed, cert.summary())
        br = cert.best_responses[worst]
        J_br, violation = own_cost_and_violation(game, x0, goals, br.states, br.inputs, worst)
        J, _ = own_cost_and_violation(game, x0, goals, sol.states, sol.inputs, worst)
        assert violation <= 1e-5, (seed, worst, violation)
        assert J - J_br == pytest.approx(cert.nash_gap_per_agent[worst], rel=1e-6, abs=1e-8)
        assert J - J_br > TOL * max(1.0, abs(J))
    # The comparison above must not be vacuous.
    assert both >= 1, f"{name}: no seed was certified by both checks"
