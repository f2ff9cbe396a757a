"""Small rotation helpers (NumPy only).

Quaternions are ``(x, y, z, w)`` like PyBullet and ``geometry_msgs``.
Rotation matrices map body-frame vectors to the world frame.
"""

from __future__ import annotations

import math

import numpy as np


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion.

    Parameters
    ----------
    q : array_like, shape (4,)
        Quaternion ``(x, y, z, w)``; normalised here.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R`` with ``v_world = R @ v_body``.
    """
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def yaw_to_quat(yaw: float) -> tuple:
    """Quaternion ``(x, y, z, w)`` of a rotation by ``yaw`` rad about world z."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


def quat_to_yaw(q) -> float:
    """Yaw (rad, ZYX Euler convention) of a quaternion ``(x, y, z, w)``.

    The quaternion is normalised first (the formula assumes unit length).
    """
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        raise ValueError("zero-length quaternion has no yaw")
    x, y, z, w = x / n, y / n, z / n, w / n
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def matrix_to_yaw(rot: np.ndarray) -> float:
    """Yaw (rad, ZYX Euler convention) of a rotation matrix."""
    return math.atan2(rot[1, 0], rot[0, 0])


def tilt_angle(rot: np.ndarray) -> float:
    """Angle in rad between the body z axis and world z (0 = level)."""
    return math.acos(max(-1.0, min(1.0, float(rot[2, 2]))))


def cross(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (faster than ``np.cross`` for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def norm3(a) -> float:
    """Euclidean norm of a 3-vector."""
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def vee(mat: np.ndarray) -> np.ndarray:
    """Vector of a skew-symmetric matrix, shape (3, 3) -> (3,)."""
    return np.array([mat[2, 1], mat[0, 2], mat[1, 0]])


def wrap_angle(angle: float) -> float:
    """Wrap an angle in rad to ``[-pi, pi)``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
