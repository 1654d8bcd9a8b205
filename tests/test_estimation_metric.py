"""The fair estimation target: the interval mean Psi_bar of Eq. 22, and the metrics built on it."""

from __future__ import annotations

import numpy as np
from stewart_pin.analysis.metrics import estimation_metrics

from stewart_pin.model.nominal import NominalModel, interval_mean_perturbation
from stewart_pin.simulation import simulate
from stewart_pin.simulation.plants import DecoupledLegPlant
from stewart_pin.simulation.trajectory import Sine, SumOfSines

M, C, K = 300.0, 2.0e4, 3.0e3  # a strongly damped leg, like the hydraulic plant's nominal
A0, F0 = 400.0, 1.3  # the known perturbation d(t) = 1500 + A0 sin(2 pi F0 t + leg phase) [N]


def _d(t: float) -> np.ndarray:
    return 1500.0 + A0 * np.sin(2 * np.pi * F0 * t + np.arange(6))


class PDWithConstantEstimate:
    """A PD law on the leg error that reports a constant estimate of d's mean, so the run has a psi_hat."""

    def __init__(self) -> None:
        self.prev = None

    def step(self, t, lengths, ref):  # noqa: ANN001, ANN201
        ld = np.zeros(6) if self.prev is None else (lengths - self.prev) / 0.01
        self.prev = lengths
        return 3000.0 * (ref.l - lengths) + 100.0 * (ref.ld - ld) + 0.5

    def report(self):  # noqa: ANN201
        return {"psi_hat": np.full(6, 1500.0)}


def _run(platform):
    plant = DecoupledLegPlant(platform, M, C, K, u_max=10.0, perturbation=lambda t, l, ld: _d(t))
    ref = SumOfSines(tuple(platform.home_pose), {"z": (Sine(0.01, 0.4),)}, 0.5)
    nominal = NominalModel(M, C, K, "given")
    return simulate(plant, PDWithConstantEstimate(), ref, 3.0, nominal=nominal, steps_per_sample=40), nominal


def test_psi_bar_from_records_is_the_exact_mean_of_psi_over_each_interval(platform):
    res, nominal = _run(platform)
    bar = interval_mean_perturbation(nominal, res.u_applied, res.l, res.ld, 0.01)
    # on this plant Psi = d(t) exactly, so the mean over [t_k, t_k+1] is an integral in closed form
    t0, t1 = res.t[:-1, None], res.t[1:, None]
    w = 2 * np.pi * F0
    phase = np.arange(6)
    exact = 1500.0 - A0 * (np.cos(w * t1 + phase) - np.cos(w * t0 + phase)) / (w * 0.01)
    # RK4 at 40 steps per sample: the recorded l, ld carry ~1e-11 m errors, divided by T and scaled by M
    np.testing.assert_allclose(bar, exact, rtol=0, atol=1e-5)
    # and it is not the raw sample: the sinusoid moves by up to A0 w T / 2 = 16 N within an interval
    assert np.abs(res.psi[:-1] - bar).max() > 5.0


def test_a_constant_estimate_scores_a_skill_of_about_one(platform):
    res, _ = _run(platform)
    m = estimation_metrics(res, 1.0)
    # the constant is d's mean, so its error is the sinusoid itself: skill = RMS(sin)/std(sin) = 1
    # up to the mean of the sinusoid over a window of 2.6 periods (a few per cent)
    assert 0.95 < m["psi_skill"] < 1.05
    rms_bar = np.sqrt(1500.0**2 + A0**2 / 2)
    assert abs(m["psi_nrmse"] - (A0 / np.sqrt(2)) / rms_bar) < 0.01
    assert m["psi_convergence_s"] is None or m["psi_convergence_s"] >= 0
