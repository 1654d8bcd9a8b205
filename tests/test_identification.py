"""Known answers for the nominal model's identification (``stewart_pin.simulation.identification``).

On the decoupled plant (six legs that obey ``M ldd + C ld = K_sv u`` exactly) the fitted ZOH model is
the plant itself, so what the identification returns can be held to round-off: the fit, its error,
the band it was fitted over, the shapes, the defaults it scales from the rig and the progress it
reports. The signals it uses (the time-stretched pulse, the held-out multisine) are checked by their
defining formulas.
"""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin import StewartGeometry, StewartPlatform
from stewart_pin.errors import InputError, SimulationError
from stewart_pin.simulation.identification import (
    START_FLOOR,
    identify_nominal,
    multisine,
    starting_guess,
    tsp,
    zoh_model,
)
from stewart_pin.simulation.plants import DecoupledLegPlant


@pytest.fixture(scope="module")
def exact(platform):
    """The identification of a known decoupled plant, two legs excited, with its progress calls."""
    calls = []
    plant = DecoupledLegPlant(platform, M=300.0, C=4500.0, K_sv=2000.0)
    r = identify_nominal(plant, 2000.0, N=512, legs=(0, 3), progress=lambda k, n: calls.append((k, n)))
    return r, calls


def test_the_exact_plant_is_recovered_to_round_off(exact):
    r, _ = exact
    # the ZOH model is the plant: the fit lands on it to 5e-10 (M) and 5e-8 (C) here; 1e-6 leaves room
    # for another machine's floating-point order, and catches any change of the model or the fit
    np.testing.assert_allclose(r.nominal.M_TL, 300.0, rtol=1e-6)
    np.testing.assert_allclose(r.nominal.C_TL, 4500.0, rtol=1e-6)
    np.testing.assert_array_equal(r.nominal.K_sv, 2000.0)
    assert r.fit_error.max() < 1e-6 and r.validation_nrmse.max() < 1e-6


def test_the_fit_error_is_the_relative_rms_of_the_response_against_the_fitted_model(exact):
    r, _ = exact
    w = 2 * np.pi * r.frequencies
    for i in (0, 3):
        model = zoh_model(float(r.nominal.M_TL[i]), float(r.nominal.C_TL[i]), 2000.0, w, r.meta["dt"])
        want = np.sqrt(np.mean(np.abs(r.frf[i] - model) ** 2) / np.mean(np.abs(r.frf[i]) ** 2))
        assert r.fit_error[i] == pytest.approx(want, rel=1e-9)


def test_the_band_the_shapes_and_the_legs_not_excited(exact):
    r, _ = exact
    freqs = np.fft.fftfreq(512, 0.01)
    band = freqs[(freqs >= 1.0) & (freqs <= 10.0)]
    np.testing.assert_array_equal(r.frequencies, band)  # exactly the FFT bins from 1 to 10 Hz
    assert r.frf.shape == (6, band.size) and r.impulse.shape == (6, 512)
    assert r.fit_error.shape == (6,) and r.validation_nrmse.shape == (6,)
    for i in (1, 2, 4, 5):  # not excited: the first excited leg's figures
        assert r.nominal.M_TL[i] == r.nominal.M_TL[0] and r.nominal.C_TL[i] == r.nominal.C_TL[0]
        assert r.fit_error[i] == r.fit_error[0] and r.validation_nrmse[i] == r.validation_nrmse[0]
    assert np.all(r.frf[1] == 0) and np.all(r.frf[3] != 0)


def test_progress_counts_two_experiments_per_leg(exact):
    _, calls = exact
    assert calls == [(2, 4), (4, 4)]


