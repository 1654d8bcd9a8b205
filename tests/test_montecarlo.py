"""Monte-Carlo statistics: intervals that cover at their stated rate, failure rates, the integrator's sensitivity."""

from __future__ import annotations

import json

import numpy as np
import pytest
from stewart_pin.analysis.montecarlo import QUANTILES, mean_interval, sensitivity, study, study_figure, write_study
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.analysis.sweep import monte_carlo_runs, run_batch

from stewart_pin.errors import InputError


def _records(values: dict[str, list[float | None]]) -> list[dict]:
    """Records as a sweep writes them: ``None`` is a failed run."""
    out = []
    for c, vals in values.items():
        for i, v in enumerate(vals):
            ok = v is not None
            out.append({"key": f"{c}-{i}", "controller": c, "status": "completed" if ok else "failed",
                        "metrics": {"rms_error_m": v, "chattering_tv": 2 * v} if ok else None})  # fmt: skip
    return out


def test_the_mean_interval_covers_a_known_mean_at_its_stated_rate():
    """400 samples of 40 draws from an exponential (skewed, mean 1): the 95 % interval must cover 1 in about 95 %.

    The tolerance: with 400 trials the coverage's own standard deviation is 1.1 %; BCa on skewed
    data of 40 draws is known to undercover by one to two points. 90-99 % fails a method that is
    wrong (a percentile interval of the wrong level, a standard-error interval at 68 %: 60-70 %).
    """
    rng = np.random.default_rng(12)
    hits = sum(mean_interval(rng.exponential(1.0, 40), 0.95, seed=k).covers(1.0) for k in range(400))
    assert 0.90 <= hits / 400 <= 0.99, hits


def test_a_lower_level_gives_a_narrower_interval_and_a_seed_the_same_interval():
    x = np.random.default_rng(3).normal(5.0, 2.0, 60)
    wide, narrow = mean_interval(x, 0.99, seed=1), mean_interval(x, 0.80, seed=1)
    assert wide.high - wide.low > narrow.high - narrow.low > 0
    assert mean_interval(x, 0.95, seed=4) == mean_interval(x, 0.95, seed=4)
    assert wide.value == pytest.approx(5.0, abs=3 * 2.0 / np.sqrt(60))


def test_a_study_counts_failures_with_a_wilson_interval_and_leaves_them_out_of_the_metrics():
    vals = list(np.random.default_rng(0).lognormal(0.0, 0.3, 30))
    st = study(_records({"a": vals + [None] * 10, "b": vals}), ["rms_error_m", "chattering_tv"])
    assert st.runs == {"a": 40, "b": 30} and st.failed == {"a": 10, "b": 0}
    fr = st.failure_rate["a"]
    z = 1.959964  # Wilson's interval for 10 of 40, written out
    centre, half = (0.25 + z**2 / 80) / (1 + z**2 / 40), z * np.sqrt(0.25 * 0.75 / 40 + z**2 / 6400) / (1 + z**2 / 40)
    assert (
        fr.value == 0.25
        and fr.low == pytest.approx(centre - half, abs=1e-6)
        and fr.high == pytest.approx(centre + half, abs=1e-6)
    )
    assert st.failure_rate["b"].low == 0.0 and 0.0 < st.failure_rate["b"].high < 0.15
    m = st.metrics["a"]["rms_error_m"]
    assert m.n == 30 and m.mean.value == pytest.approx(np.mean(vals)) and m.std == pytest.approx(np.std(vals, ddof=1))
    assert set(m.quantiles) == set(QUANTILES)
    q = m.quantiles
    assert q[0.05].value < q[0.5].value < q[0.95].value
    assert all(v.low <= v.value <= v.high for v in [m.mean, *q.values()])
    assert st.metrics["a"]["chattering_tv"].mean.value == pytest.approx(2 * m.mean.value)


