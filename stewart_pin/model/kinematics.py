"""Analytic kinematics of the 6-UPS platform (pure numpy, batched).

Pose ``q = [x, y, z, roll, pitch, yaw]`` [m, rad] of the platform frame in the
base frame, ``R = Rz(yaw) Ry(pitch) Rx(roll)``. Leg ``i`` runs from the
universal-joint centre ``b_i`` (base frame) to the spherical-joint centre
``a_i`` (platform frame):

.. math::
    d_i = p + R a_i - b_i, \\quad l_i = \\lVert d_i \\rVert, \\quad u_i = d_i / l_i

The leg Jacobian ``J = dl/dq`` (``ld = J qd``, with ``qd`` the plain time
derivative of ``q``) has rows

.. math::
    J_i = [\\, u_i^T, \\; ((R a_i) \\times u_i)^T E(q) \\,]

where ``E`` maps rpy rates to the world angular velocity. Every function
accepts a batch: arrays of shape ``(N, 6)`` for ``N`` poses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import (
    ForwardKinematicsError,
    InputError,
    JointLimitError,
    ParameterError,
    SingularityError,
    StrokeLimitError,
    as_finite_array,
)
from ..jit import kernel as _jit
from .rotations import cross, rotation_and_rate_map, rpy_rate_map, rpy_rate_map_dot, rpy_to_matrix

__all__ = [
    "StewartKinematics",
    "LegState",
    "check_stroke",
    "first_leg_outside",
    "inverse_and_condition",
    "leg_vector",
    "jacobian_row",
    "unit_asin",
    "unit_arcsin",
    "unit_arccos",
]


@_jit
def unit_asin(x: float) -> float:  # pragma: no cover - compiled
    """``asin`` of a unit vector's component [rad], the component clipped to ``[-1, 1]``.

    A component of a vector normalised in floating point can come out as
    ``1 + 2e-16``, where ``asin`` has no value; the clip makes it ``pi / 2``.
    """
    return math.asin(min(1.0, max(-1.0, x)))


def unit_arcsin(x: np.ndarray) -> np.ndarray:
    """:func:`unit_asin` of an array of unit vectors' components [rad]."""
    return np.arcsin(np.clip(x, -1.0, 1.0))


def unit_arccos(cosines: np.ndarray) -> np.ndarray:
    """Angles [rad] whose cosines are dot products of unit vectors, each clipped to ``[-1, 1]``.

    Against the same round-off as :func:`unit_asin`: parallel unit vectors give
    ``0`` (and opposite ones ``pi``), never NaN.
    """
    return np.arccos(np.clip(cosines, -1.0, 1.0))


@_jit
def leg_vector(
    q: np.ndarray, R: np.ndarray, a: np.ndarray, b: np.ndarray, ra: np.ndarray, u: np.ndarray
) -> float:  # pragma: no cover - compiled
    """One leg: ``ra = R a_i``, ``d = p + R a_i - b_i``, ``u = d / l``; returns ``l = |d|`` [m].

    The leg-length equation of ``docs/physics.md`` ("Conventions"), for the
    compiled kernels (:func:`pose_kernel` here and the velocity map's).
    """
    for i in range(3):
        ra[i] = R[i, 0] * a[0] + R[i, 1] * a[1] + R[i, 2] * a[2]
    d0 = q[0] + ra[0] - b[0]
    d1 = q[1] + ra[1] - b[1]
    d2 = q[2] + ra[2] - b[2]
    ln = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    u[0], u[1], u[2] = d0 / ln, d1 / ln, d2 / ln
    return ln


@_jit
def jacobian_row(ra: np.ndarray, u: np.ndarray, E: np.ndarray, row: np.ndarray) -> None:  # pragma: no cover - compiled
    """``J_i = [u^T, ((R a_i) x u)^T E]``, the leg Jacobian's row of one leg, into ``row`` (6,)."""
    m0 = ra[1] * u[2] - ra[2] * u[1]
    m1 = ra[2] * u[0] - ra[0] * u[2]
    m2 = ra[0] * u[1] - ra[1] * u[0]
    for j in range(3):
        row[j] = u[j]
        row[3 + j] = m0 * E[0, j] + m1 * E[1, j] + m2 * E[2, j]


