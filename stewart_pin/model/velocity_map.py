"""The map ``S(q)`` from pose rates to tree velocities, its time derivative, and the reductions.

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

Each row ``n^T`` of ``Jc_i^{-1}`` gives a row ``[n^T, ((R a_i) x n)^T E]`` of
``S``. Differentiating (``ld = u.v``, ``ud = (v - ld u)/l``, ``s1 = u.w1``,
``cd = -s1 s1d / c``, ``k = ld/l + cd/c``):

.. math::
    \\dot n_x = -\\dot w_2 / (l c) - k\\, n_x, \\quad
    \\dot n_y = -(\\dot s_1 u + s_1 \\dot u) / (l c) - k\\, n_y, \\quad
    \\dot n_l = \\dot u

which gives ``Sdot`` in closed form. The kernels are compiled with numba: at
these sizes (6 legs, 3 x 3 blocks) numpy's per-call overhead would cost ten
times the Pinocchio kernels themselves.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["tree_state_kernel", "reduce_dynamics", "solve_forward_dynamics"]

_jit = numba.njit(cache=True, fastmath=False, nogil=True)


@_jit
def tree_state_kernel(
    q: np.ndarray,
    qd: np.ndarray,
    with_velocity: bool,
    b: np.ndarray,
    a: np.ndarray,
    axis1: np.ndarray,
    frames_T: np.ndarray,
    q_leg: np.ndarray,
    rows_leg: np.ndarray,
    ff_q: int,
    ff_v: int,
    Q: np.ndarray,
    Qd: np.ndarray,
    S: np.ndarray,
    Sdot: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """Fill ``Q`` (nq,), ``S`` (nv, 6) and, if ``with_velocity``, ``Qd`` (nv,) and ``Sdot`` (nv, 6).

    Returns:
        ``False`` (and fills nothing) if ``q`` or ``qd`` holds a NaN or inf.

    """
    for i in range(6):
        if not (math.isfinite(q[i]) and math.isfinite(qd[i])):
            return False
    cr, sr = math.cos(q[3]), math.sin(q[3])
    cp, sp = math.cos(q[4]), math.sin(q[4])
    cy, sy = math.cos(q[5]), math.sin(q[5])
    R = np.empty((3, 3))
    R[0, 0] = cy * cp
    R[0, 1] = cy * sp * sr - sy * cr
    R[0, 2] = cy * sp * cr + sy * sr
    R[1, 0] = sy * cp
    R[1, 1] = sy * sp * sr + cy * cr
    R[1, 2] = sy * sp * cr - cy * sr
    R[2, 0] = -sp
    R[2, 1] = cp * sr
    R[2, 2] = cp * cr
    E = np.zeros((3, 3))
    E[0, 0] = cy * cp
    E[0, 1] = -sy
    E[1, 0] = sy * cp
    E[1, 1] = cy
    E[2, 0] = -sp
    E[2, 2] = 1.0
    # platform configuration: position and quaternion [x, y, z, w]
    hr, hp, hy = 0.5 * q[3], 0.5 * q[4], 0.5 * q[5]
    chr_, shr = math.cos(hr), math.sin(hr)
    chp, shp = math.cos(hp), math.sin(hp)
    chy, shy = math.cos(hy), math.sin(hy)
    Q[ff_q] = q[0]
    Q[ff_q + 1] = q[1]
    Q[ff_q + 2] = q[2]
    Q[ff_q + 3] = shr * chp * chy - chr_ * shp * shy
    Q[ff_q + 4] = chr_ * shp * chy + shr * chp * shy
    Q[ff_q + 5] = chr_ * chp * shy - shr * shp * chy
    Q[ff_q + 6] = chr_ * chp * chy + shr * shp * shy
    # platform rows of S: [R^T, 0; 0, R^T E]
    for i in range(6):
        for j in range(6):
            S[ff_v + i, j] = 0.0
    for i in range(3):
        for j in range(3):
            S[ff_v + i, j] = R[j, i]
            acc = 0.0
            for m in range(3):
                acc += R[m, i] * E[m, j]
            S[ff_v + 3 + i, 3 + j] = acc
    Ed = np.zeros((3, 3))
    omega = np.zeros(3)
    if with_velocity:
        pd_, yd = qd[4], qd[5]
        Ed[0, 0] = -sy * cp * yd - cy * sp * pd_
        Ed[0, 1] = -cy * yd
        Ed[1, 0] = cy * cp * yd - sy * sp * pd_
        Ed[1, 1] = -sy * yd
        Ed[2, 0] = -cp * pd_
        for i in range(3):
            omega[i] = E[i, 0] * qd[3] + E[i, 1] * qd[4] + E[i, 2] * qd[5]
        wb = np.empty(3)
        for i in range(3):
            wb[i] = R[0, i] * omega[0] + R[1, i] * omega[1] + R[2, i] * omega[2]
        # d/dt R^T = -[w_b]x R^T
        Rtd = np.empty((3, 3))
        for j in range(3):
            c0, c1, c2 = R[j, 0], R[j, 1], R[j, 2]  # column j of R^T
            Rtd[0, j] = -(wb[1] * c2 - wb[2] * c1)
            Rtd[1, j] = -(wb[2] * c0 - wb[0] * c2)
            Rtd[2, j] = -(wb[0] * c1 - wb[1] * c0)
        for i in range(6):
            for j in range(6):
                Sdot[ff_v + i, j] = 0.0
        for i in range(3):
            Qd[ff_v + i] = R[0, i] * qd[0] + R[1, i] * qd[1] + R[2, i] * qd[2]
            Qd[ff_v + 3 + i] = wb[i]
            for j in range(3):
                Sdot[ff_v + i, j] = Rtd[i, j]
                acc = 0.0
                for m in range(3):
                    acc += Rtd[i, m] * E[m, j] + R[m, i] * Ed[m, j]
                Sdot[ff_v + 3 + i, 3 + j] = acc
    ra = np.empty(3)
    u = np.empty(3)
    n = np.empty((3, 3))
    nd = np.empty((3, 3))
    rad = np.empty(3)
    v = np.empty(3)
    ud = np.empty(3)
    w2 = np.empty(3)
    w2d = np.empty(3)
    m1 = np.empty(3)
    m2 = np.empty(3)
    for k in range(6):
        for i in range(3):
            ra[i] = R[i, 0] * a[k, 0] + R[i, 1] * a[k, 1] + R[i, 2] * a[k, 2]
        d0 = q[0] + ra[0] - b[k, 0]
        d1 = q[1] + ra[1] - b[k, 1]
        d2 = q[2] + ra[2] - b[k, 2]
        ln = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        u[0], u[1], u[2] = d0 / ln, d1 / ln, d2 / ln
        ul0 = frames_T[k, 0, 0] * u[0] + frames_T[k, 0, 1] * u[1] + frames_T[k, 0, 2] * u[2]
        ul1 = frames_T[k, 1, 0] * u[0] + frames_T[k, 1, 1] * u[1] + frames_T[k, 1, 2] * u[2]
        ul2 = frames_T[k, 2, 0] * u[0] + frames_T[k, 2, 1] * u[1] + frames_T[k, 2, 2] * u[2]
        Q[q_leg[k, 0]] = math.atan2(-ul1, ul2)
        Q[q_leg[k, 1]] = math.asin(min(1.0, max(-1.0, ul0)))
        Q[q_leg[k, 2]] = ln
        w10, w11, w12 = axis1[k, 0], axis1[k, 1], axis1[k, 2]
        s1 = u[0] * w10 + u[1] * w11 + u[2] * w12
        c = math.sqrt(1.0 - s1 * s1)
        w2[0] = (u[1] * w12 - u[2] * w11) / c
        w2[1] = (u[2] * w10 - u[0] * w12) / c
        w2[2] = (u[0] * w11 - u[1] * w10) / c
        lc = ln * c
        for i in range(3):
            n[0, i] = -w2[i] / lc
            n[1, i] = (axis1[k, i] - s1 * u[i]) / lc
            n[2, i] = u[i]
        for r in range(3):
            row = rows_leg[k, r]
            m1[0] = ra[1] * n[r, 2] - ra[2] * n[r, 1]
            m1[1] = ra[2] * n[r, 0] - ra[0] * n[r, 2]
            m1[2] = ra[0] * n[r, 1] - ra[1] * n[r, 0]
            for j in range(3):
                S[row, j] = n[r, j]
                S[row, 3 + j] = m1[0] * E[0, j] + m1[1] * E[1, j] + m1[2] * E[2, j]
        if not with_velocity:
            continue
        rad[0] = omega[1] * ra[2] - omega[2] * ra[1]
        rad[1] = omega[2] * ra[0] - omega[0] * ra[2]
        rad[2] = omega[0] * ra[1] - omega[1] * ra[0]
        for i in range(3):
            v[i] = qd[i] + rad[i]
        ld = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
        for i in range(3):
            ud[i] = (v[i] - ld * u[i]) / ln
        s1d = ud[0] * w10 + ud[1] * w11 + ud[2] * w12
        cd = -s1 * s1d / c
        kk = ld / ln + cd / c
        w2d[0] = ((ud[1] * w12 - ud[2] * w11) - w2[0] * cd) / c
        w2d[1] = ((ud[2] * w10 - ud[0] * w12) - w2[1] * cd) / c
        w2d[2] = ((ud[0] * w11 - ud[1] * w10) - w2[2] * cd) / c
        for i in range(3):
            nd[0, i] = -w2d[i] / lc - kk * n[0, i]
            nd[1, i] = -(s1d * u[i] + s1 * ud[i]) / lc - kk * n[1, i]
            nd[2, i] = ud[i]
        for r in range(3):
            row = rows_leg[k, r]
            Qd[row] = n[r, 0] * v[0] + n[r, 1] * v[1] + n[r, 2] * v[2]
            # m1 = ra x n, m2 = rad x n + ra x nd
            m1[0] = ra[1] * n[r, 2] - ra[2] * n[r, 1]
            m1[1] = ra[2] * n[r, 0] - ra[0] * n[r, 2]
            m1[2] = ra[0] * n[r, 1] - ra[1] * n[r, 0]
            m2[0] = rad[1] * n[r, 2] - rad[2] * n[r, 1] + ra[1] * nd[r, 2] - ra[2] * nd[r, 1]
            m2[1] = rad[2] * n[r, 0] - rad[0] * n[r, 2] + ra[2] * nd[r, 0] - ra[0] * nd[r, 2]
            m2[2] = rad[0] * n[r, 1] - rad[1] * n[r, 0] + ra[0] * nd[r, 1] - ra[1] * nd[r, 0]
            for j in range(3):
                Sdot[row, j] = nd[r, j]
                Sdot[row, 3 + j] = (
                    m2[0] * E[0, j]
                    + m2[1] * E[1, j]
                    + m2[2] * E[2, j]
                    + m1[0] * Ed[0, j]
                    + m1[1] * Ed[1, j]
                    + m1[2] * Ed[2, j]
                )
    return True


@_jit
def reduce_dynamics(
    M: np.ndarray,
    C: np.ndarray,
    g: np.ndarray,
    S: np.ndarray,
    Sdot: np.ndarray,
    rows_p: np.ndarray,
    cylinder: bool,
    mats: np.ndarray,
    vecs: np.ndarray,
) -> float:  # pragma: no cover - compiled
    """Task-space (Eq. 18) and, if ``cylinder``, cylinder-space (Eq. 19) terms, in place.

    Writes ``mats[0..3] = M_P, C_P, J, Jdot`` and ``vecs[0] = G_P`` with
    ``M_P = S^T M S``, ``C_P = S^T C S + S^T M Sdot``, ``G_P = S^T g``; with
    ``cylinder`` also ``mats[4..7] = M~, C~, J^-1, d(J^-1)/dt`` and ``vecs[1] = G~``.

    Returns:
        The 1-norm condition number of ``J`` (``inf`` if singular), or 0 when
        ``cylinder`` is false.

    """
    StM = S.T @ M
    MP = StM @ S
    CP = S.T @ (C @ S) + StM @ Sdot
    GP = S.T @ g
    mats[0] = MP
    mats[1] = CP
    vecs[0] = GP
    for k in range(6):
        r = rows_p[k]
        for j in range(6):
            mats[2, k, j] = S[r, j]
            mats[3, k, j] = Sdot[r, j]
    if not cylinder:
        return 0.0
    J = mats[2].copy()
    det = np.linalg.det(J)
    if det == 0.0 or not np.isfinite(det):
        return np.inf
    Jinv = np.linalg.inv(J)
    n1 = 0.0
    n2 = 0.0
    for j in range(6):
        s_a = 0.0
        s_b = 0.0
        for i in range(6):
            s_a += abs(J[i, j])
            s_b += abs(Jinv[i, j])
        n1 = max(n1, s_a)
        n2 = max(n2, s_b)
    Jinv_dot = -(Jinv @ mats[3].copy() @ Jinv)
    JinvT = Jinv.T.copy()
    mats[4] = JinvT @ (MP @ Jinv)
    mats[5] = JinvT @ (MP @ Jinv_dot + CP @ Jinv)
    mats[6] = Jinv
    mats[7] = Jinv_dot
    vecs[1] = JinvT @ GP
    return n1 * n2


@_jit
def solve_forward_dynamics(
    M: np.ndarray,
    h: np.ndarray,
    S: np.ndarray,
    rows_p: np.ndarray,
    f: np.ndarray,
    leg_mass: np.ndarray,
    wrench: np.ndarray,
    qdd: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Solve ``(M_P + J^T diag(m) J) qdd = J^T f - S^T h + w`` for ``qdd``, in place.

    With ``h = rnea(Q, Qd, Sdot qd) = S``-lifted ``C_P qd + G_P`` this is Eq. 18
    (``m = 0``), or Eq. 18 with the actuators' own inertia ``M_A`` reflected
    through the legs (``m = M_A``; ``f`` must then already hold ``-M_A Jdot qd``).
    """
    MP = S.T @ (M @ S)
    rhs = -(S.T @ h)
    for j in range(6):
        rhs[j] += wrench[j]
    for k in range(6):
        r = rows_p[k]
        for j in range(6):
            rhs[j] += S[r, j] * f[k]
            if leg_mass[k] != 0.0:
                for i in range(6):
                    MP[j, i] += S[r, j] * leg_mass[k] * S[r, i]
    qdd[:] = np.linalg.solve(MP, rhs)
