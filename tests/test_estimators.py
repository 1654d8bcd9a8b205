"""Observer design on the real nominal model and the discrete ESO: known answers, from the objects themselves."""

from __future__ import annotations

import numpy as np
import pytest
from stewart_pin.analysis.runs import leg_limits
from stewart_pin.control import GainError
from stewart_pin.control.design import error_map, place_poles, poles_at_bandwidth, spectral_radius
from stewart_pin.control.eso import ExtendedStateObserver
from stewart_pin.control.gains import ESOGains
from stewart_pin.control.model import state_form
from stewart_pin.control.smc import SMCWithESO

from stewart_pin.model.nominal import NominalModel, interval_mean_perturbation
from stewart_pin.rig import BUILTIN_RIGS
from stewart_pin.simulation import simulate
from stewart_pin.simulation.plants import DecoupledLegPlant
from stewart_pin.simulation.trajectory import Sine, SumOfSines

LIMITS = leg_limits(BUILTIN_RIGS["reference"], BUILTIN_RIGS["reference"].platform())

T = 0.01


@pytest.mark.parametrize("kind", ["sso", "spo", "eso"])
@pytest.mark.parametrize("aT", [0.0, 0.1, 1.0, 2.5, 4.4, 5.0])
def test_placed_eigenvalues_are_where_asked(kind, aT):
    n = 2 if kind == "sso" else 3
    z = np.array([0.3, 0.55, 0.8][:n]) if n == 3 else np.array([0.4 + 0.2j, 0.4 - 0.2j])
    g = place_poles(kind, aT / T, T, z)
    got = np.sort_complex(np.linalg.eigvals(error_map(kind, g, aT / T, T)))
    # distinct poles: eigenvalues are well conditioned, only round-off of the 3x3 solve remains
    np.testing.assert_allclose(got, np.sort_complex(z), rtol=0, atol=1e-9)
    # repeated poles (the defaults): checked on the characteristic polynomial, which stays well conditioned
    zz = poles_at_bandwidth(kind, 80.0, T)
    gg = place_poles(kind, aT / T, T, zz)
    np.testing.assert_allclose(np.poly(error_map(kind, gg, aT / T, T)), np.poly(zz), rtol=0, atol=1e-9)
    assert spectral_radius(error_map(kind, gg, aT / T, T)) < 1


def test_unreachable_or_unstable_poles_are_refused():
    with pytest.raises(GainError, match="unit circle"):
        place_poles("eso", 10.0, T, [0.5, 0.5, 1.2])
    with pytest.raises(GainError, match="3 discrete poles"):
        place_poles("spo", 10.0, T, [0.5, 0.5])


def _nominal(a: float) -> NominalModel:
    M = 300.0
    return NominalModel(M, a * M, 3000.0)


@pytest.mark.parametrize("third", [None, 25.0])
@pytest.mark.parametrize("a", [0.5, 16.0, 90.0, 110.0, 438.0])  # a T from 0.005 to 4.4, both sides of 1
def test_the_eso_objects_error_map_has_the_placed_poles(a, third):
    """Identify A - LC by running the observer itself on an exact nominal trajectory, one unit error at a time."""
    form = state_form(_nominal(a))
    obs = ExtendedStateObserver(ESOGains(bandwidth=60.0, perturbation_bandwidth=third), form, T)
    true = np.array([1.4, 0.05, -2.0])  # x1 [m], x2 [m/s], Psi_a [m/s^2], the same on every leg
    u = np.full(6, 0.3)
    e, p, g12 = obs._e[0], obs._p[0], obs._g12[0]
    b = form.b[0]
    nxt = np.array([true[0] + p * true[1] + g12 * (b * 0.3 + true[2]), e * true[1] + p * (b * 0.3 + true[2]), true[2]])
    columns = []
    for j in range(3):
        obs.reset(np.full(6, true[0]))
        obs.x2 = np.full(6, true[1])
        obs.x3 = np.full(6, true[2])
        for arr, k in ((obs.x1, 0), (obs.x2, 1), (obs.x3, 2)):
            if k == j:
                arr += 1e-3
        obs.advance(np.full(6, true[0]), u)
        columns.append((np.array([obs.x1[0], obs.x2[0], obs.x3[0]]) - nxt) / 1e-3)
    F = np.column_stack(columns)
    # by default the third pole sits at half the bandwidth on a lightly damped leg (a T < 1)
    default_third = 30.0 if a * T < 1 else 60.0
    want = np.exp(-np.array([60.0, 60.0, default_third if third is None else third]) * T)
    np.testing.assert_allclose(np.poly(F), np.poly(want), rtol=0, atol=1e-6)