def test_the_defaults_scale_with_the_rigs_stroke_and_valve(exact, platform):
    r, _ = exact
    # the reference stroke (0.5 m) and valve (10 V): 30 % of the valve, 20 V/m
    assert r.meta["amplitude"] == pytest.approx(3.0, rel=1e-15) and r.meta["gain"] == pytest.approx(20.0, rel=1e-15)
    assert r.meta["band_hz"] == [1.0, 10.0] and r.meta["N"] == 512 and r.meta["legs"] == [0, 3]
    assert r.meta["seed"] == 0
    plant = DecoupledLegPlant(platform, M=300.0, C=4500.0, K_sv=2000.0, u_max=5.0)
    half = identify_nominal(plant, 2000.0, N=512, legs=(0,), u_max=5.0)
    assert half.meta["amplitude"] == pytest.approx(1.5, rel=1e-15)  # 30 % of a 5 V valve
    assert half.meta["gain"] == pytest.approx(10.0, rel=1e-15)  # 20 V/m scaled by 5 V / 10 V


@pytest.mark.parametrize(
    "stroke, amplitude, gain",
    [
        ((1.245, 1.495), 1.5, 40.0),  # a 0.25 m stroke: half the excitation, twice the loop gain
        ((0.97, 1.77), 3.0, 12.5),  # a 0.8 m stroke: the excitation not raised above 30 %, the gain / 1.6
    ],
)
def test_the_excitation_and_the_loop_follow_the_stroke(stroke, amplitude, gain):
    p = StewartPlatform.from_geometry(StewartGeometry(stroke_min=stroke[0], stroke_max=stroke[1]))
    r = identify_nominal(DecoupledLegPlant(p, M=300.0, C=4500.0, K_sv=2000.0), 2000.0, N=512, legs=(0,))
    assert r.meta["amplitude"] == pytest.approx(amplitude, rel=1e-12)
    assert r.meta["gain"] == pytest.approx(gain, rel=1e-12)
    np.testing.assert_allclose(r.nominal.M_TL, 300.0, rtol=1e-6)  # and the fit is as exact


@pytest.mark.slow
def test_the_default_experiment_excites_every_leg_over_1024_samples(platform):
    r = identify_nominal(DecoupledLegPlant(platform, M=300.0, C=4500.0, K_sv=2000.0), 2000.0)
    assert r.meta["N"] == 1024 and r.meta["legs"] == [0, 1, 2, 3, 4, 5] and r.meta["seed"] == 0
    assert r.impulse.shape == (6, 1024) and np.all(r.frf != 0)  # every leg measured
    np.testing.assert_allclose(r.nominal.M_TL, 300.0, rtol=1e-6)


def test_a_light_weakly_damped_leg_is_identified_not_refused(platform):
    """Masses and dampings below 1 (a 0.5 kg leg) are positive parameters like any other."""
    r = identify_nominal(DecoupledLegPlant(platform, M=0.5, C=0.8, K_sv=0.02), 0.02, N=512, legs=(0,))
    assert r.nominal.M_TL[0] == pytest.approx(0.5, rel=0.01) and r.nominal.C_TL[0] == pytest.approx(0.8, rel=0.01)


def test_a_leg_that_leaves_its_stroke_while_identifying_says_so_once(platform):
    plant = DecoupledLegPlant(platform, M=30.0, C=100.0, K_sv=2000.0)  # too lively for the default excitation
    with pytest.raises(SimulationError) as err:
        identify_nominal(plant, 2000.0, N=512, legs=(3,))
    text = str(err.value)
    assert text.startswith(
        "t = 1 s: while identifying the nominal model (leg 4, excitation 3 V, position loop 20 V/m): "
    )
    assert text.count("t = ") == 1 and "outside the stroke" in text


@pytest.mark.parametrize("N, m", [(32, None), (100, None), (96, None), (256, 0), (256, 128)])
def test_a_bad_pulse_is_refused(N, m):
    with pytest.raises(InputError):
        tsp(N, m)


def test_the_smallest_pulse_and_stretch_are_taken():
    assert tsp(64)[0].shape == (64,) and tsp(256, 1)[0].shape == (256,) and tsp(256, 127)[0].shape == (256,)


