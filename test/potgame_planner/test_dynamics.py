"""Dynamics match hand-computed steps."""
import math

import casadi as ca
import numpy as np
import pytest

from potgame_planner.dynamics import human, integrator, make_dynamics, unicycle


def _step(dyn, x, u, dt):
    return np.asarray(dyn.discrete(dt)(x, u)).ravel()


def test_unicycle_step_matches_hand_euler():
    x, u, h = [1.0, 2.0, math.pi / 6], [2.0, 0.5], 0.1
    expected = [1.0 + h * 2.0 * math.cos(math.pi / 6),
                2.0 + h * 2.0 * math.sin(math.pi / 6),
                math.pi / 6 + h * 0.5]
    assert np.allclose(_step(unicycle(), x, u, h), expected, atol=1e-14)


def test_human_keeps_constant_height():
    x, u, h = [0.0, 0.0, 1.0, math.pi / 2], [1.5, -1.0], 0.1
    nxt = _step(human(), x, u, h)
    assert np.allclose(nxt, [0.0, 0.15, 1.0, math.pi / 2 - 0.1], atol=1e-14)


def test_six_dof_integrator_is_the_paper_quadrotor_model():
    dyn = integrator(6)
    assert dyn.state_names == ("px", "py", "pz", "phi", "theta", "psi")
    assert dyn.position_indices == (0, 1, 2) and dyn.heading_index == 5
    x = np.arange(6.0)
    u = np.array([1.0, -1.0, 0.5, 0.0, 0.1, -0.2])
    assert np.allclose(_step(dyn, x, u, 0.1), x + 0.1 * u, atol=1e-15)


def test_integrator_of_any_dimension_and_symbolic_use():
    dyn = integrator(2)
    xs, us = ca.SX.sym("x", 2), ca.SX.sym("u", 2)
    expr = dyn.step(xs, us, 0.5)
    jac = ca.Function("j", [xs, us], [ca.jacobian(expr, us)])
    assert np.allclose(np.asarray(jac([0, 0], [0, 0])), 0.5 * np.eye(2))


@pytest.mark.parametrize("kind, dim", [("rocket", None), ("integrator", None), ("integrator", 0)])
def test_bad_dynamics_rejected(kind, dim):
    with pytest.raises(ValueError):
        make_dynamics(kind, dim)
