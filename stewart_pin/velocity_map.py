"""The map ``S(q)`` from pose rates to tree velocities, and its time derivative.

For a pose ``q`` the tree coordinates (platform free-flyer + 18 leg joints)
follow from the loop closures, so ``Qd = S(q) qd`` with ``S = dQ/dq`` (24 x 6).

Platform rows (Pinocchio's free-flyer velocity is the body-frame linear and
angular velocity): ``v = R^T pd``, ``w_b = R^T E rpyd``.

Leg rows: the rod tip moves with the platform anchor, ``v_i = pd + w x R a_i``,
and the leg joint rates are ``Jc_i^{-1} v_i`` with the closed-form inverse of the
3 x 3 joint Jacobian ``Jc_i = [w1 x r, w2 x r, u]`` (``r = l u``, ``w1`` the first
universal-joint axis, ``w2 = (u x w1) / c`` the second, ``c = |u x w1|``):

.. math::
    Jc_i^{-1} = \\begin{bmatrix} -w_2^T / (l c) \\\\ (w_1 - (u^T w_1) u)^T / (l c) \\\\ u^T \\end{bmatrix}

Each row ``n^T`` of ``Jc_i^{-1}`` gives a row ``[n^T, ((R a_i) x n)^T E]`` of ``S``,
and its derivative gives ``Sdot`` in closed form (no finite differences).
"""

from __future__ import annotations

import numpy as np

from .kinematics import LegState
from .rotations import cross, rpy_rate_map_dot

__all__ = ["leg_row_directions", "velocity_map", "velocity_map_dot"]


def leg_row_directions(s: LegState, axis1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows of ``Jc^{-1}`` for every leg.

    Args:
        s: Leg state of N poses.
        axis1: First universal-joint axis of each leg (base frame), shape (6, 3).

    Returns:
        ``n`` of shape (N, 6, 3, 3) (rows for theta_x, theta_y, l), the cosine
        ``c`` (N, 6) and ``s1 = u . w1`` (N, 6).
    """
    u = s.u
    s1 = np.einsum("nki,ki->nk", u, axis1)
    c = np.sqrt(1.0 - s1 * s1)
    w2 = cross(u, axis1) / c[..., None]
    lc = (s.lengths * c)[..., None]
    n = np.empty(u.shape[:2] + (3, 3))
    n[..., 0, :] = -w2 / lc
    n[..., 1, :] = (axis1 - s1[..., None] * u) / lc
    n[..., 2, :] = u
    return n, c, s1


def velocity_map(s: LegState, n: np.ndarray, out: np.ndarray, rows_ff: slice, rows_leg: np.ndarray) -> None:
    """Fill ``S`` (shape (N, 24, 6)) in place.

    Args:
        s: Leg state of N poses.
        n: Leg row directions from :func:`leg_row_directions`.
        out: Destination, shape (N, nv, 6).
        rows_ff: Free-flyer velocity rows (6 of them).
        rows_leg: Leg joint rows, shape (6, 3) (theta_x, theta_y, l per leg).
    """
    Rt = np.swapaxes(s.R, 1, 2)
    ff = rows_ff.start
    out[:, ff : ff + 3, :3] = Rt
    out[:, ff : ff + 3, 3:] = 0.0
    out[:, ff + 3 : ff + 6, :3] = 0.0
    out[:, ff + 3 : ff + 6, 3:] = np.matmul(Rt, s.E)
    out[:, rows_leg, :3] = n
    out[:, rows_leg, 3:] = np.matmul(cross(s.ra[:, :, None, :], n), s.E[:, None])


def velocity_map_dot(
    s: LegState,
    n: np.ndarray,
    c: np.ndarray,
    s1: np.ndarray,
    axis1: np.ndarray,
    qd: np.ndarray,
    out: np.ndarray,
    rows_ff: slice,
    rows_leg: np.ndarray,
) -> None:
    """Fill ``Sdot = dS/dt`` along ``qd`` (shape (N, 6)) in place, shape (N, nv, 6).

    With ``v`` the anchor velocity, ``ld = u.v``, ``ud = (v - ld u) / l``,
    ``s1d = ud . w1``, ``cd = -s1 s1d / c`` and ``k = ld / l + cd / c``:

    .. math::
        \\dot n_x = -\\dot w_2 / (l c) - k\\, n_x, \\quad
        \\dot n_y = -(\\dot s_1 u + s_1 \\dot u) / (l c) - k\\, n_y, \\quad
        \\dot n_l = \\dot u
    """
    E = s.E
    rpyd = qd[:, 3:]
    omega = np.matmul(E, rpyd[..., None])[..., 0]
    ra_dot = cross(omega[:, None, :], s.ra)
    v = qd[:, None, :3] + ra_dot
    u = s.u
    ld = np.einsum("nki,nki->nk", u, v)
    l = s.lengths
    ud = (v - ld[..., None] * u) / l[..., None]
    s1d = np.einsum("nki,ki->nk", ud, axis1)
    cd = -s1 * s1d / c
    k = (ld / l + cd / c)[..., None]
    lc = (l * c)[..., None]
    w2 = -n[..., 0, :] * lc
    w2d = (cross(ud, axis1) - w2 * cd[..., None]) / c[..., None]
    nd = np.empty_like(n)
    nd[..., 0, :] = -w2d / lc - k * n[..., 0, :]
    nd[..., 1, :] = -(s1d[..., None] * u + s1[..., None] * ud) / lc - k * n[..., 1, :]
    nd[..., 2, :] = ud
    Ed = rpy_rate_map_dot(s.rpy, rpyd)
    Rt = np.swapaxes(s.R, 1, 2)
    omega_b = np.matmul(Rt, omega[..., None])[..., 0]
    # d/dt R^T = -[w_b]x R^T
    Rt_dot = -cross(omega_b[:, None, :], np.swapaxes(Rt, 1, 2)).swapaxes(1, 2)
    ff = rows_ff.start
    out[:, ff : ff + 3, :3] = Rt_dot
    out[:, ff : ff + 3, 3:] = 0.0
    out[:, ff + 3 : ff + 6, :3] = 0.0
    out[:, ff + 3 : ff + 6, 3:] = np.matmul(Rt_dot, E) + np.matmul(Rt, Ed)
    out[:, rows_leg, :3] = nd
    ra_b = s.ra[:, :, None, :]
    out[:, rows_leg, 3:] = np.matmul(
        cross(ra_dot[:, :, None, :], n) + cross(ra_b, nd), E[:, None]
    ) + np.matmul(cross(ra_b, n), Ed[:, None])