@pytest.mark.parametrize("m", [None, 32])
def test_the_pulse_is_the_optimised_tsp_centred_in_its_period(m):
    N = 256
    v, H = tsp(N, m)
    m = N // 4 if m is None else m
    k = np.arange(N // 2 + 1)
    half = np.exp(1j * 4 * np.pi * m * k**2 / N**2) * np.exp(-2j * np.pi * k * (N // 2 - m) / N)
    scale = 1.0 / np.max(np.abs(np.real(np.fft.ifft(np.concatenate([half, np.conj(half[-2:0:-1])])))))
    np.testing.assert_allclose(H[: N // 2 + 1], half * scale, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(H[N // 2 + 1 :], np.conj(H[1 : N // 2][::-1]), rtol=1e-12)  # a real signal
    assert np.max(np.abs(v)) == pytest.approx(1.0, rel=1e-15)
    np.testing.assert_allclose(np.fft.fft(v), H, atol=1e-9 * np.abs(H).max())


def test_the_validation_multisine_has_the_bands_bins_only_each_at_one_amplitude():
    N = 256
    freqs = np.fft.fftfreq(N, 0.01)
    band = (freqs >= 1.0) & (freqs <= 10.0)
    v = multisine(N, band, seed=3)
    assert np.max(np.abs(v)) == pytest.approx(1.0, rel=1e-15)
    V = np.abs(np.fft.fft(v))
    inside = band | np.roll(band[::-1], 1)  # and the mirrored bins of the negative frequencies
    np.testing.assert_allclose(V[inside], V[inside][0], rtol=1e-9)
    assert V[~inside].max() < 1e-9 * V[inside][0]
    np.testing.assert_array_equal(multisine(N, band, seed=3), v)
    assert not np.allclose(multisine(N, band, seed=4), v)
    # each cosine's phase is the seeded draw, uniform in [0, 2 pi): the FFT's angle at its bin
    bins = np.flatnonzero(band[: N // 2])
    want = np.random.default_rng(3).uniform(0, 2 * np.pi, bins.size)
    got = np.angle(np.fft.fft(v)[bins]) % (2 * np.pi)
    np.testing.assert_allclose(np.exp(1j * got), np.exp(1j * want), atol=1e-9)


def test_the_fits_starting_guess_is_exact_on_a_delayed_second_order_response():
    # a continuous leg K / (s (M s + C)) delayed by half a sample is exactly what the starting guess
    # inverts: linear least squares on exact data returns M and C to round-off (1e-9 leaves room
    # for the sums' order; a wrong power of w, sign or delay moves them by far more)
    dt, K, M, C = 0.01, 2000.0, 300.0, 4500.0
    w = 2 * np.pi * np.linspace(1.0, 10.0, 40)
    G = K / (1j * w * (1j * w * M + C)) * np.exp(-1j * w * dt / 2)
    assert starting_guess(G, w, K, dt) == pytest.approx((M, C), rel=1e-9)
    # the ZOH model itself is within 3 % of it in the 1-10 Hz band (the start, not the answer)
    assert starting_guess(zoh_model(M, C, K, w, dt), w, K, dt) == pytest.approx((M, C), rel=0.03)


def test_a_response_of_the_wrong_sign_starts_the_fit_from_the_floor():
    # a leg that moves against its command gives a negative linear estimate of both M and C; the
    # fit in logarithms then starts from the documented floor, 1e-3 kg and 1e-3 N s/m
    dt, K = 0.01, 2000.0
    w = 2 * np.pi * np.linspace(1.0, 10.0, 40)
    G = -K / (1j * w * (1j * w * 300.0 + 4500.0)) * np.exp(-1j * w * dt / 2)
    assert starting_guess(G, w, K, dt) == (1e-3, 1e-3) == (START_FLOOR, START_FLOOR)
