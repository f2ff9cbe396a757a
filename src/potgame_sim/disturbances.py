"""Seeded disturbances: wind gusts on the drones, noise on their measured poses.

Both models are off by default (see :class:`~potgame_sim.config.DisturbanceConfig`).

Wind. Drone ``i`` feels the force ``f_i(t) = w + g_i(t)`` in N, world frame
(ENU), at its centre of mass: ``w`` is the steady wind (the same for every
drone) and ``g_i`` the gust, three independent first-order Gauss-Markov
(Ornstein-Uhlenbeck) processes per drone, one per world axis, with
stationary standard deviation ``sigma`` and correlation time ``tau``
(``E[g(t) g(t + s)] = sigma^2 exp(-|s| / tau)``). It advances once per physics
step ``dt`` with the exact discretisation

    g <- a g + sqrt(1 - a^2) sigma n,    a = exp(-dt / tau),  n ~ N(0, I),

so its statistics do not depend on the physics rate. The gusts start from the
stationary distribution (``g(0) ~ N(0, sigma^2 I)``: the wind is already
blowing at t = 0). The drones' gusts are independent of each other, so their
difference loads the rod.

Measurement noise. The *measured* pose (what the simulator publishes, like a
motion-capture sample) is the true pose plus Gaussian position noise (std
per world axis) and a yaw error: a rotation about world z by a Gaussian angle
(roll and pitch are not perturbed). The onboard controller keeps using the
true state, like a Crazyflie whose onboard estimator (IMU fused with mocap)
is much smoother than the raw mocap samples; only consumers of the published
pose (the planner) see the noise. One sample is drawn per control step, so
reading the pose does not consume random numbers.

Reproducibility. One :class:`numpy.random.Generator` seeded with
``config.seed`` spawns two independent streams, one for the gusts and one
for the measurement noise, so switching the pose noise on or off leaves the
gusts (and the physics) unchanged. A model that is off draws nothing: with
the default config no random number is ever drawn.
"""

from __future__ import annotations

import math

import numpy as np

from .config import DisturbanceConfig


class Disturbances:
    """Wind-gust forces and pose-measurement noise for ``n_drones`` drones.

    Parameters
    ----------
    config : DisturbanceConfig
        Validated disturbance settings.
    n_drones : int
        Number of drones; rows of the arrays below follow the drone order.
    physics_dt : float
        Physics step in s (one gust update per step).

    Attributes
    ----------
    gust : ndarray, shape (n_drones, 3)
        Current gust force in N, world frame (zeros when gusts are off).
    forces_enabled, noise_enabled : bool
        Wind/gusts act; the measured pose is noisy.
    rng : numpy.random.Generator
        The seeded root generator (only spawns the two streams).
    streams : tuple of numpy.random.Generator
        ``(gust stream, noise stream)``.
    samples_drawn : int
        Number of normal variates drawn so far (0 while everything is off).
    """

    def __init__(self, config: DisturbanceConfig, n_drones: int, physics_dt: float) -> None:
        self.config = config
        self.n_drones = int(n_drones)
        self.forces_enabled = config.forces_enabled
        self.noise_enabled = config.noise_enabled
        self._wind = np.asarray(config.wind_force_n, dtype=float).reshape(3)
        self._sigma = float(config.gust_std_n)
        self._a = math.exp(-physics_dt / config.gust_tau_s)
        # sqrt(1 - a^2) sigma, with 1 - a^2 = -expm1(-2 dt / tau) (no cancellation)
        self._b = math.sqrt(-math.expm1(-2.0 * physics_dt / config.gust_tau_s)) * self._sigma
        self._pos_std = float(config.pose_noise_std_m)
        self._yaw_std = float(config.yaw_noise_std_rad)
        self.rng = np.random.default_rng(config.seed)
        self.streams = tuple(self.rng.spawn(2))
        self.samples_drawn = 0
        self.gust = np.zeros((self.n_drones, 3))
        if self._sigma > 0:
            self.gust = self._sigma * self._normal(0, (self.n_drones, 3))

    def _normal(self, stream: int, shape) -> np.ndarray:
        out = self.streams[stream].standard_normal(shape)
        self.samples_drawn += out.size
        return out

    def step(self) -> np.ndarray:
        """Advance the gusts one physics step and return the total forces.

        Returns
        -------
        ndarray, shape (n_drones, 3)
            Steady wind plus gust per drone in N, world frame, to apply at
            each centre of mass during the coming physics step.
        """
        if self._sigma > 0:
            self.gust = self._a * self.gust + self._b * self._normal(0, (self.n_drones, 3))
        return self._wind + self.gust

    def measure(self, positions: np.ndarray,
                quaternions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One noisy pose measurement per drone.

        Parameters
        ----------
        positions : ndarray, shape (n_drones, 3)
            True centres of mass in m, world frame.
        quaternions : ndarray, shape (n_drones, 4)
            True orientations ``(x, y, z, w)``, body to world.

        Returns
        -------
        positions : ndarray, shape (n_drones, 3)
            Measured positions in m (true + N(0, pose_noise_std_m^2) per axis).
        quaternions : ndarray, shape (n_drones, 4)
            Measured orientations: the true one rotated about world z by
            N(0, yaw_noise_std_rad^2) (measured yaw = true yaw + error).
        """
        pos = np.array(positions, dtype=float).reshape(self.n_drones, 3)
        quat = np.array(quaternions, dtype=float).reshape(self.n_drones, 4)
        if self._pos_std > 0:
            pos += self._pos_std * self._normal(1, (self.n_drones, 3))
        if self._yaw_std > 0:
            half = 0.5 * self._yaw_std * self._normal(1, self.n_drones)
            s, c = np.sin(half), np.cos(half)
            x, y, z, w = quat.T
            # (0, 0, s, c) * q, Hamilton product: rotation about world z
            quat = np.column_stack([c * x - s * y, c * y + s * x, c * z + s * w, c * w - s * z])
        return pos, quat
