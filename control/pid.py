"""A PID per leg, scaled by the nominal model: the practitioner's baseline (``pid``).

.. math:: u = \\frac{1}{b}\\left(k_p e + k_i \\int e\\,dt + k_d \\dot e_f\\right) + \\frac{a}{b}\\dot x_{d}

with ``e = l_d - l``, ``e_f`` the derivative through a first-order filter, the
integral frozen while the valve saturates (anti-windup), and the gains placed
from a closed-loop bandwidth ``omega`` on the nominal double integrator:
``k_p = 3 omega^2``, ``k_d = 3 omega``, ``k_i = omega^3`` (a triple pole at ``-omega``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .batching import Batchable
from .errors import GainError
from .gains import check_dt
from .model import LegLimits, LegReferenceLike, NominalLegModel, check_positive, clip, state_form
from .synthesis import designed

__all__ = ["PIDGains", "LegPID"]


@dataclass(frozen=True)
class PIDGains:
    """PID tuning.

    Attributes:
        omega: Closed-loop bandwidth [rad/s] (triple pole); ``omega * dt`` well below 1.
        derivative_filter: Time constant of the derivative filter [s].
    """

    omega: float = 12.0
    derivative_filter: float = 0.02

    def __post_init__(self) -> None:
        """Both finite and > 0."""
        check_positive(self, "omega", "derivative_filter")


class LegPID(Batchable):
    """PID with feed-forward of the reference velocity and acceleration.

    Args:
        nominal: Nominal model (scales the gains to volts).
        dt: Control period [s].
        gains: PID tuning (default: the triple pole designed for the rig and period, :mod:`~stewart_pin.control.synthesis`).
        limits: The rig's limits (the valve command limit ``u_max`` [V]).
    """

    def __repr__(self) -> str:
        """One line: period and tuning."""
        g = self.gains
        return f"LegPID(T = {self.dt:g} s, omega = {g.omega:.4g} rad/s, derivative filter {g.derivative_filter:.4g} s)"

    def __init__(
        self, nominal: NominalLegModel, dt: float = 0.01, gains: PIDGains | None = None, *, limits: LegLimits
    ) -> None:
        """Validate."""
        self.form = state_form(nominal)
        self.dt = check_dt(dt)
        if not isinstance(limits, LegLimits):
            raise GainError("LegPID.limits", limits, "the rig's LegLimits(u_max, stroke_centre, stroke_half)")
        self.gains = gains if gains is not None else PIDGains(omega=designed("pid", self.dt, limits)["omega"])
        self.limits = limits
        self.u_max = limits.u_max
        self._prev: np.ndarray | None = None
        self.reset(0.0, np.zeros(6))

    def reset(self, t: float, lengths: np.ndarray) -> None:
        """Zero the integral and the derivative filter."""
        self._integral = np.zeros(np.shape(lengths))
        self._prev = None
        self._ed = np.zeros(np.shape(lengths))

    def step(self, t: float, lengths: np.ndarray, reference: LegReferenceLike) -> np.ndarray:
        """Six valve commands [V]."""
        y = self._vector(lengths, "lengths")
        l_d = self._vector(reference.l, "reference.l")
        ld_d = self._vector(reference.ld, "reference.ld")
        ldd_d = self._vector(reference.ldd, "reference.ldd")
        w, tf, dt = self.gains.omega, self.gains.derivative_filter, self.dt
        e = l_d - y
        if self._prev is not None:
            raw = (e - self._prev) / dt
            alpha = dt / (tf + dt)
            self._ed = self._ed + alpha * (raw - self._ed)
        self._prev = e
        v = 3 * w * w * e + w**3 * self._integral + 3 * w * self._ed + ldd_d + self.form.a * ld_d
        u = v / self.form.b
        sat_u = clip(u, -self.u_max, self.u_max)
        self._integral = self._integral + np.where(sat_u == u, e * dt, 0.0)
        self._check(t, y, (l_d, ld_d, ldd_d), u=sat_u)
        return sat_u
