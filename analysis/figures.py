"""Figures of a comparison, in the paper's layout (Fig. 5-14), controllers in their colours everywhere.

:func:`comparison_figures` returns matplotlib ``Figure`` objects (the object API:
no pyplot, the user's backend is never touched), to restyle, show in a notebook
or save; :func:`write_figures` saves them as PNG files.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from stewart_pin.atomic import atomic_path
from stewart_pin.model.nominal import NominalModel, interval_mean_perturbation
from stewart_pin.simulation.results import SimulationResult

from .palette import controller_colours

__all__ = ["FIGURES", "comparison_figures", "write_figures"]

#: Resolution of the PNG files [dots per inch].
DPI = 90

#: Colours of legs 1-6 inside one controller's panel (controllers keep theirs from :mod:`.palette`).
LEG_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]


def _title(ax, text, colour):  # noqa: ANN001, ANN202
    """A panel title in the controller's colour (the same as in the animation and the other figures)."""
    ax.set_title(text, fontsize=10, color=colour, y=1.0)


def _legs(ax, t, y, scale, ylabel, title):  # noqa: ANN001, ANN202
    for i in range(y.shape[1]):
        ax.plot(t, y[:, i] * scale, lw=0.9, color=LEG_COLOURS[i % 6], label=f"leg {i + 1}")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10, y=1.0)
    ax.grid(alpha=0.3)


def _figure(rows: int, cols: int, size: tuple[float, float]) -> tuple[Any, Any]:
    """A figure and its axes grid, laid out by fixed margins (``tight_layout`` costs most of a figure's time)."""
    fig = Figure(figsize=size)
    axs = fig.subplots(rows, cols, sharex=True, squeeze=False)
    h = size[1]
    fig.subplots_adjust(
        left=0.08, right=0.98, top=1 - 0.35 / h, bottom=0.5 / h, hspace=0.45 / max(h / rows, 0.5), wspace=0.25
    )
    return fig, axs


def reference_figure(results: dict[str, SimulationResult]) -> Any:
    """Reference leg positions and velocities (the paper's Fig. 5-6)."""
    r0 = next(iter(results.values()))
    fig, axs = _figure(2, 1, (8, 6))
    axs = axs[:, 0]
    _legs(axs[0], r0.t, r0.l_ref - r0.l_ref[0], 1e3, "l_d - l_d(0) [mm]", "Reference leg positions (Fig. 5)")
    _legs(axs[1], r0.t, r0.ld_ref, 1e3, "ld_d [mm/s]", "Reference leg velocities (Fig. 6)")
    axs[0].legend(ncol=6, fontsize=7, loc="upper right")
    axs[1].set_xlabel("t [s]")
    return fig


def tracking_figure(results: dict[str, SimulationResult]) -> Any:
    """Leg position and velocity errors per controller (Fig. 7-10)."""
    n = len(results)
    colours = controller_colours(results)
    fig, axs = _figure(n, 2, (11, 2.3 * n + 0.6))
    for row, (name, r) in enumerate(results.items()):
        _legs(axs[row, 0], r.t, r.leg_error, 1e3, "e [mm]", f"{name}: leg position error (Fig. 7/9)")
        _legs(axs[row, 1], r.t, r.ld - r.ld_ref, 1e3, "de/dt [mm/s]", f"{name}: leg velocity error (Fig. 8/10)")
        for ax in axs[row]:
            _title(ax, ax.get_title(), colours[name])
    axs[0, 0].legend(ncol=6, fontsize=7, loc="upper right")
    for ax in axs[-1]:
        ax.set_xlabel("t [s]")
    return fig


def error_envelope_figure(results: dict[str, SimulationResult]) -> Any:
    """The worst leg's ``|e|`` against time, one line per controller in its colour (log scale)."""
    colours = controller_colours(results)
    fig = Figure(figsize=(9, 3.6))
    ax = fig.subplots()
    fig.subplots_adjust(left=0.1, right=0.98, top=0.9, bottom=0.15)
    for name, r in results.items():
        ax.semilogy(
            r.t, np.maximum(np.abs(r.leg_error).max(axis=1) * 1e3, 1e-6), lw=0.9, color=colours[name], label=name
        )
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max_i |e_i| [mm]")
    ax.set_title("Worst leg error per controller", fontsize=10, y=1.0)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncol=min(len(results), 6))
    return fig


def _estimators(results: dict[str, SimulationResult]) -> dict[str, SimulationResult]:
    return {k: r for k, r in results.items() if "psi_hat" in r.internals and r.psi is not None}


def estimation_figure(results: dict[str, SimulationResult]) -> Any:
    """Observer estimation errors of the controllers with an estimator (Fig. 11-12), or ``None``."""
    est = _estimators(results)
    if not est:
        return None
    m = len(est)
    colours = controller_colours(results)
    fig, axs = _figure(m, 2, (11, 2.3 * m + 0.6))
    for row, (name, r) in enumerate(est.items()):
        if "x1_err" in r.internals:
            _legs(
                axs[row, 0], r.t, r.internals["x1_err"], 1e3, "x~1 [mm]", f"{name}: estimation position error (Fig. 11)"
            )
        if "x2_err" in r.internals:
            _legs(
                axs[row, 1],
                r.t,
                r.internals["x2_err"],
                1e3,
                "x~2 [mm/s]",
                f"{name}: estimation velocity error (Fig. 12)",
            )
        for ax in axs[row]:
            _title(ax, ax.get_title(), colours[name])
    for ax in axs[-1]:
        ax.set_xlabel("t [s]")
    return fig


