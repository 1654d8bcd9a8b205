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

import numpy as np

from ..jit import kernel as _jit
from ..jit import stack_matrix, stack_vector
from .kinematics import inverse_and_condition, leg_vector, unit_asin
from .rotations import rate_map_dot_into, rotation_and_rate_map, rpy_quaternion_into

__all__ = [
    "tree_state_kernel",
    "packed_state_kernel",
    "leg_acceleration_kernel",
    "reduce_dynamics",
    "solve_forward_dynamics",
    "inertia_support",
    "tree_configurations",
    "static_leg_forces_kernel",
]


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
    bias: np.ndarray,
    legs: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """Fill ``Q`` (nq,) and ``S`` (nv, 6); with velocity also ``Qd``, ``Sdot``, ``Sdot qd`` and ``legs``.

    ``legs`` (3, 6) holds the leg lengths, ``J qd`` and ``Jdot qd``.

    Returns:
        ``False`` (and fills nothing) if ``q`` or ``qd`` holds a NaN or inf.

    """
    for i in range(6):
        if not (math.isfinite(q[i]) and math.isfinite(qd[i])):
            return False
    R = stack_matrix(3, 3)
    E = stack_matrix(3, 3)
    rotation_and_rate_map(q[3], q[4], q[5], R, E)
    # platform configuration: position and quaternion [x, y, z, w]
    Q[ff_q] = q[0]
    Q[ff_q + 1] = q[1]
    Q[ff_q + 2] = q[2]
    rpy_quaternion_into(q[3], q[4], q[5], Q, ff_q + 3)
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
    Ed = stack_matrix(3, 3)
    omega = stack_vector(3)
    if with_velocity:
        rate_map_dot_into(q[4], q[5], qd[4], qd[5], Ed)
        for i in range(3):
            omega[i] = E[i, 0] * qd[3] + E[i, 1] * qd[4] + E[i, 2] * qd[5]
        wb = stack_vector(3)
        for i in range(3):
            wb[i] = R[0, i] * omega[0] + R[1, i] * omega[1] + R[2, i] * omega[2]
        # d/dt R^T = -[w_b]x R^T
        Rtd = stack_matrix(3, 3)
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
    ra = stack_vector(3)
    u = stack_vector(3)
    n = stack_matrix(3, 3)
    nd = stack_matrix(3, 3)
    rad = stack_vector(3)
    v = stack_vector(3)
    ud = stack_vector(3)
    w2 = stack_vector(3)
    w2d = stack_vector(3)
    m1 = stack_vector(3)
    m2 = stack_vector(3)
    for k in range(6):
        ln = leg_vector(q, R, a[k], b[k], ra, u)
        ul0 = frames_T[k, 0, 0] * u[0] + frames_T[k, 0, 1] * u[1] + frames_T[k, 0, 2] * u[2]
        ul1 = frames_T[k, 1, 0] * u[0] + frames_T[k, 1, 1] * u[1] + frames_T[k, 1, 2] * u[2]
        ul2 = frames_T[k, 2, 0] * u[0] + frames_T[k, 2, 1] * u[1] + frames_T[k, 2, 2] * u[2]
        Q[q_leg[k, 0]] = math.atan2(-ul1, ul2)
        Q[q_leg[k, 1]] = unit_asin(ul0)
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
    if with_velocity:
        nv = Sdot.shape[0]
        for i in range(nv):
            acc = 0.0
            for j in range(6):
                acc += Sdot[i, j] * qd[j]
            bias[i] = acc
        for k in range(6):
            legs[0, k] = Q[q_leg[k, 2]]
            legs[1, k] = Qd[rows_leg[k, 2]]
            legs[2, k] = bias[rows_leg[k, 2]]
    return True


@_jit
def _mm6(A: np.ndarray, B: np.ndarray, out: np.ndarray, transpose_a: bool) -> None:  # pragma: no cover - compiled
    """``out = A B`` (or ``A^T B``) for 6 x 6 matrices (loops: cheaper than a BLAS call at this size)."""
    for i in range(6):
        for j in range(6):
            acc = 0.0
            for k in range(6):
                acc += (A[k, i] if transpose_a else A[i, k]) * B[k, j]
            out[i, j] = acc


