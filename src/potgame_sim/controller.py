"""Onboard-style cascaded position/attitude controller for one Crazyflie.

Outer loop (position, world frame): a PID on the position error with
velocity and acceleration feed-forward gives a desired acceleration

    a_cmd = a_ff + Kp (p_ref - p) + Kd (v_ref - v) + Ki int(p_ref - p) dt,

limited in tilt, and the desired force ``F = m_ff (a_cmd + g e_z)``, where the
feed-forward mass ``m_ff`` is the drone's mass plus the carried payload share
(half the rod). The collective thrust is ``F`` projected on the current body
z axis; the desired attitude has body z along ``F`` and the reference yaw.

Inner loop (attitude, body frame): the geometric (Lee/Mellinger) attitude
error ``e_R = vee(R_d^T R - R^T R_d) / 2`` and rate error ``e_w = w``
give the torque ``tau = J (-kR e_R - kW e_w) + w x J w``.
The gains are accelerations (per unit mass / inertia), so they do not depend
on the payload.

Both loops run at the control rate; the result is turned into rotor thrusts
by :class:`potgame_sim.crazyflie.Mixer`. The setpoint type lives in
:mod:`potgame_sim.setpoint` (re-exported here).

Level mode (``update(..., level=True)``, the firmware watchdog's first
stage, see :mod:`potgame_sim.commander`): x/y control is off -- zero
horizontal acceleration command and no horizontal integral, so the attitude
is levelled and the drone drifts with its momentum -- while the altitude and
yaw of the setpoint are still held.

Tuning (defaults of :class:`ControllerGains`, 240 Hz, 20 ms motor lag): the
position gains are the reference cascaded-PID gains divided by the mass
(0.4/0.027 ~ 14.8 1/s^2, 0.2/0.027 ~ 7.4 1/s horizontally), slightly
rounded, with the vertical loop softened to 30/11 (damping ~1). The attitude
loop is ~30 rad/s (roll/pitch) with damping ~1, about 5x faster than the
position loop. The integral is small and only integrates near the setpoint
(``i_range``) so steps do not wind it up; it removes payload-mass errors.
Measured: 0.5 m step overshoot < 0.1 %, settling (2.5 cm) ~1.15 s in x/y,
~0.9 s in z; 1 m/s trapezoidal full-state tracking error < 2 cm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .crazyflie import CrazyflieParams, Mixer
from .rotations import cross, norm3, vee
from .setpoint import Setpoint

__all__ = ["CascadedController", "ControlOutput", "ControllerGains", "Setpoint"]

_XY = np.array([True, True, False])


@dataclass
class ControllerGains:
    """Gains of :class:`CascadedController`.

    Attributes
    ----------
    kp : tuple, shape (3,)
        Position gains (x, y, z) in 1/s^2.
    kd : tuple, shape (3,)
        Velocity gains in 1/s.
    ki : tuple, shape (3,)
        Position-integral gains in 1/s^3.
    i_limit : tuple, shape (3,)
        Clamp of the position-error integral in m s.
    i_range : float
        The integral only accumulates on axes whose position error is below
        this (m), so large steps do not wind it up.
    k_att : tuple, shape (3,)
        Attitude gains (roll, pitch, yaw) in 1/s^2.
    k_rate : tuple, shape (3,)
        Body-rate gains in 1/s.
    max_tilt_rad : float
        Largest commanded tilt in rad.
    max_accel : float
        Bound on the norm of the commanded acceleration in m/s^2.
    """

    kp: tuple = (14.0, 14.0, 30.0)
    kd: tuple = (7.0, 7.0, 11.0)
    ki: tuple = (0.5, 0.5, 2.0)
    i_limit: tuple = (0.2, 0.2, 0.2)
    i_range: float = 0.05
    k_att: tuple = (900.0, 900.0, 150.0)
    k_rate: tuple = (60.0, 60.0, 25.0)
    max_tilt_rad: float = math.radians(35.0)
    max_accel: float = 12.0


@dataclass
class ControlOutput:
    """One controller update.

    Attributes
    ----------
    thrusts : ndarray, shape (4,)
        Rotor thrusts in N (M1..M4), within the rotor limits.
    thrust : float
        Commanded collective thrust in N (before the mixer).
    torque : ndarray, shape (3,)
        Commanded body torque in N m.
    desired_rotation : ndarray, shape (3, 3)
        Attitude reference (body to world).
    """

    thrusts: np.ndarray
    thrust: float
    torque: np.ndarray
    desired_rotation: np.ndarray


class CascadedController:
    """Position + attitude controller of one drone.

    Parameters
    ----------
    dt : float
        Control period in s.
    params : CrazyflieParams
        The vehicle.
    gains : ControllerGains
        Loop gains.
    payload_mass : float
        Mass in kg the drone carries (half the rod), added to the thrust
        feed-forward.
    """

    def __init__(self, dt: float, params: CrazyflieParams | None = None,
                 gains: ControllerGains | None = None, payload_mass: float = 0.0) -> None:
        self.dt = float(dt)
        self.params = params or CrazyflieParams()
        self.gains = gains or ControllerGains()
        self.mixer = Mixer(self.params)
        self.mass_ff = self.params.mass + float(payload_mass)
        self._inertia = np.asarray(self.params.inertia, dtype=float)
        self._kp = np.asarray(self.gains.kp, dtype=float)
        self._kd = np.asarray(self.gains.kd, dtype=float)
        self._ki = np.asarray(self.gains.ki, dtype=float)
        self._ilim = np.asarray(self.gains.i_limit, dtype=float)
        self._katt = np.asarray(self.gains.k_att, dtype=float)
        self._krate = np.asarray(self.gains.k_rate, dtype=float)
        self._integral = np.zeros(3)

    def reset(self) -> None:
        """Clear the integral state."""
        self._integral[:] = 0.0

    def update(self, setpoint: Setpoint, position: np.ndarray, velocity: np.ndarray,
               rotation: np.ndarray, omega_body: np.ndarray,
               level: bool = False) -> ControlOutput:
        """Compute rotor thrusts for the current state.

        Parameters
        ----------
        setpoint : Setpoint
            Reference in the world frame.
        position, velocity : ndarray, shape (3,)
            Drone position (m) and velocity (m/s), world frame.
        rotation : ndarray, shape (3, 3)
            Body-to-world rotation.
        omega_body : ndarray, shape (3,)
            Angular velocity in rad/s, body frame.
        level : bool
            x/y control off (see the module docstring): only the setpoint's
            altitude and yaw are tracked, the attitude is levelled.

        Returns
        -------
        ControlOutput
        """
        g = self.params.gravity
        e_p = setpoint.position - position
        e_v = setpoint.velocity - velocity
        active = np.abs(e_p) < self.gains.i_range
        if level:                       # no horizontal integral (and none kept for later)
            active = active & ~_XY
            self._integral[:2] = 0.0
        self._integral = np.clip(self._integral + np.where(active, e_p, 0.0) * self.dt,
                                 -self._ilim, self._ilim)
        acc = (setpoint.acceleration + self._kp * e_p + self._kd * e_v
               + self._ki * self._integral)
        if level:                       # zero horizontal acceleration: level attitude
            acc[:2] = 0.0
        acc = self._limit_acceleration(acc, g)
        force = self.mass_ff * (acc + np.array([0.0, 0.0, g]))
        z_des = force / norm3(force)
        rot_des = self._desired_rotation(z_des, setpoint.yaw)
        thrust = float(force @ rotation[:, 2])
        thrust = min(max(thrust, 0.0), self.params.max_total_thrust)

        e_r = 0.5 * vee(rot_des.T @ rotation - rotation.T @ rot_des)
        jw = self._inertia * omega_body
        torque = self._inertia * (-self._katt * e_r - self._krate * omega_body)
        torque = torque + cross(omega_body, jw)
        thrusts = self.mixer.thrusts_from_wrench(thrust, torque)
        return ControlOutput(thrusts=thrusts, thrust=thrust, torque=torque,
                             desired_rotation=rot_des)

    def _limit_acceleration(self, acc: np.ndarray, g: float) -> np.ndarray:
        norm = norm3(acc)
        if norm > self.gains.max_accel:
            acc = acc * (self.gains.max_accel / norm)
        # keep the thrust vector pointing up and within the tilt limit
        az = max(acc[2] + g, 0.2 * g)
        horiz = acc[:2]
        h = math.hypot(horiz[0], horiz[1])
        h_max = az * math.tan(self.gains.max_tilt_rad)
        if h > h_max:
            horiz = horiz * (h_max / h)
        return np.array([horiz[0], horiz[1], az - g])

    @staticmethod
    def _desired_rotation(z_des: np.ndarray, yaw: float) -> np.ndarray:
        x_c = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        y_des = cross(z_des, x_c)
        y_des /= norm3(y_des)
        x_des = cross(y_des, z_des)
        return np.column_stack([x_des, y_des, z_des])
