"""Comparison metrics per controller and per leg (``docs/physics.md``, "Metrics").

All metrics are taken after a transient window (the scenario's ``transient``):

- ``rms_error_m``, ``peak_error_m``: leg tracking error ``e = l - l_d`` (mean over legs; per leg too);
- ``rms_pose_error``: pose error, translation [m] and rotation [rad];
- ``chattering_tv``: total variation of the command per second, ``sum |u_k+1 - u_k| / T`` [V/s];
- ``hf_fraction``: fraction of the command's energy (mean removed) above 10 Hz;
- ``error_hf_fraction``: the same of the leg error: an oscillation of the legs themselves (an oil
  column the loop excites) that a command dominated by the motion's own energy does not show;
- perturbation estimation, for controllers that estimate it, against ``Psi_bar_k``, the exact
  mean of ``Psi`` over the control interval ``[t_k, t_k+1]`` (what a sampled estimator can know;
  :func:`~stewart_pin.model.nominal.interval_mean_perturbation`), the estimate at ``t_k`` being
  compared with the last finished interval's mean ``Psi_bar_{k-1}``:

  - ``psi_nrmse``: ``RMS(Psi^_k - Psi_bar_{k-1}) / RMS(Psi_bar)``;
  - ``psi_skill``: the same error per leg divided by that leg's standard deviation of ``Psi_bar``,
    mean over legs (a perfect constant estimate scores about 1; lower is better);
  - ``psi_nrmse_raw``: ``RMS(Psi^ - Psi) / RMS(Psi)`` against the raw sample of ``Psi`` at ``t_k``;
  - ``psi_convergence_s``: first time after which the RMS of ``Psi^_k - Psi_bar_{k-1}`` over a
    sliding 0.5 s window (all legs) stays below 20 % of ``RMS(Psi_bar)`` (counted from t = 0);
    ``None`` when it never settles (``psi_nrmse`` is ``None`` only without an estimator);
- ``x1_err_rms_m``, ``x2_err_rms``: observer errors, where reported;
- ``peak_command_v``, ``saturation_s``: largest ``|u|`` and time at the valve limit.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from stewart_pin.errors import InputError
from stewart_pin.model.nominal import NominalModel, interval_mean_perturbation
from stewart_pin.simulation.results import SimulationResult

__all__ = [
    "Metric",
    "MetricRegistry",
    "default_metrics",
    "rms",
    "total_variation_rate",
    "high_frequency_fraction",
    "convergence_time",
    "estimation_metrics",
    "metrics",
    "tracking_rms",
]


def rms(x: np.ndarray, axis: int | None = 0) -> np.ndarray:
    """Root mean square along ``axis``."""
    return np.sqrt(np.mean(np.square(x), axis=axis))


def total_variation_rate(u: np.ndarray, dt: float) -> np.ndarray:
    """``sum_k |u_k+1 - u_k|`` divided by the span ``(n - 1) dt`` [units/s], per column."""
    return np.abs(np.diff(u, axis=0)).sum(axis=0) / ((u.shape[0] - 1) * dt)


def high_frequency_fraction(u: np.ndarray, dt: float, cutoff: float = 10.0) -> np.ndarray:
    """Fraction of the (mean-removed) signal energy above ``cutoff`` [Hz], per column."""
    x = u - u.mean(axis=0)
    P = np.abs(np.fft.rfft(x, axis=0)) ** 2
    f = np.fft.rfftfreq(u.shape[0], dt)
    total = P.sum(axis=0)
    return np.where(total > 0, P[f > cutoff].sum(axis=0) / np.where(total > 0, total, 1.0), 0.0)


def convergence_time(t: np.ndarray, err: np.ndarray, threshold: float, window: float = 0.5) -> float | None:
    """First time after which the windowed RMS of ``err`` (all legs) stays below ``threshold``.

    The window ends at each sample and spans ``window`` seconds (shorter at the
    start); ``None`` if it never settles.
    """
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    w = max(1, int(round(window / dt)))
    sq = np.mean(np.square(err), axis=1)
    csum = np.concatenate([[0.0], np.cumsum(sq)])
    idx = np.arange(1, len(t) + 1)
    lo = np.maximum(idx - w, 0)
    windowed = np.sqrt((csum[idx] - csum[lo]) / (idx - lo))
    bad = windowed > threshold
    if not bad.any():
        return float(t[0])
    last = int(np.nonzero(bad)[0][-1])
    return None if last + 1 >= len(t) else float(t[last + 1])


def estimation_metrics(res: SimulationResult, transient: float) -> dict[str, Any] | None:
    """``psi_nrmse``, ``psi_skill``, ``psi_nrmse_raw``, ``psi_convergence_s`` and per-leg figures, or ``None``.

    ``None`` when the run has no estimate (``psi_hat``), no recorded ``Psi``, or no nominal model in its metadata.
    A figure whose unit is zero (no perturbation after the transient, or a leg whose ``Psi_bar``
    does not vary at all) is ``None`` too: there is nothing to estimate it against. ``psi_skill``
    is then the mean over the legs that have one.
    """
    psi_hat = res.internals.get("psi_hat")
    nom = res.meta.get("nominal")
    if psi_hat is None or res.psi is None or not nom or len(res) < 3:
        return None
    nominal = NominalModel(nom["M_TL"], nom["C_TL"], nom["K_sv"], nom.get("source", "given"))
    dt = float(res.meta["dt"])
    bar = interval_mean_perturbation(nominal, res.u_applied, res.l, res.ld, dt)  # (n - 1, 6): [t_k, t_k+1]
    err = psi_hat[1:] - bar  # the estimate at t_k against the interval that ended at t_k
    keep = res.t[1:] >= transient
    if keep.sum() < 2:
        return None
    ref = float(rms(bar[keep], None))
    leg_err, leg_ref, leg_std = rms(err[keep]), rms(bar[keep]), np.std(bar[keep], axis=0)
    skill = [float(e / s) if s > 0 else None for e, s in zip(leg_err, leg_std, strict=True)]
    defined = [x for x in skill if x is not None]
    raw_keep = res.t >= transient
    raw_ref = float(rms(res.psi[raw_keep], None))
    return {
        "psi_nrmse": float(rms(err[keep], None) / ref) if ref > 0 else None,
        "psi_skill": float(np.mean(defined)) if defined else None,
        "psi_nrmse_raw": float(rms((psi_hat - res.psi)[raw_keep], None) / raw_ref) if raw_ref > 0 else None,
        "psi_convergence_s": convergence_time(res.t[1:], err, 0.2 * ref) if ref > 0 else None,
        "per_leg": {
            "psi_nrmse": [float(e / r) if r > 0 else None for e, r in zip(leg_err, leg_ref, strict=True)],
            "psi_skill": skill,
        },
    }


def tracking_rms(res: SimulationResult, transient: float) -> float:
    """``rms_error_m``: RMS of the leg error ``e = l - l_d`` after ``transient`` [s], mean over legs [m]."""
    return float(rms(res.leg_error[res.t >= transient]).mean())


def metrics(
    res: SimulationResult, transient: float, u_max: float | None = None, registry: MetricRegistry | None = None
) -> dict[str, Any]:
    """The metrics of one run (JSON-ready; per-leg lists under ``per_leg``).

    ``u_max`` [V]: the valve limit for ``saturation_s`` (default: the rig's, recorded in the run's
    metadata; ``saturation_s`` is ``None`` when neither is known). ``registry``: whose
    metrics with a ``compute`` function are added (default: :data:`default_metrics`).
    """
    dt = float(res.meta["dt"])
    if u_max is None:
        u_max = res.meta.get("u_max")
    keep = res.t >= transient
    e = res.leg_error[keep]
    u = res.u[keep]
    pose_err = (res.q - res.q_ref)[keep]
    out: dict[str, Any] = {
        "rms_error_m": tracking_rms(res, transient),
        "peak_error_m": float(np.abs(e).max()),
        "rms_pose_error": {
            "translation_m": float(rms(np.linalg.norm(pose_err[:, :3], axis=1), None)),
            "rotation_rad": float(rms(np.linalg.norm(pose_err[:, 3:], axis=1), None)),
        },
        "chattering_tv": float(total_variation_rate(u, dt).mean()),
        "hf_fraction": float(high_frequency_fraction(u, dt).mean()),
        "error_hf_fraction": float(high_frequency_fraction(e, dt).mean()),
        "peak_command_v": float(np.abs(res.u).max()),
        "saturation_s": None
        if u_max is None
        else float(np.sum(np.any(np.abs(res.u_applied) >= u_max * (1 - 1e-12), axis=1)) * dt),
        "psi_nrmse": None,
        "psi_skill": None,
        "psi_nrmse_raw": None,
        "psi_convergence_s": None,
        "psi_gravity_share": res.meta.get("psi_gravity_share"),
        "x1_err_rms_m": None,
        "x2_err_rms": None,
        "per_leg": {
            "rms_error_m": rms(e).tolist(),
            "peak_error_m": np.abs(e).max(axis=0).tolist(),
            "chattering_tv": total_variation_rate(u, dt).tolist(),
            "error_hf_fraction": high_frequency_fraction(e, dt).tolist(),
        },
    }
    est = estimation_metrics(res, transient)
    if est is not None:
        per_leg = est.pop("per_leg")
        out.update(est)
        out["per_leg"].update(per_leg)
    for key, name in (("x1_err", "x1_err_rms_m"), ("x2_err", "x2_err_rms")):
        if key in res.internals:
            out[name] = float(rms(res.internals[key][keep], None))
    for m in registry if registry is not None else default_metrics:
        if m.compute is not None:  # a metric declared with its own function (a user's)
            value = m.compute(res, transient)
            out[m.key] = None if value is None else float(value)
    return out


# ------------------------------------------------------------------ declarations
@dataclass(frozen=True)
class Metric:
    """A metric, declared once: every table, sweep summary and anchor reads it from here.

    Attributes:
        key: Its name in the metrics dict and the JSON (``rms_error_m``).
        header: Column heading of the comparison table (``None``: not a column).
        unit: SI unit of the value (``""``: dimensionless).
        description: One line for the report and the docs.
        scale: Factor from the value to the table's cell (``1e3``: metres shown as mm).
        spec: Format of the cell (``".3f"``).
        width: Column width [characters].
        summary: Whether a sweep's ``summary.csv`` has a column of it.
        rerun_tolerance: ``(relative, absolute floor)`` within which a rerun on another machine
            must reproduce an anchored value (``None``: not anchored).
        compute: ``compute(result, transient) -> float | None`` for a metric that is not among
            :func:`metrics`' own (a user's); ``None`` for the built-ins.
        cell: ``cell(metrics_of_a_run) -> str`` for a cell that is not the scaled value.
    """

    key: str
    header: str | None
    unit: str
    description: str
    scale: float = 1.0
    spec: str = ".3f"
    width: int = 9
    summary: bool = False
    rerun_tolerance: tuple[float, float] | None = None
    compute: Callable[[SimulationResult, float], float | None] | None = None
    cell: Callable[[dict[str, Any]], str] | None = None

    def __post_init__(self) -> None:
        """Check the key and the layout."""
        if not self.key or not self.key.isidentifier():
            raise InputError("metric.key", f"must be an identifier, got {self.key!r}")
        if self.header is not None and self.width < len(self.header):
            raise InputError(f"metric {self.key}.width", f"{self.width} is narrower than the header {self.header!r}")

    def format(self, m: dict[str, Any]) -> str:
        """The table cell of this metric for one run's metrics (``-`` for ``None``)."""
        if self.cell is not None:
            return self.cell(m)
        v = m.get(self.key)
        return "-" if v is None else format(v * self.scale, self.spec)


