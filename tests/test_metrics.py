"""Known answers for every metric of ``analysis/metrics.py``, on hand-built results (no simulation).

Each test builds a ``SimulationResult`` whose error, command and estimate are chosen so the
metric's value is known in closed form, and asserts it to rounding (1e-12 relative): these are
exact identities, a wrong window, normalisation, sign or mean shows at once.
"""

from __future__ import annotations

import numpy as np
import pytest
from stewart_pin.analysis.metrics import (
    convergence_time,
    default_metrics,
    estimation_metrics,
    high_frequency_fraction,
    metrics,
    rms,
    total_variation_rate,
    tracking_rms,
)

from stewart_pin import NominalModel
from stewart_pin.model.nominal import interval_mean_perturbation
from stewart_pin.simulation.results import SimulationResult

DT = 0.01


def _result(n: int = 400, seed: int = 0, **arrays: np.ndarray) -> SimulationResult:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    base = {name: rng.normal(size=(n, 6)) * 1e-3 + 1.3 for name in ("l", "l_ref", "l_measured")}
    base |= {name: rng.normal(size=(n, 6)) * 1e-2 for name in ("ld", "ld_ref", "ldd_ref", "u", "u_applied")}
    base |= {"q": rng.normal(size=(n, 6)) * 1e-3, "q_ref": rng.normal(size=(n, 6)) * 1e-3, "qd": np.zeros((n, 6))}
    base.update(arrays)
    psi = arrays.get("psi")
    base.pop("psi", None)
    internals = arrays.get("internals", {})
    base.pop("internals", None)
    meta = {"dt": DT, "status": "completed", "u_max": 10.0}
    return SimulationResult(t=t, psi=psi, internals=internals, meta=meta, **base)  # type: ignore[arg-type]


def test_rms_over_an_axis_and_over_everything():
    x = np.array([[3.0, 1.0], [4.0, 1.0]])
    np.testing.assert_allclose(rms(x), [np.sqrt(12.5), 1.0], rtol=1e-15)
    assert rms(x, None) == pytest.approx(np.sqrt((9 + 1 + 16 + 1) / 4), rel=1e-15)
    np.testing.assert_allclose(rms(x, 1), [np.sqrt(5.0), np.sqrt(8.5)], rtol=1e-15)


def test_total_variation_of_a_ramp_is_its_slope_and_of_a_constant_zero():
    n = 101
    u = np.outer(np.arange(n) * DT, [2.0, -3.0, 0.0, 1.0, 1.0, 1.0])  # slopes 2, -3, 0, 1 [V/s]
    np.testing.assert_allclose(total_variation_rate(u, DT), [2.0, 3.0, 0.0, 1.0, 1.0, 1.0], rtol=1e-12)
    zigzag = np.tile([[0.0], [1.0]], (50, 6))  # 99 jumps of 1 over 0.99 s
    np.testing.assert_allclose(total_variation_rate(zigzag, DT), 100.0, rtol=1e-12)


def test_error_hf_fraction_sees_the_legs_oscillate_where_the_command_does_not():
    """A 1 mm, 1 Hz tracking error with a 0.5 mm, 30 Hz oscillation on it (exact bins over 4 s):
    the error's energy above 10 Hz is 0.25 / 1.25, on every leg, while the command (a slow tone
    here) has none; per leg too. Exact bins: the fraction is exact up to rounding."""
    t = np.arange(400) * DT
    slow, fast = 1e-3 * np.sin(2 * np.pi * 1.0 * t), 0.5e-3 * np.sin(2 * np.pi * 30.0 * t)
    ref = np.full((400, 6), 1.3)
    err = np.column_stack([slow + fast] * 5 + [slow])  # the last leg does not oscillate
    u = np.column_stack([np.sin(2 * np.pi * 0.5 * t)] * 6)
    m = metrics(_result(l=ref + err, l_ref=ref, u=u, u_applied=u), transient=0.0)
    assert m["hf_fraction"] == pytest.approx(0.0, abs=1e-20)
    np.testing.assert_allclose(m["per_leg"]["error_hf_fraction"], [0.2] * 5 + [0.0], rtol=1e-9, atol=1e-20)
    assert m["error_hf_fraction"] == pytest.approx(5 * 0.2 / 6, rel=1e-9)
    assert "error_hf_fraction" in default_metrics.keys() and default_metrics.get("error_hf_fraction").header is None


