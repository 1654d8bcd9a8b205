"""A robot arm mounted on the platform, its joints following a prescribed trajectory: its load on the platform, exactly.

The arm (any fixed-base URDF, such as example-robot-data's UR5) is put on a free-flyer root
whose body is the platform's (the platform joint of the tree is a free flyer of the same
convention, so its configuration and velocity carry over as they are). For that combined
model Pinocchio's Newton-Euler gives the generalised force the root must supply,

.. math::
    \\tau_{ff} = A(q_a)\\, a_{ff} + b(Q_{ff}, V_{ff}, q_a, \\dot q_a, \\ddot q_a)

with ``A`` the top-left 6x6 block of ``crba`` (the arm's composite inertia seen from the
platform body, in its frame) and ``b`` the root rows of ``rnea`` at ``a_ff = 0`` (gravity,
the velocity terms and the reaction to the arm's own joint accelerations). The platform
feels ``-tau_ff``; with the tree's ``a_ff = S_ff qdd + (Sdot qd)_ff`` (``S_ff`` the platform
joint's rows of the velocity map), Eq. 18 becomes

.. math::
    (M_P + S_{ff}^T A S_{ff})\\,\\ddot q + C_P \\dot q + G_P
        + S_{ff}^T \\big(A (\\dot S \\dot q)_{ff} + b\\big) = J^T f

which is what appending the arm to the platform's tree with its joints prescribed gives
(``docs/physics.md``, "A robot arm on the platform"; a test checks it against ``crba`` and
``rnea`` of the appended model).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InputError, as_finite_array

__all__ = ["MountedArm"]


class MountedArm:
    """A fixed-base arm on the platform body.

    Args:
        urdf: The arm's URDF (its ``base_link`` is put at ``mount``).
        mount: Position of the arm's base in the platform body's frame [m], shape (3,).
        yaw: Rotation of the arm's base about the platform's z axis [rad].
        gravity: Gravity [m/s^2] (the platform's: ``StewartPlatform.gravity``).

    Attributes:
        urdf: The arm's URDF file.
        arm: The arm's own Pinocchio model (fixed base).
        model: The arm on a free-flyer root of zero mass (the platform body's stand-in).
        placement: The mount as an SE3 in the platform body's frame.
        nq: The arm's joint count.

    Raises:
        InputError: An arm that is not a chain of one-degree-of-freedom joints, a bad mount.
    """

    def __init__(self, urdf: str | Path, mount: np.ndarray, yaw: float, gravity: float) -> None:
        """Load the arm and put it on the free-flyer root."""
        self.urdf = Path(urdf)
        self.arm = pin.buildModelFromUrdf(str(self.urdf))
        if self.arm.nq != self.arm.nv:
            raise InputError("arm", f"{self.urdf.name}: every joint must have one degree of freedom (nq = nv)")
        mount = as_finite_array(mount, "arm.mount", (3,))
        c, s = np.cos(yaw), np.sin(yaw)
        self.placement = pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), mount)
        root = pin.Model()
        jid = root.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "platform")
        fid = root.addFrame(pin.Frame("platform_body", jid, 0, pin.SE3.Identity(), pin.FrameType.BODY))
        self.model = pin.appendModel(root, self.arm, fid, self.placement)
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity]), np.zeros(3))
        self.arm.gravity = self.model.gravity
        self.nq = self.arm.nq
        self._data = self.model.createData()

    @property
    def mass(self) -> float:
        """The arm's mass [kg] (every body, its base included)."""
        return float(sum(i.mass for i in self.model.inertias))

    def load(
        self, Q_ff: np.ndarray, V_ff: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` of the module doc: ``tau_ff = A a_ff + b`` [kg, kg m, kg m^2; N, N m].

        Args:
            Q_ff: The platform joint's configuration (position, quaternion ``x y z w``), shape (7,).
            V_ff: Its velocity (Pinocchio's, in the body frame), shape (6,).
            q: Arm joint positions [rad], shape (nq,).
            qd: Arm joint velocities [rad/s], shape (nq,).
            qdd: Arm joint accelerations [rad/s^2], shape (nq,).
        """
        Q = np.concatenate([Q_ff, q])
        V = np.concatenate([V_ff, qd])
        Acc = np.concatenate([np.zeros(6), qdd])
        M = pin.crba(self.model, self._data, Q)
        b = pin.rnea(self.model, self._data, Q, V, Acc)
        return np.array(M[:6, :6]), np.array(b[:6])  # Python's crba returns the whole symmetric matrix

    def composite_inertia(self, q: np.ndarray) -> pin.Inertia:
        """The arm held still at ``q`` as one rigid body, in the platform body's frame (sum of its bodies' inertias)."""
        data = self.model.createData()
        Q = np.concatenate([np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), np.asarray(q, dtype=float)])
        pin.forwardKinematics(self.model, data, Q)
        total = pin.Inertia.Zero()
        for j in range(1, self.model.njoints):
            total += data.oMi[j].act(self.model.inertias[j])
        return total

    def link_poses(self, q: np.ndarray, links: list[str]) -> dict[str, np.ndarray]:
        """Each named link's pose in the platform body's frame at arm configuration ``q``, as 4x4."""
        data = self.model.createData()
        Q = np.concatenate([np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), np.asarray(q, dtype=float)])
        pin.framesForwardKinematics(self.model, data, Q)
        out = {}
        for link in links:
            fid = self.model.getFrameId(link)
            if fid >= self.model.nframes:
                raise InputError("arm", f"{self.urdf.name} has no link {link!r}")
            out[link] = data.oMf[fid].homogeneous
        return out
