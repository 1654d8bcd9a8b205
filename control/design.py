"""Observer gains placed on the sampled error dynamics of the real nominal leg model.

Each observer of this package, run at the control period ``T`` on the nominal
leg ``xdd = -a xd + b u + Psi_a`` (``a = C_TL / M_TL``), has a linear error map
inside its boundary layer, ``x~_{k+1} = A_d(L) x~_k``, whose entries include the
ZOH-exact velocity pole ``e = exp(-a T)`` and ``p = (1 - e) / a``
(:func:`~stewart_pin.control.observer.zoh_coefficients`). The gains enter only the
first column of ``A_d``, so the coefficients of its characteristic polynomial are
affine in the gains, and placing the eigenvalues is a linear solve: exact for
any ``a T`` (the continuous formulas, such as the SPO's ``(s + lambda)^3``, ignore
``a`` and leave a slow root near ``l3 / (l2 + a l1)`` when ``a`` is large).

The maps, with the perturbation held constant over a sample:

- ``"sso"`` (sliding state observer, Eq. 4/12): ``[[1 - T L1, T], [-p L2, e]]``;
- ``"spo"`` (sliding perturbation observer, third state ``x3 = Psi_a``, Euler position line):
  ``[[1 - T l1, T, 0], [-p l2, e, p], [-T l3, 0, 1]]``;
- ``"eso"`` (discrete extended-state observer on the ZOH-exact model, predictor form):
  ``[[1 - l1, p, g12], [-l2, e, p], [-l3, 0, 1]]`` with ``g12 = (T - p) / a``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import GainError
from .sampling import zoh_coefficients

__all__ = [
    "KINDS",
    "error_map",
    "place_poles",
    "spectral_radius",
    "poles_at_bandwidth",
    "characteristic_polynomial",
    "fan_learning_rate",
]

#: Observer kinds and the number of their error states.
KINDS = {"sso": 2, "spo": 3, "eso": 3}


def _coefficients(a: float, dt: float) -> tuple[float, float, float]:
    e, p, _, g12 = (float(np.asarray(c).ravel()[0]) for c in zoh_coefficients(np.array([a]), dt))
    return e, p, g12


def error_map(kind: str, gains: tuple[float, ...] | np.ndarray, a: float, dt: float) -> np.ndarray:
    """The sampled estimation-error map ``A_d`` of observer ``kind`` with gains ``(L1, L2[, L3])``.

    Args:
        kind: ``"sso"``, ``"spo"`` or ``"eso"`` (see the module doc).
        gains: One gain per error state.
        a: Nominal ``C_TL / M_TL`` of the leg [1/s], >= 0.
        dt: Sample period ``T`` [s].

    """
    if kind not in KINDS:
        raise GainError("observer kind", kind, f"one of {sorted(KINDS)}")
    g = [float(x) for x in np.asarray(gains, dtype=float).ravel()]
    if len(g) != KINDS[kind]:
        raise GainError(f"{kind} gains", gains, f"{KINDS[kind]} numbers")
    e, p, g12 = _coefficients(a, dt)
    if kind == "sso":
        return np.array([[1.0 - dt * g[0], dt], [-p * g[1], e]])
    if kind == "spo":
        return np.array([[1.0 - dt * g[0], dt, 0.0], [-p * g[1], e, p], [-dt * g[2], 0.0, 1.0]])
    return np.array([[1.0 - g[0], p, g12], [-g[1], e, p], [-g[2], 0.0, 1.0]])


def characteristic_polynomial(A: np.ndarray) -> np.ndarray:
    """Coefficients ``[1, c1, ..., cn]`` of ``det(z I - A)`` by the Faddeev-LeVerrier recursion.

    From traces of matrix products, not from eigenvalues (``np.poly`` of a matrix
    goes through its eigenvalues and inherits their round-off).
    """
    n = A.shape[0]
    c = [1.0]
    Mk = np.zeros_like(A, dtype=float)
    for k in range(1, n + 1):
        Mk = A @ Mk + c[-1] * np.eye(n)
        c.append(-np.trace(A @ Mk) / k)
    return np.array(c)


def spectral_radius(A: np.ndarray) -> float:
    """Largest eigenvalue magnitude of ``A`` (below 1: the sampled error contracts)."""
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def place_poles(kind: str, a: float, dt: float, poles: tuple[complex, ...] | np.ndarray) -> np.ndarray:
    """Gains that give the sampled error map of ``kind`` exactly the eigenvalues ``poles``.

    Args:
        kind: ``"sso"``, ``"spo"`` or ``"eso"``.
        a: Nominal ``C_TL / M_TL`` of the leg [1/s].
        dt: Sample period [s].
        poles: Desired discrete eigenvalues (``z``-plane), one per error state, in
            conjugate pairs where complex, each inside the unit circle.

    Returns:
        The gains ``(L1, L2[, L3])`` as an array.

    Raises:
        GainError: Wrong number of poles, a pole on or outside the unit circle, or a
            placement that the structure cannot reach (singular system).

    """
    n = KINDS.get(kind)
    if n is None:
        raise GainError("observer kind", kind, f"one of {sorted(KINDS)}")
    z = np.asarray(poles, dtype=complex).ravel()
    if z.size != n:
        raise GainError(f"{kind} poles", poles, f"{n} discrete poles")
    if np.any(np.abs(z) >= 1.0):
        raise GainError(f"{kind} poles", poles, "inside the unit circle (|z| < 1)")
    want = np.real_if_close(np.poly(z), tol=1e6)
    if np.iscomplexobj(want):
        raise GainError(f"{kind} poles", poles, "real or in complex-conjugate pairs")
    # the characteristic polynomial is affine in the gains: c(L) = c0 + G L
    c0 = characteristic_polynomial(error_map(kind, np.zeros(n), a, dt))
    G = np.column_stack([characteristic_polynomial(error_map(kind, np.eye(n)[i], a, dt)) - c0 for i in range(n)])
    try:
        gains = np.linalg.solve(G[1:], (want - c0)[1:])
    except np.linalg.LinAlgError as exc:
        raise GainError(f"{kind} poles", poles, "reachable by this observer's gains (singular placement)") from exc
    # checked on the characteristic polynomial, which repeated poles leave well conditioned
    # (their computed eigenvalues scatter by the cube root of round-off, about 1e-5)
    got = characteristic_polynomial(error_map(kind, gains, a, dt))
    if not np.allclose(got, want, rtol=0, atol=1e-9 * max(1.0, float(np.abs(want).max()))):
        raise GainError(f"{kind} poles", poles, f"placeable (the characteristic polynomial came out {got})")
    return gains


def poles_at_bandwidth(kind: str, bandwidth: float, dt: float) -> np.ndarray:
    """All error poles at ``z = exp(-bandwidth T)``: the sampled image of ``(s + bandwidth)^n``.

    Args:
        kind: Observer kind (sets how many poles).
        bandwidth: Continuous-time pole magnitude [rad/s], > 0 and with ``bandwidth T < 30``.
        dt: Sample period [s].

    """
    if not (math.isfinite(bandwidth) and bandwidth > 0 and bandwidth * dt < 30):
        raise GainError("observer bandwidth", bandwidth, "a finite number > 0 [rad/s] with bandwidth * T < 30")
    return np.full(KINDS[kind], math.exp(-bandwidth * dt))


def fan_learning_rate(
    a: np.ndarray, L1: float, L2: float, w1: float, w2: float, phi_sq: np.ndarray, adaptation_time: float
) -> np.ndarray:
    """Each leg's FAN learning rate ``gamma`` for a given adaptation time constant (Eq. 11 on the real nominal leg).

    Inside the observer's boundary layer, with the observer errors quasi-static
    (``x~1 = Psi_a~ / (L2 + a L1)``, ``x~2 = L1 x~1`` in the measurable form), the
    adaptive law ``theta' = -gamma (w1 x~1 + w2 x~2) phibar`` moves the estimate
    ``theta . phibar`` as a first-order lag with time constant
    ``tau = (L2 + a L1) / (gamma (w1 + w2 L1) |phibar|^2)``; this solves it for ``gamma``.
    The nominal damping ``a`` makes the paper's fixed ``gamma`` about twenty times slower
    on a valve-controlled leg than on the linear plant.

    Args:
        a: ``C_TL / M_TL`` per leg [1/s].
        L1: The observer's linear gain ``k1/eps + a1`` [1/s].
        L2: ``k2/eps + a2`` [1/s^2].
        w1: Weight of the position error [1/m].
        w2: Weight of the velocity error [s/m].
        phi_sq: ``|phibar|^2`` per leg at the operating point (the centre of the input square).
        adaptation_time: The time constant wanted [s].

    Returns:
        ``gamma`` per leg.
    """
    a = np.asarray(a, dtype=float)
    if not (math.isfinite(adaptation_time) and adaptation_time > 0):
        raise GainError("adaptation_time", adaptation_time, "a finite number > 0 [s]")
    return (L2 + a * L1) / (adaptation_time * (w1 + w2 * L1) * np.asarray(phi_sq, dtype=float))