def _decoupled_run(platform, d, bandwidth=80.0, duration=4.0):
    nominal = _nominal(16.0)
    plant = DecoupledLegPlant(platform, nominal.M_TL, nominal.C_TL, nominal.K_sv, perturbation=lambda t, l, ld: d(t))
    ref = SumOfSines(tuple(platform.home_pose), {"z": (Sine(0.02, 0.3),)}, 0.5)
    ctrl = SMCWithESO(nominal, T, ESOGains(bandwidth=bandwidth), limits=LIMITS)
    res = simulate(plant, ctrl, ref, duration, nominal=nominal, steps_per_sample=20)
    bar = interval_mean_perturbation(nominal, res.u_applied, res.l, res.ld, T)
    return res, bar


def test_the_eso_recovers_a_constant_perturbation(platform):
    res, bar = _decoupled_run(platform, lambda t: np.full(6, 1500.0))
    est = res.internals["psi_hat"][1:]
    keep = res.t[1:] >= 1.5
    # a constant is in the observer's model: the error decays with the placed poles (|z| = 0.45 per sample)
    assert np.abs(est[keep] - 1500.0).max() < 0.01 * 1500.0
    np.testing.assert_allclose(bar[keep], 1500.0, rtol=1e-6)  # the plant obeys the nominal model exactly


def test_the_eso_follows_a_1_hz_sinusoid_with_the_lag_its_poles_predict(platform):
    A, w = 300.0, 2 * np.pi * 1.0
    res, bar = _decoupled_run(platform, lambda t: 1500.0 + A * np.sin(w * t), bandwidth=80.0)
    est = res.internals["psi_hat"][1:]
    t = res.t[1:]
    keep = t >= 2.0
    err = (est - bar)[keep, 0]
    # prediction: with the perturbation piecewise constant (d_k over [t_k, t_k+1]) the predictor's x3
    # before the measurement at t_k misses d_k by E(z) D(z), E = -(z - 1) [(zI - F)^-1 e3]_3, F the placed
    # error map; the estimate reported at t_k is x3 after that measurement, z (1 + E) D, and the metric
    # compares it with the interval that ended at t_k, z^-1 D
    F = ExtendedStateObserver(ESOGains(bandwidth=80.0), state_form(_nominal(16.0)), T)
    Fm = error_map("eso", F.L[:, 0], 16.0, T)
    z = np.exp(1j * w * T)
    E = -(z - 1) * np.linalg.solve(z * np.eye(3) - Fm, np.array([0.0, 0.0, 1.0]))[2]
    H_err = z * (1 + E) - 1 / z
    predicted = abs(H_err) * A  # amplitude of the error sinusoid [N], in force units (M_TL scale cancels)
    measured = np.sqrt(2) * np.sqrt(np.mean(err**2))
    # the plant's perturbation is continuous, not piecewise constant: second order in w T (about 0.4 %)
    assert abs(measured - predicted) < 0.05 * predicted, (measured, predicted)
    assert measured < 0.3 * A  # and the estimate does follow it


def _identified_map(obs, y: float, u: float, base: tuple[float, float, float], delta: float) -> np.ndarray:
    """Columns of the error map from the observer object itself: its update is affine in its own state."""

    def step(x):  # noqa: ANN001, ANN202
        obs.reset(np.full(6, x[0]))
        obs.x2, obs.x3 = np.full(6, x[1]), np.full(6, x[2])
        obs.advance(np.full(6, y), np.full(6, u))
        return np.array([obs.x1[0], obs.x2[0], obs.x3[0]])

    ref = step(np.array(base))
    return np.column_stack([(step(np.array(base) + delta * np.eye(3)[j]) - ref) / delta for j in range(3)])


@pytest.mark.parametrize("a", [0.5, 16.0, 438.0])
def test_the_designed_spo_objects_error_map_has_the_placed_poles(a):
    from stewart_pin.control.gains import SPOGains
    from stewart_pin.control.observer import SlidingPerturbationObserver

    obs = SlidingPerturbationObserver(SPOGains.designed(20.0), state_form(_nominal(a)), T)
    # inside the boundary layer (|x~1| < eps = 2 mm) the observer is linear
    F = _identified_map(obs, y=1.4, u=0.2, base=(1.4, 0.05, -1.0), delta=1e-5)
    np.testing.assert_allclose(np.poly(F), np.poly(poles_at_bandwidth("spo", 20.0, T)), rtol=0, atol=1e-6)
    # and the continuous design does not place them there once a T is not small
    cont = SlidingPerturbationObserver(SPOGains.paper(), state_form(_nominal(a)), T)
    Fc = _identified_map(cont, y=1.4, u=0.2, base=(1.4, 0.05, -1.0), delta=1e-5)
    if a * T > 1:
        assert spectral_radius(Fc) > spectral_radius(F) + 0.05
