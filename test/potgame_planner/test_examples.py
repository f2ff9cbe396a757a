"""The README's library examples run and produce certified equilibria."""
import numpy as np

from potgame_planner import examples


def test_four_unicycles_example_is_a_certified_equilibrium():
    sol, cert = examples.four_unicycles()
    assert sol.success and cert.certified
    assert min(sol.min_distances.values()) >= 0.3 - 1e-4


def test_custom_cost_example_keeps_agents_apart():
    sol, cert = examples.custom_cost_crossing()
    assert sol.success and cert.certified, cert.summary()
    gaps = np.linalg.norm(sol.states["p"] - sol.states["q"], axis=1)[1:]
    assert gaps.min() >= 0.4 - 1e-4
