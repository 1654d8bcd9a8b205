"""Linear hydraulic actuator (Eq. 20) and the total cylinder-space model (Eq. 21).

Per leg ``i`` the cylinder obeys

.. math::
    M_{A,i} \\ddot l_i + C_{A,i} \\dot l_i + f_i + F_{fr}(\\dot l_i) = K_{sv,i}\\, \\mathrm{sat}(u_i)

with ``f`` the axial force the leg exerts on the platform, and the rigid body
obeys Eq. 19, ``M~ ldd + C~ ld + G~ = f + J^{-T} w`` (``w`` an external wrench
on the platform). Together (Eq. 21):

.. math::
    M_T \\ddot l + C_T \\dot l + G_T + F_{fr}(\\dot l) = K_{sv} \\mathrm{sat}(u) + J^{-T} w,
    \\quad M_T = \\tilde M + M_A,\\; C_T = \\tilde C + C_A,\\; G_T = \\tilde G

What ``M_A`` holds: only what the URDF does not. The barrel, rod, piston and
cross are URDF bodies and are already inside ``M~`` through Pinocchio, so
``M_A`` is the equivalent mass of the oil columns and the seal friction mass
(a few kg); counting the rod again would be wrong.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import as_finite_array
from ..jit import kernel as _jit
from ..params import check_number, check_per_leg
from .dynamics import CylinderSpaceDynamics

__all__ = ["HydraulicActuator", "TotalDynamics", "seal_friction"]


@_jit
def seal_friction(ld: float, b: float, fc: float, v_s: float) -> float:  # pragma: no cover - compiled
    """Seal friction of one leg [N]: viscous ``b ld`` plus Coulomb ``F_c tanh(ld / v_s)`` smoothed over ``v_s`` [m/s]."""
    return b * ld + fc * math.tanh(ld / v_s)


@_jit
def _friction_batch(
    ld: np.ndarray, b: np.ndarray, fc: np.ndarray, v_s: float, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    for n in range(ld.shape[0]):
        for i in range(6):
            out[n, i] = seal_friction(ld[n, i], b[i], fc[i], v_s)


@dataclass(frozen=True, eq=False)
class HydraulicActuator:
    """Parameters of the linear cylinder model of Eq. 20 (scalars apply to all six legs).

    The defaults are those of a 100 mm-bore, 0.5 m-stroke servo cylinder at
    about 200 bar: a spool constant giving 20 kN at the 10 V command limit,
    hydraulic damping of a valve-controlled cylinder near null, and seal
    friction of 1-2 % of the rated force.

    Attributes:
        M_A: Oil-column and seal equivalent mass per leg [kg] (not the rod: see module doc).
        C_A: Equivalent hydraulic damping per leg [N s/m].
        K_sv: Spool constant, force per valve command [N/V].
        viscous_friction: Seal viscous friction [N s/m].
        coulomb_friction: Seal Coulomb friction amplitude [N].
        coulomb_velocity: Velocity scale of the smooth Coulomb term ``tanh(ld / v_s)`` [m/s].
        u_max: Valve command saturation [V].

    """

    M_A: np.ndarray | float = 5.0
    C_A: np.ndarray | float = 4000.0
    K_sv: np.ndarray | float = 2000.0
    viscous_friction: np.ndarray | float = 500.0
    coulomb_friction: np.ndarray | float = 200.0
    coulomb_velocity: float = 0.01
    u_max: float = 10.0

    def __post_init__(self) -> None:
        """Broadcast to six legs and validate (:class:`~stewart_pin.errors.ParameterError` naming the field)."""
        for name, minimum, strict in (
            ("M_A", 0.0, False),
            ("C_A", 0.0, False),
            ("K_sv", 0.0, True),
            ("viscous_friction", 0.0, False),
            ("coulomb_friction", 0.0, False),
        ):
            object.__setattr__(self, name, check_per_leg(self, name, getattr(self, name), minimum, strict=strict))
        check_number(self, "coulomb_velocity", self.coulomb_velocity, 0.0, 100.0, low_open=True, unit="m/s")
        check_number(self, "u_max", self.u_max, 0.0, 1e4, low_open=True, unit="V")
        # writable copies for the compiled friction (numba dispatches read-only arrays slowly)
        object.__setattr__(self, "_b", np.array(self.viscous_friction))
        object.__setattr__(self, "_fc", np.array(self.coulomb_friction))

    def with_errors(self, ksv_error: float = 0.0, friction_scale: float = 1.0) -> HydraulicActuator:
        """The true actuator when the machine differs from this nominal one (every other field kept).

        Args:
            ksv_error: ``K_sv`` becomes ``(1 + ksv_error) K_sv``.
            friction_scale: Factor on the viscous and Coulomb seal friction.
        """
        return replace(
            self,
            K_sv=np.asarray(self.K_sv) * (1.0 + ksv_error),
            viscous_friction=np.asarray(self.viscous_friction) * friction_scale,
            coulomb_friction=np.asarray(self.coulomb_friction) * friction_scale,
        )

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """Valve command after saturation at ``+-u_max`` [V], shape (6,)."""
        return np.minimum(np.maximum(np.asarray(u, dtype=float), -self.u_max), self.u_max)

    def friction(self, ld: np.ndarray) -> np.ndarray:
        """Seal friction force opposing the cylinder [N]: ``b ld + F_c tanh(ld / v_s)`` (:func:`seal_friction`), shape (6,)."""
        ld = np.ascontiguousarray(ld, dtype=float)
        out = np.empty(ld.shape)
        _friction_batch(ld.reshape(-1, 6), self._b, self._fc, self.coulomb_velocity, out.reshape(-1, 6))
        return out

    def force(self, u: np.ndarray) -> np.ndarray:
        """Hydraulic force ``K_sv sat(u)`` [N], shape (6,)."""
        return self.K_sv * self.saturate(u)  # type: ignore[operator]

    def total_dynamics(self, cyl: CylinderSpaceDynamics) -> TotalDynamics:
        """The total model of Eq. 21 from the rigid-body cylinder-space terms."""
        M_T = cyl.M + np.diag(self.M_A)  # type: ignore[arg-type]
        C_T = cyl.C + np.diag(self.C_A)  # type: ignore[arg-type]
        return TotalDynamics(M_T, C_T, cyl.G.copy(), cyl)


@dataclass(frozen=True, eq=False)
class TotalDynamics:
    """Eq. 21: ``M_T ldd + C_T ld + G_T + friction(ld) = K_sv sat(u) + J^-T w``.

    Attributes:
        M_T: ``M~ + M_A`` [kg], shape (6, 6).
        C_T: ``C~ + C_A`` [kg/s], shape (6, 6).
        G_T: ``G~`` [N], shape (6,).
        cylinder: The rigid-body terms it was built from.

    """

    M_T: np.ndarray
    C_T: np.ndarray
    G_T: np.ndarray
    cylinder: CylinderSpaceDynamics

    def leg_acceleration(
        self, actuator: HydraulicActuator, u: np.ndarray, ld: np.ndarray, disturbance: np.ndarray | None = None
    ) -> np.ndarray:
        """Solve Eq. 21 for ``ldd`` [m/s^2].

        Args:
            actuator: The actuator parameters.
            u: Valve command [V], shape (6,).
            ld: Leg velocities [m/s], shape (6,).
            disturbance: Leg-space disturbance force ``J^-T w`` [N], shape (6,), or ``None``.

        """
        u = as_finite_array(u, "u", (6,))
        ld = as_finite_array(ld, "ld", (6,))
        rhs = actuator.force(u) - self.C_T @ ld - self.G_T - actuator.friction(ld)
        if disturbance is not None:
            rhs = rhs + as_finite_array(disturbance, "disturbance", (6,))
        return np.linalg.solve(self.M_T, rhs)
