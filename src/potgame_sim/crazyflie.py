"""Crazyflie 2.x physical parameters and the X-configuration motor mixer.

Body frame (FLU, REP-103): ``x`` forward, ``y`` left, ``z`` up. The four
rotors sit on the diagonals (X configuration), numbered like the Crazyflie
firmware: M1 front-right, M2 rear-right, M3 rear-left, M4 front-left (here
indices 0..3). M1 and M3 spin counter-clockwise seen from above and so exert
a clockwise (negative-z) reaction torque on the body; M2 and M4 the opposite.

Thrust of rotor ``i`` is ``f_i = kf * w_i**2`` (N, ``w`` in rpm), its
reaction torque about body ``z`` is ``s_i * km * w_i**2 = s_i * (km/kf) f_i``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

GRAVITY = 9.81
"""Gravitational acceleration in m/s^2 (pointing along world -z)."""


@dataclass(frozen=True)
class CrazyflieParams:
    """Physical parameters of a Crazyflie 2.x (the cf2x model).

    Attributes
    ----------
    mass : float
        Total mass in kg.
    arm : float
        Distance from the centre of mass to each rotor axis in m.
    kf : float
        Thrust coefficient in N / rpm^2.
    km : float
        Rotor drag-torque coefficient in N m / rpm^2.
    thrust_to_weight : float
        Maximum total thrust divided by the weight; fixes the maximum rpm.
    inertia : tuple of float
        Principal moments ``(Ixx, Iyy, Izz)`` in kg m^2 about the body axes.
    collision_radius, collision_height : float
        The collision cylinder (m), axis along body ``z``.
    prop_radius : float
        Propeller radius in m (for visuals only).
    gravity : float
        Gravitational acceleration in m/s^2.
    motor_time_constant : float
        First-order lag in s between commanded and produced rotor thrust
        (0 = instantaneous).
    """

    mass: float = 0.027
    arm: float = 0.0397
    kf: float = 3.16e-10
    km: float = 7.94e-12
    thrust_to_weight: float = 2.25
    inertia: tuple = (1.4e-5, 1.4e-5, 2.17e-5)
    collision_radius: float = 0.06
    collision_height: float = 0.025
    prop_radius: float = 0.0231
    gravity: float = GRAVITY
    motor_time_constant: float = 0.02

    @property
    def weight(self) -> float:
        """Weight ``m g`` in N."""
        return self.mass * self.gravity

    @property
    def max_total_thrust(self) -> float:
        """Maximum collective thrust in N (``thrust_to_weight * m g``)."""
        return self.thrust_to_weight * self.weight

    @property
    def max_rotor_thrust(self) -> float:
        """Maximum thrust of one rotor in N."""
        return self.max_total_thrust / 4.0

    @property
    def max_rpm(self) -> float:
        """Maximum rotor speed in rpm (about 21,700)."""
        return math.sqrt(self.max_rotor_thrust / self.kf)

    @property
    def hover_rpm(self) -> float:
        """Rotor speed in rpm at which the four rotors carry the weight."""
        return math.sqrt(self.weight / (4.0 * self.kf))

    @property
    def rotor_positions(self) -> np.ndarray:
        """Rotor hub positions, shape (4, 3), m, body frame (M1..M4)."""
        d = self.arm / math.sqrt(2.0)
        return np.array([[d, -d, 0.0], [-d, -d, 0.0], [-d, d, 0.0], [d, d, 0.0]])

    @property
    def yaw_signs(self) -> np.ndarray:
        """Sign of each rotor's reaction torque about body ``z``, shape (4,)."""
        return np.array([-1.0, 1.0, -1.0, 1.0])


@dataclass
class Mixer:
    """Map rotor thrusts to collective thrust and body torques and back.

    The wrench is ``w = [T, tau_x, tau_y, tau_z]`` (N, N m, body frame) and
    ``w = M @ f`` for the rotor thrusts ``f`` (shape (4,), N). Rotor speeds are
    limited to ``[0, max_rpm]``, so thrusts to ``[0, max_rotor_thrust]``.

    Parameters
    ----------
    params : CrazyflieParams
        The vehicle.
    """

    params: CrazyflieParams = field(default_factory=CrazyflieParams)

    def __post_init__(self) -> None:
        pos = self.params.rotor_positions
        ratio = self.params.km / self.params.kf
        self.matrix = np.vstack([
            np.ones(4),
            pos[:, 1],
            -pos[:, 0],
            ratio * self.params.yaw_signs,
        ])
        self.inverse = np.linalg.inv(self.matrix)
        self.f_max = self.params.max_rotor_thrust

    def wrench_from_thrusts(self, thrusts: np.ndarray) -> tuple[float, np.ndarray]:
        """Collective thrust and body torque produced by rotor thrusts.

        Parameters
        ----------
        thrusts : array_like, shape (4,)
            Rotor thrusts in N (M1..M4).

        Returns
        -------
        thrust : float
            Collective thrust along body ``z`` in N.
        torque : ndarray, shape (3,)
            Body torque in N m, body frame.
        """
        w = self.matrix @ np.asarray(thrusts, dtype=float)
        return float(w[0]), w[1:]

    def thrusts_from_wrench(self, thrust: float, torque: np.ndarray) -> np.ndarray:
        """Rotor thrusts realising a wrench, within the rotor limits.

        Without saturation this is the exact inverse of
        :meth:`wrench_from_thrusts`. When a rotor would leave ``[0, f_max]``
        the yaw torque is dropped first; then the collective thrust is shifted
        (roll/pitch torques kept) and, if the torque spread alone exceeds the
        range, the roll/pitch torques are scaled down; the result is clipped.

        Parameters
        ----------
        thrust : float
            Desired collective thrust in N.
        torque : array_like, shape (3,)
            Desired body torque in N m.

        Returns
        -------
        ndarray, shape (4,)
            Rotor thrusts in N, each in ``[0, max_rotor_thrust]``.
        """
        tau = np.asarray(torque, dtype=float)
        f = self.inverse @ np.array([thrust, tau[0], tau[1], tau[2]])
        if self._feasible(f):
            return f
        f = self.inverse @ np.array([thrust, tau[0], tau[1], 0.0])
        if not self._feasible(f):
            mean = f.mean()
            diff = f - mean
            spread = diff.max() - diff.min()
            if spread > self.f_max:
                diff *= self.f_max / spread
            lo, hi = -diff.min(), self.f_max - diff.max()
            f = diff + min(max(mean, lo), hi)
        return np.clip(f, 0.0, self.f_max)

    def rpm_from_thrusts(self, thrusts: np.ndarray) -> np.ndarray:
        """Rotor speeds in rpm for thrusts in N, clipped to ``[0, max_rpm]``."""
        f = np.clip(np.asarray(thrusts, dtype=float), 0.0, None)
        return np.minimum(np.sqrt(f / self.params.kf), self.params.max_rpm)

    def thrusts_from_rpm(self, rpm: np.ndarray) -> np.ndarray:
        """Rotor thrusts in N for speeds in rpm, clipped to ``[0, max_rpm]``."""
        w = np.clip(np.asarray(rpm, dtype=float), 0.0, self.params.max_rpm)
        return self.params.kf * w ** 2

    def _feasible(self, f: np.ndarray) -> bool:
        return bool(f.min() >= 0.0 and f.max() <= self.f_max)