def test_a_metric_without_spread_has_a_point_interval_and_bad_input_is_refused():
    st = study(_records({"a": [1.0, 1.0, 1.0]}), ["rms_error_m"])
    m = st.metrics["a"]["rms_error_m"].mean
    assert (m.value, m.low, m.high) == (1.0, 1.0, 1.0)
    with pytest.raises(InputError, match="level"):
        study(_records({"a": [1.0]}), level=1.5)
    with pytest.raises(InputError, match="at least one"):
        study([])
    with pytest.raises(InputError, match="finite"):
        mean_interval([1.0, float("nan")])


def test_the_study_is_written_as_json_markdown_a_figure_and_a_dataframe(tmp_path):
    st = study(_records({"a": list(np.linspace(1e-3, 2e-3, 20)), "b": [None, 3e-3, 4e-3]}), ["rms_error_m"])
    files = write_study(st, tmp_path)
    assert files == {"json": "monte_carlo.json", "report": "monte_carlo.md", "figure": "monte_carlo.png"}
    data = json.loads((tmp_path / "monte_carlo.json").read_text())
    assert data["failed"] == {"a": 0, "b": 1} and set(data["metrics"]["a"]["rms_error_m"]["quantiles"]) == {
        "p5",
        "p50",
        "p95",
    }
    assert "1/3 failed" not in (tmp_path / "monte_carlo.md").read_text()  # the figure's label, not the text's
    assert "b: 3 runs, 1 failed" in (tmp_path / "monte_carlo.md").read_text()
    pytest.importorskip("pandas")
    df = st.to_dataframe()
    assert df.loc[("a", "rms_error_m"), "mean"] == pytest.approx(1.5e-3)
    assert df.loc[("a", "rms_error_m"), "mean_low"] < 1.5e-3 < df.loc[("a", "rms_error_m"), "mean_high"]


@pytest.mark.slow
def test_the_sensitivity_repeats_runs_at_twice_the_steps_and_a_smooth_loop_barely_moves():
    base = BUILTIN["paper"].replace(duration=1.5, transient=0.5)
    MC = {"payload_mass": (100.0, 400.0), "ksv_error": (-0.2, 0.2)}
    recs = run_batch([s.to_dict() for s in monte_carlo_runs(base, MC, ["pid"], 5, 2)])
    again = sensitivity(recs, 3)
    assert [r["key"] for r in again] == [r["key"] for r in recs[:3]]
    assert {r["scenario"]["steps_per_sample"] for r in again} == {6}  # the linear plant's 3, doubled
    st = study(recs, ["rms_error_m"], sensitivity_records=again)
    med, worst = st.metrics["pid"]["rms_error_m"].sensitivity
    assert st.sensitivity_runs == {"pid": 3}
    # pid on the linear plant is smooth: the RK4 error is far below 0.1 % (a chattering loop moves by 10-30 %)
    assert 0.0 <= med <= worst < 1e-3
    with pytest.raises(InputError, match="sensitivity"):
        sensitivity(recs, -1)


def test_the_intervals_are_scipys_bca_bootstrap_with_the_stated_resamples_and_seed():
    from scipy import stats as sps
    from stewart_pin.analysis.montecarlo import RESAMPLES

    x = np.random.default_rng(8).gamma(2.0, 1.0, 30)
    ref = sps.bootstrap((x,), lambda v, axis=-1: np.mean(v, axis=axis), n_resamples=RESAMPLES, confidence_level=0.9,
                        method="BCa", rng=np.random.default_rng(5), vectorized=True).confidence_interval  # fmt: skip
    got = mean_interval(x, 0.9, seed=5)
    assert RESAMPLES == 2000 and (got.low, got.high) == (ref.low, ref.high) and got.value == np.mean(x)


def test_the_sensitivity_is_the_median_and_largest_relative_change_over_the_repeated_runs():
    base = _records({"a": [1.0, 2.0, 4.0, 8.0]})
    again = _records({"a": [1.1, 2.0, 3.0]})  # +10 %, 0 %, -25 %; the fourth run not repeated
    st = study(base, ["rms_error_m"], sensitivity_records=again)
    assert st.sensitivity_runs == {"a": 3}
    med, worst = st.metrics["a"]["rms_error_m"].sensitivity
    assert med == pytest.approx(0.1) and worst == pytest.approx(0.25)
    assert study(base, ["rms_error_m"]).metrics["a"]["rms_error_m"].sensitivity is None
    single = study(_records({"a": [2.0]}), ["rms_error_m"]).metrics["a"]["rms_error_m"]
    assert single.std == 0.0 and single.n == 1


