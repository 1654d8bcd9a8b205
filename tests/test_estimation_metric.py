"""The fair estimation target: the interval mean Psi_bar of Eq. 22, and the metrics built on it."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from stewart_pin.analysis.metrics import estimation_metrics, metrics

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


class OneLegDriven:
    """Drives leg 1 only; the other five legs stay at rest. Its ``psi_hat`` is zero, or ``knows(t)``."""

    def __init__(self, amplitude: float, knows=None) -> None:  # noqa: ANN001
        self.amplitude, self.knows, self.t = amplitude, knows, 0.0

    def step(self, t, lengths, ref):  # noqa: ANN001, ANN201
        self.t = t
        return np.array([self.amplitude * np.sin(3.0 * t), 0.0, 0.0, 0.0, 0.0, 0.0])

    def report(self):  # noqa: ANN201
        return {"psi_hat": np.zeros(6) if self.knows is None else self.knows(self.t)}


def _one_leg_run(platform, amplitude: float, perturbed: bool, scale: float = 1.0, knowing: bool = False):
    def d(t, l=None, ld=None):  # noqa: ANN001, ANN202
        out = np.zeros(6)
        out[0] = scale * 300.0 * np.sin(2 * np.pi * F0 * t) if perturbed else 0.0
        return out

    plant = DecoupledLegPlant(platform, M, C, K, u_max=10.0, perturbation=d)
    hold = SumOfSines(tuple(platform.home_pose), {"z": (Sine(0.0, 0.4),)}, 0.5)
    ctrl = OneLegDriven(amplitude, d if knowing else None)
    return simulate(plant, ctrl, hold, 3.0, nominal=NominalModel(M, C, K, "given"), steps_per_sample=40)


def test_legs_with_no_perturbation_have_no_skill_and_do_not_flatter_the_mean(platform):
    # legs 2-6 rest exactly, so their Psi_bar is exactly zero: a skill against a zero spread is no
    # figure (it was 0 / 1e-12 = 0, which made the mean over six legs a sixth of leg 1's)
    res = _one_leg_run(platform, 0.2, perturbed=True)
    assert np.ptp(res.l[:, 1:], axis=0).max() == 0.0 and np.ptp(res.l[:, 0]) > 1e-3
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no division by zero on the way
        m = estimation_metrics(res, 1.0)
    assert m["per_leg"]["psi_skill"][1:] == [None] * 5 and m["per_leg"]["psi_nrmse"][1:] == [None] * 5
    # a zero estimate of a zero-mean sinusoid: skill about 1 on leg 1, and the mean is leg 1's
    assert 0.9 < m["per_leg"]["psi_skill"][0] < 1.1
    assert m["psi_skill"] == m["per_leg"]["psi_skill"][0]
    json.dumps(m, allow_nan=False)


def test_a_run_with_no_perturbation_at_all_has_no_estimation_figures_and_strict_json(platform):
    res = _one_leg_run(platform, 0.0, perturbed=False)  # every leg at rest, nothing to estimate
    assert not np.any(res.psi) and np.ptp(res.l, axis=0).max() == 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = metrics(res, 1.0)
    for key in ("psi_nrmse", "psi_skill", "psi_nrmse_raw", "psi_convergence_s"):  # 20 % of nothing: no settling
        assert m[key] is None, key
    assert m["per_leg"]["psi_skill"] == [None] * 6
    json.dumps(m, allow_nan=False)  # no NaN a strict JSON reader refuses


def test_the_estimation_figures_do_not_depend_on_the_perturbations_scale(platform):
    # a linear plant driven and perturbed a thousand times less: the same motion and perturbation
    # scaled, so the same figures (a small perturbation, its spread well below 1, is a figure too)
    big, small = (_one_leg_run(platform, 0.2 * f, perturbed=True, scale=f) for f in (1.0, 1e-3))
    a, b = (estimation_metrics(r, 1.0) for r in (big, small))
    assert 0.0 < np.std(small.psi[:, 0]) < 1.0
    for key in ("psi_nrmse", "psi_skill", "psi_nrmse_raw"):
        assert b[key] == pytest.approx(a[key], rel=1e-6), key  # round-off of a motion 1000 times smaller
    for key in ("psi_nrmse", "psi_skill"):
        assert b["per_leg"][key][0] == pytest.approx(a["per_leg"][key][0], rel=1e-6), key
        assert b["per_leg"][key][1:] == a["per_leg"][key][1:] == [None] * 5
    # an estimate that knows the perturbation settles at once, whatever its scale
    big, small = (_one_leg_run(platform, 0.2 * f, perturbed=True, scale=f, knowing=True) for f in (1.0, 1e-3))
    a, b = (estimation_metrics(r, 1.0) for r in (big, small))
    assert a["psi_convergence_s"] is not None and b["psi_convergence_s"] == a["psi_convergence_s"]
    assert b["psi_nrmse"] == pytest.approx(a["psi_nrmse"], rel=1e-6) and a["psi_nrmse"] < 0.2
