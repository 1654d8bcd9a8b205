"""Sliding state observers, discrete-time at the control period (forward Euler).

:class:`SlidingStateObserver` is Eq. 4 / Eq. 12 of the paper with the print's
errors corrected (``docs/physics.md``, "Controller equations as corrected"): per leg, with ``x~1 = x1^ - x1``,

.. math::
    \\dot{\\hat x}_1 = \\hat x_2 - k_1 \\mathrm{sat}(\\tilde x_1/\\varepsilon) - a_1 \\tilde x_1

    \\dot{\\hat x}_2 = f(\\hat x) + b u + \\hat\\Psi_a - k_2 \\mathrm{sat}(\\tilde x_1/\\varepsilon) - a_2 \\tilde x_1

(the print's ``sgn`` in the second line chatters at 10 ms; the same ``sat`` is
used). Inside the boundary layer the error dynamics are linear with
``L1 = k1/eps + a1`` and ``L2 = k2/eps + a2``.

:class:`SlidingPerturbationObserver` adds a third state that estimates the
perturbation directly (the sliding perturbation observer of Moura, Elmali and
Olgac, here in extended-state form with all three error poles at ``-lambda``).

Discretisation at the control period: the position line by forward Euler, the
velocity line exactly for its nominal pole with the rest held over the sample
(``x2+ = e^{-aT} x2 + (1 - e^{-aT})/a v2``, :func:`zoh_coefficients`). Plain Euler
would do for a slow nominal pole, but a valve-controlled cylinder identified as
``M s^2 + C s`` can have ``a = C/M`` of several hundred per second, where Euler at
10 ms is unstable (``a T > 2``). Integrating the position line exactly as well
was tried and rejected: it feeds the command into the position estimate within
the sample and, measured on the reference platform, makes the loop chatter when
the true spool gain is 20 % above the nominal one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .design import error_map, place_poles, poles_at_bandwidth
from .gains import ObserverGains, SPOGains
from .model import StateForm, sat
from .sampling import zoh_coefficients

__all__ = [
    "SlidingStateObserver",
    "SlidingPerturbationObserver",
    "observer_error_matrix",
    "discrete_error_matrix",
    "zoh_coefficients",
]


def observer_error_matrix(gains: ObserverGains, a: float = 0.0) -> np.ndarray:
    """Linearised estimation-error dynamics inside the boundary layer, ``d/dt [x~1, x~2] = A [x~1, x~2]``.

    With the nominal damping ``a = C_TL/M_TL`` the second row gains ``-a`` on ``x~2``.
    """
    return np.array([[-gains.L1, 1.0], [-gains.L2, -a]])


def discrete_error_matrix(gains: ObserverGains, a: float, dt: float) -> np.ndarray:
    """The sampled observer's error map inside the boundary layer: ``[x~1, x~2]+ = A_d [x~1, x~2]``.

    The discretisation of :meth:`SlidingStateObserver.advance_with` applied to the
    error with the perturbation known (``v1 = -L1 x~1``, ``v2 = -L2 x~1``):
    ``A_d = [[1 - T L1, T], [-p L2, e]]``.
    """
    return error_map("sso", (gains.L1, gains.L2), a, dt)


class SlidingStateObserver:
    """Eq. 4 / Eq. 12 for six legs.

    Args:
        gains: Observer gains.
        form: Nominal state-form coefficients.
        dt: Sample period [s].
    """

    def __init__(self, gains: ObserverGains, form: StateForm, dt: float) -> None:
        """Start at rest at zero length (call :meth:`reset`)."""
        self.gains, self.form, self.dt = gains, form, dt
        self.reset(np.zeros(6))
        self._k1, self._k2, self._a1, self._a2 = gains.k1, gains.k2, gains.a1, gains.a2
        self._inv_eps = 1.0 / gains.eps
        self._e, self._p, _, _ = zoh_coefficients(form.a, dt)

    def reset(self, lengths: np.ndarray) -> None:
        """Start at the measured lengths with zero velocity."""
        self.x1 = np.array(lengths, dtype=float)
        self.x2 = np.zeros(self.x1.shape)

    def innovation(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``x~1`` [m], ``sat(x~1/eps)`` and the observer's own ``x1^'`` [m/s] for measurement ``y``."""
        e = self.x1 - y
        s = sat(e * self._inv_eps)
        return e, s, self.x2 - self._k1 * s - self._a1 * e

    def position_rate(self, x1_err: np.ndarray) -> np.ndarray:
        """``x1^'`` [m/s], the observer's own derivative of the position estimate."""
        return self.x2 - self._k1 * sat(x1_err * self._inv_eps) - self._a1 * x1_err

    def advance_with(self, e: np.ndarray, s: np.ndarray, x1_rate: np.ndarray, u: np.ndarray, psi_a: np.ndarray) -> None:
        """One step from a precomputed :meth:`innovation` (the controllers' hot path).

        ``x1+ = x1 + T x1^'``; ``x2+ = e x2 + p v2`` with ``v2 = b u + Psi_a^ - k2 s - a2 x~1``
        held over the sample (see the module doc and :func:`zoh_coefficients`).
        """
        v2 = self.form.b * u + psi_a - self._k2 * s - self._a2 * e
        self.x1 = self.x1 + self.dt * x1_rate
        self.x2 = self._e * self.x2 + self._p * v2

    def advance(self, y: np.ndarray, u: np.ndarray, psi_a: np.ndarray) -> None:
        """One step under the applied command ``u`` [V] and the estimate ``Psi_a^`` [m/s^2]."""
        self.advance_with(*self.innovation(y), u, psi_a)


