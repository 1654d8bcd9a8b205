"""Exact reduced dynamics of the closed chain in task space (Eq. 18) and cylinder space (Eq. 19).

With ``S = dQ/dq`` the map from pose rates to tree velocities
(:mod:`stewart_pin.model.velocity_map`; ``docs/physics.md``, "Exact reduced dynamics") and Pinocchio's tree terms ``M``, ``C``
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

import threading
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import InputError, SingularityError, as_finite_array
from .kinematics import StewartKinematics
from .state import ClosedChainState
from .terms import CylinderSpaceDynamics, TaskSpaceDynamics, TreeState
from .urdf_loader import URDFDescription
from .velocity_map import (
    inertia_support,
    leg_acceleration_kernel,
    packed_state_kernel,
    reduce_dynamics,
    solve_forward_dynamics,
    static_leg_forces_kernel,
    tree_configurations,
    tree_state_kernel,
)

__all__ = ["TaskSpaceDynamics", "CylinderSpaceDynamics", "ClosedChainDynamics", "TreeState", "EvaluationWorkspace"]


class ClosedChainDynamics:
    """Reduced dynamics of the 6-UPS closed chain on a Pinocchio tree model (Eq. 18-19).

    :class:`stewart_pin.StewartPlatform` owns one, built from its URDF. Every
    computation goes through a :class:`~stewart_pin.model.state.ClosedChainState`
    (:meth:`state`), an immutable value; Pinocchio's ``Data`` workspace is one
    per thread (created on a thread's first call), which the kernels overwrite
    before they read, so no result depends on earlier calls and one object
    serves several threads at once.

    Args:
        model: Pinocchio model of the open tree (nq 25, nv 24).
        kinematics: Closed-form kinematics of the same mechanism.
        description: Checked URDF description (joint names of each leg).

    Attributes:
        model: The Pinocchio model (never modified).
        kinematics: The closed-form kinematics.
        platform_joint_id: Pinocchio joint id of the platform's free flyer.
        rod_joint_ids: Joint id of each leg's prismatic joint, leg order, shape (6,).
        prismatic_rows: Velocity index of each leg's prismatic joint (``J = S[prismatic_rows]``), shape (6,).
        leg_velocity_rows: Velocity indices of each leg's three joints, shape (6, 3).
        leg_config_rows: Configuration indices of each leg's three joints, shape (6, 3).
        kernel_rows: A writable copy of ``prismatic_rows`` for the compiled kernels (numba
            dispatches read-only arrays slowly); read it, never write it.
        support: The tree's inertia pattern (:func:`~stewart_pin.model.velocity_map.inertia_support`).
        kernel_tables: The geometry and index tables of the packed state kernel (floats, ints).

    """

    def __init__(self, model: pin.Model, kinematics: StewartKinematics, description: URDFDescription) -> None:
        """Index the tree."""
        self.model = model
        self.kinematics = kinematics
        nv = model.nv
        if model.nq != nv + 1 or nv != 24:
            raise InputError(
                "model", f"expected nq 25, nv 24 for six 3-dof legs and a free flyer, got {model.nq}, {nv}"
            )
        jid = model.getJointId
        fj = jid(description.platform_joint)
        self.platform_joint_id = fj
        rows, qrows, rods = [], [], []
        for leg in description.legs:
            ids = [jid(leg.ujoint_x.name), jid(leg.ujoint_y.name), jid(leg.prismatic.name)]
            rows.append([model.joints[i].idx_v for i in ids])
            qrows.append([model.joints[i].idx_q for i in ids])
            rods.append(ids[2])
        self.rod_joint_ids = _frozen(np.array(rods, dtype=np.int64))
        self.leg_velocity_rows = _frozen(np.array(rows, dtype=np.int64))
        self.leg_config_rows = _frozen(np.array(qrows, dtype=np.int64))
        self.prismatic_rows = _frozen(np.ascontiguousarray(self.leg_velocity_rows[:, 2]))
        # writable private copies for the compiled kernels: numba's dispatch of
        # read-only arrays costs about twice that of writable ones
        self.kernel_rows = np.array(self.prismatic_rows)
        self._kernel_args = (
            np.array(kinematics.base_joints),
            np.array(kinematics.platform_joints),
            np.array(kinematics.ujoint_frames[:, :, 0]),
            np.array(kinematics.ujoint_frames_T),
            np.array(self.leg_config_rows),
            np.array(self.leg_velocity_rows),
            int(model.joints[fj].idx_q),
            int(model.joints[fj].idx_v),
        )
        self._nq, self._nv = int(model.nq), int(nv)
        dof_joint = np.empty(nv, dtype=np.int64)
        for j in range(1, model.njoints):
            dof_joint[model.joints[j].idx_v : model.joints[j].idx_v + model.joints[j].nv] = j
        self.support = inertia_support(np.array(model.parents), dof_joint)
        b, a, axis1, frames_T, q_leg, rows_leg, ff_q, ff_v = self._kernel_args
        self.kernel_tables = (
            np.concatenate([b.ravel(), a.ravel(), axis1.ravel(), frames_T.ravel()]),
            np.concatenate([q_leg.ravel(), rows_leg.ravel(), np.array([ff_q, ff_v, self._nq, self._nv])]).astype(
                np.int64
            ),
        )
        self._local = threading.local()
        self.home = _frozen(self._find_home())

    def __getstate__(self) -> dict[str, Any]:
        """Everything but the per-thread workspaces."""
        out = dict(self.__dict__)
        del out["_local"]
        return out

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore, with fresh per-thread workspaces."""
        self.__dict__.update(state)
        self._local = threading.local()

    def workspace(self) -> EvaluationWorkspace:
        """Arrays for evaluating the forward dynamics at states ``x = [q, qd, ...]``, owned by the caller.

        The simulator's derivative evaluations use one per run: no allocation and no
        state object per evaluation (:class:`EvaluationWorkspace`).
        """
        return EvaluationWorkspace(self)

    def _data(self) -> pin.Data:
        """This thread's Pinocchio workspace (created on first use)."""
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = self.model.createData()
        return data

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

    # ---------------------------------------------------------------- states
    def state(self, q: np.ndarray, qd: np.ndarray) -> ClosedChainState:
        """The :class:`~stewart_pin.model.state.ClosedChainState` of pose ``q`` and rate ``qd`` (each (6,)).

        Raises:
            InputError: A wrong shape or a non-finite value.

        """
        q = np.array(q, dtype=np.float64)
        qd = np.array(qd, dtype=np.float64)
        if q.shape != (6,):
            raise InputError("q", f"expected shape (6,), got {q.shape}")
        if qd.shape != (6,):
            raise InputError("qd", f"expected shape (6,), got {qd.shape}")
        nv = self._nv
        Q, Qd, S, Sdot = np.empty(self._nq), np.empty(nv), np.empty((nv, 6)), np.empty((nv, 6))
        bias, legs = np.empty(nv), np.empty((3, 6))
        if not tree_state_kernel(q, qd, True, *self._kernel_args, Q, Qd, S, Sdot, bias, legs):
            as_finite_array(q, "q")
            as_finite_array(qd, "qd")
        return ClosedChainState(self, q, qd, Q, Qd, S, Sdot, bias, legs)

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
        bias, legs = np.empty(model.nv), np.empty((3, 6))
        for i in range(N):
            if not tree_state_kernel(q[i], vv[i], with_v, *args, Q[i], Qd[i], S[i], Sdot[i], bias, legs):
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

    # ------------------------------------------------- operations on a state
    def _tree_arrays(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``Q``, ``Qd``, ``S``, ``Sdot`` of one state in fresh arrays: the pose-argument calls' path.

        The same kernel as :meth:`state`, without building a state object (its
        other outputs go to this thread's scratch arrays, written before any read).
        """
        q = _vector6(q, "q")
        qd = _vector6(qd, "qd")
        nv = self._nv
        Q, Qd, S, Sdot = np.empty(self._nq), np.empty(nv), np.empty((nv, 6)), np.empty((nv, 6))
        scratch = getattr(self._local, "scratch", None)
        if scratch is None:
            scratch = self._local.scratch = (np.empty(nv), np.empty((3, 6)))
        if not tree_state_kernel(q, qd, True, *self._kernel_args, Q, Qd, S, Sdot, *scratch):
            as_finite_array(q, "q")
            as_finite_array(qd, "qd")
        return Q, Qd, S, Sdot

    def _reduce(
        self, Q: np.ndarray, Qd: np.ndarray, S: np.ndarray, Sdot: np.ndarray, cylinder: bool
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Pinocchio's tree terms at ``(Q, Qd)``, reduced by :func:`reduce_dynamics`."""
        model, data = self.model, self._data()
        M = pin.crba(model, data, Q)
        C = pin.computeCoriolisMatrix(model, data, Q, Qd)
        g = pin.computeGeneralizedGravity(model, data, Q)
        mats = np.empty((8, 6, 6))
        vecs = np.empty((2, 6))
        cond = reduce_dynamics(M, C, g, S, Sdot, self.kernel_rows, cylinder, mats, vecs)
        return mats, vecs, cond

    @staticmethod
    def _task(reduced: tuple[np.ndarray, np.ndarray, float]) -> TaskSpaceDynamics:
        mats, vecs, _ = reduced
        return TaskSpaceDynamics(mats[0], mats[1], vecs[0], mats[2], mats[3])

    def _cylinder(self, reduced: tuple[np.ndarray, np.ndarray, float]) -> CylinderSpaceDynamics:
        mats, vecs, cond = reduced
        if not cond <= self.kinematics.condition_limit:
            raise SingularityError(cond, self.kinematics.condition_limit)
        return CylinderSpaceDynamics(mats[4], mats[5], vecs[1], mats[2], mats[6], mats[7], cond)

    def task_terms(self, st: ClosedChainState) -> TaskSpaceDynamics:
        """Eq. 18 terms at a state (see :meth:`ClosedChainState.task_space`)."""
        return self._task(self._reduce(st.arrays.Q, st.arrays.Qd, st.arrays.S, st.arrays.Sdot, False))

    def cylinder_terms(self, st: ClosedChainState) -> CylinderSpaceDynamics:
        """Eq. 19 terms at a state (see :meth:`ClosedChainState.cylinder_space`)."""
        return self._cylinder(self._reduce(st.arrays.Q, st.arrays.Qd, st.arrays.S, st.arrays.Sdot, True))

    def accelerate(
        self,
        st: ClosedChainState,
        f: np.ndarray,
        leg_mass: np.ndarray | None = None,
        wrench: np.ndarray | None = None,
    ) -> np.ndarray:
        """Pose acceleration at a state (see :meth:`ClosedChainState.accelerate`)."""
        qdd = np.empty(6)
        _forward(
            self.model,
            self._data(),
            st.arrays.Q,
            st.arrays.Qd,
            st.arrays.S,
            st.arrays.tree_bias,
            self.kernel_rows,
            self.support,
            f,
            leg_mass,
            wrench,
            qdd,
        )
        return qdd

    def leg_acceleration(self, S: np.ndarray, legs: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """``ldd = J qdd + Jdot qd`` [m/s^2] from a tree state's ``S`` and leg rows ``[l, J qd, Jdot qd]``."""
        out = np.empty(6)
        leg_acceleration_kernel(S, self.kernel_rows, legs[2], np.ascontiguousarray(qdd, dtype=np.float64), out)
        return out

    def inverse(self, st: ClosedChainState, qdd: np.ndarray) -> np.ndarray:
        """Leg forces for ``qdd`` at a state (see :meth:`ClosedChainState.inverse_dynamics`)."""
        qdd = as_finite_array(qdd, "qdd", (6,))
        S = st.arrays.S
        tau = pin.rnea(
            self.model, self._data(), st.arrays.Q, st.arrays.Qd, S @ qdd + st.arrays.tree_bias
        )  # the state's Sdot qd
        J = S[self.prismatic_rows]
        try:
            return np.linalg.solve(J.T, S.T @ tau)
        except np.linalg.LinAlgError as exc:
            raise SingularityError(float("inf"), self.kinematics.condition_limit) from exc

    def kinetic(self, st: ClosedChainState) -> float:
        """Kinetic energy at a state [J]."""
        return float(pin.computeKineticEnergy(self.model, self._data(), st.arrays.Q, st.arrays.Qd))

    # ------------------------------------------------- the pose-argument API
    def task_space_dynamics(self, q: np.ndarray, qd: np.ndarray) -> TaskSpaceDynamics:
        """Task-space dynamics of Eq. 18 at one state or a batch.

        Args:
            q: Pose [m, rad], shape (6,) or (N, 6).
            qd: Pose rate [m/s, rad/s], same shape.

        Returns:
            ``M``, ``C``, ``G``, ``J``, ``Jdot`` (with a leading N axis for a batch).

        """
        if np.ndim(q) == 1:
            return self._task(self._reduce(*self._tree_arrays(q, qd), False))
        qq, vv, _ = self._state_args(q, qd)
        if vv is None:
            raise InputError("qd", "is required")
        N = qq.shape[0]
        M, C, G = np.empty((N, 6, 6)), np.empty((N, 6, 6)), np.empty((N, 6))
        J, Jd = np.empty((N, 6, 6)), np.empty((N, 6, 6))
        for i in range(N):
            t = self._task(self._reduce(*self._tree_arrays(qq[i], vv[i]), False))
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
        return self._cylinder(self._reduce(*self._tree_arrays(q, qd), True))

    def cylinder_space_dynamics_batch(self, q: np.ndarray, qd: np.ndarray) -> CylinderSpaceDynamics:
        """Eq. 19 for N states (shapes (N, 6)); arrays carry a leading N axis.

        Raises:
            SingularityError: At the first state whose ``J`` is too ill-conditioned.

        """
        qq, vv, _ = self._state_args(q, qd)
        if vv is None:
            raise InputError("qd", "is required")
        N = qq.shape[0]
        out = [np.empty((N, 6, 6)) for _ in range(5)]
        G = np.empty((N, 6))
        cond = np.empty(N)
        for i in range(N):
            cs = self._cylinder(self._reduce(*self._tree_arrays(qq[i], vv[i]), True))
            out[0][i], out[1][i], out[2][i], out[3][i], out[4][i] = cs.M, cs.C, cs.J, cs.Jinv, cs.Jinv_dot
            G[i], cond[i] = cs.G, cs.condition_number
        return CylinderSpaceDynamics(out[0], out[1], G, out[2], out[3], out[4], cond)  # type: ignore[arg-type]

    def static_leg_forces_batch(self, q: np.ndarray) -> np.ndarray:
        """Eq. 19's ``G~`` at N poses at rest (shape (N, 6)) [N]: what ``cylinder_space_dynamics_batch(q, 0).G`` gives.

        The same reduction on the same gravity vector, bit for bit (a test checks), without the
        mass and Coriolis matrices ``G~`` does not depend on, the kinematics and the reduction
        each one compiled loop over the poses (:func:`~.velocity_map.tree_configurations`,
        :func:`~.velocity_map.static_leg_forces_kernel`) around Pinocchio's gravity per pose.

        Raises:
            SingularityError: At the first pose whose ``J`` is too ill-conditioned.
        """
        qq, _, _ = self._state_args(q, None)
        model, data, nv, N = self.model, self._data(), self._nv, qq.shape[0]
        Q, S = np.empty((N, self._nq)), np.empty((N, nv, 6))
        tree_configurations(qq, *self._kernel_args, Q, S)  # qq is finite (checked)
        g = np.empty((N, nv))
        gravity = pin.computeGeneralizedGravity
        for i in range(N):
            g[i] = gravity(model, data, Q[i])
        G, cond = np.empty((N, 6)), np.empty(N)
        limit = self.kinematics.condition_limit
        bad = static_leg_forces_kernel(S, g, self.kernel_rows, limit, G, cond)
        if bad >= 0:
            raise SingularityError(float(cond[bad]), limit)
        return G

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
        st = self.state(q, qd)
        return self.accelerate(st, as_finite_array(f, "f", (6,)))

    def leg_rates(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Leg lengths [m], rates ``J qd`` [m/s] and ``Jdot qd`` [m/s^2] at one state, each (6,) (fresh arrays)."""
        return self.state(q, qd).leg_kinematics()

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
        return self.inverse(self.state(q, qd), qdd)

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Kinetic energy of every body [J] (Pinocchio on the closed-loop tree state)."""
        return self.kinetic(self.state(q, qd))

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy of every body [J] (zero at z = 0 of the base)."""
        q = as_finite_array(q, "q", (6,))
        return float(pin.computePotentialEnergy(self.model, self._data(), self._tree(q[None], None).Q[0]))

    def loop_closure_error(self, Q: np.ndarray) -> np.ndarray:
        """Distance between each rod tip and its platform anchor [m], shape (6,).

        Computed by Pinocchio's forward kinematics of the full tree configuration ``Q``.
        """
        Q = as_finite_array(Q, "Q", (self.model.nq,))
        data = self._data()
        pin.forwardKinematics(self.model, data, Q)
        oMp = data.oMi[self.platform_joint_id]
        out = np.empty(6)
        for k in range(6):
            tip = data.oMi[int(self.rod_joint_ids[k])].translation
            anchor = oMp.act(self.kinematics.platform_joints[k])
            out[k] = np.linalg.norm(tip - anchor)
        return out


_ZERO6 = np.zeros(6)
_ZERO6.setflags(write=False)


def _tree_terms(
    model: pin.Model, data: pin.Data, Q: np.ndarray, Qd: np.ndarray, tree_bias: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The tree's ``M = crba(Q)`` and ``h = rnea(Q, Qd, Sdot qd)``: what Eq. 18's solve takes from Pinocchio."""
    return pin.crba(model, data, Q), pin.rnea(model, data, Q, Qd, tree_bias)


def _forward(
    model: pin.Model,
    data: pin.Data,
    Q: np.ndarray,
    Qd: np.ndarray,
    S: np.ndarray,
    tree_bias: np.ndarray,
    rows: np.ndarray,
    support: np.ndarray,
    f: np.ndarray,
    leg_mass: np.ndarray | None,
    wrench: np.ndarray | None,
    out: np.ndarray,
) -> None:
    """Eq. 18 solved for the pose acceleration from a tree state, into ``out``.

    ``M`` from ``crba``, ``h = rnea(Q, Qd, Sdot qd)`` (the tree's bias along the closed
    chain), then :func:`~stewart_pin.model.velocity_map.solve_forward_dynamics`, the one
    place the solve itself is written. A state object (:meth:`ClosedChainDynamics.accelerate`,
    the public path) and a workspace (:meth:`EvaluationWorkspace.accelerate`) come here; the
    plants' compiled derivatives (:mod:`stewart_pin.simulation.plants.kernels`) call that solve
    directly after the same two Pinocchio calls, fused with their force laws.
    """
    M, h = _tree_terms(model, data, Q, Qd, tree_bias)
    solve_forward_dynamics(
        M,
        h,
        S,
        rows,
        support,
        f,
        _ZERO6 if leg_mass is None else leg_mass,
        _ZERO6 if wrench is None else wrench,
        out,
    )


class EvaluationWorkspace:
    """One caller's arrays for the forward dynamics at a state ``x = [q, qd, ...]``: the simulator's fast path.

    :meth:`kinematics` fills the tree state of ``x`` (the same compiled kernel as
    :meth:`ClosedChainDynamics.state`, on packed arguments), after which ``legs``
    holds the leg lengths, ``J qd`` and ``Jdot qd`` (rows of a (3, 6) view, valid until
    the next call); :meth:`accelerate` then gives the pose acceleration exactly as
    :meth:`ClosedChainState.accelerate` does, bit for bit (a test checks), and
    :meth:`terms` hands a plant's compiled solve what it needs. It holds the creating
    thread's Pinocchio data, so it is not for sharing between threads: each simulation
    run has its own, lent from sample to sample.

    Args:
        dynamics: The mechanism's dynamics.
    """

    __slots__ = (
        "_dyn", "_model", "_data", "_floats", "_ints", "_work", "Q", "Qd", "S", "Sdot", "bias", "legs", "rows", "support"
    )  # fmt: skip

    def __init__(self, dynamics: ClosedChainDynamics) -> None:
        """Allocate the work array and its views (and take this thread's Pinocchio data)."""
        self._dyn = dynamics
        self._model, self._data = dynamics.model, dynamics._data()
        #: Velocity index of each leg's prismatic joint (``J = S[rows]``), shape (6,).
        self.rows = dynamics.kernel_rows
        #: The tree's inertia pattern (:func:`~stewart_pin.model.velocity_map.inertia_support`).
        self.support = dynamics.support
        self._floats, self._ints = dynamics.kernel_tables
        nq, nv = dynamics._nq, dynamics._nv
        self._work = w = np.empty(nq + 14 * nv + 18)
        o = 0
        self.Q = w[o : o + nq]
        o += nq
        self.Qd = w[o : o + nv]
        o += nv
        self.S = w[o : o + 6 * nv].reshape(nv, 6)
        o += 6 * nv
        self.Sdot = w[o : o + 6 * nv].reshape(nv, 6)
        o += 6 * nv
        self.bias = w[o : o + nv]
        o += nv
        self.legs = w[o : o + 18].reshape(3, 6)

    @property
    def dynamics(self) -> ClosedChainDynamics:
        """The dynamics whose arrays these are."""
        return self._dyn

    @staticmethod
    def leg_rows(dynamics: ClosedChainDynamics, x: np.ndarray) -> np.ndarray | None:
        """``[l, J qd, Jdot qd]`` (3, 6) of ``x[:12] = [q, qd]`` in a new array, or ``None`` if ``x`` is not finite.

        The kernel of :meth:`kinematics` on a bare work array (no views, no state object):
        a plant's leg lengths and velocities at a sample.
        """
        work = np.empty(dynamics._nq + 14 * dynamics._nv + 18)
        if not packed_state_kernel(x, dynamics.kernel_tables[0], dynamics.kernel_tables[1], work):
            return None
        return work[-18:].reshape(3, 6)

    def kinematics(self, x: np.ndarray) -> bool:
        """Fill the tree state of ``x[:12] = [q, qd]``; ``False`` (nothing filled) if it holds a NaN or inf."""
        return bool(packed_state_kernel(x, self._floats, self._ints, self._work))

    def accelerate(
        self, f: np.ndarray, leg_mass: np.ndarray | None, wrench: np.ndarray | None, out: np.ndarray
    ) -> None:
        """Pose acceleration under leg forces ``f`` [N] into ``out`` (6,), after :meth:`kinematics`."""
        d = self._dyn
        _forward(
            self._model,
            self._data,
            self.Q,
            self.Qd,
            self.S,
            self.bias,
            d.kernel_rows,
            d.support,
            f,
            leg_mass,
            wrench,
            out,
        )

    def terms(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """:meth:`kinematics` of ``x`` then Pinocchio's ``M`` and ``h``: ``(M, h)``, or ``None`` if ``x`` is not finite.

        One call for what each derivative evaluation needs before the plant's compiled solve
        (:func:`~stewart_pin.model.velocity_map.solve_forward_dynamics` with :attr:`rows` and
        :attr:`support`); the arrays are Pinocchio's own, valid until the next call. Nothing is
        filled for a state that holds a NaN or inf.
        """
        if not packed_state_kernel(x, self._floats, self._ints, self._work):
            return None
        return _tree_terms(self._model, self._data, self.Q, self.Qd, self.bias)

    def leg_acceleration(self, qdd: np.ndarray) -> np.ndarray:
        """``ldd = J qdd + Jdot qd`` [m/s^2] at the state of the last :meth:`kinematics`, shape (6,)."""
        return self._dyn.leg_acceleration(self.S, self.legs, qdd)


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


def _vector6(value: np.ndarray, name: str) -> np.ndarray:
    """A (6,) float array view or copy of ``value`` (finiteness is checked by the kernel)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (6,):
        raise InputError(name, f"expected shape (6,), got {arr.shape}")
    return arr
