"""A rod carried by two drones: a capsule body on two ball joints.

A world may hold several rods (one per carrying pair; a drone carries at
most one, see :meth:`potgame_sim.config.WorldConfig.validate`).

The rod is its own dynamic body (capsule along its local z axis, ~10 g)
joined to each drone by a ``JOINT_POINT2POINT`` constraint (a ball joint, so
no torque reaches the drones' attitude loops when attached at the centre).
Rod-drone collisions are filtered out. PyBullet's constraints are soft and
solved iteratively, so the attachment points can drift apart under load; the
monitor measures that drift from the real rod pose (:meth:`Rod.pivots`).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from .rotations import quat_to_matrix


def _quat_z_to(direction: np.ndarray) -> list:
    """Quaternion ``(x, y, z, w)`` rotating the z axis onto ``direction``."""
    z = np.array([0.0, 0.0, 1.0])
    u = direction / np.linalg.norm(direction)
    c = float(z @ u)
    if c < -1.0 + 1e-9:
        return [1.0, 0.0, 0.0, 0.0]
    axis = np.cross(z, u)
    q = np.array([axis[0], axis[1], axis[2], 1.0 + c])
    return list(q / np.linalg.norm(q))


class Rod:
    """A capsule rod joined to two drone bodies.

    Parameters
    ----------
    client : int
        PyBullet physics client id.
    body_a, body_b : int
        PyBullet body ids of the two drones.
    length : float
        Distance between the attachment points in m.
    mass : float
        Rod mass in kg.
    radius : float
        Capsule radius in m.
    attach_offset_z : float
        Attachment point below each drone's centre in m (body frame -z).
    max_force : float
        ``maxForce`` of each constraint in N.
    name : str
        The rod's name in the monitor and in contacts (``rod:<a>-<b>``).
    """

    def __init__(self, client: int, body_a: int, body_b: int, length: float = 0.5,
                 mass: float = 0.010, radius: float = 0.005, attach_offset_z: float = 0.0,
                 max_force: float = 1000.0, name: str = "rod") -> None:
        self.client = client
        self.name = name
        self.length = float(length)
        self.bodies = (body_a, body_b)
        self._drone_anchor = np.array([0.0, 0.0, -float(attach_offset_z)])
        self._rod_anchors = (np.array([0.0, 0.0, -0.5 * self.length]),
                             np.array([0.0, 0.0, 0.5 * self.length]))
        a, b = (self._drone_point(body) for body in self.bodies)
        cid = client
        col = pb.createCollisionShape(pb.GEOM_CAPSULE, radius=radius, height=self.length,
                                      physicsClientId=cid)
        vis = pb.createVisualShape(pb.GEOM_CAPSULE, radius=radius, length=self.length,
                                   rgbaColor=[0.9, 0.5, 0.1, 1.0], physicsClientId=cid)
        self.body = pb.createMultiBody(baseMass=mass, baseCollisionShapeIndex=col,
                                       baseVisualShapeIndex=vis,
                                       basePosition=list(0.5 * (a + b)),
                                       baseOrientation=_quat_z_to(b - a), physicsClientId=cid)
        pb.changeDynamics(self.body, -1, linearDamping=0.0, angularDamping=0.01,
                          physicsClientId=cid)
        self.constraints = []
        for drone, anchor in zip(self.bodies, self._rod_anchors):
            pb.setCollisionFilterPair(self.body, drone, -1, -1, 0, physicsClientId=cid)
            c = pb.createConstraint(drone, -1, self.body, -1, pb.JOINT_POINT2POINT,
                                    [0.0, 0.0, 0.0], list(self._drone_anchor), list(anchor),
                                    physicsClientId=cid)
            pb.changeConstraint(c, maxForce=float(max_force), physicsClientId=cid)
            self.constraints.append(c)

    def _drone_point(self, body: int) -> np.ndarray:
        pos, quat = pb.getBasePositionAndOrientation(body, physicsClientId=self.client)
        return np.array(pos) + quat_to_matrix(quat) @ self._drone_anchor

    def pivots(self) -> tuple[np.ndarray, np.ndarray]:
        """Attachment points in the world frame.

        Returns
        -------
        drone_points : ndarray, shape (2, 3)
            The attachment point on each drone, m.
        rod_points : ndarray, shape (2, 3)
            The matching end point on the rod body, m.
        """
        drone_pts = np.array([self._drone_point(b) for b in self.bodies])
        pos, quat = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        rot = quat_to_matrix(quat)
        rod_pts = np.array([np.array(pos) + rot @ a for a in self._rod_anchors])
        return drone_pts, rod_pts

    def constraint_forces(self) -> np.ndarray:
        """Constraint reaction forces of the two joints, shape (2, 3), N."""
        return np.array([pb.getConstraintState(c, physicsClientId=self.client)[:3]
                         for c in self.constraints])
