"""Statistics of a Monte-Carlo study that carry their uncertainty.

For each controller and metric of a sweep's records: the mean, the standard deviation and the
5th, 50th and 95th percentiles, each with a bootstrap confidence interval (``scipy.stats.bootstrap``,
BCa, seeded: the same records give the same intervals), the failure rate with its Wilson interval
(``scipy.stats.binomtest``), and, when given, the metric's numerical sensitivity: how much it
moves when a sample of the runs is repeated at twice the integrator's steps (a chattering loop's
RMS is known to move by tens of percent with the step count, so a difference between
controllers smaller than that is not a result).

:func:`study` computes them, :func:`write_study` writes ``monte_carlo.json``, ``monte_carlo.md``
and ``monte_carlo.png``, :meth:`Study.to_dataframe` gives a pandas table.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from stewart_pin.atomic import atomic_path, atomic_write
from stewart_pin.errors import InputError
from stewart_pin.lazy import lazy_module
from stewart_pin.simulation.results import optional_module

from .metrics import default_metrics
from .runs import build
from .scenario import scenario_from_dict
from .sweep import run_batch

sps = lazy_module("scipy.stats")  # imported at its first use (stewart_pin.lazy)

__all__ = [
    "Interval",
    "MetricStatistics",
    "Study",
    "study",
    "sensitivity",
    "write_study",
    "study_figure",
    "mean_interval",
    "QUANTILES",
]

#: The percentiles reported for every metric.
QUANTILES = (0.05, 0.5, 0.95)

#: Bootstrap resamples per interval: the interval's own Monte-Carlo error is then below 1 % of its width.
RESAMPLES = 2000


@dataclass(frozen=True)
class Interval:
    """An estimate and its confidence interval.

    Attributes:
        value: The estimate (``nan`` with no data).
        low: Lower end of the interval.
        high: Upper end of the interval.
    """

    value: float
    low: float
    high: float

    def covers(self, x: float) -> bool:
        """Whether ``x`` lies in the interval."""
        return bool(self.low <= x <= self.high)


@dataclass(frozen=True)
class MetricStatistics:
    """One metric of one controller over the completed runs of a study.

    Attributes:
        metric: The metric's key (``rms_error_m``), in its SI unit.
        n: Completed runs with a value.
        mean: The mean with its interval.
        std: The sample standard deviation (``ddof = 1``).
        quantiles: Percentile (``0.05``) -> its value and interval.
        sensitivity: The median and the largest relative change of the metric at twice the
            integrator's steps over the repeated sample, or ``None`` if not measured.
    """

    metric: str
    n: int
    mean: Interval
    std: float
    quantiles: dict[float, Interval]
    sensitivity: tuple[float, float] | None = None


@dataclass(frozen=True)
class Study:
    """The statistics of a Monte-Carlo study, controller by controller.

    Attributes:
        level: Confidence level of every interval.
        runs: Controller -> runs in the study.
        failed: Controller -> runs that stopped early (or whose metrics could not be computed).
        failure_rate: Controller -> the failure rate with its Wilson interval.
        metrics: Controller -> metric key -> :class:`MetricStatistics`.
        sensitivity_runs: Controller -> runs repeated at twice the steps (0: not measured).
    """

    level: float
    runs: dict[str, int]
    failed: dict[str, int]
    failure_rate: dict[str, Interval]
    metrics: dict[str, dict[str, MetricStatistics]]
    sensitivity_runs: dict[str, int] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """Plain data (the quantiles keyed by their percent, ``"p5"``)."""

        def ms(m: MetricStatistics) -> dict[str, Any]:
            d = asdict(m)
            d["quantiles"] = {f"p{round(q * 100)}": asdict(v) for q, v in m.quantiles.items()}
            d["sensitivity"] = None if m.sensitivity is None else {"median": m.sensitivity[0], "max": m.sensitivity[1]}
            return d

        return {
            "level": self.level,
            "runs": self.runs,
            "failed": self.failed,
            "failure_rate": {c: asdict(v) for c, v in self.failure_rate.items()},
            "sensitivity_runs": self.sensitivity_runs,
            "metrics": {c: {k: ms(m) for k, m in ms_.items()} for c, ms_ in self.metrics.items()},
        }

    def to_dataframe(self) -> Any:
        """One row per controller and metric: n, mean and its interval, std, the percentiles, the sensitivity."""
        pd = optional_module("pandas", "pandas")
        rows = []
        for c, ms_ in self.metrics.items():
            for k, m in ms_.items():
                row: dict[str, Any] = {"controller": c, "metric": k, "n": m.n, "failure_rate": self.failure_rate[c].value,
                                       "mean": m.mean.value, "mean_low": m.mean.low, "mean_high": m.mean.high, "std": m.std}  # fmt: skip
                for q, v in m.quantiles.items():
                    p = f"p{round(q * 100)}"
                    row.update({p: v.value, f"{p}_low": v.low, f"{p}_high": v.high})
                row["sensitivity_median"] = None if m.sensitivity is None else m.sensitivity[0]
                row["sensitivity_max"] = None if m.sensitivity is None else m.sensitivity[1]
                rows.append(row)
        return pd.DataFrame(rows).set_index(["controller", "metric"])

    def text(self) -> str:
        """A plain-text table: each metric's mean [interval], median and 95th percentile, and the failures."""
        pct = round(self.level * 100)
        lines = [f"Monte-Carlo statistics ({pct} % bootstrap intervals; sensitivity: change at twice the RK4 steps)"]
        for c, ms_ in self.metrics.items():
            fr = self.failure_rate[c]
            lines.append(f"{c}: {self.runs[c]} runs, {self.failed[c]} failed "
                         f"({fr.value * 100:.1f} %, interval {fr.low * 100:.1f}-{fr.high * 100:.1f} %)")  # fmt: skip
            for k, m in ms_.items():
                scale = default_metrics.get(k).scale if k in default_metrics else 1.0
                unit = {1e3: "mm"}.get(scale, default_metrics.get(k).unit if k in default_metrics else "")
                p50, p95 = m.quantiles.get(0.5), m.quantiles.get(0.95)
                sens = (
                    ""
                    if m.sensitivity is None
                    else f"  sensitivity {m.sensitivity[0] * 100:.2g} % (max {m.sensitivity[1] * 100:.2g} %)"
                )
                lines.append(
                    f"  {k:<20} mean {m.mean.value * scale:.4g} [{m.mean.low * scale:.4g}, {m.mean.high * scale:.4g}] "
                    f"median {p50.value * scale if p50 else math.nan:.4g} p95 {p95.value * scale if p95 else math.nan:.4g} {unit}{sens}"
                )  # fmt: skip
        return "\n".join(lines)