def test_energy_above_10_hz_of_tones_on_exact_bins():
    n = 200  # 2 s: 0.5 Hz bins, every tone below on a bin
    t = np.arange(n) * DT
    low, high = 3.0 * np.sin(2 * np.pi * 2.0 * t), 1.0 * np.sin(2 * np.pi * 20.0 * t)
    u = np.column_stack([low + high, low, high + 5.0, np.zeros(n), low + high, low + high])
    f = high_frequency_fraction(u, DT)
    assert f[0] == pytest.approx(1.0 / 10.0, rel=1e-12)  # energy ratio 1 : 9
    assert f[1] == pytest.approx(0.0, abs=1e-20) and f[2] == pytest.approx(1.0, rel=1e-12)  # the mean is removed
    assert f[3] == 0.0  # no energy at all: 0, not NaN
    assert high_frequency_fraction(u, DT, cutoff=1.0)[1] == pytest.approx(1.0, rel=1e-12)
    assert high_frequency_fraction(u, DT, cutoff=25.0)[0] == pytest.approx(0.0, abs=1e-20)
    edge = np.column_stack([np.sin(2 * np.pi * 10.0 * t)] * 6)  # a tone at the cutoff is not above it
    assert high_frequency_fraction(edge, DT)[0] == pytest.approx(0.0, abs=1e-20)


def test_convergence_is_the_first_sample_after_the_window_has_left_the_last_large_error():
    t = np.arange(300) * DT
    err = np.zeros((300, 6))
    err[:100] = 1.0  # large up to 0.99 s, zero from 1.00 s
    # the 0.1 s window ending at sample k spans k-9..k: its RMS is sqrt(m/10) with m large samples;
    # below 0.2 once m <= 0, i.e. from the window ending at sample 109 (t = 1.09 s)
    assert convergence_time(t, err, 0.2, window=0.1) == pytest.approx(1.09, abs=1e-12)
    # threshold 0.5: the window ending at sample k holds m = 109 - k large samples; sqrt(m/10) <= 0.5
    # for m <= 2, so the last window above it ends at 106 and the error has settled from t = 1.07 s
    assert convergence_time(t, err, 0.5, window=0.1) == pytest.approx(1.07, abs=1e-12)
    assert convergence_time(t, np.zeros((300, 6)), 0.1) == 0.0  # never above: the first sample
    assert convergence_time(t, np.ones((300, 6)), 0.1) is None  # never settles
    late = np.zeros((300, 6))
    late[-1] = 1.0  # large at the very last sample: not settled within the run
    assert convergence_time(t, late, 0.1, window=0.1) is None


def test_the_tracking_rms_and_peak_ignore_the_transient_exactly():
    n = 400
    e = np.zeros((n, 6))
    e[:100] = 1.0  # a huge error before the transient (t < 1 s)
    e[100:, 0], e[100:, 1] = 2e-3, -4e-3
    ref = np.full((n, 6), 1.3)
    res = _result(n, l=ref + e, l_ref=ref)
    assert tracking_rms(res, 1.0) == pytest.approx((2e-3 + 4e-3) / 6, rel=1e-12)  # mean over legs of each RMS
    m = metrics(res, 1.0)
    assert m["rms_error_m"] == pytest.approx((2e-3 + 4e-3) / 6, rel=1e-12)
    assert m["peak_error_m"] == pytest.approx(4e-3, rel=1e-12)
    np.testing.assert_allclose(m["per_leg"]["rms_error_m"], [2e-3, 4e-3, 0, 0, 0, 0], rtol=1e-12, atol=1e-18)
    assert tracking_rms(res, 0.0) > 0.4  # with the transient the huge error dominates


def test_command_metrics_take_the_transient_and_saturation_counts_samples_at_the_limit():
    n = 400
    u = np.zeros((n, 6))
    u[:100] = np.arange(100)[:, None] % 2 * 10.0  # chattering before the transient only
    u[100:] = np.outer(np.arange(300) * DT, np.ones(6))  # a 1 V/s ramp after it
    applied = np.clip(u, -10.0, 10.0)
    applied[150:155, 2] = -10.0  # five samples at the limit on one leg
    m = metrics(_result(n, u=u, u_applied=applied), 1.0)
    assert m["chattering_tv"] == pytest.approx(1.0, rel=1e-12)
    assert m["saturation_s"] == pytest.approx((50 + 5) * DT, rel=1e-12)  # the 50 samples at +10 V before 1 s too
    assert m["peak_command_v"] == pytest.approx(10.0, rel=1e-12)
    assert m["per_leg"]["chattering_tv"] == pytest.approx([1.0] * 6, rel=1e-12)