@_jit
def packed_state_kernel(
    x: np.ndarray, floats: np.ndarray, ints: np.ndarray, work: np.ndarray
) -> bool:  # pragma: no cover - compiled
    """:func:`tree_state_kernel` at the state ``x = [q, qd, ...]`` on packed arguments: four instead of seventeen.

    The simulator calls this once per derivative evaluation, where the dispatch of
    seventeen arguments costs a third of the kernel itself. ``floats`` holds the
    platform's base joints, platform joints, first universal-joint axes (each (6, 3))
    and joint frames (6, 3, 3), flattened in that order; ``ints`` the leg configuration
    and velocity rows (each (6, 3)), the free-flyer's ``idx_q`` and ``idx_v``, ``nq`` and
    ``nv``; ``work`` receives ``Q`` (nq), ``Qd`` (nv), ``S`` and ``Sdot`` (nv x 6 each),
    ``Sdot qd`` (nv) and the legs' ``l, J qd, Jdot qd`` (3 x 6), in that order
    (:class:`~stewart_pin.model.dynamics.EvaluationWorkspace` holds the views).
    """
    nq, nv = ints[38], ints[39]
    o = 0
    Q = work[o : o + nq]
    o += nq
    Qd = work[o : o + nv]
    o += nv
    S = work[o : o + 6 * nv].reshape(nv, 6)
    o += 6 * nv
    Sdot = work[o : o + 6 * nv].reshape(nv, 6)
    o += 6 * nv
    bias = work[o : o + nv]
    o += nv
    legs = work[o : o + 18].reshape(3, 6)
    return tree_state_kernel(
        x[:6],
        x[6:12],
        True,
        floats[0:18].reshape(6, 3),
        floats[18:36].reshape(6, 3),
        floats[36:54].reshape(6, 3),
        floats[54:108].reshape(6, 3, 3),
        ints[0:18].reshape(6, 3),
        ints[18:36].reshape(6, 3),
        ints[36],
        ints[37],
        Q,
        Qd,
        S,
        Sdot,
        bias,
        legs,
    )