class MetricRegistry:
    """The declared metrics, in table order."""

    def __init__(self) -> None:
        """Empty registry."""
        self._metrics: dict[str, Metric] = {}

    def register(self, metric: Metric, *, replace: bool = False) -> Metric:
        """Add a metric (``replace=True`` to overwrite one of the same key); returns it."""
        if not isinstance(metric, Metric):
            raise InputError("metric", f"must be a Metric, got {metric!r}")
        if metric.key in self._metrics and not replace:
            raise InputError("metric", f"a metric named {metric.key!r} is already registered (pass replace=True)")
        self._metrics[metric.key] = metric
        return metric

    def unregister(self, key: str) -> None:
        """Remove a metric (a test's or a script's own)."""
        self._metrics.pop(key, None)

    def get(self, key: str) -> Metric:
        """The metric declared as ``key``."""
        try:
            return self._metrics[key]
        except KeyError:
            raise InputError("metric", f"unknown metric {key!r}; known: {', '.join(self._metrics)}") from None

    def keys(self) -> list[str]:
        """Every key, in table order."""
        return list(self._metrics)

    def columns(self) -> list[Metric]:
        """The comparison table's columns."""
        return [m for m in self._metrics.values() if m.header is not None]

    def summary_keys(self) -> list[str]:
        """The columns of a sweep's summary."""
        return [m.key for m in self._metrics.values() if m.summary]

    def tolerances(self) -> dict[str, tuple[float, float]]:
        """Key -> rerun tolerance of the anchored metrics."""
        return {k: m.rerun_tolerance for k, m in self._metrics.items() if m.rerun_tolerance is not None}

    def __iter__(self) -> Iterator[Metric]:
        return iter(list(self._metrics.values()))

    def __contains__(self, key: object) -> bool:
        return key in self._metrics