def test_pose_errors_are_the_rms_of_the_translation_and_rotation_norms_after_the_transient():
    n = 400
    q_ref = np.zeros((n, 6))
    q = q_ref.copy()
    q[:100] = 1.0
    q[100:, 0], q[100:, 1] = 3e-3, 4e-3  # |translation| 5 mm
    q[100:, 5] = 0.02
    m = metrics(_result(n, q=q, q_ref=q_ref), 1.0)
    assert m["rms_pose_error"]["translation_m"] == pytest.approx(5e-3, rel=1e-12)
    assert m["rms_pose_error"]["rotation_rad"] == pytest.approx(0.02, rel=1e-12)


def test_estimation_metrics_are_the_error_against_the_interval_mean_over_its_rms():
    n = 400
    rng = np.random.default_rng(3)
    nominal = NominalModel(np.full(6, 280.0), np.full(6, 4500.0), np.full(6, 2000.0), "analytic")
    res = _result(n)
    bar = interval_mean_perturbation(nominal, res.u_applied, res.l, res.ld, DT)  # (n - 1, 6)
    noise = rng.normal(size=(n - 1, 6))
    scale = np.array([0.1, 0.2, 0.3, 0.1, 0.1, 0.1])[None, :] * rms(bar)[None, :]
    psi_hat = np.zeros((n, 6))
    psi_hat[1:] = bar + scale * noise / rms(noise)[None, :]  # each leg's error: exactly its share of RMS(bar)
    psi = psi_hat * 0.5  # the raw sample: psi_hat - psi = psi / 1
    res.psi = psi
    res.internals["psi_hat"] = psi_hat
    res.meta["nominal"] = nominal.to_dict()
    m = estimation_metrics(res, 0.0)
    assert m is not None
    err = psi_hat[1:] - bar
    assert m["psi_nrmse"] == pytest.approx(float(rms(err, None) / rms(bar, None)), rel=1e-12)
    np.testing.assert_allclose(m["per_leg"]["psi_nrmse"], [0.1, 0.2, 0.3, 0.1, 0.1, 0.1], rtol=1e-12)
    skill = rms(err) / np.std(bar, axis=0)
    assert m["psi_skill"] == pytest.approx(float(skill.mean()), rel=1e-12)
    assert m["psi_nrmse_raw"] == pytest.approx(1.0, rel=1e-12)  # |psi_hat - psi| = |psi|
    # after a transient: only the intervals that end at or after it count
    late = estimation_metrics(res, 2.0)
    keep = res.t[1:] >= 2.0
    assert late["psi_nrmse"] == pytest.approx(float(rms(err[keep], None) / rms(bar[keep], None)), rel=1e-12)
    assert late["psi_nrmse"] != pytest.approx(m["psi_nrmse"], rel=1e-6)


def test_estimation_metrics_are_none_without_an_estimate_a_record_or_a_nominal_model():
    res = _result(50)
    assert estimation_metrics(res, 0.0) is None  # no psi_hat
    res.internals["psi_hat"] = np.zeros((50, 6))
    assert estimation_metrics(res, 0.0) is None  # no recorded psi
    res.psi = np.ones((50, 6))
    assert estimation_metrics(res, 0.0) is None  # no nominal model
    res.meta["nominal"] = NominalModel(np.ones(6), np.ones(6), np.ones(6)).to_dict()
    assert estimation_metrics(res, 0.0) is not None
    assert estimation_metrics(res, 0.49) is None  # fewer than two intervals after the transient
    m = metrics(res, 0.0)
    assert m["psi_convergence_s"] is None or m["psi_convergence_s"] >= 0.0


def test_observer_errors_are_their_rms_after_the_transient_and_a_users_metric_is_added():
    n = 400
    x1 = np.zeros((n, 6))
    x1[:100] = 9.0
    x1[100:] = 2e-4
    res = _result(n, internals={"x1_err": x1, "x2_err": -x1})
    m = metrics(res, 1.0)
    assert m["x1_err_rms_m"] == pytest.approx(2e-4, rel=1e-12) and m["x2_err_rms"] == pytest.approx(2e-4, rel=1e-12)
    reg = default_metrics  # the declared set: every key the table shows is computed
    assert {k for k in reg.keys()} <= set(m)


