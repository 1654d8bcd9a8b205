"""Roll-pitch-yaw rotations and their rate maps: each formula written once.

Convention (``docs/physics.md``, "Conventions"): ``R = Rz(yaw) @ Ry(pitch) @
Rx(roll)`` (URDF rpy, the same as ``pinocchio.rpy.rpyToMatrix``); ``E`` maps rpy
rates to the world-frame angular velocity, ``omega = E(rpy) rpy_dot``.

The formulas live in the compiled single-pose functions :func:`rotation_and_rate_map`,
:func:`rate_map_dot_into` and :func:`rpy_quaternion_into`, which the compiled
kinematics and velocity-map kernels call; the batched array functions
(:func:`rpy_to_matrix`, :func:`rpy_rate_map`, :func:`rpy_rate_map_dot`) loop them
over a batch.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel as _jit

__all__ = [
    "cross",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "rpy_rate_map",
    "rpy_rate_map_dot",
    "rotation_and_rate_map",
    "rate_map_dot_into",
    "rpy_quaternion_into",
]


@_jit
def rotation_and_rate_map(
    roll: float, pitch: float, yaw: float, R: np.ndarray, E: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Fill ``R`` (3, 3) and ``E`` (3, 3) of one set of rpy angles [rad].

    .. math::
        R = R_z(\\psi) R_y(\theta) R_x(\\phi), \\quad
        E = \begin{bmatrix} c_\\psi c_\theta & -s_\\psi & 0 \\
            s_\\psi c_\theta & c_\\psi & 0 \\ -s_\theta & 0 & 1 \\end{bmatrix}
    """
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    R[0, 0] = cy * cp
    R[0, 1] = cy * sp * sr - sy * cr
    R[0, 2] = cy * sp * cr + sy * sr
    R[1, 0] = sy * cp
    R[1, 1] = sy * sp * sr + cy * cr
    R[1, 2] = sy * sp * cr - cy * sr
    R[2, 0] = -sp
    R[2, 1] = cp * sr
    R[2, 2] = cp * cr
    E[0, 0] = cy * cp
    E[0, 1] = -sy
    E[0, 2] = 0.0
    E[1, 0] = sy * cp
    E[1, 1] = cy
    E[1, 2] = 0.0
    E[2, 0] = -sp
    E[2, 1] = 0.0
    E[2, 2] = 1.0


@_jit
def rate_map_dot_into(
    pitch: float, yaw: float, pitch_dot: float, yaw_dot: float, Ed: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Fill ``Ed = dE/dt`` (3, 3) along the rpy rates (``E`` does not depend on roll)."""
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    Ed[0, 0] = -sy * cp * yaw_dot - cy * sp * pitch_dot
    Ed[0, 1] = -cy * yaw_dot
    Ed[0, 2] = 0.0
    Ed[1, 0] = cy * cp * yaw_dot - sy * sp * pitch_dot
    Ed[1, 1] = -sy * yaw_dot
    Ed[1, 2] = 0.0
    Ed[2, 0] = -cp * pitch_dot
    Ed[2, 1] = 0.0
    Ed[2, 2] = 0.0


@_jit
def rpy_quaternion_into(
    roll: float, pitch: float, yaw: float, out: np.ndarray, offset: int
) -> None:  # pragma: no cover - compiled
    """Write the unit quaternion ``[x, y, z, w]`` of ``R`` (Pinocchio's order) at ``out[offset:offset + 4]``."""
    hr, hp, hy = 0.5 * roll, 0.5 * pitch, 0.5 * yaw
    chr_, shr = math.cos(hr), math.sin(hr)
    chp, shp = math.cos(hp), math.sin(hp)
    chy, shy = math.cos(hy), math.sin(hy)
    out[offset] = shr * chp * chy - chr_ * shp * shy
    out[offset + 1] = chr_ * shp * chy + shr * chp * shy
    out[offset + 2] = chr_ * chp * shy - shr * shp * chy
    out[offset + 3] = chr_ * chp * chy + shr * shp * shy


@_jit
def _batch_rotations(rpy: np.ndarray, R: np.ndarray, E: np.ndarray) -> None:  # pragma: no cover - compiled
    for n in range(rpy.shape[0]):
        rotation_and_rate_map(rpy[n, 0], rpy[n, 1], rpy[n, 2], R[n], E[n])


@_jit
def _batch_rate_dots(rpy: np.ndarray, rates: np.ndarray, Ed: np.ndarray) -> None:  # pragma: no cover - compiled
    for n in range(rpy.shape[0]):
        rate_map_dot_into(rpy[n, 1], rpy[n, 2], rates[n, 1], rates[n, 2], Ed[n])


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


def _rotations(rpy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rpy = np.asarray(rpy, dtype=float)
    flat = np.ascontiguousarray(rpy.reshape(-1, 3))
    R = np.empty((flat.shape[0], 3, 3))
    E = np.empty((flat.shape[0], 3, 3))
    _batch_rotations(flat, R, E)
    shape = rpy.shape[:-1] + (3, 3)
    return R.reshape(shape), E.reshape(shape)


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrices ``R = Rz(yaw) Ry(pitch) Rx(roll)`` of angles [rad], shape (..., 3) -> (..., 3, 3)."""
    return _rotations(rpy)[0]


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
    """``E(rpy)`` with ``omega = E rpy_dot`` (see :func:`rotation_and_rate_map`), shape (..., 3) -> (..., 3, 3)."""
    return _rotations(rpy)[1]


def rpy_rate_map_dot(rpy: np.ndarray, rpy_dot: np.ndarray) -> np.ndarray:
    """Time derivative of :func:`rpy_rate_map` along ``rpy_dot`` [rad/s], shape (..., 3, 3)."""
    rpy = np.asarray(rpy, dtype=float)
    rates = np.broadcast_to(np.asarray(rpy_dot, dtype=float), rpy.shape)
    flat = np.ascontiguousarray(rpy.reshape(-1, 3))
    Ed = np.empty((flat.shape[0], 3, 3))
    _batch_rate_dots(flat, np.ascontiguousarray(rates.reshape(-1, 3)), Ed)
    return Ed.reshape(rpy.shape[:-1] + (3, 3))
