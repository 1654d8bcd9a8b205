"""The linear plant with a robot arm on the platform, its joints prescribed (``linear`` plus ``[arm]``).

The platform's equation of motion gains the arm's composite inertia and its reaction
(:mod:`stewart_pin.model.arm`, Eq. 18 with the arm):

.. math::
    (M_P + J^T M_A J + S_{ff}^T A S_{ff})\\,\\ddot q
        = J^T f - S^T h - S_{ff}^T \\big(A (\\dot S \\dot q)_{ff} + b\\big) + w

with ``f`` Eq. 20's leg forces (less ``M_A Jdot qd``), ``h = rnea(Q, Qd, Sdot qd)`` of the
platform's tree (``S^T h = C_P qd + G_P``) and ``A``, ``b`` the arm's load at the arm's
prescribed ``q_a(t)``. The controllers are not told of the arm: its weight and its motion
are part of the perturbation ``Psi`` of Eq. 22. Evaluated through Pinocchio's ``crba``
and ``rnea`` of both models and a dense solve (no compiled fast path).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ...errors import InputError
from ...model.actuator import HydraulicActuator
from ...model.arm import MountedArm
from ...model.platform import StewartPlatform
from ...model.state import ClosedChainState
from ..trajectory import JointMotion
from .base import Disturbance, Held
from .linear import LinearPlant

__all__ = ["ArmPlant"]


class ArmPlant(LinearPlant):
    """:class:`LinearPlant` carrying a :class:`~stewart_pin.model.arm.MountedArm` that follows ``motion``.

    Args:
        platform: The mechanism (its payload is the true payload; the arm comes on top).
        actuator: Cylinder parameters.
        arm: The arm and its mount.
        motion: The arm's joint trajectory.
        disturbance: External generalised force on the platform, or ``None``.
    """

    description = "Eq. 20-21 with a robot arm on the platform, its joints prescribed"

    def __init__(
        self,
        platform: StewartPlatform,
        actuator: HydraulicActuator | None,
        arm: MountedArm,
        motion: JointMotion,
        disturbance: Disturbance | None = None,
    ) -> None:
        """Store the parts and index the platform joint's rows of the tree."""
        super().__init__(platform, actuator, disturbance)
        if len(motion.home) != arm.nq:
            raise InputError("motion", f"the arm has {arm.nq} joints, its motion {len(motion.home)}")
        self.arm, self.motion = arm, motion
        joint = platform.model.joints[platform.dynamics.platform_joint_id]
        self._ff_q = slice(joint.idx_q, joint.idx_q + joint.nq)
        self._ff_v = slice(joint.idx_v, joint.idx_v + joint.nv)
        self._rows = np.asarray(platform.dynamics.prismatic_rows)
        self._data = platform.model.createData()

    def task_terms(self, t: float, st: ClosedChainState) -> tuple[np.ndarray, np.ndarray]:
        """``(M_P + S_ff^T A S_ff, S^T h + S_ff^T (A (Sdot qd)_ff + b))`` at ``t``: Eq. 18's mass and bias with the arm."""
        model, data = self.platform.model, self._data
        S, Q, Qd = st.S, st.Q, st.Qd
        bias = st.Sdot @ st.qd
        M = pin.crba(model, data, Q)  # whole and symmetric (Pinocchio's Python binding fills the lower triangle)
        h = pin.rnea(model, data, Q, Qd, bias)
        qa, qda, qdda = self.motion.at(t)
        A, b = self.arm.load(Q[self._ff_q], Qd[self._ff_v], qa, qda, qdda)
        S_ff = S[self._ff_v]
        return S.T @ M @ S + S_ff.T @ A @ S_ff, S.T @ h + S_ff.T @ (A @ bias[self._ff_v] + b)

    def gravity_load(self, t: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The static load in leg space [N] at each ``(t, q)``: the platform's ``G~`` and the arm's weight, shape (n, 6)."""
        out = np.empty_like(np.asarray(q, dtype=float))
        for k in range(len(q)):
            st = self.platform.state(q[k], np.zeros(6))
            qa = self.motion.at(float(t[k]))[0]
            _, b = self.arm.load(st.Q[self._ff_q], np.zeros(6), qa, np.zeros(self.arm.nq), np.zeros(self.arm.nq))
            G_P = self.platform.task_space_dynamics(q[k], np.zeros(6)).G + st.S[self._ff_v].T @ b
            out[k] = np.linalg.solve(st.S[self._rows].T, G_P)
        return out

    def _acc(self, t: float, x: np.ndarray, valve_force: np.ndarray) -> tuple[np.ndarray, ClosedChainState]:
        st = self.platform.state(x[:6], x[6:12])
        f, w = self.leg_forces(t, st, valve_force)  # the linear plant's Eq. 20
        M, h = self.task_terms(t, st)
        J = st.S[self._rows]
        rhs = J.T @ f - h + (0.0 if w is None else w)
        return np.linalg.solve(M + J.T @ (self._M_A[:, None] * J), rhs), st

    def held_derivative(self, t: float, x: np.ndarray, held: Held) -> np.ndarray:
        """``[qd, qdd]`` under the valve force of ``held`` (through a state object)."""
        qdd, _ = self._acc(t, x, held.value)
        return np.concatenate([x[6:12], qdd])

    def held_leg_motion(
        self, t: float, x: np.ndarray, u: np.ndarray, held: Held, xdot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd = J qdd + Jdot qd`` of the state ``x`` whose derivative was ``xdot``."""
        st = self.platform.state(x[:6], x[6:12])
        lengths, ld, _ = st.leg_kinematics()
        return lengths, ld, st.leg_acceleration(xdot[6:12])

    def steps_per_sample(self, dt: float) -> int:
        """The linear plant's, and at least 20 per period of the arm's fastest joint."""
        fastest = max(self.motion.frequency)
        return max(super().steps_per_sample(dt), int(np.ceil(20.0 * fastest * dt)))
