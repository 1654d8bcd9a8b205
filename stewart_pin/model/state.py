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

from typing import Any, NamedTuple, Protocol

import numpy as np

from .terms import CylinderSpaceDynamics, TaskSpaceDynamics


class ClosedChainDynamics(Protocol):
    """What a state asks of the dynamics that made it (:class:`~stewart_pin.model.dynamics.ClosedChainDynamics`)."""

    kernel_rows: np.ndarray

    def state(self, q: np.ndarray, qd: np.ndarray) -> ClosedChainState: ...  # noqa: D102
    def task_terms(self, st: ClosedChainState) -> TaskSpaceDynamics: ...  # noqa: D102
    def cylinder_terms(self, st: ClosedChainState) -> CylinderSpaceDynamics: ...  # noqa: D102
    def accelerate(self, st: ClosedChainState, f: np.ndarray, leg_mass: Any, wrench: Any) -> np.ndarray: ...  # noqa: D102
    def leg_acceleration(self, S: np.ndarray, legs: np.ndarray, qdd: np.ndarray) -> np.ndarray: ...  # noqa: D102
    def inverse(self, st: ClosedChainState, qdd: np.ndarray) -> np.ndarray: ...  # noqa: D102
    def kinetic(self, st: ClosedChainState) -> float: ...  # noqa: D102


__all__ = ["ClosedChainState", "StateArrays"]


class StateArrays(NamedTuple):
    """A state's own arrays, for the dynamics' compiled kernels: read them, never write them.

    Attributes:
        Q: Tree configuration, (nq,).
        Qd: Tree velocity, (nv,).
        S: Velocity map, (nv, 6).
        Sdot: Its rate, (nv, 6).
        tree_bias: ``Sdot qd``, (nv,).
        legs: Rows ``l, J qd, Jdot qd``, (3, 6).
    """

    Q: np.ndarray
    Qd: np.ndarray
    S: np.ndarray
    Sdot: np.ndarray
    tree_bias: np.ndarray
    legs: np.ndarray


class ClosedChainState:
    """The state ``(q, qd)`` of the closed chain and what it determines.

    Build it with :meth:`stewart_pin.StewartPlatform.state` (or
    :meth:`~stewart_pin.model.dynamics.ClosedChainDynamics.state`).

    Attributes (read-only views of arrays the state owns):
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

    __slots__ = ("_dynamics", "_q", "_qd", "_Q", "_Qd", "_S", "_Sdot", "_tree_bias", "_legs")

    def __init__(
        self,
        dynamics: ClosedChainDynamics,
        q: np.ndarray,
        qd: np.ndarray,
        Q: np.ndarray,
        Qd: np.ndarray,
        S: np.ndarray,
        Sdot: np.ndarray,
        tree_bias: np.ndarray,
        legs: np.ndarray,
    ) -> None:
        """Take ownership of the arrays (use :meth:`ClosedChainDynamics.state`, which computes them)."""
        self._dynamics = dynamics
        self._q, self._qd, self._Q, self._Qd, self._S, self._Sdot = q, qd, Q, Qd, S, Sdot
        self._tree_bias, self._legs = tree_bias, legs  # legs: rows l, J qd, Jdot qd

    # The arrays are the state's own; the attributes below are read-only views
    # of them (a caller cannot change a state); the compiled kernels read them
    # through ``arrays``.
    q = property(lambda self: _view(self._q), doc="Pose [m, rad], (6,).")
    qd = property(lambda self: _view(self._qd), doc="Pose rate [m/s, rad/s], (6,).")
    Q = property(lambda self: _view(self._Q), doc="Tree configuration, every loop closed, (nq,).")
    Qd = property(lambda self: _view(self._Qd), doc="Tree velocity ``S qd``, (nv,).")
    S = property(lambda self: _view(self._S), doc="``dQd/dqd``, (nv, 6).")
    Sdot = property(lambda self: _view(self._Sdot), doc="``dS/dt`` along ``qd``, (nv, 6).")
    tree_bias = property(lambda self: _view(self._tree_bias), doc="``Sdot qd``, (nv,).")
    lengths = property(lambda self: _view(self._legs[0]), doc="Leg lengths [m], (6,).")
    ld = property(lambda self: _view(self._legs[1]), doc="Leg rates ``J qd`` [m/s], (6,).")
    Jdot_qd = property(lambda self: _view(self._legs[2]), doc="``Jdot qd`` [m/s^2], (6,).")

    @property
    def arrays(self) -> StateArrays:
        """The state's own (writable) arrays for compiled kernels, which dispatch read-only views slowly."""
        return StateArrays(self._Q, self._Qd, self._S, self._Sdot, self._tree_bias, self._legs)

    def leg_kinematics(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fresh, writable copies of ``(lengths, ld, Jdot_qd)`` [m, m/s, m/s^2], each (6,): what a plant needs."""
        legs = self._legs.copy()
        return legs[0], legs[1], legs[2]

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle as the call that rebuilds it on the (pickled) dynamics."""
        return (_rebuild, (self._dynamics, self._q.copy(), self._qd.copy()))

    def __repr__(self) -> str:
        return (
            f"ClosedChainState(q={np.array2string(self._q, precision=4)}, qd={np.array2string(self._qd, precision=4)})"
        )

    # ----------------------------------------------------------------- terms
    @property
    def J(self) -> np.ndarray:
        """Leg Jacobian ``J = dl/dq`` (the prismatic rows of ``S``), shape (6, 6), a fresh array."""
        return self._S[self._dynamics.kernel_rows]

    @property
    def Jdot(self) -> np.ndarray:
        """``dJ/dt`` along ``qd`` (the prismatic rows of ``Sdot``), shape (6, 6), a fresh array."""
        return self._Sdot[self._dynamics.kernel_rows]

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
        return self._dynamics.leg_acceleration(self._S, self._legs, qdd)

    def inverse_dynamics(self, qdd: np.ndarray) -> np.ndarray:
        """Leg forces [N] that produce ``qdd``: ``f = J^-T S^T rnea(Q, Qd, S qdd + Sdot qd)``, shape (6,)."""
        return self._dynamics.inverse(self, qdd)

    def kinetic_energy(self) -> float:
        """Kinetic energy of every body [J]."""
        return self._dynamics.kinetic(self)


def _view(arr: np.ndarray) -> np.ndarray:
    v = arr.view()
    v.setflags(write=False)
    return v


def _rebuild(dynamics: ClosedChainDynamics, q: np.ndarray, qd: np.ndarray) -> ClosedChainState:
    return dynamics.state(q, qd)