def _convergence_cell(m: dict[str, Any]) -> str:
    """``-`` without an estimator, ``never`` for an estimate that never settled, else the time [s]."""
    if m.get("psi_nrmse") is None:
        return "-"
    return "never" if m.get("psi_convergence_s") is None else format(m["psi_convergence_s"], ".2f")


def _builtin_metrics() -> MetricRegistry:
    """The metrics :func:`metrics` computes, with their table layout and rerun tolerances.

    Rerun tolerances: runs are seeded and deterministic, so on one machine a rerun is
    bit-identical; the tolerance is for other machines, whose numpy/BLAS may order sums
    differently (1e-12 differences that a well-damped closed loop does not amplify). 2 % is
    far below what any planted controller bug moves (20-140 %); the floors keep figures near
    zero (0.003 of energy above 10 Hz) from failing on noise.
    """
    r = MetricRegistry()
    for m in (
        Metric("rms_error_m", "RMS e [mm]", "m", "RMS leg tracking error after the transient, mean over legs",
               1e3, ".3f", 10, True, (0.02, 1e-6)),
        Metric("peak_error_m", "peak e [mm]", "m", "largest |leg error| after the transient",
               1e3, ".3f", 11, True, (0.02, 2e-6)),
        Metric("chattering_tv", "TV u [V/s]", "V/s", "total variation of the command per second, mean over legs",
               1.0, ".2f", 11, True, (0.02, 0.05)),
        Metric("hf_fraction", "u>10Hz", "", "fraction of the command's energy (mean removed) above 10 Hz",
               1.0, ".3f", 7, False, (0.02, 0.002)),
        Metric("error_hf_fraction", None, "", "fraction of the leg error's energy (mean removed) above 10 Hz: the legs' own oscillation"),
        Metric("psi_nrmse", "Psi NRMSE", "", "RMS(Psi^_k - Psi_bar_k-1) / RMS(Psi_bar)",
               1.0, ".3f", 9, True, (0.02, 0.003)),
        Metric("psi_skill", "Psi skill", "", "the same error per leg over that leg's std of Psi_bar (a constant: about 1)",
               1.0, ".3f", 9, False, (0.02, 0.005)),
        Metric("psi_nrmse_raw", "raw NRMSE", "", "RMS(Psi^ - Psi) / RMS(Psi) against the raw sample at t_k",
               1.0, ".3f", 9, False, (0.02, 0.003)),
        Metric("psi_convergence_s", "Psi conv [s]", "s", "time after which the windowed estimation error stays below 20 %",
               1.0, ".2f", 12, cell=_convergence_cell),
        Metric("peak_command_v", "peak u [V]", "V", "largest |u|", 1.0, ".2f", 10),
        Metric("psi_gravity_share", "Psi grav", "", "RMS of the static load G~(q) over RMS of Psi: how much of the perturbation is gravity",
               1.0, ".2f", 8, True, (0.02, 0.005)),
        Metric("saturation_s", None, "s", "time at the valve limit"),
        Metric("x1_err_rms_m", None, "m", "RMS of the observer's position error, where reported"),
        Metric("x2_err_rms", None, "m/s", "RMS of the observer's velocity error, where reported"),
    ):  # fmt: skip
        r.register(m)
    return r


#: The declared metrics: the built-ins; a metric registered here reaches compare, sweep and the report.
default_metrics = _builtin_metrics()