def _interval(values: np.ndarray, statistic: Any, level: float, seed: int) -> Interval:
    """The statistic of ``values`` and its BCa bootstrap interval (percentile where BCa is undefined)."""
    value = float(statistic(values))
    if values.shape[0] < 2 or float(np.ptp(values)) == 0.0:  # no spread: the interval is the value itself
        return Interval(value, value, value)
    for method in ("BCa", "percentile"):
        res = sps.bootstrap((values,), statistic, n_resamples=RESAMPLES, confidence_level=level, method=method,
                            rng=np.random.default_rng(seed), vectorized=True)  # fmt: skip
        low, high = float(res.confidence_interval.low), float(res.confidence_interval.high)
        if math.isfinite(low) and math.isfinite(high):
            return Interval(value, min(low, value), max(high, value))
    return Interval(value, math.nan, math.nan)  # pragma: no cover - both methods degenerate


def _quantile(q: float) -> Any:
    def f(x: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.quantile(x, q, axis=axis)

    return f


def mean_interval(values: Any, level: float = 0.95, seed: int = 0) -> Interval:
    """The mean of ``values`` with its bootstrap interval at ``level``."""
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or x.shape[0] == 0 or not np.isfinite(x).all():
        raise InputError("values", "must be a non-empty 1-D array of finite numbers")
    return _interval(x, lambda v, axis=-1: np.mean(v, axis=axis), level, seed)


def study(
    records: list[dict[str, Any]],
    metrics: list[str] | None = None,
    *,
    level: float = 0.95,
    seed: int = 0,
    sensitivity_records: list[dict[str, Any]] | None = None,
) -> Study:
    """The statistics of a sweep's ``records`` (from :func:`~.sweep.sweep`), per controller.

    Args:
        records: The sweep's records (each with ``controller``, ``status``, ``metrics``).
        metrics: Metric keys (default: the sweep summary's columns).
        level: Confidence level of the intervals, in (0, 1).
        seed: Seed of the bootstrap resampling.
        sensitivity_records: The same runs repeated at twice the steps (:func:`sensitivity`), matched by key.
    """
    if not (isinstance(level, float) and 0.0 < level < 1.0):
        raise InputError("level", f"must be a confidence level in (0, 1), got {level!r}")
    if not records:
        raise InputError("records", "a study needs at least one run")
    keys = metrics if metrics is not None else default_metrics.summary_keys()
    again = {r["key"]: r for r in (sensitivity_records or [])}
    runs: dict[str, int] = {}
    failed: dict[str, int] = {}
    rates: dict[str, Interval] = {}
    out: dict[str, dict[str, MetricStatistics]] = {}
    repeated: dict[str, int] = {}
    for c in sorted({r["controller"] for r in records}):
        mine = [r for r in records if r["controller"] == c]
        ok = [r for r in mine if r.get("status") == "completed" and r.get("metrics")]
        runs[c], failed[c] = len(mine), len(mine) - len(ok)
        ci = sps.binomtest(failed[c], len(mine)).proportion_ci(confidence_level=level, method="wilson")
        rates[c] = Interval(failed[c] / len(mine), float(ci.low), float(ci.high))
        pairs = [(r, again[r["key"]]) for r in ok if r["key"] in again and again[r["key"]].get("metrics")]
        repeated[c] = len(pairs)
        out[c] = {}
        for k in keys:
            vals = np.array([r["metrics"][k] for r in ok if r["metrics"].get(k) is not None], dtype=float)
            vals = vals[np.isfinite(vals)]
            if vals.shape[0] == 0:
                continue
            mean = _interval(vals, lambda v, axis=-1: np.mean(v, axis=axis), level, seed)
            qs = {q: _interval(vals, _quantile(q), level, seed) for q in QUANTILES}
            sens = None
            changes = [abs(b["metrics"][k] - a["metrics"][k]) / abs(a["metrics"][k]) for a, b in pairs
                       if a["metrics"].get(k) and b["metrics"].get(k) is not None]  # fmt: skip
            if changes:
                sens = (float(np.median(changes)), float(np.max(changes)))
            std = float(np.std(vals, ddof=1)) if vals.shape[0] > 1 else 0.0
            out[c][k] = MetricStatistics(k, int(vals.shape[0]), mean, std, qs, sens)
    return Study(level, runs, failed, rates, out, repeated)


def sensitivity(records: list[dict[str, Any]], per_controller: int, factor: int = 2) -> list[dict[str, Any]]:
    """The first ``per_controller`` completed runs of each controller again at ``factor`` times the RK4 steps.

    Each run is repeated with its scenario's ``steps_per_sample`` set to ``factor`` times what its
    plant takes for it (``"auto"`` resolved on the run's own rig); the records come back in the
    order of the sample (for :func:`study`'s ``sensitivity_records``).
    """
    if not (isinstance(per_controller, int) and per_controller >= 0 and isinstance(factor, int) and factor >= 2):
        raise InputError("sensitivity", "give a whole number of runs >= 0 and a whole factor >= 2")
    picked: list[dict[str, Any]] = []
    for c in sorted({r["controller"] for r in records}):
        done = [r for r in records if r["controller"] == c and r.get("status") == "completed"]
        picked.extend(done[:per_controller])
    specs = []
    for r in picked:
        s = scenario_from_dict(r["scenario"], r["key"])
        steps = s.steps_per_sample if s.steps_per_sample != "auto" else build(s).plant.steps_per_sample(s.dt)
        specs.append({**{k: r[k] for k in ("key", "controller", "params")},
                      "scenario": {**r["scenario"], "steps_per_sample": factor * int(steps)}})  # fmt: skip
    return run_batch(specs) if specs else []


def write_study(st: Study, out: str | Path, metric: str = "rms_error_m") -> dict[str, str]:
    """``monte_carlo.json``, ``monte_carlo.md`` and ``monte_carlo.png`` (``metric``'s spread per controller) in ``out``."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write(folder / "monte_carlo.json", json.dumps(st.to_json(), indent=1))
    atomic_write(folder / "monte_carlo.md", "# Monte-Carlo statistics\n\n```\n" + st.text() + "\n```\n")
    files = {"json": "monte_carlo.json", "report": "monte_carlo.md"}
    fig = study_figure(st, metric)
    if fig is not None:
        with atomic_path(folder / "monte_carlo.png", suffix=".png") as tmp:
            fig.savefig(tmp, dpi=100, format="png")
        files["figure"] = "monte_carlo.png"
    return files


def study_figure(st: Study, metric: str = "rms_error_m") -> Figure | None:
    """``metric``'s spread per controller: the 5-95 % band of the runs, the median, the mean with its interval.

    ``None`` if no controller has the metric. Values in the table's unit (mm for lengths).
    """
    have = [c for c in st.metrics if metric in st.metrics[c]]
    if not have:
        return None
    scale = default_metrics.get(metric).scale if metric in default_metrics else 1.0
    fig = Figure(figsize=(max(4.0, 1.2 * len(have) + 2), 4))
    ax = fig.subplots()
    for i, c in enumerate(have):
        m = st.metrics[c][metric]
        lo, mid, hi = (m.quantiles[p].value * scale for p in QUANTILES)
        ax.plot([i, i], [lo, hi], color="0.6", lw=6, solid_capstyle="butt", label="5-95 % of runs" if i == 0 else None)
        mean = m.mean.value * scale
        err = [[mean - m.mean.low * scale], [m.mean.high * scale - mean]]
        ax.errorbar([i], [mean], yerr=err, fmt="o", color="k", capsize=4,
                    label=f"mean, {round(st.level * 100)} % interval" if i == 0 else None)  # fmt: skip
        ax.plot([i], [mid], "_", color="C3", ms=16, mew=2, label="median" if i == 0 else None)
    ax.set_xlim(-0.6, len(have) - 0.4)
    ax.set_xticks(range(len(have)), [f"{c}\n{st.failed[c]}/{st.runs[c]} failed" for c in have], fontsize=8)
    unit = "mm" if scale == 1e3 else (default_metrics.get(metric).unit if metric in default_metrics else "")
    ax.set_ylabel(f"{metric} [{unit}]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.subplots_adjust(left=0.14, right=0.98, top=0.95, bottom=0.2)
    return fig
