"""Comparison metrics per controller and per leg (``docs/physics.md``, "Metrics").

All metrics are taken after a transient window (the scenario's ``transient``):

- ``rms_error_m``, ``peak_error_m``: leg tracking error ``e = l - l_d`` (mean over legs; per leg too);
- ``rms_pose_error``: pose error, translation [m] and rotation [rad];
- ``chattering_tv``: total variation of the command per second, ``sum |u_k+1 - u_k| / T`` [V/s];
- ``hf_fraction``: fraction of the command's energy (mean removed) above 10 Hz;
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

from typing import Any

import numpy as np

from stewart_pin.simulation.results import SimulationResult

__all__ = [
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
    """
    from stewart_pin.model.nominal import NominalModel, interval_mean_perturbation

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
    skill = rms(err[keep]) / np.maximum(np.std(bar[keep], axis=0), 1e-12)
    raw_keep = res.t >= transient
    return {
        "psi_nrmse": float(rms(err[keep], None) / ref),
        "psi_skill": float(skill.mean()),
        "psi_nrmse_raw": float(rms((psi_hat - res.psi)[raw_keep], None) / rms(res.psi[raw_keep], None)),
        "psi_convergence_s": convergence_time(res.t[1:], err, 0.2 * ref),
        "per_leg": {"psi_nrmse": (rms(err[keep]) / rms(bar[keep])).tolist(), "psi_skill": skill.tolist()},
    }


def tracking_rms(res: SimulationResult, transient: float) -> float:
    """``rms_error_m``: RMS of the leg error ``e = l - l_d`` after ``transient`` [s], mean over legs [m]."""
    return float(rms(res.leg_error[res.t >= transient]).mean())


def metrics(res: SimulationResult, transient: float, u_max: float | None = None) -> dict[str, Any]:
    """The metrics of one run (JSON-ready; per-leg lists under ``per_leg``).

    ``u_max`` [V]: the valve limit for ``saturation_s`` (default: the rig's, recorded in the run's
    metadata; ``saturation_s`` is ``None`` when neither is known).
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
        "peak_command_v": float(np.abs(res.u).max()),
        "saturation_s": None
        if u_max is None
        else float(np.sum(np.any(np.abs(res.u_applied) >= u_max * (1 - 1e-12), axis=1)) * dt),
        "psi_nrmse": None,
        "psi_skill": None,
        "psi_nrmse_raw": None,
        "psi_convergence_s": None,
        "x1_err_rms_m": None,
        "x2_err_rms": None,
        "per_leg": {
            "rms_error_m": rms(e).tolist(),
            "peak_error_m": np.abs(e).max(axis=0).tolist(),
            "chattering_tv": total_variation_rate(u, dt).tolist(),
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
    return out
