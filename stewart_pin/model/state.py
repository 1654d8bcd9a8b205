"""One closed-chain state: everything a pose and its rate determine, as an immutable value.

:meth:`stewart_pin.StewartPlatform.state` returns a :class:`ClosedChainState`. It
holds the tree coordinates ``Q``, ``Qd`` of the closed loop, the velocity map
``S = dQ/dq`` and its rate ``Sdot`` (``docs/physics.md``, section "Exact reduced
dynamics"), the leg lengths ``l``, rates ``ld = J qd`` and ``Jdot qd``; its
methods give the task-space and cylinder-space dynamics (Eq. 18, 19), the pose
acceleration under leg forces, and the leg acceleration of a pose acceleration.

Nothing in it changes after construction (its arrays are read-only), and no
method reads anything but the state and the platform's constant model, so a
result never depends on which calls came before it, and one state (or one
platform) serves several threads at once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .dynamics import ClosedChainDynamics, CylinderSpaceDynamics, TaskSpaceDynamics

__all__ = ["ClosedChainState"]


class ClosedChainState:
    """The state ``(q, qd)`` of the closed chain and what it determines.

    Build it with :meth:`stewart_pin.StewartPlatform.state` (or
    :meth:`~stewart_pin.model.dynamics.ClosedChainDynamics.state`).

    Attributes:
        q: Pose ``[x, y, z, roll, pitch, yaw]`` [m, rad], shape (6,).
        qd: Pose rate (plain time derivative of ``q``) [m/s, rad/s], shape (6,).
        Q: Pinocchio configuration of the tree with every loop closed, shape (nq,).
        Qd: Tree velocity ``S qd``, shape (nv,).
        S: ``dQd/dqd``, shape (nv, 6).
        Sdot: ``dS/dt`` along ``qd``, shape (nv, 6).
        tree_bias: ``Sdot qd``, the tree acceleration at ``qdd = 0``, shape (nv,).
        lengths: Leg lengths ``l`` [m], shape (6,).
        ld: Leg rates ``J qd`` [m/s], shape (6,).
        Jdot_qd: ``Jdot qd`` [m/s^2], shape (6,).

    """

    __slots__ = ("_dynamics", "q", "qd", "Q", "Qd", "S", "Sdot", "tree_bias", "lengths", "ld", "Jdot_qd")

    _dynamics: ClosedChainDynamics
    q: np.ndarray
    qd: np.ndarray
    Q: np.ndarray
    Qd: np.ndarray
    S: np.ndarray
    Sdot: np.ndarray
    tree_bias: np.ndarray
    lengths: np.ndarray
    ld: np.ndarray
    Jdot_qd: np.ndarray

    def __init__(self, dynamics: ClosedChainDynamics, **arrays: np.ndarray) -> None:
        """Store read-only arrays (use :meth:`ClosedChainDynamics.state`, which computes them)."""
        object.__setattr__(self, "_dynamics", dynamics)
        for name, value in arrays.items():
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    def __setattr__(self, name: str, value: Any) -> None:
        """Refuse: a state is a value."""
        raise AttributeError(f"ClosedChainState is immutable (cannot set {name!r})")

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle as the call that rebuilds it on the (pickled) dynamics."""
        return (_rebuild, (self._dynamics, np.array(self.q), np.array(self.qd)))

    def __repr__(self) -> str:
        return f"ClosedChainState(q={np.array2string(self.q, precision=4)}, qd={np.array2string(self.qd, precision=4)})"

    # ----------------------------------------------------------------- terms
    @property
    def J(self) -> np.ndarray:
        """Leg Jacobian ``J = dl/dq`` (the prismatic rows of ``S``), shape (6, 6), a fresh array."""
        return self.S[self._dynamics.prismatic_rows]

    @property
    def Jdot(self) -> np.ndarray:
        """``dJ/dt`` along ``qd`` (the prismatic rows of ``Sdot``), shape (6, 6), a fresh array."""
        return self.Sdot[self._dynamics.prismatic_rows]

    def task_space(self) -> TaskSpaceDynamics:
        """Eq. 18 terms ``M_P``, ``C_P``, ``G_P``, ``J``, ``Jdot`` at this state."""
        return self._dynamics.task_terms(self)

    def cylinder_space(self) -> CylinderSpaceDynamics:
        """Eq. 19 terms ``M~``, ``C~``, ``G~`` (and ``J^-1``, ``d(J^-1)/dt``) at this state.

        Raises:
            SingularityError: ``J`` is singular or too ill-conditioned.

        """
        return self._dynamics.cylinder_terms(self)

    def accelerate(
        self, f: np.ndarray, leg_mass: np.ndarray | None = None, wrench: np.ndarray | None = None
    ) -> np.ndarray:
        """Pose acceleration under leg forces (Eq. 18, with reflected actuator masses).

        Solves ``(M_P + J^T diag(m) J) qdd + C_P qd + G_P = J^T f + w``.

        Args:
            f: Leg forces [N], shape (6,); with ``leg_mass`` they must already
                include ``-M_A Jdot qd``.
            leg_mass: Actuator masses ``M_A`` [kg], shape (6,), or ``None``.
            wrench: External generalised force on the platform, conjugate to ``q`` [N, N m], or ``None``.

        Returns:
            ``qdd`` [m/s^2, rad/s^2], shape (6,).

        """
        return self._dynamics.accelerate(self, f, leg_mass, wrench)

    def leg_acceleration(self, qdd: np.ndarray) -> np.ndarray:
        """``ldd = J qdd + Jdot qd`` [m/s^2], shape (6,)."""
        return self.S[self._dynamics.prismatic_rows] @ qdd + self.Jdot_qd

    def inverse_dynamics(self, qdd: np.ndarray) -> np.ndarray:
        """Leg forces [N] that produce ``qdd``: ``f = J^-T S^T rnea(Q, Qd, S qdd + Sdot qd)``, shape (6,)."""
        return self._dynamics.inverse(self, qdd)

    def kinetic_energy(self) -> float:
        """Kinetic energy of every body [J]."""
        return self._dynamics.kinetic(self)


def _rebuild(dynamics: ClosedChainDynamics, q: np.ndarray, qd: np.ndarray) -> ClosedChainState:
    return dynamics.state(q, qd)