def _interval_means(r: SimulationResult) -> Any:
    """``Psi_bar`` of a run (its nominal model from the metadata), or ``None``."""
    nom = r.meta.get("nominal")
    if not nom or len(r) < 3:
        return None
    nominal = NominalModel(nom["M_TL"], nom["C_TL"], nom["K_sv"])
    return interval_mean_perturbation(nominal, r.u_applied, r.l, r.ld, float(r.meta["dt"]))


def perturbation_figure(results: dict[str, SimulationResult]) -> Any:
    """The perturbation of Eq. 22 and each estimate, per leg (Fig. 13-14), or ``None``.

    Black: ``Psi_bar``, the mean over each control interval (what a sampled
    estimator can know), drawn at the interval's end; grey behind it: the raw
    samples of ``Psi``; dashed: each estimate.
    """
    est = _estimators(results)
    if not est:
        return None
    colours = controller_colours(results)
    fig, axs = _figure(3, 2, (11, 7.5))
    r0 = next(iter(est.values()))
    bar = _interval_means(r0)
    for i, ax in enumerate(axs.ravel()):
        ax.plot(r0.t, r0.psi[:, i], color="0.6", lw=0.6, alpha=0.6, label="raw Psi at t_k")
        if bar is not None:
            ax.plot(r0.t[1:], bar[:, i], color="k", lw=1.3, label="Psi_bar, interval mean (Fig. 13)")
        for name, r in est.items():
            ax.plot(
                r.t,
                r.internals["psi_hat"][:, i],
                lw=0.9,
                ls="--",
                color=colours[name],
                label=f"{name} estimate (Fig. 14)",
            )
        ax.set_title(f"leg {i + 1}", fontsize=9, y=1.0)
        ax.set_ylabel("Psi [N]")
        ax.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=7)
    for ax in axs[-1]:
        ax.set_xlabel("t [s]")
    return fig


def estimation_spectra_figure(results: dict[str, SimulationResult]) -> Any:
    """Power spectrum of each estimator's error against ``Psi_bar`` (mean over legs): where in frequency it fails."""
    est = {k: r for k, r in _estimators(results).items() if _interval_means(r) is not None}
    if not est:
        return None

    colours = controller_colours(results)
    fig = Figure(figsize=(8, 4.2))
    ax = fig.subplots()
    fig.subplots_adjust(left=0.11, right=0.98, top=0.9, bottom=0.13)
    drawn = 0
    for name, r in est.items():
        err = r.internals["psi_hat"][1:] - _interval_means(r)
        err = err - err.mean(axis=0)
        dt = float(r.meta["dt"])
        f = np.fft.rfftfreq(err.shape[0], dt)
        P = (np.abs(np.fft.rfft(err, axis=0)) ** 2).mean(axis=1) * 2 * dt / err.shape[0]
        if not np.any(P[1:] > 0):  # an error that does not vary has no spectrum to draw on log axes
            continue
        ax.loglog(f[1:], P[1:], lw=0.9, color=colours[name], label=name)
        drawn += 1
    ax.set_xlabel("f [Hz]")
    ax.set_ylabel("error PSD [N^2/Hz]")
    ax.set_title("Spectrum of Psi^_k - Psi_bar_k-1, mean over legs", fontsize=10, y=1.0)
    ax.grid(alpha=0.3, which="both")
    if drawn:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no estimator's error varies: no spectrum", ha="center", va="center", transform=ax.transAxes)
    return fig


def commands_figure(results: dict[str, SimulationResult]) -> Any:
    """Valve commands per controller: chattering shows here."""
    n = len(results)
    colours = controller_colours(results)
    fig, axs = _figure(n, 1, (9, 1.9 * n + 0.6))
    for row, (name, r) in enumerate(results.items()):
        _legs(axs[row, 0], r.t, r.u, 1.0, "u [V]", f"{name}: valve commands")
        _title(axs[row, 0], axs[row, 0].get_title(), colours[name])
    axs[0, 0].legend(ncol=6, fontsize=7, loc="upper right")
    axs[-1, 0].set_xlabel("t [s]")
    return fig


#: The comparison's figures, by key, in report order.
FIGURES = {
    "reference": reference_figure,
    "tracking_errors": tracking_figure,
    "error_envelopes": error_envelope_figure,
    "estimation_errors": estimation_figure,
    "perturbation": perturbation_figure,
    "estimation_spectra": estimation_spectra_figure,
    "commands": commands_figure,
}


def comparison_figures(results: dict[str, SimulationResult], keys: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The comparison's figures as matplotlib ``Figure`` objects, by key (all of :data:`FIGURES`, or ``keys``).

    Figures that do not apply (no estimator among the runs) are left out, and so are runs that
    stopped before their second sample (nothing to plot); with none left, there are no figures.
    """
    results = {n: r for n, r in results.items() if len(r) >= 2}
    figs: dict[str, Any] = {}
    if not results:
        return figs
    for key in keys if keys is not None else tuple(FIGURES):
        fig = FIGURES[key](results)
        if fig is not None:
            figs[key] = fig
    return figs


def write_figures(
    results: dict[str, SimulationResult], out: Path, dpi: int = DPI, keys: tuple[str, ...] | None = None
) -> dict[str, str]:
    """Save :func:`comparison_figures` (all, or ``keys``) as PNG files in ``out``; returns key -> file name.

    Each file is written atomically (a temporary file renamed into place).
    """
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    for key, fig in comparison_figures(results, keys).items():
        name = f"{key}.png"
        with atomic_path(out / name) as tmp:
            fig.savefig(tmp, dpi=dpi, format="png")
        files[key] = name
    return files
