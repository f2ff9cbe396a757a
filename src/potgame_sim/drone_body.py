"""A Crazyflie as a PyBullet multibody driven by rotor forces.

The body is a single base link: a collision cylinder (r 0.06 m, h 0.025 m)
with the Crazyflie mass and principal inertia (set with ``changeDynamics``,
overriding the shape-derived inertia), no damping. The rotor thrusts follow
the commanded ones with a first-order lag (``motor_time_constant``). Each
physics step the four rotor thrusts are applied with ``applyExternalForce`` along body z at the
rotor hubs and the rotors' reaction (yaw) torque with
``applyExternalTorque``; PyBullet integrates. External disturbance forces
(wind) are applied at the centre of mass in the world frame
(:meth:`DroneBody.apply_world_force`). The pose is never reset after
spawning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from .crazyflie import CrazyflieParams
from .rotations import quat_to_matrix, yaw_to_quat


@dataclass
class DroneState:
    """Kinematic state of one drone.

    Attributes
    ----------
    position : ndarray, shape (3,)
        Centre of mass in m, world frame.
    quaternion : ndarray, shape (4,)
        Orientation ``(x, y, z, w)``, body to world.
    rotation : ndarray, shape (3, 3)
        Body-to-world rotation matrix.
    velocity : ndarray, shape (3,)
        Linear velocity in m/s, world frame.
    omega_body : ndarray, shape (3,)
        Angular velocity in rad/s, body frame.
    """

    position: np.ndarray
    quaternion: np.ndarray
    rotation: np.ndarray
    velocity: np.ndarray
    omega_body: np.ndarray


class DroneBody:
    """One simulated Crazyflie in a PyBullet world.

    Parameters
    ----------
    client : int
        PyBullet physics client id.
    start : array_like, shape (3,)
        Spawn position in m, world frame.
    yaw : float
        Spawn yaw in rad.
    params : CrazyflieParams
        The vehicle.
    physics_dt : float
        Physics step in s (for the motor lag).
    initial_thrust : float
        Thrust of each rotor at spawn in N (hovering start).
    color : sequence of float, shape (4,)
        RGBA of the visual.
    """

    def __init__(self, client: int, start, yaw: float = 0.0,
                 params: CrazyflieParams | None = None, physics_dt: float = 1.0 / 480.0,
                 initial_thrust: float = 0.0, color=(0.1, 0.3, 0.9, 1.0)) -> None:
        self.client = client
        self.params = params or CrazyflieParams()
        p = self.params
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=p.collision_radius,
                                      height=p.collision_height, physicsClientId=client)
        vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=p.collision_radius,
                                   length=p.collision_height, rgbaColor=list(color),
                                   physicsClientId=client)
        self.body = pb.createMultiBody(baseMass=p.mass, baseCollisionShapeIndex=col,
                                       baseVisualShapeIndex=vis,
                                       basePosition=[float(v) for v in start],
                                       baseOrientation=yaw_to_quat(yaw),
                                       physicsClientId=client)
        pb.changeDynamics(self.body, -1, mass=p.mass, localInertiaDiagonal=list(p.inertia),
                          linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
        self._rotor_pos = [list(r) for r in p.rotor_positions]
        self._yaw_ratio = p.km / p.kf
        self._yaw_signs = p.yaw_signs
        tau = p.motor_time_constant
        self._lag = 1.0 if tau <= 0 else 1.0 - math.exp(-physics_dt / tau)
        self.commanded = np.full(4, float(initial_thrust))
        self.thrusts = self.commanded.copy()

    def state(self) -> DroneState:
        """Read the current state from PyBullet."""
        pos, quat = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        vel, omega = pb.getBaseVelocity(self.body, physicsClientId=self.client)
        rot = quat_to_matrix(quat)
        return DroneState(position=np.array(pos), quaternion=np.array(quat), rotation=rot,
                          velocity=np.array(vel), omega_body=rot.T @ np.array(omega))

    def set_thrusts(self, thrusts: np.ndarray) -> None:
        """Latch commanded rotor thrusts (N, shape (4,)) for the following steps."""
        self.commanded = np.asarray(thrusts, dtype=float).copy()

    def apply_forces(self) -> None:
        """Advance the motor lag and apply rotor forces and yaw torque.

        Must be called before every ``stepSimulation`` (PyBullet clears
        external forces after each step).
        """
        cid = self.client
        self.thrusts += self._lag * (self.commanded - self.thrusts)
        for f, r in zip(self.thrusts, self._rotor_pos):
            pb.applyExternalForce(self.body, -1, [0.0, 0.0, float(f)], r, pb.LINK_FRAME,
                                  physicsClientId=cid)
        tau_z = float(self._yaw_ratio * (self._yaw_signs @ self.thrusts))
        pb.applyExternalTorque(self.body, -1, [0.0, 0.0, tau_z], pb.LINK_FRAME,
                               physicsClientId=cid)

    def apply_world_force(self, force) -> None:
        """Apply an external force at the centre of mass for the next physics step.

        Parameters
        ----------
        force : array_like, shape (3,)
            Force in N, world frame (no torque: it acts at the centre of
            mass). Like :meth:`apply_forces`, call it before every
            ``stepSimulation``.
        """
        pos, _ = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        pb.applyExternalForce(self.body, -1, [float(f) for f in force], pos, pb.WORLD_FRAME,
                              physicsClientId=self.client)

    def dynamics_info(self) -> tuple:
        """``(mass kg, inertia diagonal kg m^2)`` as PyBullet holds them."""
        info = pb.getDynamicsInfo(self.body, -1, physicsClientId=self.client)
        return info[0], tuple(info[2])