def test_convergence_details_the_default_window_a_late_start_and_the_first_sample():
    t = 5.0 + np.arange(300) * DT  # a run that does not start at zero: the step is t[1] - t[0]
    err = np.zeros((300, 6))
    err[:100] = 1.0
    # the default window is 0.5 s (50 samples): settled once the window ending at k holds no large sample
    assert convergence_time(t, err, 1e-9) == pytest.approx(t[149], abs=1e-12)
    assert convergence_time(t, err, 1e-9, window=0.1) == pytest.approx(t[109], abs=1e-12)
    first = np.zeros((300, 6))
    first[0] = 1.0  # only the first sample is large; the windows are shorter at the start (k + 1 samples):
    # RMS sqrt(1 / (k + 1)) > 0.5 up to k = 2, settled from t[3]
    assert convergence_time(t, first, 0.5, window=0.1) == pytest.approx(t[3], abs=1e-12)
    assert convergence_time(t, err, 1e-9, window=0.001) == pytest.approx(t[100], abs=1e-12)  # a window of one sample
    assert convergence_time(t[:1], err[:1] * 0.0, 0.1) == pytest.approx(5.0)  # one sample, nothing to settle


def test_small_signals_and_the_per_leg_peaks():
    n = 200
    t = np.arange(n) * DT
    tiny = 1e-4 * (np.sin(2 * np.pi * 2.0 * t) + np.sin(2 * np.pi * 20.0 * t))  # total energy far below 1
    assert high_frequency_fraction(np.column_stack([tiny] * 6), DT)[0] == pytest.approx(0.5, rel=1e-9)
    ref = np.full((n, 6), 1.3)
    e = np.zeros((n, 6))
    e[150, 2], e[180, 4] = 5e-3, -7e-3
    m = metrics(_result(n, l=ref + e, l_ref=ref), 1.0)
    np.testing.assert_allclose(m["per_leg"]["peak_error_m"], [0, 0, 5e-3, 0, 7e-3, 0], atol=1e-15)


def test_pose_errors_are_measured_from_the_reference_not_from_zero():
    n = 400
    q_ref = np.tile([0.1, -0.2, 1.2, 0.01, 0.02, 0.03], (n, 1))
    q = q_ref.copy()
    q[100:, 2] += 4e-3
    m = metrics(_result(n, q=q, q_ref=q_ref), 1.0)
    assert m["rms_pose_error"]["translation_m"] == pytest.approx(4e-3, rel=1e-9)
    assert m["rms_pose_error"]["rotation_rad"] == pytest.approx(0.0, abs=1e-15)


def _estimating(n: int, step_until: int | None = None):  # noqa: ANN202
    """A result whose estimate is the interval mean plus a known error (a step, or none)."""
    nominal = NominalModel(np.full(6, 280.0), np.full(6, 4500.0), np.full(6, 2000.0), "analytic")
    res = _result(n)
    bar = interval_mean_perturbation(nominal, res.u_applied, res.l, res.ld, DT)
    psi_hat = np.zeros((n, 6))
    psi_hat[1:] = bar
    if step_until is not None:
        psi_hat[1 : step_until + 1] += 1e6 * rms(bar, None)  # far above 20 % of RMS(bar) until then
    res.psi, res.internals["psi_hat"], res.meta["nominal"] = psi_hat.copy(), psi_hat, nominal.to_dict()
    return res


def test_the_estimate_settles_when_its_windowed_error_falls_below_a_fifth_of_the_perturbation():
    res = _estimating(400, step_until=100)  # intervals 0..99 (ending at t = 0.01 .. 1.00 s) wrong
    m = estimation_metrics(res, 0.0)
    # the 0.5 s window (50 intervals) ending at interval j holds a wrong one up to j = 148: settled at interval 149
    assert m["psi_convergence_s"] == pytest.approx(res.t[1:][149], abs=1e-12)
    assert estimation_metrics(_estimating(400), 0.0)["psi_nrmse"] == pytest.approx(0.0, abs=1e-12)


def test_the_fewest_samples_that_still_give_estimation_metrics():
    assert estimation_metrics(_estimating(3), 0.0) is not None  # three samples: two intervals
    assert estimation_metrics(_estimating(2), 0.0) is None
    res = _estimating(10)
    assert estimation_metrics(res, res.t[-2] - 1e-9) is not None  # the last two intervals after the transient
    assert estimation_metrics(res, res.t[-1] - 1e-9) is None  # one interval is not enough