@_jit
def inverse_and_condition(J: np.ndarray, Jinv: np.ndarray) -> float:  # pragma: no cover - compiled
    """Write ``J^-1`` into ``Jinv``; return the 1-norm condition number ``||J||_1 ||J^-1||_1``.

    Returns ``inf`` (``Jinv`` then holds no inverse) if ``J`` is singular. The one
    definition of the conditioning used by the workspace checks and by the
    cylinder-space reduction.
    """
    n = J.shape[0]
    # Gauss-Jordan elimination with partial pivoting on [J | I] (no LAPACK call:
    # at 6 x 6 its dispatch costs more than the arithmetic)
    A = J.copy()
    for i in range(n):
        for j in range(n):
            Jinv[i, j] = 1.0 if i == j else 0.0
    for col in range(n):
        piv = col
        best = abs(A[col, col])
        for r in range(col + 1, n):
            if abs(A[r, col]) > best:
                best, piv = abs(A[r, col]), r
        if not (best > 0.0 and math.isfinite(best)):
            return np.inf
        if piv != col:
            for j in range(n):
                A[col, j], A[piv, j] = A[piv, j], A[col, j]
                Jinv[col, j], Jinv[piv, j] = Jinv[piv, j], Jinv[col, j]
        inv_p = 1.0 / A[col, col]
        for j in range(n):
            A[col, j] *= inv_p
            Jinv[col, j] *= inv_p
        for r in range(n):
            if r != col:
                fct = A[r, col]
                if fct != 0.0:
                    for j in range(n):
                        A[r, j] -= fct * A[col, j]
                        Jinv[r, j] -= fct * Jinv[col, j]
    n1 = 0.0
    n2 = 0.0
    for j in range(n):
        s_a = 0.0
        s_b = 0.0
        for i in range(n):
            s_a += abs(J[i, j])
            s_b += abs(Jinv[i, j])
        n1 = max(n1, s_a)
        n2 = max(n2, s_b)
    return n1 * n2


