"""The dynamics' results: the task-space terms of Eq. 18, the cylinder-space terms of Eq. 19, the tree state.

Plain frozen records, computed by :class:`~stewart_pin.model.dynamics.ClosedChainDynamics`
and returned by a :class:`~stewart_pin.model.state.ClosedChainState`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TaskSpaceDynamics", "CylinderSpaceDynamics", "TreeState"]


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
