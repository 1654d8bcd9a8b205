"""The nominal leg sampled exactly at the control period: the zero-order-hold coefficients.

Every sampled observer and every design of one (:mod:`.design`) discretises the nominal
leg ``x1' = x2``, ``x2' = -a x2 + b u`` the same way, through :func:`zoh_coefficients`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["zoh_coefficients"]


def zoh_coefficients(a: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact one-step coefficients of ``x1' = x2 + v1``, ``x2' = -a x2 + v2`` with ``v`` held.

    Returns ``(e, p, dt, g12)`` (arrays like ``a``) such that::

        x1+ = x1 + p x2 + dt v1 + g12 v2
        x2+ = e x2 + p v2,        e = exp(-a dt),  p = (1 - e) / a,  g12 = (dt - p) / a

    (``p -> dt`` and ``g12 -> dt^2 / 2`` as ``a -> 0``).
    """
    a = np.asarray(a, dtype=float)
    x = a * dt
    small = np.abs(x) < 1e-6
    safe = np.where(small, 1.0, a)
    p = np.where(small, dt * (1 - x / 2), -np.expm1(-x) / safe)
    g12 = np.where(small, dt * dt * (0.5 - x / 6), (dt - p) / safe)
    e = np.exp(-x)
    return e, p, np.full_like(a, dt), g12