@_jit
def _batch_condition(J: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    Jinv = np.empty((J.shape[1], J.shape[1]))
    for n in range(J.shape[0]):
        out[n] = inverse_and_condition(np.ascontiguousarray(J[n]), Jinv)


@_jit
def pose_kernel(
    q: np.ndarray, b: np.ndarray, a: np.ndarray, want_J: bool, lengths: np.ndarray, J: np.ndarray
) -> bool:  # pragma: no cover - compiled
    """Leg lengths and (if ``want_J``) the leg Jacobian of one pose; ``False`` if ``q`` is not finite or beyond 1e6.

    The closed form of :meth:`StewartKinematics.leg_state` and
    :meth:`StewartKinematics.jacobian_from_state` for one pose, without numpy's
    per-call overhead on 3-vectors (a single pose is the hot path of simulations).
    """
    for i in range(6):
        if not (math.isfinite(q[i]) and abs(q[i]) <= 1e6):
            return False
    R = np.empty((3, 3))
    E = np.empty((3, 3))
    rotation_and_rate_map(q[3], q[4], q[5], R, E)
    ra = np.empty(3)
    u = np.empty(3)
    for k in range(6):
        lengths[k] = leg_vector(q, R, a[k], b[k], ra, u)
        if want_J:
            jacobian_row(ra, u, E, J[k])
    return True


@_jit
def first_leg_outside(lengths: np.ndarray, stroke: np.ndarray, margin: float) -> int:  # pragma: no cover - compiled
    """Index of the first leg outside ``[min - margin, max + margin]``, or -1 (NaN counts as outside)."""
    for i in range(lengths.shape[0]):
        if not (stroke[i, 0] - margin <= lengths[i] <= stroke[i, 1] + margin):
            return i
    return -1


def check_stroke(lengths: np.ndarray, stroke: np.ndarray, margin: float = 0.0) -> None:
    """Raise :class:`StrokeLimitError` for the first leg outside ``[min - margin, max + margin]``.

    The one stroke check of the package (kinematics, plants, scenario checks).

    Args:
        lengths: Leg lengths [m], shape (6,).
        stroke: ``[[min, max], ...]`` per leg [m], shape (6, 2), a writable array
            (numba's dispatch of read-only arrays is slower).
        margin: Tolerance added on both sides [m].

    """
    i = first_leg_outside(lengths, stroke, margin)
    if i >= 0:
        lo, hi = stroke[i]
        raise StrokeLimitError(i + 1, float(lengths[i]), float(lo), float(hi))


@dataclass(frozen=True)
class LegState:
    """Leg quantities at a batch of poses (all arrays carry the batch axis first).

    Attributes:
        rpy: Platform roll, pitch, yaw [rad], shape (N, 3).
        R: Platform rotation, shape (N, 3, 3).
        E: rpy-rate to world angular-velocity map, shape (N, 3, 3).
        ra: Spherical-joint offsets ``R a_i`` [m], shape (N, 6, 3).
        lengths: Leg lengths ``l_i`` [m], shape (N, 6).
        u: Leg unit vectors ``u_i`` (base to platform), shape (N, 6, 3).

    """

    rpy: np.ndarray
    R: np.ndarray
    E: np.ndarray
    ra: np.ndarray
    lengths: np.ndarray
    u: np.ndarray


@dataclass(frozen=True, eq=False)
class StewartKinematics:
    """Closed-form kinematics of a 6-UPS platform.

    Attributes:
        base_joints: Universal-joint centres ``b_i`` in the base frame [m], shape (6, 3).
        platform_joints: Spherical-joint centres ``a_i`` in the platform frame [m], shape (6, 3).
        ujoint_frames: Universal-joint frame orientations in the base frame, shape
            (6, 3, 3); column 0 is the first revolute axis, column 1 the second
            axis at zero angle, column 2 the leg direction at zero angles.
        stroke: Leg length limits ``[min, max]`` per leg [m], shape (6, 2).
        ujoint_limits: Limits of the two universal-joint angles per leg [rad],
            shape (6, 2, 2) as ``[[x_min, x_max], [y_min, y_max]]``.
        spherical_limits: Largest leg angle from the platform normal [rad], shape (6,).
        condition_limit: Largest accepted condition number of ``J`` (1-norm estimate).

    """

    base_joints: np.ndarray
    platform_joints: np.ndarray
    ujoint_frames: np.ndarray
    stroke: np.ndarray
    ujoint_limits: np.ndarray
    spherical_limits: np.ndarray
    condition_limit: float = 1e6
    _frames_T: np.ndarray = field(init=False, repr=False)
    #: The universal-joint frames transposed (base-to-joint rotations), shape (6, 3, 3), read-only.
    ujoint_frames_T: np.ndarray = field(init=False, repr=False)
    _kernel_b: np.ndarray = field(init=False, repr=False)
    _kernel_a: np.ndarray = field(init=False, repr=False)
    _kernel_stroke: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Freeze copies of the arrays and check shapes."""
        shapes = {
            "base_joints": (6, 3),
            "platform_joints": (6, 3),
            "ujoint_frames": (6, 3, 3),
            "stroke": (6, 2),
            "ujoint_limits": (6, 2, 2),
            "spherical_limits": (6,),
        }
        for name, shape in shapes.items():
            arr = as_finite_array(getattr(self, name), name, shape).copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if not np.all(self.stroke[:, 0] < self.stroke[:, 1]):
            raise ParameterError(self, "stroke", self.stroke.tolist(), "each leg's min must be < its max [m]")
        if not self.condition_limit > 1:
            raise ParameterError(self, "condition_limit", self.condition_limit, "must be > 1")
        ft = np.ascontiguousarray(np.swapaxes(self.ujoint_frames, 1, 2))
        ft.setflags(write=False)
        object.__setattr__(self, "_frames_T", ft)
        object.__setattr__(self, "ujoint_frames_T", ft)
        # writable private copies for the compiled kernel (numba dispatches read-only arrays slowly)
        object.__setattr__(self, "_kernel_b", np.array(self.base_joints))
        object.__setattr__(self, "_kernel_a", np.array(self.platform_joints))
        object.__setattr__(self, "_kernel_stroke", np.array(self.stroke))

    # ------------------------------------------------------------ core, batched
    def leg_state(self, q: np.ndarray) -> LegState:
        """Leg vectors of a batch of poses (no input checks; see :meth:`leg_lengths`).

        Args:
            q: Poses, shape (N, 6).

        """
        R = rpy_to_matrix(q[:, 3:])
        ra = np.matmul(self.platform_joints, np.swapaxes(R, 1, 2))
        d = ra + (q[:, None, :3] - self.base_joints)
        lengths = np.sqrt(np.einsum("nki,nki->nk", d, d))
        u = d / lengths[..., None]
        return LegState(q[:, 3:], R, rpy_rate_map(q[:, 3:]), ra, lengths, u)

    def jacobian_from_state(self, s: LegState) -> np.ndarray:
        """Leg Jacobian from a :class:`LegState`, shape (N, 6, 6)."""
        J = np.empty(s.u.shape[:2] + (6,))
        J[..., :3] = s.u
        J[..., 3:] = np.matmul(cross(s.ra, s.u), s.E)
        return J

    def jacobian_dot_from_state(self, s: LegState, qd: np.ndarray) -> np.ndarray:
        """Time derivative of ``J`` along ``qd`` (shape (N, 6)), shape (N, 6, 6).

        .. math::
            \\dot u_i = (v_i - (u_i^T v_i) u_i) / l_i, \\quad
            v_i = \\dot p + \\omega \\times R a_i
        """
        omega = np.matmul(s.E, qd[:, 3:, None])[..., 0]
        ra_dot = cross(omega[:, None, :], s.ra)
        v = qd[:, None, :3] + ra_dot
        u_dot = (v - np.einsum("nki,nki->nk", s.u, v)[..., None] * s.u) / s.lengths[..., None]
        Ed = rpy_rate_map_dot(s.rpy, qd[:, 3:])
        Jd = np.empty(s.u.shape[:2] + (6,))
        Jd[..., :3] = u_dot
        Jd[..., 3:] = np.matmul(cross(ra_dot, s.u) + cross(s.ra, u_dot), s.E) + np.matmul(cross(s.ra, s.u), Ed)
        return Jd

    def ujoint_angles_from_state(self, s: LegState) -> np.ndarray:
        """Universal-joint angles ``[theta_x, theta_y]`` per leg [rad], shape (N, 6, 2).

        In the joint frame the leg direction is
        ``Rx(theta_x) Ry(theta_y) e_z = [s_y, -s_x c_y, c_x c_y]``.
        """
        ul = np.matmul(self._frames_T, s.u[..., None])[..., 0]
        out = np.empty(s.u.shape[:2] + (2,))
        out[..., 0] = np.arctan2(-ul[..., 1], ul[..., 2])
        out[..., 1] = unit_arcsin(ul[..., 0])
        return out

    # ------------------------------------------------------------- public API
    @staticmethod
    def _poses(q: np.ndarray, name: str = "q") -> tuple[np.ndarray, bool]:
        arr = as_finite_array(q, name)
        if np.any(np.abs(arr) > 1e6):
            raise InputError(name, "values beyond 1e6 [m, rad] are not a pose of this mechanism")
        if arr.shape == (6,):
            return arr[None, :], True
        if arr.ndim == 2 and arr.shape[1] == 6:
            return arr, False
        raise InputError(name, f"expected shape (6,) or (N, 6), got {arr.shape}")

    def leg_lengths(self, q: np.ndarray) -> np.ndarray:
        """Leg lengths (inverse kinematics).

        Args:
            q: Pose [m, rad], shape (6,) or (N, 6).

        Returns:
            Leg lengths [m], shape (6,) or (N, 6).

        """
        if _is_pose(q):
            return self._one_pose(q, False)[0]
        qq, single = self._poses(q)
        return self.leg_state(qq).lengths

    def leg_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Leg Jacobian ``J = dl/dq`` (``ld = J qd``).

        Args:
            q: Pose [m, rad], shape (6,) or (N, 6).

        Returns:
            ``J``, shape (6, 6) or (N, 6, 6).

        """
        if _is_pose(q):
            return self._one_pose(q, True)[1]
        qq, _ = self._poses(q)
        return self.jacobian_from_state(self.leg_state(qq))

    def leg_lengths_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Leg lengths and Jacobian in one pass (shapes as the two calls)."""
        if _is_pose(q):
            return self._one_pose(q, True)
        qq, _ = self._poses(q)
        s = self.leg_state(qq)
        return s.lengths, self.jacobian_from_state(s)

    def _one_pose(self, q: np.ndarray, want_J: bool) -> tuple[np.ndarray, np.ndarray]:
        """Compiled single-pose path; falls back to the checked path for a clear error."""
        lengths = np.empty(6)
        J = np.empty((6, 6))
        if not pose_kernel(q, self._kernel_b, self._kernel_a, want_J, lengths, J):
            self._poses(q)  # raises the package's InputError
        return lengths, J

    def leg_jacobian_dot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Time derivative of the leg Jacobian, ``Jdot = dJ/dt`` along ``qd``.

        Args:
            q: Pose [m, rad], shape (6,) or (N, 6).
            qd: Pose rate [m/s, rad/s], same shape as ``q``.

        Returns:
            ``Jdot``, shape (6, 6) or (N, 6, 6).

        """
        qq, single = self._poses(q)
        vv, _ = self._poses(qd, "qd")
        if vv.shape != qq.shape:
            raise InputError("qd", f"must have the shape of q {qq.shape}, got {vv.shape}")
        Jd = self.jacobian_dot_from_state(self.leg_state(qq), vv)
        return Jd[0] if single else Jd

    def ujoint_angles(self, q: np.ndarray) -> np.ndarray:
        """Passive universal-joint angles, shape (6, 2) or (N, 6, 2) [rad]."""
        qq, single = self._poses(q)
        ang = self.ujoint_angles_from_state(self.leg_state(qq))
        return ang[0] if single else ang

    def spherical_angles(self, q: np.ndarray) -> np.ndarray:
        """Angle between each leg and the platform normal, shape (6,) or (N, 6) [rad]."""
        qq, single = self._poses(q)
        ang = self.spherical_angles_from_state(self.leg_state(qq))
        return ang[0] if single else ang

    @staticmethod
    def spherical_angles_from_state(s: LegState) -> np.ndarray:
        """Angle between each leg and the platform normal [rad], shape (N, 6)."""
        return unit_arccos(np.einsum("nki,ni->nk", s.u, s.R[:, :, 2]))

    @staticmethod
    def condition_number(J: np.ndarray) -> np.ndarray:
        """1-norm condition number of ``J`` (:func:`inverse_and_condition`), shape () or (N,); ``inf`` if singular."""
        Jb = np.ascontiguousarray(J[None] if J.ndim == 2 else J, dtype=float)
        out = np.empty(Jb.shape[0])
        _batch_condition(Jb, out)
        return out[0] if J.ndim == 2 else out

    def workspace_mask(self, q: np.ndarray) -> np.ndarray:
        """Which poses satisfy every workspace limit (stroke, joints, conditioning).

        Args:
            q: Poses, shape (N, 6) (or (6,)).

        Returns:
            Boolean mask, shape (N,) (or ()).

        """
        qq, single = self._poses(q)
        s = self.leg_state(qq)
        ok = np.all((s.lengths >= self.stroke[:, 0]) & (s.lengths <= self.stroke[:, 1]), axis=1)
        ang = self.ujoint_angles_from_state(s)
        lim = self.ujoint_limits
        ok &= np.all((ang >= lim[..., 0]) & (ang <= lim[..., 1]), axis=(1, 2))
        ok &= np.all(self.spherical_angles_from_state(s) <= self.spherical_limits, axis=1)
        ok &= self.condition_number(self.jacobian_from_state(s)) <= self.condition_limit
        return ok[0] if single else ok

    def check_lengths(self, lengths: np.ndarray) -> np.ndarray:
        """Check six leg lengths against the stroke; return them as an array.

        Raises:
            StrokeLimitError: The first leg outside its stroke.

        """
        arr = as_finite_array(lengths, "lengths", (6,))
        check_stroke(arr, self._kernel_stroke)
        return arr

    def check_pose(self, q: np.ndarray) -> None:
        """Raise if a single pose violates a workspace limit.

        Raises:
            StrokeLimitError: A leg outside its stroke (which leg, length, limits).
            JointLimitError: A universal or spherical joint past its limit.
            SingularityError: ``J`` too ill-conditioned (its condition number).

        """
        qq, _ = self._poses(q)
        if qq.shape[0] != 1:
            raise InputError("q", "check_pose takes one pose of shape (6,)")
        s = self.leg_state(qq)
        self.check_lengths(s.lengths[0])
        ang = self.ujoint_angles_from_state(s)[0]
        for i in range(6):
            for k, axis in enumerate(("universal joint x", "universal joint y")):
                lo, hi = self.ujoint_limits[i, k]
                if not lo <= ang[i, k] <= hi:
                    raise JointLimitError(i + 1, axis, float(ang[i, k]), float(max(-lo, hi)))
        sph = self.spherical_angles(qq[0])
        for i in range(6):
            if sph[i] > self.spherical_limits[i]:
                raise JointLimitError(i + 1, "spherical joint", float(sph[i]), float(self.spherical_limits[i]))
        cond = float(self.condition_number(self.jacobian_from_state(s)[0]))
        if cond > self.condition_limit:
            raise SingularityError(cond, self.condition_limit)

    def forward_kinematics(
        self,
        lengths: np.ndarray,
        guess: np.ndarray | None = None,
        *,
        tol: float = 1e-13,
        max_iterations: int = 50,
    ) -> np.ndarray:
        """Pose from six leg lengths by Newton's method on the closed form.

        Each step solves ``J(q_k) dq = l(q_k) - l*`` and halves the step while
        it does not reduce the residual, so it converges from the home pose
        over the whole workspace.

        Args:
            lengths: Leg lengths [m], shape (6,), within the stroke.
            guess: Start pose, shape (6,); ``None`` starts at ``[0, 0, h, 0, 0, 0]``
                with ``h`` the mean length's height.
            tol: Leg-length residual at which to stop [m].
            max_iterations: Newton iterations allowed.

        Returns:
            Pose ``q`` [m, rad], shape (6,).

        Raises:
            StrokeLimitError: A length outside the stroke.
            ForwardKinematicsError: No convergence (residual and iterations), or a
                singular Jacobian on the way.

        """
        target = self.check_lengths(lengths)
        if guess is None:
            q = self.home_guess(float(np.mean(target)))
        else:
            q = as_finite_array(guess, "guess", (6,)).copy()
        b, a = self._kernel_b, self._kernel_a
        lengths_k, J = np.empty(6), np.empty((6, 6))
        if not pose_kernel(q, b, a, True, lengths_k, J):
            raise ForwardKinematicsError(float("inf"), 0, target, "the guess is not a finite pose")
        res = lengths_k - target
        err = float(np.max(np.abs(res)))
        for it in range(1, max_iterations + 1):
            if err <= tol:
                return q
            try:
                step = np.linalg.solve(J, res)
            except np.linalg.LinAlgError as exc:
                raise ForwardKinematicsError(err, it, target, "singular Jacobian") from exc
            alpha = 1.0
            J_new = np.empty((6, 6))
            while True:
                q_new = q - alpha * step
                l_new = np.empty(6)
                if not pose_kernel(q_new, b, a, True, l_new, J_new):
                    raise ForwardKinematicsError(err, it, target, "the iterate left the finite range")
                res_new = l_new - target
                err_new = float(np.max(np.abs(res_new)))
                if err_new < err or alpha < 1e-6 or err_new <= tol:
                    break
                alpha *= 0.5
            if not err_new < err and err_new > tol:
                # Stalled at round-off: accept if already tiny, else fail.
                if err < 1e-11:
                    return q
                raise ForwardKinematicsError(err, it, target, "no descent direction")
            q, J, res, err = q_new, J_new, res_new, err_new
        if err <= tol:
            return q
        raise ForwardKinematicsError(err, max_iterations, target)

    def home_guess(self, length: float) -> np.ndarray:
        """Pose ``[0, 0, h, 0, 0, 0]`` whose leg lengths are closest to ``length`` [m]."""
        b = self.base_joints
        a = self.platform_joints
        horiz = np.linalg.norm((a - b)[:, :2], axis=1)
        dz = (a - b)[:, 2]
        h = float(np.mean(np.sqrt(np.maximum(length**2 - horiz**2, 1e-6)) - dz))
        return np.array([0.0, 0.0, h, 0.0, 0.0, 0.0])


def _is_pose(q: object) -> bool:
    """Whether ``q`` is already a contiguous float64 array of shape (6,) (the fast path)."""
    return type(q) is np.ndarray and q.shape == (6,) and q.dtype == np.float64