def test_the_text_json_and_figure_say_the_studys_numbers():
    vals = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3]
    st = study(_records({"a": vals + [None]}), ["rms_error_m"], sensitivity_records=_records({"a": [1.02e-3]}))
    m = st.metrics["a"]["rms_error_m"]
    fr = st.failure_rate["a"]
    lines = st.text().splitlines()
    assert lines[0].startswith("Monte-Carlo statistics (95 % bootstrap intervals")
    assert lines[1] == f"a: 6 runs, 1 failed ({100 / 6:.1f} %, interval {fr.low * 100:.1f}-{fr.high * 100:.1f} %)"
    assert lines[2].split()[:3] == ["rms_error_m", "mean", f"{m.mean.value * 1e3:.4g}"]
    assert f"median {m.quantiles[0.5].value * 1e3:.4g} p95 {m.quantiles[0.95].value * 1e3:.4g} mm" in lines[2]
    assert lines[2].endswith("sensitivity 2 % (max 2 %)")
    data = st.to_json()
    q = data["metrics"]["a"]["rms_error_m"]["quantiles"]
    assert q["p5"]["value"] == m.quantiles[0.05].value and q["p95"]["high"] == m.quantiles[0.95].high
    assert data["metrics"]["a"]["rms_error_m"]["sensitivity"] == {
        "median": pytest.approx(0.02),
        "max": pytest.approx(0.02),
    }
    assert data["failure_rate"]["a"]["value"] == pytest.approx(1 / 6)
    from stewart_pin.analysis.montecarlo import study_figure

    ax = study_figure(st).axes[0]
    band, *_ = [ln for ln in ax.lines if ln.get_linewidth() == 6]
    np.testing.assert_allclose(band.get_ydata(), [m.quantiles[0.05].value * 1e3, m.quantiles[0.95].value * 1e3])
    median = [ln for ln in ax.lines if ln.get_marker() == "_" and ln.get_markersize() == 16][0]
    assert median.get_ydata()[0] == pytest.approx(m.quantiles[0.5].value * 1e3)
    mean = [ln for ln in ax.lines if ln.get_marker() == "o"][0]
    assert mean.get_ydata()[0] == pytest.approx(m.mean.value * 1e3)
    caps = sorted(y for ln in ax.lines if ln.get_marker() == "_" and ln.get_markersize() != 16 for y in ln.get_ydata())
    assert caps == pytest.approx([m.mean.low * 1e3, m.mean.high * 1e3])
    assert ax.get_ylabel() == "rms_error_m [mm]" and ax.get_xticklabels()[0].get_text() == "a\n1/6 failed"
    assert study_figure(st, "no_such_metric") is None


def test_the_defaults_and_edges_of_the_intervals_and_the_tables_sensitivity_columns():
    x = np.random.default_rng(1).normal(0.0, 1.0, 25)
    assert mean_interval(x) == mean_interval(x, 0.95, seed=0)  # the stated defaults
    one = mean_interval([2.0])
    assert (one.value, one.low, one.high) == (2.0, 2.0, 2.0)  # one value: accepted, a point interval
    with pytest.raises(InputError):
        mean_interval(np.ones((2, 2)))
    base = _records({"a": [1.0, 2.0, 4.0]})
    st = study(base, ["rms_error_m"], sensitivity_records=_records({"a": [1.1, 2.0, 3.0]}))
    d = st.to_json()["metrics"]["a"]["rms_error_m"]["sensitivity"]
    assert d == {"median": pytest.approx(0.1), "max": pytest.approx(0.25)}
    assert st.text().splitlines()[2].endswith("sensitivity 10 % (max 25 %)")
    pytest.importorskip("pandas")
    row = st.to_dataframe().loc[("a", "rms_error_m")]
    assert row["sensitivity_median"] == pytest.approx(0.1) and row["sensitivity_max"] == pytest.approx(0.25)
    assert row["p50"] == st.metrics["a"]["rms_error_m"].quantiles[0.5].value and row["n"] == 3


