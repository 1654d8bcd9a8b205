"""Exact reduced dynamics of the closed chain in task space (Eq. 18) and cylinder space (Eq. 19).

With ``S = dQ/dq`` the map from pose rates to tree velocities
(:mod:`stewart_pin.model.velocity_map`) and Pinocchio's tree terms ``M``, ``C``
(``computeCoriolisMatrix``, for which ``Mdot - 2C`` is skew) and ``g``:

.. math::
    M_P = S^T M S, \\quad C_P = S^T C S + S^T M \\dot S, \\quad G_P = S^T g,
    \\quad J = B^T S

and ``M_P qdd + C_P qd + G_P = J^T f`` (Eq. 18), ``f`` the axial leg forces
(positive pushing the platform away from the base). In cylinder space (Eq. 19):

.. math::
    \\tilde M = J^{-T} M_P J^{-1}, \\quad
    \\tilde C = J^{-T} M_P \\tfrac{d}{dt}(J^{-1}) + J^{-T} C_P J^{-1}, \\quad
    \\tilde G = J^{-T} G_P

with ``d/dt(J^{-1}) = -J^{-1} Jdot J^{-1}``, so that ``M~ ldd + C~ ld + G~ = f``.
Every body of the URDF (platform, payload, crosses, cylinders, rods) enters
through Pinocchio; nothing is lumped or neglected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError, SingularityError, as_finite_array
from .kinematics import StewartKinematics
from .urdf_loader import URDFDescription
from .velocity_map import reduce_dynamics, solve_forward_dynamics, tree_state_kernel

__all__ = ["TaskSpaceDynamics", "CylinderSpaceDynamics", "ClosedChainDynamics", "TreeState"]


@dataclass(frozen=True, eq=False)
class TreeState:
    """Full tree configuration and velocity map of one or more poses.

    Attributes:
        Q: Pinocchio configurations, shape (N, nq).
        S: ``dQd/dqd``, shape (N, nv, 6).
        Sdot: ``dS/dt`` (``None`` when no velocity was given), shape (N, nv, 6).
        Qd: Tree velocities ``S qd`` (``None`` without velocity), shape (N, nv).

    """

    Q: np.ndarray
    S: np.ndarray
    Sdot: np.ndarray | None
    Qd: np.ndarray | None


@dataclass(frozen=True, eq=False)
class TaskSpaceDynamics:
    """Task-space terms of Eq. 18: ``M qdd + C qd + G = J^T f``.

    Attributes:
        M: Inertia matrix ``M_P`` [kg, kg m, kg m^2], shape (6, 6) (or (N, 6, 6)).
        C: Coriolis/centrifugal matrix ``C_P``, shape (6, 6).
        G: Gravity vector ``G_P`` [N, N m], shape (6,).
        J: Leg Jacobian ``dl/dq``, shape (6, 6).
        Jdot: ``dJ/dt``, shape (6, 6).

    """

    M: np.ndarray
    C: np.ndarray
    G: np.ndarray
    J: np.ndarray
    Jdot: np.ndarray


@dataclass(frozen=True, eq=False)
class CylinderSpaceDynamics:
    """Cylinder-space terms of Eq. 19: ``M ldd + C ld + G = f``.

    Attributes:
        M: ``M~ = J^-T M_P J^-1`` [kg], shape (6, 6).
        C: ``C~ = J^-T M_P d(J^-1)/dt + J^-T C_P J^-1`` [kg/s], shape (6, 6).
        G: ``G~ = J^-T G_P`` [N], shape (6,).
        J: Leg Jacobian, shape (6, 6).
        Jinv: ``J^-1``, shape (6, 6).
        Jinv_dot: ``d(J^-1)/dt = -J^-1 Jdot J^-1``, shape (6, 6).
        condition_number: 1-norm condition number of ``J``.

    """

    M: np.ndarray
    C: np.ndarray
    G: np.ndarray
    J: np.ndarray
    Jinv: np.ndarray
    Jinv_dot: np.ndarray
    condition_number: float


class ClosedChainDynamics:
    """Reduced dynamics of the 6-UPS closed chain on a Pinocchio tree model.

    Base class of :class:`stewart_pin.StewartPlatform`, which builds it from a URDF.

    Args:
        model: Pinocchio model of the open tree.
        kinematics: Closed-form kinematics of the same mechanism.
        description: Checked URDF description (joint names of each leg).

    """

    def __init__(self, model: pin.Model, kinematics: StewartKinematics, description: URDFDescription) -> None:
        """Index the tree and preallocate work arrays."""
        self.model = model
        self.data = model.createData()
        self.kinematics = kinematics
        nv = model.nv
        if model.nq != nv + 1 or nv != 24:
            raise InputError(
                "model", f"expected nq 25, nv 24 for six 3-dof legs and a free flyer, got {model.nq}, {nv}"
            )
        jid = model.getJointId
        fj = jid(description.platform_joint)
        self._platform_jid = fj
        self._ff_q = model.joints[fj].idx_q
        self._ff_v = model.joints[fj].idx_v
        rows, qrows, rods = [], [], []
        for leg in description.legs:
            ids = [jid(leg.ujoint_x.name), jid(leg.ujoint_y.name), jid(leg.prismatic.name)]
            rows.append([model.joints[i].idx_v for i in ids])
            qrows.append([model.joints[i].idx_q for i in ids])
            rods.append(ids[2])
        self._rows_leg = np.array(rows)
        self._q_leg = np.array(qrows)
        self._rod_jids = rods
        self._rows_ff = slice(self._ff_v, self._ff_v + 6)
        self._prismatic_rows = self._rows_leg[:, 2].copy()
        self._axis1 = np.ascontiguousarray(kinematics.ujoint_frames[:, :, 0])
        self._kernel_args = (
            np.ascontiguousarray(kinematics.base_joints),
            np.ascontiguousarray(kinematics.platform_joints),
            self._axis1,
            np.ascontiguousarray(kinematics._frames_T),
            np.ascontiguousarray(self._q_leg, dtype=np.int64),
            np.ascontiguousarray(self._rows_leg, dtype=np.int64),
            int(self._ff_q),
            int(self._ff_v),
        )
        self._prismatic_rows = np.ascontiguousarray(self._prismatic_rows, dtype=np.int64)
        # one-state work arrays for the hot path (this object is not thread-safe)
        self._Q1 = np.empty(model.nq)
        self._Qd1 = np.empty(nv)
        self._S1 = np.empty((nv, 6))
        self._Sd1 = np.empty((nv, 6))
        self._tree_acc = np.zeros(nv)
        self._home = self._find_home()

    def _find_home(self) -> np.ndarray:
        """Home pose: the height at which every leg points along its joint frame's z axis."""
        kin = self.kinematics
        hs, res = [], 0.0
        for k in range(6):
            A = np.column_stack([kin.ujoint_frames[k][:, 2], [0.0, 0.0, -1.0]])
            rhs = kin.platform_joints[k] - kin.base_joints[k]
            sol, *_ = np.linalg.lstsq(A, rhs, rcond=None)
            res = max(res, float(np.linalg.norm(A @ sol - rhs)))
            hs.append(sol[1])
        if res < 1e-9 and np.ptp(hs) < 1e-9 and hs[0] > 0:
            return np.array([0.0, 0.0, float(np.mean(hs)), 0.0, 0.0, 0.0])
        return kin.home_guess(float(np.mean(kin.stroke)))

    # ---------------------------------------------------------- tree state
    def _tree(self, q: np.ndarray, qd: np.ndarray | None) -> TreeState:
        """Tree configuration, ``S`` and ``Sdot`` of N poses (no input checks)."""
        N = q.shape[0]
        model = self.model
        Q = np.empty((N, model.nq))
        S = np.empty((N, model.nv, 6))
        with_v = qd is not None
        Sdot = np.empty((N, model.nv, 6)) if with_v else np.empty((N, 0, 0))
        Qd = np.empty((N, model.nv)) if with_v else np.empty((N, 0))
        vv = qd if qd is not None else np.zeros_like(q)
        args = self._kernel_args
        for i in range(N):
            if not tree_state_kernel(q[i], vv[i], with_v, *args, Q[i], Qd[i], S[i], Sdot[i]):
                as_finite_array(q[i], f"q[{i}]")
                as_finite_array(vv[i], f"qd[{i}]")
        return TreeState(Q, S, Sdot if with_v else None, Qd if with_v else None)

    def _state_args(self, q: np.ndarray, qd: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None, bool]:
        qq, single = self.kinematics._poses(q, "q")
        vv = None
        if qd is not None:
            vv, _ = self.kinematics._poses(qd, "qd")
            if vv.shape != qq.shape:
                raise InputError("qd", f"must have the shape of q {qq.shape}, got {vv.shape}")
        return qq, vv, single

    def tree_state(self, q: np.ndarray, qd: np.ndarray | None = None) -> TreeState:
        """Closed-loop tree configuration ``Q``, ``S``, ``Sdot`` and ``Qd`` of pose(s) ``q``.

        Args:
            q: Pose(s), shape (6,) or (N, 6).
            qd: Pose rate(s), same shape, or ``None``.

        Returns:
            A :class:`TreeState` with a leading batch axis (N = 1 for one pose).

        """
        qq, vv, _ = self._state_args(q, qd)
        return self._tree(qq, vv)

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """Full Pinocchio configuration (nq,) of pose ``q`` (shape (6,)), every loop closed."""
        return self.tree_state(as_finite_array(q, "q", (6,))).Q[0]

    # ------------------------------------------------------------ task space
    def _one_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Fill the one-state work arrays ``Q``, ``Qd``, ``S``, ``Sdot`` (inputs checked finite)."""
        if not tree_state_kernel(q, qd, True, *self._kernel_args, self._Q1, self._Qd1, self._S1, self._Sd1):
            as_finite_array(q, "q")
            as_finite_array(qd, "qd")

    def _reduce(self, cylinder: bool) -> tuple[np.ndarray, np.ndarray, float]:
        """Pinocchio's tree terms at the one-state arrays, reduced by :func:`reduce_dynamics`."""
        model, data, Q = self.model, self.data, self._Q1
        M = pin.crba(model, data, Q)
        C = pin.computeCoriolisMatrix(model, data, Q, self._Qd1)
        g = pin.computeGeneralizedGravity(model, data, Q)
        mats = np.empty((8, 6, 6))
        vecs = np.empty((2, 6))
        cond = reduce_dynamics(M, C, g, self._S1, self._Sd1, self._prismatic_rows, cylinder, mats, vecs)
        return mats, vecs, cond

    def _task_terms(self) -> TaskSpaceDynamics:
        mats, vecs, _ = self._reduce(False)
        return TaskSpaceDynamics(mats[0], mats[1], vecs[0], mats[2], mats[3])

    def _cylinder_terms(self) -> CylinderSpaceDynamics:
        mats, vecs, cond = self._reduce(True)
        if not cond <= self.kinematics.condition_limit:
            raise SingularityError(cond, self.kinematics.condition_limit)
        return CylinderSpaceDynamics(mats[4], mats[5], vecs[1], mats[2], mats[6], mats[7], cond)

    def task_space_dynamics(self, q: np.ndarray, qd: np.ndarray) -> TaskSpaceDynamics:
        """Task-space dynamics of Eq. 18 at one state or a batch.

        Args:
            q: Pose [m, rad], shape (6,) or (N, 6).
            qd: Pose rate [m/s, rad/s], same shape.

        Returns:
            ``M``, ``C``, ``G``, ``J``, ``Jdot`` (with a leading N axis for a batch).

        """
        if np.ndim(q) == 1:
            self._one_state(_vector6(q, "q"), _vector6(qd, "qd"))
            return self._task_terms()
        qq, vv, _ = self._state_args(q, qd)
        assert vv is not None
        N = qq.shape[0]
        M = np.empty((N, 6, 6))
        C = np.empty((N, 6, 6))
        G = np.empty((N, 6))
        J = np.empty((N, 6, 6))
        Jd = np.empty((N, 6, 6))
        for i in range(N):
            self._one_state(qq[i], vv[i])
            t = self._task_terms()
            M[i], C[i], G[i], J[i], Jd[i] = t.M, t.C, t.G, t.J, t.Jdot
        return TaskSpaceDynamics(M, C, G, J, Jd)

    def cylinder_space_dynamics(self, q: np.ndarray, qd: np.ndarray) -> CylinderSpaceDynamics:
        """Cylinder-space dynamics of Eq. 19 at one state.

        Args:
            q: Pose [m, rad], shape (6,).
            qd: Pose rate [m/s, rad/s], shape (6,).

        Raises:
            SingularityError: ``J`` is singular or its condition number exceeds
                ``kinematics.condition_limit``.

        """
        self._one_state(_vector6(q, "q"), _vector6(qd, "qd"))
        return self._cylinder_terms()

    def cylinder_space_dynamics_batch(self, q: np.ndarray, qd: np.ndarray) -> CylinderSpaceDynamics:
        """Eq. 19 for N states (shapes (N, 6)); arrays carry a leading N axis.

        Raises:
            SingularityError: At the first state whose ``J`` is too ill-conditioned.

        """
        qq, vv, _ = self._state_args(q, qd)
        assert vv is not None
        N = qq.shape[0]
        out = [np.empty((N, 6, 6)) for _ in range(5)]
        G = np.empty((N, 6))
        cond = np.empty(N)
        for i in range(N):
            self._one_state(qq[i], vv[i])
            cs = self._cylinder_terms()
            out[0][i], out[1][i], out[2][i], out[3][i], out[4][i] = cs.M, cs.C, cs.J, cs.Jinv, cs.Jinv_dot
            G[i], cond[i] = cs.G, cs.condition_number
        return CylinderSpaceDynamics(out[0], out[1], G, out[2], out[3], out[4], cond)  # type: ignore[arg-type]

    # --------------------------------------------------- forward / inverse
    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Pose acceleration under leg forces: solve Eq. 18 for ``qdd``.

        Uses ``S^T rnea(Q, Qd, Sdot qd) = C_P qd + G_P`` and ``M_P = S^T crba S``.

        Args:
            q: Pose [m, rad], shape (6,).
            qd: Pose rate [m/s, rad/s], shape (6,).
            f: Axial leg forces [N], shape (6,).

        Returns:
            ``qdd`` [m/s^2, rad/s^2], shape (6,).

        """
        q = _vector6(q, "q")
        qd = _vector6(qd, "qd")
        f = as_finite_array(f, "f", (6,))
        self._one_state(q, qd)
        model, data = self.model, self.data
        M = pin.crba(model, data, self._Q1)
        h = pin.rnea(model, data, self._Q1, self._Qd1, self._Sd1 @ qd)
        qdd = np.empty(6)
        solve_forward_dynamics(M, h, self._S1, self._prismatic_rows, f, _ZERO6, _ZERO6, qdd)
        return qdd

    # ------------------------------------------- plant path (used by the simulator)
    def leg_rates(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Leg lengths, velocities and ``Jdot qd`` at one state (sets the work arrays).

        First half of :meth:`accelerate`: a plant computes its leg forces from
        these, then calls :meth:`accelerate`. Arrays are fresh copies.

        Returns:
            ``l`` [m], ``ld = J qd`` [m/s] and ``Jdot qd`` [m/s^2], each (6,).
        """
        self._one_state(_vector6(q, "q"), _vector6(qd, "qd"))
        self._tree_acc = self._Sd1 @ qd
        rows = self._prismatic_rows
        return self._Q1[self._q_leg[:, 2]], self._Qd1[rows], self._tree_acc[rows]

    def leg_acceleration(self, qdd: np.ndarray) -> np.ndarray:
        """``ldd = J qdd + Jdot qd`` [m/s^2] at the state of the last :meth:`leg_rates` call, shape (6,)."""
        rows = self._prismatic_rows
        return self._S1[rows] @ qdd + self._tree_acc[rows]

    def accelerate(
        self, f: np.ndarray, leg_mass: np.ndarray | None = None, wrench: np.ndarray | None = None
    ) -> np.ndarray:
        """Pose acceleration at the state of the last :meth:`leg_rates` call.

        Solves ``(M_P + J^T diag(m) J) qdd + C_P qd + G_P = J^T f + w`` (Eq. 18, with
        the actuators' own inertia ``m = M_A`` reflected through the legs when given).

        Args:
            f: Leg forces [N], shape (6,); with ``leg_mass`` they must already
                include ``-M_A Jdot qd``.
            leg_mass: Actuator masses ``M_A`` [kg], shape (6,), or ``None``.
            wrench: External generalised force on the platform [N, N m], shape (6,), or ``None``.

        Returns:
            ``qdd`` [m/s^2, rad/s^2], shape (6,).
        """
        model, data = self.model, self.data
        M = pin.crba(model, data, self._Q1)
        h = pin.rnea(model, data, self._Q1, self._Qd1, self._tree_acc)
        qdd = np.empty(6)
        solve_forward_dynamics(
            M,
            h,
            self._S1,
            self._prismatic_rows,
            f,
            _ZERO6 if leg_mass is None else leg_mass,
            _ZERO6 if wrench is None else wrench,
            qdd,
        )
        return qdd

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Leg forces that produce ``qdd``: ``f = J^-T S^T rnea(Q, Qd, S qdd + Sdot qd)``.

        Args:
            q: Pose [m, rad], shape (6,).
            qd: Pose rate [m/s, rad/s], shape (6,).
            qdd: Pose acceleration [m/s^2, rad/s^2], shape (6,).

        Returns:
            Axial leg forces ``f`` [N], shape (6,).

        Raises:
            SingularityError: ``J`` is singular.

        """
        q = as_finite_array(q, "q", (6,))
        qd = as_finite_array(qd, "qd", (6,))
        qdd = as_finite_array(qdd, "qdd", (6,))
        self._one_state(q, qd)
        S = self._S1
        tau = pin.rnea(self.model, self.data, self._Q1, self._Qd1, S @ qdd + self._Sd1 @ qd)
        J = S[self._prismatic_rows]
        try:
            return np.linalg.solve(J.T, S.T @ tau)
        except np.linalg.LinAlgError as exc:
            raise SingularityError(float("inf"), self.kinematics.condition_limit) from exc

    # ---------------------------------------------------------------- energy
    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Kinetic energy of every body [J] (Pinocchio on the closed-loop tree state)."""
        q = as_finite_array(q, "q", (6,))
        qd = as_finite_array(qd, "qd", (6,))
        self._one_state(q, qd)
        return float(pin.computeKineticEnergy(self.model, self.data, self._Q1, self._Qd1))

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy of every body [J] (zero at z = 0 of the base)."""
        q = as_finite_array(q, "q", (6,))
        return float(pin.computePotentialEnergy(self.model, self.data, self._tree(q[None], None).Q[0]))


_ZERO6 = np.zeros(6)
_ZERO6.setflags(write=False)


def _vector6(value: np.ndarray, name: str) -> np.ndarray:
    """A (6,) float array view or copy of ``value`` (finiteness is checked by the kernel)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (6,):
        raise InputError(name, f"expected shape (6,), got {arr.shape}")
    return arr
