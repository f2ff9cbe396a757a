"""The swept keep-out constraint (:class:`LookaheadClearance`)."""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..constraints import INPUT, Constraint


@dataclass(frozen=True)
class LookaheadClearance(Constraint):
    """Keep drone ``a`` out of the keep-out cylinder swept ahead of human ``around``.

    The paper's horizon (0.5 s) is shorter than the time a walking person
    needs to cross a rod pair's path, so a planner that only keeps the
    cylinders apart at the horizon's steps flies into the space in front of a
    person that the person will occupy a moment after the horizon ends, and
    is trapped there at the next cycles.  This constraint looks further ahead
    along the human's predicted motion: for every step ``k = 0..T-1`` it
    keeps the drone's next position ``p_a,k+1`` at least ``radius`` away
    (horizontally) from the discs centred at

    ``c_j = p_h,k+1 + tau_j v_k (cos theta_k+1, sin theta_k+1)``,
    ``tau_j = j L / n`` for ``j = 1..n``,

    i.e. where the human would be ``tau_j`` seconds after step ``k+1`` if it
    kept its predicted speed ``v_k`` (at least ``min_speed``) and heading.
    The next states are formed from ``x_k, u_k`` with the agents' own
    dynamics, so this is an *input* stage constraint (steps ``0..T-1``) on
    states ``1..T``; it is shared by the drone and the human (with
    ``min_speed = 0`` a human could satisfy it by walking slower, which the
    ``bounded`` model rules out).
    Sign convention: each row is ``g = (r^2 - |p_a - c_j|^2) / (2 r) <= 0``.

    Attributes
    ----------
    a, around : str
        Drone and human names.
    radius : float
        Keep-out radius (m), margin included.
    lookahead_s : float
        Sweep length L (s).
    points : int
        Number of discs n.
    dt : float
        Step length (s) of the game.
    step_a, step_around : callable
        The agents' ``Dynamics.step`` functions.
    dims_a, dims_around : tuple of int
        Horizontal position components of the drone and the human.
    heading_index : int
        The human's heading component.
    speed_index : int
        The human's speed input component.
    min_speed : float
        The sweep assumes at least this speed (m/s), so that a person
        standing still keeps a swept keep-out along the direction they face
        (they may start walking at any moment); 0 = the predicted speed only.
    """

    a: str
    around: str
    radius: float
    lookahead_s: float
    points: int
    dt: float
    step_a: object
    step_around: object
    dims_a: tuple = (0, 1)
    dims_around: tuple = (0, 1)
    heading_index: int = 3
    speed_index: int = 0
    min_speed: float = 0.0
    equality: bool = False
    stage: str = INPUT

    @property
    def agents(self):
        return (self.a, self.around)

    def expr(self, x, u):
        xa = self.step_a(x[self.a], u[self.a], self.dt)
        xh = self.step_around(x[self.around], u[self.around], self.dt)
        pa = ca.vertcat(*[xa[i] for i in self.dims_a])
        ph = ca.vertcat(*[xh[i] for i in self.dims_around])
        th = xh[self.heading_index]
        v = u[self.around][self.speed_index]
        if self.min_speed > 0:
            v = ca.fmax(v, self.min_speed)
        direction = ca.vertcat(ca.cos(th), ca.sin(th))
        rows = []
        for j in range(1, self.points + 1):
            c = ph + (j * self.lookahead_s / self.points) * v * direction
            rows.append((self.radius ** 2 - ca.sumsqr(pa - c)) / (2 * self.radius))
        return ca.vertcat(*rows)

    def label(self):
        return (f"lookahead_clearance({self.a} around {self.around}, {self.lookahead_s:g} s) "
                f">= {self.radius:g} m")
