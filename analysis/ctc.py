"""Computed-torque control with the exact closed-chain model: the best case a model can give (``ctc``).

It uses what the other controllers may not: the Pinocchio model of the true
mechanism (Eq. 19-21). From the measured leg lengths it recovers the pose by
forward kinematics, the rates by backward differences, and commands

.. math::
    u = K_{sv}^{-1}\\left[M_T(\\ddot l_d + k_d (\\dot l_d - \\dot l) + k_p (l_d - l))
        + C_T \\dot l + G_T + F_{fr}(\\dot l)\\right]

with ``k_p = omega^2``, ``k_d = 2 omega`` (critically damped error dynamics).
It lives in ``stewart_pin.analysis`` because ``stewart_pin.control`` never sees the model.
"""

from __future__ import annotations

import numpy as np
from stewart_pin.control.errors import ControllerStateError, GainError
from stewart_pin.control.model import LegLimits, LegReferenceLike, NominalLegModel, vector6
from stewart_pin.control.synthesis import designed

from stewart_pin import HydraulicActuator, StewartPlatform

__all__ = ["ComputedTorqueController", "make_ctc"]


class ComputedTorqueController:
    """Computed torque in cylinder space on the exact model.

    Args:
        platform: The true mechanism (the model the controller inverts).
        actuator: The true actuator.
        dt: Control period [s].
        omega: Error-dynamics bandwidth [rad/s].
        u_max: Valve command limit [V] (the rig's).
    """

    needs_model = True

    def __init__(
        self,
        platform: StewartPlatform,
        actuator: HydraulicActuator,
        dt: float = 0.01,
        omega: float = 20.0,
        *,
        u_max: float,
    ) -> None:
        """Store the model."""
        if not (np.isfinite(omega) and omega > 0):
            raise GainError("ComputedTorqueController.omega", omega, "a finite number > 0 [rad/s]")
        self.platform, self.actuator, self.dt = platform, actuator, dt
        self.kp, self.kd, self.u_max = omega**2, 2 * omega, u_max
        self._q: np.ndarray | None = None
        self._prev_l: np.ndarray | None = None

    def __repr__(self) -> str:
        """One line: period and error bandwidth."""
        return f"ComputedTorqueController(T = {self.dt:g} s, omega = {self.kd / 2:.4g} rad/s, on {self.platform!r})"

    def reset(self, t: float, lengths: np.ndarray) -> None:
        """Pose of the first measurement."""
        self._q = self.platform.forward_kinematics(vector6(lengths, "lengths"))
        self._prev_l = np.array(lengths, dtype=float)

    def step(self, t: float, lengths: np.ndarray, reference: LegReferenceLike) -> np.ndarray:
        """Six valve commands [V]."""
        y = vector6(lengths, "lengths")
        q = self.platform.forward_kinematics(y, self._q)
        ld = np.zeros(6) if self._prev_l is None else (y - self._prev_l) / self.dt
        self._q, self._prev_l = q, y.copy()
        J = self.platform.leg_jacobian(q)
        qd = np.linalg.solve(J, ld)
        total = self.actuator.total_dynamics(self.platform.cylinder_space_dynamics(q, qd))
        acc = (
            vector6(reference.ldd, "reference.ldd")
            + self.kd * (vector6(reference.ld, "reference.ld") - ld)
            + self.kp * (vector6(reference.l, "reference.l") - y)
        )
        force = total.M_T @ acc + total.C_T @ ld + total.G_T + self.actuator.friction(ld)
        u = force / self.actuator.K_sv
        if not np.all(np.isfinite(u)):
            raise ControllerStateError(t, "u")
        return np.clip(u, -self.u_max, self.u_max)


def make_ctc(
    nominal: NominalLegModel,
    dt: float,
    *,
    limits: LegLimits,
    platform: StewartPlatform,
    actuator: HydraulicActuator,
    omega: float | None = None,
) -> ComputedTorqueController:
    """Registry factory: the nominal model is ignored, the exact one is used; the limit is the rig's.

    ``omega`` [rad/s]: default designed for the rig and period (:func:`stewart_pin.control.synthesis.designed`).
    """
    w = designed("ctc", dt, limits)["omega"] if omega is None else omega
    return ComputedTorqueController(platform, actuator, dt, w, u_max=limits.u_max)


make_ctc.needs_model = True  # type: ignore[attr-defined]