def test_the_text_carries_the_interval_the_std_needs_two_runs_and_zero_repeats_is_no_work():
    vals = [1e-3, 2e-3, 4e-3]
    st = study(_records({"a": vals}), ["rms_error_m"])
    m = st.metrics["a"]["rms_error_m"]
    assert f"[{m.mean.low * 1e3:.4g}, {m.mean.high * 1e3:.4g}]" in st.text().splitlines()[2]
    assert study(_records({"a": vals}), ["rms_error_m"], seed=0) == st  # the default seed is 0
    two = study(_records({"a": [1.0, 3.0]}), ["rms_error_m"]).metrics["a"]["rms_error_m"]
    assert two.std == pytest.approx(np.sqrt(2.0))  # ddof = 1 from two runs on
    assert sensitivity(_records({"a": vals}), 0) == []


def test_each_monte_carlo_run_has_its_own_seed_and_draws_that_depend_only_on_the_study_seed():
    from stewart_pin.analysis.scenario import load_scenario
    from stewart_pin.analysis.sweep import monte_carlo_runs

    base = load_scenario("paper").replace(duration=1.0, transient=0.5)
    ranges = {"payload_mass": (100.0, 400.0), "ksv_error": (-0.2, 0.2)}
    a = monte_carlo_runs(base, ranges, ["smc", "pid"], 6, seed=3)
    seeds = [r.params["seed"] for r in a if r.controller == "smc"]
    assert len(set(seeds)) == 6  # no sensor seed reused across the runs
    assert [r.params["seed"] for r in a if r.controller == "pid"] == seeds  # the same draws per controller
    draws = [r.params["payload_mass"] for r in a if r.controller == "smc"]
    assert len(set(draws)) == 6 and all(100.0 <= d <= 400.0 for d in draws)
    again = monte_carlo_runs(base, ranges, ["pid"], 6, seed=3)
    assert [r.params["payload_mass"] for r in again] == draws  # reproducible, whatever the controllers
    other = monte_carlo_runs(base, ranges, ["pid"], 6, seed=4)
    assert [r.params["payload_mass"] for r in other] != draws


def test_two_or_three_runs_get_a_real_interval_and_a_metric_of_no_registry_is_shown_unscaled():
    """The edges the statistics' mutants found: an interval needs two distinct values, not four.

    Two runs of spread 1 (``ptp == 1``) and three runs have a bootstrap interval around their mean
    (only one run, or runs that all agree, give the point interval); a metric the registry does not
    know is written and drawn as it is (scale 1, no unit), not as a length in mm.
    """
    for vals in ([0.0, 1.0], [1.0, 2.0, 4.0]):
        iv = mean_interval(vals)
        assert iv.low < iv.value < iv.high, vals
    recs = [{"key": f"a-{i}", "controller": "a", "status": "completed", "metrics": {"settle": v}}
            for i, v in enumerate([2.0, 3.0, 5.0, 7.0])]  # fmt: skip
    st = study(recs, ["settle"])
    m = st.metrics["a"]["settle"]
    assert st.text().splitlines()[2].split()[:3] == ["settle", "mean", f"{m.mean.value:.4g}"]
    ax = study_figure(st, "settle").axes[0]
    mean = [ln for ln in ax.lines if ln.get_marker() == "o"][0]
    assert mean.get_ydata()[0] == pytest.approx(m.mean.value)  # unscaled
    assert ax.get_ylabel() == "settle []"


