"""Roll-pitch-yaw rotations and their rate maps, batched over leading axes.

Convention: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (URDF rpy, the same as
``pinocchio.rpy.rpyToMatrix``). All functions take arrays of shape ``(..., 3)``
and are written without ``np.cross`` or ``np.linalg`` on small arrays, which
dominate the cost at these sizes.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "cross",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "rpy_rate_map",
    "rpy_rate_map_dot",
]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis (size 3), broadcasting the rest.

    Args:
        a: Array of shape (..., 3).
        b: Array of shape (..., 3).

    Returns:
        ``a x b``, shape the broadcast of both.

    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix of roll-pitch-yaw angles.

    .. math:: R = R_z(\\psi) R_y(\\theta) R_x(\\phi)

    Args:
        rpy: Angles ``[roll, pitch, yaw]`` [rad], shape (..., 3).

    Returns:
        Rotation matrices, shape (..., 3, 3).

    """
    rpy = np.asarray(rpy, dtype=float)
    c = np.cos(rpy)
    s = np.sin(rpy)
    cr, cp, cy = c[..., 0], c[..., 1], c[..., 2]
    sr, sp, sy = s[..., 0], s[..., 1], s[..., 2]
    R = np.empty(rpy.shape[:-1] + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw angles of a rotation matrix (pitch in [-pi/2, pi/2]).

    Args:
        R: Rotation matrices, shape (..., 3, 3).

    Returns:
        Angles ``[roll, pitch, yaw]`` [rad], shape (..., 3).

    """
    R = np.asarray(R, dtype=float)
    out = np.empty(R.shape[:-2] + (3,))
    out[..., 0] = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    out[..., 1] = np.arctan2(-R[..., 2, 0], np.hypot(R[..., 2, 1], R[..., 2, 2]))
    out[..., 2] = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return out


def rpy_rate_map(rpy: np.ndarray) -> np.ndarray:
    """Map from rpy rates to the world-frame angular velocity, ``omega = E(rpy) rpy_dot``.

    .. math::
        E = \\begin{bmatrix} c_\\psi c_\\theta & -s_\\psi & 0 \\\\
            s_\\psi c_\\theta & c_\\psi & 0 \\\\ -s_\\theta & 0 & 1 \\end{bmatrix}

    Args:
        rpy: Angles [rad], shape (..., 3).

    Returns:
        ``E``, shape (..., 3, 3).

    """
    rpy = np.asarray(rpy, dtype=float)
    cp, sp = np.cos(rpy[..., 1]), np.sin(rpy[..., 1])
    cy, sy = np.cos(rpy[..., 2]), np.sin(rpy[..., 2])
    E = np.zeros(rpy.shape[:-1] + (3, 3))
    E[..., 0, 0] = cy * cp
    E[..., 0, 1] = -sy
    E[..., 1, 0] = sy * cp
    E[..., 1, 1] = cy
    E[..., 2, 0] = -sp
    E[..., 2, 2] = 1.0
    return E


def rpy_rate_map_dot(rpy: np.ndarray, rpy_dot: np.ndarray) -> np.ndarray:
    """Time derivative of :func:`rpy_rate_map` along ``rpy_dot``.

    Args:
        rpy: Angles [rad], shape (..., 3).
        rpy_dot: Angle rates [rad/s], shape (..., 3).

    Returns:
        ``dE/dt``, shape (..., 3, 3).

    """
    rpy = np.asarray(rpy, dtype=float)
    cp, sp = np.cos(rpy[..., 1]), np.sin(rpy[..., 1])
    cy, sy = np.cos(rpy[..., 2]), np.sin(rpy[..., 2])
    pd, yd = rpy_dot[..., 1], rpy_dot[..., 2]
    Ed = np.zeros(rpy.shape[:-1] + (3, 3))
    Ed[..., 0, 0] = -sy * cp * yd - cy * sp * pd
    Ed[..., 0, 1] = -cy * yd
    Ed[..., 1, 0] = cy * cp * yd - sy * sp * pd
    Ed[..., 1, 1] = -sy * yd
    Ed[..., 2, 0] = -cp * pd
    return Ed
