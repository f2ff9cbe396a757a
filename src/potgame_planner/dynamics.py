"""Discrete-time agent dynamics ``x_{k+1} = f(x_k, u_k)`` as CasADi expressions.

Every model is a :class:`Dynamics` record: its dimensions, which state
components are positions (used by distance constraints and plots), and a
``step`` function mapping symbolic (or numeric) ``x_k, u_k`` to ``x_{k+1}``
for a step of ``dt`` seconds.  The discretisations are the ones the paper
writes down: forward Euler for the unicycle and the human, exact for the
single integrator.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Tuple

import casadi as ca

DYNAMICS_KINDS = ("unicycle", "integrator", "human")


@dataclass(frozen=True)
class Dynamics:
    """A discrete-time model of one agent.

    Attributes
    ----------
    kind : str
        One of :data:`DYNAMICS_KINDS`.
    state_dim, input_dim : int
        Dimensions ``n_i`` and ``m_i``.
    position_indices : tuple of int
        State components that are Cartesian positions in the world frame (m).
    heading_index : int or None
        State component holding the yaw angle (rad), if any.
    state_names, input_names : tuple of str
        Human-readable component names, used in error messages and plots.
    step : callable
        ``step(x, u, dt) -> x_next`` on CasADi ``SX``/``MX``/``DM`` column
        vectors of shapes ``(n_i, 1)``, ``(m_i, 1)``; ``dt`` in seconds.
    """

    kind: str
    state_dim: int
    input_dim: int
    position_indices: Tuple[int, ...]
    heading_index: int | None
    state_names: Tuple[str, ...]
    input_names: Tuple[str, ...]
    step: Callable[[ca.SX, ca.SX, float], ca.SX]

    def discrete(self, dt: float) -> ca.Function:
        """Return ``f(x, u) -> x_next`` as a CasADi function for step ``dt`` (s)."""
        x = ca.SX.sym("x", self.state_dim)
        u = ca.SX.sym("u", self.input_dim)
        return ca.Function(f"{self.kind}_step", [x, u], [self.step(x, u, dt)],
                           ["x", "u"], ["x_next"])


def _unicycle_step(x, u, dt):
    # Paper eq. (unicycle): forward Euler on [p, q, theta] with inputs [v, omega].
    return ca.vertcat(x[0] + dt * u[0] * ca.cos(x[2]),
                      x[1] + dt * u[0] * ca.sin(x[2]),
                      x[2] + dt * u[1])


def _human_step(x, u, dt):
    # Unicycle in the plane; the body-centre height r (x[2]) stays constant.
    return ca.vertcat(x[0] + dt * u[0] * ca.cos(x[3]),
                      x[1] + dt * u[0] * ca.sin(x[3]),
                      x[2],
                      x[3] + dt * u[1])


def unicycle() -> Dynamics:
    """Planar unicycle: state ``[px, py, theta]`` (m, m, rad), input ``[v, omega]``."""
    return Dynamics("unicycle", 3, 2, (0, 1), 2, ("px", "py", "theta"), ("v", "omega"),
                    _unicycle_step)


def human() -> Dynamics:
    """Walking human: state ``[px, py, r, theta]``, input ``[v, omega]``.

    ``r`` is the constant height (m) of the body centre, as in the paper's
    experiment (r = 1 for a 2 m tall keep-out cylinder).
    """
    return Dynamics("human", 4, 2, (0, 1), 3, ("px", "py", "r", "theta"), ("v", "omega"),
                    _human_step)


def integrator(dim: int) -> Dynamics:
    """Single integrator of dimension ``dim``: ``x_{k+1} = x_k + dt u_k``.

    With ``dim = 6`` this is the paper's quadrotor model: state
    ``[px, py, pz, phi, theta, psi]`` (m, rad), input their rates (m/s, rad/s).
    The first ``min(dim, 3)`` components are positions; for ``dim = 6`` the
    last one is the yaw ``psi``.
    """
    if not isinstance(dim, int) or isinstance(dim, bool) or dim < 1:
        raise ValueError(f"integrator dim must be a positive integer, got {dim!r}")
    if dim == 6:
        names = ("px", "py", "pz", "phi", "theta", "psi")
        heading = 5
    else:
        names = tuple(f"x{i}" for i in range(dim))
        heading = None
    return Dynamics("integrator", dim, dim, tuple(range(min(dim, 3))), heading, names,
                    tuple(f"d{n}" for n in names), lambda x, u, dt: x + dt * u)


def make_dynamics(kind: str, dim: int | None = None) -> Dynamics:
    """Build a model by name (``unicycle``, ``integrator`` with ``dim``, ``human``)."""
    if kind == "unicycle":
        return unicycle()
    if kind == "human":
        return human()
    if kind == "integrator":
        if dim is None:
            raise ValueError("integrator dynamics need 'dim'")
        return integrator(dim)
    raise ValueError(f"unknown dynamics {kind!r} (expected one of {', '.join(DYNAMICS_KINDS)})")