def test_the_figure_labels_each_mark_once_and_centres_the_controllers():
    """The legend names the band, the mean with the study's level and the median once each (with
    one controller too), and the controllers sit at 0, 1, ... with equal margins (a mark at an
    edge would be cut)."""
    vals = [1e-3, 2e-3, 3e-3, 5e-3, 8e-3]
    st = study(_records({"a": vals, "b": vals[::-1], "c": vals}), ["rms_error_m"], level=0.9)
    ax = study_figure(st).axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert sorted(labels) == ["5-95 % of runs", "mean, 90 % interval", "median"]
    lo, hi = ax.get_xlim()
    assert lo < 0 < 2 < hi and lo + hi == pytest.approx(2.0)  # symmetric about the middle controller
    assert [t.get_text().split("\n")[0] for t in ax.get_xticklabels()] == ["a", "b", "c"]
    one = study_figure(study(_records({"a": vals}), ["rms_error_m"])).axes[0]  # the first mark carries the labels
    assert sorted(t.get_text() for t in one.get_legend().get_texts()) == sorted(
        ["5-95 % of runs", "mean, 95 % interval", "median"]
    )


@pytest.mark.parametrize("n", [1, 3, 9])
def test_the_figures_labels_fit_inside_it_and_do_not_overlap_whatever_the_number_of_controllers(n):
    """With one, three or nine controllers (long names), every tick label, the axis label and the legend
    lie inside the figure, and no two tick labels overlap: the figure widens with the controllers."""
    vals = [1e-3, 2e-3, 3e-3, 5e-3, 8e-3]
    st = study(_records({f"smc-fan-variant-{k}": vals for k in range(n)}), ["rms_error_m"])
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = study_figure(st)
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.canvas.draw()
    page = fig.bbox
    ax = fig.axes[0]
    ticks = [t.get_window_extent(renderer) for t in ax.get_xticklabels()]
    texts = [*ticks, ax.yaxis.label.get_window_extent(renderer), ax.get_legend().get_window_extent(renderer)]
    for box in texts:  # inside the figure, to a pixel
        assert page.x0 - 1 <= box.x0 and box.x1 <= page.x1 + 1 and page.y0 - 1 <= box.y0 and box.y1 <= page.y1 + 1
    assert all(a.x1 <= b.x0 for a, b in zip(ticks, ticks[1:])), [(a.x0, a.x1) for a in ticks]


@pytest.mark.parametrize(("n", "width"), [(1, 400), (3, 560), (9, 1280)])
def test_the_figures_png_is_four_inches_high_and_widens_by_1_2_inches_per_controller(tmp_path, n, width):
    """The PNG at 100 dpi: 4 in high, 1.2 in per controller and 2 in for the axis, at least 4 in wide
    (the size the labels are shown to fit at above); read from the file's own header."""
    vals = [1e-3, 2e-3, 3e-3, 5e-3, 8e-3]
    write_study(study(_records({f"c{k}": vals for k in range(n)}), ["rms_error_m"]), tmp_path)
    head = (tmp_path / "monte_carlo.png").read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    assert (int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")) == (width, 400)


def test_the_figures_axes_take_most_of_it_and_its_legend_is_set_as_its_tick_labels():
    """No margin wasted: the axes span at least 70 % of the figure's height and 80 % of its width
    (the labels fit around them, shown above); the legend's type is the tick labels' size."""
    vals = [1e-3, 2e-3, 3e-3, 5e-3, 8e-3]
    fig = study_figure(study(_records({"a": vals, "b": vals}), ["rms_error_m"]))
    box = fig.axes[0].get_position()
    assert box.height >= 0.7 and box.width >= 0.8, box
    ax = fig.axes[0]
    sizes = {t.get_fontsize() for t in ax.get_legend().get_texts()} | {t.get_fontsize() for t in ax.get_xticklabels()}
    assert len(sizes) == 1, sizes


def test_a_studys_default_seed_is_zero_on_runs_whose_resamples_differ_by_seed():
    """With seven distinct values the bootstrap's percentiles move with the seed, so the default is visible."""
    vals = [1e-3, 2e-3, 3.5e-3, 4e-3, 6e-3, 9e-3, 1.3e-2]
    base = study(_records({"a": vals}), ["rms_error_m"])
    assert study(_records({"a": vals}), ["rms_error_m"], seed=0) == base
    assert study(_records({"a": vals}), ["rms_error_m"], seed=1) != base
