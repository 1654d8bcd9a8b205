"""Identification of the nominal model (Eq. 22) by the modified signal compression method.

A time-stretched pulse (TSP; Aoshima 1981, optimised form of Suzuki et al. 1995)

.. math::
    H(k) = \\exp(j 4 \\pi m k^2 / N^2), \\quad 0 \\le k \\le N/2, \\qquad H(N-k) = \\overline{H(k)}

has a flat magnitude spectrum and a quadratic phase: in time it is a sweep
``m`` samples long. Applied periodically to a leg, the steady-state response
``y`` compressed by the inverse filter ``conj(H)`` (circular convolution by FFT)
is the leg's impulse response. The cylinder integrates, so the pulse is added to
the command of a low-gain position loop; the frequency response from the
total command ``u`` to the leg length ``l`` is the ratio of the compressed
responses, and the second-order model ``K_sv / (M s^2 + C s)`` is fitted to it
over the band the controller uses, by linear least squares on ``K_sv / G``:

.. math::
    K_{sv} / G(j\\omega) = -M \\omega^2 + j C \\omega

``K_sv`` is taken as known (the valve's rating): only ``M/K_sv`` and ``C/K_sv``
are identifiable from command to motion. A held-out multisine validates the fit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError, SimulationError
from ..lazy import lazy_module
from ..model.actuator import HydraulicActuator
from ..model.nominal import NominalModel
from .plants import Plant
from .simulator import simulate
from .trajectory import LegReference

optimize = lazy_module("scipy.optimize")  # imported at its first use: an identification's fit (stewart_pin.lazy)

__all__ = ["tsp", "compress", "multisine", "IdentificationResult", "identify_nominal"]


def tsp(N: int, m: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One period of an optimised time-stretched pulse.

    Args:
        N: Period [samples], a power of two >= 64.
        m: Stretch [samples] (default ``N // 4``), ``0 < m < N / 2``.

    Returns:
        The signal (shape (N,), peak 1) and its spectrum ``H`` scaled the same way (shape (N,)).
    """
    if N < 64 or N & (N - 1):
        raise InputError("N", f"must be a power of two >= 64, got {N}")
    m = N // 4 if m is None else int(m)
    if not 0 < m < N // 2:
        raise InputError("m", f"must lie in (0, N/2), got {m}")
    k = np.arange(N // 2 + 1)
    half = np.exp(1j * 4 * np.pi * m * k**2 / N**2)
    H = np.concatenate([half, np.conj(half[-2:0:-1])])
    # circular shift by N/2 - m centres the sweep in the period
    shift = N // 2 - m
    H = H * np.exp(-2j * np.pi * np.arange(N) * shift / N)
    v = np.real(np.fft.ifft(H))
    scale = 1.0 / np.max(np.abs(v))
    return v * scale, H * scale


def compress(y: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Compress one steady-state period of a TSP response into the impulse response.

    Circular convolution with the inverse filter ``1/H = conj(H)/|H|^2`` by FFT.
    """
    return np.real(np.fft.ifft(np.fft.fft(y) / H))


def multisine(N: int, band: np.ndarray, seed: int) -> np.ndarray:
    """One period of the held-out validation signal: unit cosines at the band's FFT bins, seeded phases, peak 1.

    Args:
        N: Period [samples].
        band: Which of the ``N`` FFT bins (``numpy.fft.fftfreq`` order) are in the fit band, shape (N,) of bool;
            the bins above ``N / 2`` (the negative frequencies) are ignored.
        seed: Seed of the phases (uniform in ``[0, 2 pi)``).

    Returns:
        The signal, shape (N,).
    """
    bins = np.arange(1, N // 2)[np.asarray(band, dtype=bool)[1 : N // 2]]
    phases = np.random.default_rng(seed).uniform(0, 2 * np.pi, len(bins))
    v = np.sum(np.cos(2 * np.pi * np.outer(bins, np.arange(N)) / N + phases[:, None]), axis=0)
    return v / np.max(np.abs(v))


def zoh_model(M: float, C: float, K: float, w: np.ndarray, dt: float) -> np.ndarray:
    """Frequency response of the ZOH equivalent of ``K / (s (M s + C))`` at ``w`` [rad/s]."""
    a = C / M
    z = np.exp(1j * w * dt)
    return K / (M * a) * (dt / (z - 1) - 1 / a + (z - 1) / (a * (z - np.exp(-a * dt))))


#: Smallest starting guess of ``M`` [kg] and ``C`` [N s/m] of the fit: a response whose linear
#: estimate is not positive (a leg pushed the wrong way by its own command) starts from it.
START_FLOOR = 1e-3


def starting_guess(G: np.ndarray, w: np.ndarray, K: float, dt: float) -> tuple[float, float]:
    """``M, C`` from a response by linear least squares on ``K / G ~ -M w^2 + j C w`` (the fit's start).

    The ZOH's half-sample delay is taken out of ``G`` first; well below the Nyquist frequency the
    estimate is then that of the continuous leg. Each is at least :data:`START_FLOOR`, so the fit
    in logarithms always has a start.

    Args:
        G: Measured response from command to leg length [m/V] at ``w``.
        w: Frequencies [rad/s].
        K: The valve gain ``K_sv`` [N/V].
        dt: Sample period [s].
    """
    Z = K / (G * np.exp(1j * w * dt / 2))  # half-sample delay compensated: ~ -M w^2 + j C w
    M0 = max(-np.sum(Z.real * w**2) / np.sum(w**4), START_FLOOR)
    C0 = max(np.sum(Z.imag * w) / np.sum(w**2), START_FLOOR)
    return float(M0), float(C0)


def _fit_second_order(G: np.ndarray, w: np.ndarray, K: float, dt: float) -> tuple[float, float]:
    """Fit ``M, C`` of the ZOH model to a measured response (relative least squares)."""
    M0, C0 = starting_guess(G, w, K, dt)

    def resid(p: np.ndarray) -> np.ndarray:
        r = (G - zoh_model(np.exp(p[0]), np.exp(p[1]), K, w, dt)) / np.abs(G)
        return np.concatenate([r.real, r.imag])

    sol = optimize.least_squares(resid, np.log([M0, C0]), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    return float(np.exp(sol.x[0])), float(np.exp(sol.x[1]))


class _ExcitationLoop:
    """Low-gain position loop about fixed lengths, with a periodic signal on one leg."""

    def __init__(self, hold: np.ndarray, gain: float, leg: int, signal: np.ndarray, amplitude: float) -> None:
        self.hold, self.gain, self.leg = hold, gain, leg
        self.signal, self.amplitude = signal, amplitude
        self.k = 0

    def step(self, t: float, lengths: np.ndarray, reference: LegReference) -> np.ndarray:
        u = self.gain * (self.hold - lengths)
        u[self.leg] += self.amplitude * self.signal[self.k % len(self.signal)]
        self.k += 1
        return u


class _Hold:
    def __init__(self, q: np.ndarray) -> None:
        self.q = q

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.q, np.zeros(6), np.zeros(6)


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """What the identification found, per leg.

    Attributes:
        nominal: The fitted :class:`NominalModel` (``source = "identified"``).
        frequencies: FFT bin frequencies in the fit band [Hz], shape (nf,).
        frf: Measured frequency response ``l/u`` in the band [m/V], shape (6, nf).
        impulse: Compressed impulse responses of ``l`` [m], shape (6, N).
        fit_error: Relative RMS error of the fitted model over the band, shape (6,).
        validation_nrmse: Held-out multisine: RMS(predicted - measured) / RMS(measured), shape (6,).
        meta: Settings (N, dt, gain, amplitude, band, legs, the multisine's seed).
    """

    nominal: NominalModel
    frequencies: np.ndarray
    frf: np.ndarray
    impulse: np.ndarray
    fit_error: np.ndarray
    validation_nrmse: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)


def _response(
    plant: Plant, q0: np.ndarray, leg: int, signal: np.ndarray, amplitude: float, gain: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Two periods of the loop; returns the second period of ``u[leg]`` and ``l[leg]``."""
    N = len(signal)
    hold = plant.platform.leg_lengths(q0)
    ctrl = _ExcitationLoop(hold, gain, leg, signal, amplitude)
    try:
        res = simulate(plant, ctrl, _Hold(q0), 2 * N * dt, dt=dt)
    except SimulationError as exc:
        raise SimulationError(
            f"while identifying the nominal model (leg {leg + 1}, excitation {amplitude:.3g} V, position loop "
            f"{gain:.3g} V/m): {exc.message}",
            exc.time,
            exc.state,
            exc.partial,
        ) from exc
    return res.u_applied[N:, leg], res.l[N:, leg]


def identify_nominal(
    plant: Plant,
    K_sv: np.ndarray | float,
    *,
    N: int = 1024,
    dt: float = 0.01,
    gain: float | None = None,
    amplitude: float | None = None,
    u_max: float = HydraulicActuator.u_max,
    band: tuple[float, float] = (1.0, 10.0),
    q0: np.ndarray | None = None,
    legs: tuple[int, ...] = (0, 1, 2, 3, 4, 5),
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> IdentificationResult:
    """Identify ``M_TL``, ``C_TL`` per leg from simulated input/output data.

    Args:
        plant: Any :class:`~stewart_pin.simulation.plants.Plant`.
        K_sv: Known spool constants [N/V] (scalar or (6,)).
        N: TSP period [samples] (``N dt`` seconds, twice: one period to settle).
        dt: Sample period [s].
        gain: Position-loop gain [V/m] (low: it only keeps the leg in its stroke; default
            ``20 V/m`` scaled by ``u_max / 10 V`` and by the reference's 0.5 m over the rig's stroke).
        amplitude: Peak of the pulse [V] (default 30 % of ``u_max``, times the rig's stroke over
            the reference's 0.5 m where it is smaller: the leg then moves by the same fraction of
            its stroke on any rig).
        u_max: The valve's command limit [V] (the rig's; default the actuator's).
        band: Fit band [Hz].
        q0: Pose to hold (default: the platform's home pose).
        legs: Legs to excite (0-based); the others keep the first excited leg's values.
        seed: Seed of the validation multisine's phases.
        progress: ``progress(k, n)`` after each of the ``n = 2 len(legs)`` experiments.

    Returns:
        The :class:`IdentificationResult`.
    """
    K = np.broadcast_to(np.asarray(K_sv, dtype=float), (6,)).copy()
    q0 = plant.platform.home_pose if q0 is None else np.asarray(q0, dtype=float)
    stroke = plant.platform.stroke_limits
    size = float(np.mean(stroke[:, 1] - stroke[:, 0]) / 0.5)  # the rig's stroke relative to the reference's
    amplitude = 0.3 * u_max * min(1.0, size) if amplitude is None else float(amplitude)
    gain = 20.0 * (u_max / 10.0) / size if gain is None else float(gain)
    signal, H = tsp(N)
    freqs = np.fft.fftfreq(N, dt)
    sel = (freqs >= band[0]) & (freqs <= band[1])
    w = 2 * np.pi * freqs[sel]
    validation = multisine(N, sel, seed)
    M = np.zeros(6)
    C = np.zeros(6)
    frf = np.zeros((6, int(sel.sum())), dtype=complex)
    impulse = np.zeros((6, N))
    fit_err = np.full(6, np.nan)
    val = np.full(6, np.nan)
    for i in legs:
        u, y = _response(plant, q0, i, signal, amplitude, gain, dt)
        hy, hu = compress(y, H), compress(u, H)
        impulse[i] = hy
        G = np.fft.fft(hy)[sel] / np.fft.fft(hu)[sel]
        frf[i] = G
        M[i], C[i] = _fit_second_order(G, w, K[i], dt)
        Gfit = zoh_model(M[i], C[i], K[i], w, dt)
        fit_err[i] = float(np.sqrt(np.mean(np.abs(G - Gfit) ** 2) / np.mean(np.abs(G) ** 2)))
        # held-out multisine: predict l from the measured u through the fitted model
        u2, y2 = _response(plant, q0, i, validation, amplitude, gain, dt)
        U2, Y2 = np.fft.fft(u2), np.fft.fft(y2)
        Yp = np.zeros(N, dtype=complex)
        Yp[sel] = Gfit * U2[sel]
        neg = np.roll(sel[::-1], 1)  # bin N - k mirrors bin k of the band (real signals)
        Yp[neg] = np.conj(Yp[sel][::-1])
        Ym = np.zeros(N, dtype=complex)
        Ym[sel], Ym[neg] = Y2[sel], Y2[neg]
        yp, ym = np.real(np.fft.ifft(Yp)), np.real(np.fft.ifft(Ym))
        val[i] = float(np.sqrt(np.mean((yp - ym) ** 2) / np.mean(ym**2)))
        if progress is not None:
            progress(2 * (legs.index(i) + 1), 2 * len(legs))
    first = legs[0]
    for i in range(6):
        if i not in legs:
            M[i], C[i], fit_err[i], val[i] = M[first], C[first], fit_err[first], val[first]
    if not (np.all(M > 0) and np.all(C > 0)):
        raise InputError("plant", f"identification gave non-positive parameters M = {M}, C = {C}; widen the band")
    meta = {
        "N": N,
        "dt": dt,
        "gain": gain,
        "amplitude": amplitude,
        "band_hz": list(band),
        "legs": list(legs),
        "seed": seed,
    }
    return IdentificationResult(NominalModel.identified(M, C, K), freqs[sel], frf, impulse, fit_err, val, meta)
