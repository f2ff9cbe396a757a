"""Fixtures shared by the simulator tests."""
import pytest


class Trapezoid:
    """A trapezoidal move of ``d`` m at top speed ``v`` (m/s) with ramps of ``a`` (m/s^2)."""

    def __init__(self, d: float, v: float = 1.0, a: float = 2.0):
        self.d, self.v, self.a = d, v, a
        self.duration = d / v + v / a          # s

    def __call__(self, t: float) -> tuple:
        """Distance (m), speed (m/s) and acceleration (m/s^2) at ``t`` (s)."""
        d, v, a = self.d, self.v, self.a
        ta, total = v / a, self.duration
        if t < ta:
            return 0.5 * a * t * t, a * t, a
        if t < total - ta:
            return 0.5 * a * ta * ta + v * (t - ta), v, 0.0
        if t < total:
            r = total - t
            return d - 0.5 * a * r * r, a * r, -a
        return d, 0.0, 0.0


@pytest.fixture
def trapezoid():
    """The :class:`Trapezoid` profile class (build one per move)."""
    return Trapezoid