class SlidingPerturbationObserver:
    """Third-order sliding perturbation observer for six legs.

    .. math::
        \\dot{\\hat x}_1 = \\hat x_2 - k_1 s, \\quad
        \\dot{\\hat x}_2 = f(\\hat x) + b u + \\hat x_3 - k_2 s, \\quad
        \\dot{\\hat x}_3 = -k_3 s, \\qquad s = \\mathrm{sat}(\\tilde x_1/\\varepsilon)

    with ``k1/eps = 3 lambda``, ``k2/eps = 3 lambda^2``, ``k3/eps = lambda^3``:
    inside the boundary layer the error has the characteristic polynomial
    ``(s + lambda)^3`` (for ``f = 0``) and ``x3^ = Psi_a^``.
    """

    def __init__(self, gains: SPOGains, form: StateForm, dt: float) -> None:
        """Zero state (call :meth:`reset`)."""
        self.gains, self.form, self.dt = gains, form, dt
        self.reset(np.zeros(6))
        self._e, self._p, _, _ = zoh_coefficients(form.a, dt)
        lam = gains.lam
        if gains.sampled:
            z = poles_at_bandwidth("spo", lam, dt)
            per_leg = np.column_stack([place_poles("spo", float(a), dt, z) for a in form.a])
            self._L: tuple[Any, Any, Any] = (per_leg[0], per_leg[1], per_leg[2])
        else:
            self._L = (3 * lam, 3 * lam**2, lam**3)

    @property
    def L(self) -> tuple[Any, Any, Any]:
        """``(k1, k2, k3) / eps``: ``(3 lam, 3 lam^2, lam^3)``, or per-leg arrays (6,) placed on the sampled map."""
        return self._L

    def reset(self, lengths: np.ndarray) -> None:
        """Start at the measured lengths, at rest, with no perturbation estimate."""
        self.x1 = np.array(lengths, dtype=float)
        self.x2 = np.zeros(self.x1.shape)
        self.x3 = np.zeros(self.x1.shape)

    def position_rate(self, x1_err: np.ndarray) -> np.ndarray:
        """``x1^'`` [m/s]."""
        eps = self.gains.eps
        return self.x2 - self.L[0] * eps * sat(x1_err / eps)

    def advance(self, y: np.ndarray, u: np.ndarray) -> None:
        """One step under the applied command ``u`` [V], discretised as :class:`SlidingStateObserver`."""
        eps = self.gains.eps
        l1, l2, l3 = self.L
        s = eps * sat((self.x1 - y) / eps)
        v2 = self.form.b * u + self.x3 - l2 * s
        self.x1 = self.x1 + self.dt * (self.x2 - l1 * s)
        self.x2 = self._e * self.x2 + self._p * v2
        self.x3 = self.x3 - self.dt * l3 * s
