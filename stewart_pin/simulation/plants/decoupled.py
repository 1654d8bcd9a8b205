"""Six independent legs that obey the nominal model exactly: a known system to check control laws on."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...model.actuator import HydraulicActuator
from ...model.platform import StewartPlatform
from ...params import check_per_leg
from .base import Plant

__all__ = ["DecoupledLegPlant"]


class DecoupledLegPlant(Plant):
    """Six independent legs that obey the nominal model exactly: ``M ldd + C ld = K_sv sat(u) - d``.

    Not a Stewart platform: the known linear system for checking identification
    and control laws against (Eq. 22 with ``Psi = d``, a constant or
    time-varying force per leg). The pose is recovered by forward kinematics
    for the records only.

    Args:
        platform: Supplies the kinematics (stroke, forward kinematics).
        M: Leg masses [kg], (6,) or scalar.
        C: Leg damping [N s/m].
        K_sv: Spool constants [N/V].
        u_max: Command saturation [V] (default: the actuator's, :class:`~stewart_pin.model.actuator.HydraulicActuator`).
        perturbation: ``d(t, l, ld)`` [N] (shape (6,)), or ``None``.
    """

    name = "decoupled-legs"
    description = "six independent legs that obey the nominal model exactly (a known linear system)"
    n_states = 12
    rk4_steps_per_sample = 4

    def __init__(
        self,
        platform: StewartPlatform,
        M: float | np.ndarray,
        C: float | np.ndarray,
        K_sv: float | np.ndarray,
        u_max: float = HydraulicActuator.u_max,
        perturbation: Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None = None,
    ) -> None:
        """Store the parameters (broadcast to six legs)."""
        self.platform = platform
        self.M = check_per_leg(self, "M", M, 0.0, strict=True, unit="kg")
        self.C = check_per_leg(self, "C", C, 0.0, strict=False, unit="N s/m")
        self.K_sv = check_per_leg(self, "K_sv", K_sv, 0.0, strict=True, unit="N/V")
        self.u_max = float(u_max)
        self.perturbation = perturbation
        self._q_guess: np.ndarray | None = None

    def initial_state(self, q0: np.ndarray) -> np.ndarray:
        """Rest at the leg lengths of pose ``q0``."""
        return np.concatenate([self.platform.leg_lengths(np.asarray(q0, dtype=float)), np.zeros(6)])

    def applied_command(self, u: np.ndarray) -> np.ndarray:
        """``u`` clipped at ``+-u_max``."""
        return np.clip(u, -self.u_max, self.u_max)

    def hold(self, u: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
        """The valve force ``K_sv sat(u)`` [N] of a held command, shape (6,)."""
        return self.K_sv * self.applied_command(u)

    def _ldd(self, t: float, x: np.ndarray, valve_force: np.ndarray) -> np.ndarray:
        lengths, ld = x[:6], x[6:]
        d = 0.0 if self.perturbation is None else self.perturbation(t, lengths, ld)
        return (valve_force - self.C * ld - d) / self.M

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``[ld, ldd]`` under the command ``u`` [V]."""
        return self.held_derivative(t, x, self.hold(u))

    def held_derivative(self, t: float, x: np.ndarray, held: np.ndarray) -> np.ndarray:
        """``[ld, ldd]`` under the valve force ``held = hold(u)``."""
        return np.concatenate([x[6:], self._ldd(t, x, held)])

    def leg_motion(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``l, ld, ldd``."""
        return x[:6].copy(), x[6:].copy(), self._ldd(t, x, self.hold(u))

    def legs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state itself."""
        return x[:6].copy(), x[6:].copy()

    def pose(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pose by forward kinematics (warm-started), and ``J^-1 ld``."""
        q = self.platform.forward_kinematics(x[:6], self._q_guess)
        self._q_guess = q
        return q, np.linalg.solve(self.platform.leg_jacobian(q), x[6:])
