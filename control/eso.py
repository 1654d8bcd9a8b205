"""Discrete extended-state observer (ESO) on the ZOH-exact nominal leg model.

Per leg, with the perturbation ``Psi_a`` as a third state held constant over a
sample, the nominal leg sampled exactly at the control period ``T`` is

.. math::
    x_{k+1} = A x_k + B u_k, \\quad
    A = \\begin{bmatrix} 1 & p & g_{12} \\\\ 0 & e & p \\\\ 0 & 0 & 1 \\end{bmatrix}, \\quad
    B = b \\begin{bmatrix} g_{12} \\\\ p \\\\ 0 \\end{bmatrix}

with ``e = exp(-a T)``, ``p = (1 - e)/a``, ``g12 = (T - p)/a``
(:func:`~stewart_pin.control.observer.zoh_coefficients`). The observer, in
predictor form, is ``x^_{k+1} = A x^_k + B u_k + L (y_k - x^1_k)``; its error map
``A - L C`` has the eigenvalues the gains were placed for
(:func:`~stewart_pin.control.design.place_poles`, kind ``"eso"``). The design
uses the real nominal model, damping included, where the continuous formulas
would leave a slow root for a valve-controlled leg (``a T`` of several units).
This estimator is beyond the paper.
"""

from __future__ import annotations

import math

import numpy as np

from .design import place_poles, poles_at_bandwidth
from .gains import ESOGains
from .model import StateForm
from .sampling import zoh_coefficients

__all__ = ["ExtendedStateObserver", "error_poles"]


def error_poles(gains: ESOGains, a: float, dt: float) -> np.ndarray:
    """The three discrete error poles for a leg with nominal ``a`` [1/s] sampled at ``dt`` [s].

    Two at ``exp(-bandwidth T)``; the third (the perturbation state's) at
    ``perturbation_bandwidth``, or by default at half the bandwidth on a lightly damped
    leg (``a T < 1``) and at the bandwidth otherwise (:class:`ESOGains`).
    """
    z = poles_at_bandwidth("eso", gains.bandwidth, dt)
    third = gains.perturbation_bandwidth
    if third is None:
        third = gains.bandwidth / 2 if a * dt < 1.0 else gains.bandwidth
    z[2] = poles_at_bandwidth("eso", third, dt)[2]
    return z


class ExtendedStateObserver:
    """Six legs' discrete ESO; ``x3`` estimates ``Psi_a`` [m/s^2].

    Args:
        gains: Bandwidth and estimate filter.
        form: Nominal state-form coefficients (per leg ``a``, ``b``).
        dt: Sample period [s].

    Attributes:
        L: Gains ``(l1, l2, l3)`` per leg, shape (3, 6).
    """

    def __init__(self, gains: ESOGains, form: StateForm, dt: float) -> None:
        """Place the gains for each leg's own nominal model."""
        self.gains, self.form, self.dt = gains, form, dt
        self.L = np.column_stack([place_poles("eso", float(a), dt, error_poles(gains, float(a), dt)) for a in form.a])
        self._e, self._p, _, self._g12 = zoh_coefficients(form.a, dt)
        self._alpha = 1.0 - math.exp(-2 * math.pi * gains.filter_hz * dt) if gains.filter_hz > 0 else 1.0
        self.reset(np.zeros(6))

    def reset(self, lengths: np.ndarray) -> None:
        """Start at the measured lengths, at rest, with no perturbation estimate."""
        self.x1 = np.array(lengths, dtype=float)
        self.x2 = np.zeros(self.x1.shape)
        self.x3 = np.zeros(self.x1.shape)
        self.psi_a = np.zeros(self.x1.shape)  # the (filtered) estimate the control law uses

    def advance(self, y: np.ndarray, u: np.ndarray, known: np.ndarray | float = 0.0) -> np.ndarray:
        """One step with the measurement ``y`` [m] at ``t_k`` and the command ``u`` [V] held over the sample.

        Args:
            y: Measured leg lengths [m].
            u: Applied command [V].
            known: A part of the perturbation known from elsewhere, held over the sample
                [m/s^2] (the stacked network's output); ``x3`` then estimates the rest.

        Returns:
            The innovation ``y - x1^`` [m] at ``t_k``.
        """
        nu = y - self.x1
        drive = self.form.b * u + self.x3 + known
        l1, l2, l3 = self.L
        x1 = self.x1 + self._p * self.x2 + self._g12 * drive + l1 * nu
        x2 = self._e * self.x2 + self._p * drive + l2 * nu
        self.x3 = self.x3 + l3 * nu
        self.x1, self.x2 = x1, x2
        self.psi_a = self.psi_a + self._alpha * (self.x3 - self.psi_a)
        return nu