@_jit
def leg_acceleration_kernel(
    S: np.ndarray, rows: np.ndarray, jdot_qd: np.ndarray, qdd: np.ndarray, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """``out = J qdd + Jdot qd`` [m/s^2] with ``J = S[rows]`` (the legs' prismatic rows of ``S``), in place.

    Summed in one fixed order (``j = 0..5``), so a single run and a batch of runs get the same
    numbers bit for bit.
    """
    for i in range(6):
        acc = 0.0
        r = rows[i]
        for j in range(6):
            acc += S[r, j] * qdd[j]
        out[i] = acc + jdot_qd[i]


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
    nv = S.shape[0]
    MS = np.zeros_like(S)
    W = np.zeros_like(S)  # C S + M Sdot
    for r in range(nv):  # row by row, the inner loop over the six contiguous columns
        for c in range(nv):
            m = M[r, c]
            cc = C[r, c]
            if m == 0.0 and cc == 0.0:
                continue  # the tree's M and C are block-diagonal by branch: most entries are zero
            for j in range(6):
                MS[r, j] += m * S[c, j]
                W[r, j] += cc * S[c, j] + m * Sdot[c, j]
    # written element by element: numba compiles an array-to-array assignment
    # (``mats[0] = MP``) into seconds of broadcasting machinery
    MP = mats[0]
    CP = mats[1]
    GP = vecs[0]
    for i in range(6):
        for j in range(6):
            a_mp = 0.0
            a_cp = 0.0
            for r in range(nv):
                a_mp += S[r, i] * MS[r, j]
                a_cp += S[r, i] * W[r, j]
            MP[i, j] = a_mp
            CP[i, j] = a_cp
        a_g = 0.0
        for r in range(nv):
            a_g += S[r, i] * g[r]
        GP[i] = a_g
    for k in range(6):
        r = rows_p[k]
        for j in range(6):
            mats[2, k, j] = S[r, j]
            mats[3, k, j] = Sdot[r, j]
    if not cylinder:
        return 0.0
    Jinv = mats[6]
    cond = inverse_and_condition(mats[2], Jinv)
    if not np.isfinite(cond):
        return np.inf
    # d(J^-1)/dt = -J^-1 Jdot J^-1; M~ = J^-T M_P J^-1; C~ = J^-T (M_P d(J^-1)/dt + C_P J^-1); G~ = J^-T G_P
    T1 = np.empty_like(mats[0])
    T2 = np.empty_like(mats[0])
    Jinv_dot = mats[7]
    _mm6(mats[3], Jinv, T1, False)
    _mm6(Jinv, T1, Jinv_dot, False)
    for i in range(6):
        for j in range(6):
            Jinv_dot[i, j] = -Jinv_dot[i, j]
    _mm6(MP, Jinv, T1, False)
    _mm6(Jinv, T1, mats[4], True)
    _mm6(MP, Jinv_dot, T1, False)
    _mm6(CP, Jinv, T2, False)
    for i in range(6):
        for j in range(6):
            T1[i, j] += T2[i, j]
    _mm6(Jinv, T1, mats[5], True)
    for i in range(6):
        acc = 0.0
        for r in range(6):
            acc += Jinv[r, i] * GP[r]
        vecs[1, i] = acc
    return cond


@_jit
def solve_forward_dynamics(
    M: np.ndarray,
    h: np.ndarray,
    S: np.ndarray,
    rows_p: np.ndarray,
    support: np.ndarray,
    f: np.ndarray,
    leg_mass: np.ndarray,
    wrench: np.ndarray,
    qdd: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Solve ``(M_P + J^T diag(m) J) qdd = J^T f - S^T h + w`` for ``qdd``, in place.

    With ``h = rnea(Q, Qd, Sdot qd) = S``-lifted ``C_P qd + G_P`` this is Eq. 18
    (``m = 0``), or Eq. 18 with the actuators' own inertia ``M_A`` reflected
    through the legs (``m = M_A``; ``f`` must then already hold ``-M_A Jdot qd``).

    ``support`` is the tree's inertia pattern (:func:`inertia_support`): row ``r`` of ``M``
    can be non-zero only in columns ``support[nv + 1 + support[r] : nv + 1 + support[r + 1]]``
    (the joints on one branch), so ``M S`` sums only those, in the same order as a dense
    product (what it skips are exact zeros). Only the lower triangle of ``M_P`` is formed:
    the Cholesky factorisation reads no other.
    """
    nv = S.shape[0]
    MS = stack_matrix(nv, 6)
    for r in range(nv):
        lo, hi = nv + 1 + support[r], nv + 1 + support[r + 1]
        for j in range(6):
            acc = 0.0
            for p in range(lo, hi):
                c = support[p]
                acc += M[r, c] * S[c, j]
            MS[r, j] = acc
    MP = stack_matrix(6, 6)
    rhs = stack_vector(6)
    for i in range(6):
        for j in range(i + 1):
            acc = 0.0
            for r in range(nv):
                acc += S[r, i] * MS[r, j]
            MP[i, j] = acc
        acc = 0.0
        for r in range(nv):
            acc += S[r, i] * h[r]
        rhs[i] = wrench[i] - acc
    for k in range(6):
        r = rows_p[k]
        for j in range(6):
            rhs[j] += S[r, j] * f[k]
            if leg_mass[k] != 0.0:
                for i in range(j + 1):
                    MP[j, i] += S[r, j] * leg_mass[k] * S[r, i]
    _cholesky_solve6(MP, rhs, qdd)


def inertia_support(parents: np.ndarray, joint_of_dof: np.ndarray) -> np.ndarray:
    """Where a kinematic tree's joint-space inertia can be non-zero, packed for :func:`solve_forward_dynamics`.

    ``M[r, c]`` of ``crba`` is structurally zero unless the joints of dofs ``r`` and ``c``
    lie on one branch (one is an ancestor of the other, or they are the same joint).

    Args:
        parents: Parent joint index of each joint (Pinocchio's ``model.parents``; joint 0 the universe).
        joint_of_dof: Joint index of each velocity dof, shape (nv,).

    Returns:
        ``[ptr (nv + 1), columns...]`` (int64): row ``r``'s columns, increasing, are
        ``out[nv + 1 + ptr[r] : nv + 1 + ptr[r + 1]]``.
    """
    parents = np.asarray(parents, dtype=np.int64)

    def line(j: int) -> set[int]:
        out = set()
        while j > 0:
            out.add(j)
            j = int(parents[j])
        return out

    joints = [int(j) for j in joint_of_dof]
    ancestors = {j: line(j) for j in set(joints)}
    ptr, cols = [0], []
    for r, jr in enumerate(joints):
        row = [c for c, jc in enumerate(joints) if jc in ancestors[jr] or jr in ancestors[jc]]
        cols += row
        ptr.append(len(cols))
    return np.array(ptr + cols, dtype=np.int64)


@_jit
def _cholesky_solve6(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:  # pragma: no cover - compiled
    """Solve ``A x = b`` for a symmetric positive-definite 6 x 6 ``A`` (the reduced inertia), by Cholesky.

    A non-positive pivot (a singular configuration) leaves NaN in ``x``, which the
    simulator reports as a non-finite state.
    """
    L = stack_matrix(6, 6)
    for j in range(6):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            for i in range(6):
                x[i] = np.nan
            return
        L[j, j] = math.sqrt(d)
        for i in range(j + 1, 6):
            v = A[i, j]
            for k in range(j):
                v -= L[i, k] * L[j, k]
            L[i, j] = v / L[j, j]
    y = stack_vector(6)
    for i in range(6):
        v = b[i]
        for k in range(i):
            v -= L[i, k] * y[k]
        y[i] = v / L[i, i]
    for i in range(5, -1, -1):
        v = y[i]
        for k in range(i + 1, 6):
            v -= L[k, i] * x[k]
        x[i] = v / L[i, i]


@_jit
def tree_configurations(
    q: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    axis1: np.ndarray,
    frames_T: np.ndarray,
    q_leg: np.ndarray,
    rows_leg: np.ndarray,
    ff_q: int,
    ff_v: int,
    Q: np.ndarray,
    S: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """``Q[i]`` (nq) and ``S[i]`` (nv x 6) of each pose ``q[i]`` (N x 6) at rest, in one compiled loop.

    The same kernel as one pose's (:func:`tree_state_kernel` without the velocity terms,
    which neither ``Q`` nor ``S`` depends on), so the same numbers bit for bit.

    Returns:
        The first pose holding a NaN or inf (its rows and those after it are not filled), else -1.
    """
    nv = S.shape[1]
    Qd, Sdot, bias, legs = np.empty(nv), np.empty((nv, 6)), np.empty(nv), np.empty((3, 6))
    rest = np.zeros(6)
    for i in range(q.shape[0]):
        if not tree_state_kernel(
            q[i], rest, False, b, a, axis1, frames_T, q_leg, rows_leg, ff_q, ff_v, Q[i], Qd, S[i], Sdot, bias, legs
        ):
            return i
    return -1


@_jit
def static_leg_forces_kernel(
    S: np.ndarray, g: np.ndarray, rows_p: np.ndarray, limit: float, G: np.ndarray, cond: np.ndarray
) -> int:  # pragma: no cover - compiled
    """Eq. 19's ``G~ = J^-T S^T g`` of each pose: ``G[i]`` from its ``S[i]`` (nv x 6) and tree gravity ``g[i]`` (nv).

    ``cond[i]`` receives the 1-norm condition number of pose ``i``'s ``J``.

    The gravity part of :func:`reduce_dynamics`, term by term in its order (``G_P = S^T g``, ``J``
    the prismatic rows of ``S``, its inverse by
    :func:`~stewart_pin.model.kinematics.inverse_and_condition`, ``G~ = J^-T G_P``): the same
    numbers bit for bit, without the mass and Coriolis matrices ``G~`` does not depend on.

    Returns:
        The first pose whose ``J`` has a 1-norm condition number above ``limit`` (``inf`` for a
        singular one), else -1.
    """
    nv = S.shape[1]
    GP = np.empty(6)
    J = np.empty((6, 6))
    Jinv = np.empty((6, 6))
    for p in range(S.shape[0]):
        for i in range(6):
            a_g = 0.0
            for r in range(nv):
                a_g += S[p, r, i] * g[p, r]
            GP[i] = a_g
        for k in range(6):
            r = rows_p[k]
            for j in range(6):
                J[k, j] = S[p, r, j]
        cond[p] = inverse_and_condition(J, Jinv)
        if not cond[p] <= limit:
            return p
        for i in range(6):
            acc = 0.0
            for r in range(6):
                acc += Jinv[r, i] * GP[r]
            G[p, i] = acc
    return -1