def test_a_metrics_cell_is_its_value_scaled_to_the_tables_unit():
    from stewart_pin.analysis.metrics import Metric

    assert default_metrics.get("rms_error_m").format({"rms_error_m": 1.2345e-3}) == "1.234"  # metres shown as mm
    assert default_metrics.get("peak_error_m").format({"peak_error_m": 2e-3}) == "2.000"
    assert default_metrics.get("chattering_tv").format({"chattering_tv": 0.5}) == "0.50"
    assert default_metrics.get("rms_error_m").format({"rms_error_m": None}) == "-"
    mine = Metric("mine", "mine", "", "a user's, with the default layout")
    assert mine.format({"mine": 0.5}) == "0.500" and mine.width >= len("mine")


def test_convergence_of_a_two_sample_run_and_of_an_error_at_the_second_last_sample():
    t = np.array([0.0, 0.01])
    err = np.array([[1.0] * 6, [0.0] * 6])
    assert convergence_time(t, err, 0.1, window=0.02) is None  # two-sample window: sqrt(1/2) at the end
    assert convergence_time(t, err, 0.1, window=0.01) == pytest.approx(0.01)  # one-sample window
    t = np.arange(100) * DT
    err = np.zeros((100, 6))
    err[98] = 1.0  # large at the second-last sample only: settled at the last one
    assert convergence_time(t, err, 0.1, window=0.01) == pytest.approx(t[99], abs=1e-12)


def test_the_settling_threshold_is_a_fifth_of_the_perturbations_rms():
    res = _estimating(400)
    bar = res.internals["psi_hat"][1:].copy()
    ref = float(rms(bar, None))
    res.internals["psi_hat"][1:101] += 0.3 * ref  # 0.3 of RMS(bar) on every leg until interval 99
    m = estimation_metrics(res, 0.0)
    # the 50-interval window ending at j holds m = 149 - j wrong ones: 0.3 sqrt(m / 50) > 0.2 for m >= 23,
    # so the last window above a fifth ends at j = 126 and the estimate has settled at interval 127
    assert m["psi_convergence_s"] == pytest.approx(res.t[1:][127], abs=1e-12)


def test_each_columns_scale_is_its_headers_unit():
    """A cell shows the value in the unit its header names: millimetres for ``[mm]``, else the SI value."""
    for m in default_metrics.columns():
        assert m.scale == (1e3 if "[mm]" in m.header else 1.0), m.key


def test_the_rerun_tolerances_are_the_ones_docs_testing_states():
    """2 % relative for every anchored figure; the floors near zero as ``docs/testing.md`` gives them."""
    from pathlib import Path

    text = " ".join((Path(__file__).resolve().parents[1] / "docs" / "testing.md").read_text(encoding="utf-8").split())
    tol = default_metrics.tolerances()
    assert set(tol) == {"rms_error_m", "peak_error_m", "chattering_tv", "hf_fraction", "psi_nrmse", "psi_skill",
                        "psi_nrmse_raw", "psi_gravity_share"}  # fmt: skip
    assert {rel for rel, _ in tol.values()} == {0.02} and "2 % relative" in text
    stated = {
        "rms_error_m": f"{tol['rms_error_m'][1] * 1e6:g} um of RMS error",
        "peak_error_m": f"{tol['peak_error_m'][1] * 1e6:g} um of peak",
        "chattering_tv": f"{tol['chattering_tv'][1]:g} V/s of command variation",
        "hf_fraction": f"{tol['hf_fraction'][1]:g} of command energy above 10 Hz",
    }
    for key, phrase in stated.items():
        assert phrase in text, (key, phrase)
    scores = [tol[k][1] for k in ("psi_nrmse", "psi_skill", "psi_nrmse_raw", "psi_gravity_share")]
    assert f"{min(scores):g}-{max(scores):g} of the estimation scores" in text
    assert tol["psi_nrmse"][1] == tol["psi_nrmse_raw"][1] == min(scores)  # the two NRMSEs alike, the skill looser


def test_the_table_is_as_narrow_as_its_headers_and_every_cell_fits():
    """Each column is its header's width (one more at most), and a typical cell fits in it."""
    typical = {"rms_error_m": 0.0123, "peak_error_m": 0.0456, "chattering_tv": 661.23, "hf_fraction": 0.984,
               "psi_nrmse": 0.22, "psi_skill": 1.03, "psi_nrmse_raw": 0.23, "psi_convergence_s": 1.5,
               "peak_command_v": 10.0, "psi_gravity_share": 0.98}  # fmt: skip
    for m in default_metrics.columns():
        assert len(m.header) <= m.width <= len(m.header) + 1, m.key
        assert len(m.format(typical)) <= m.width, m.key
