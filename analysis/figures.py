"""Figures of a comparison, in the paper's layout (Fig. 5-14), as PNG files (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

from stewart_pin.simulation.results import SimulationResult

__all__ = ["write_figures"]

LEG_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]


def _legs(ax, t, y, scale, ylabel, title):  # noqa: ANN001, ANN202
    for i in range(y.shape[1]):
        ax.plot(t, y[:, i] * scale, lw=0.9, color=LEG_COLOURS[i % 6], label=f"leg {i + 1}")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)


def write_figures(results: dict[str, SimulationResult], out: Path) -> dict[str, str]:
    """Write the figures; returns figure key -> file name (relative to ``out``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    any_res = next(iter(results.values()))
    t = any_res.t

    fig, axs = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    _legs(axs[0], t, any_res.l_ref - any_res.l_ref[0], 1e3, "l_d - l_d(0) [mm]", "Reference leg positions (Fig. 5)")
    _legs(axs[1], t, any_res.ld_ref, 1e3, "ld_d [mm/s]", "Reference leg velocities (Fig. 6)")
    axs[0].legend(ncol=6, fontsize=7, loc="upper right")
    axs[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "reference.png", dpi=110)
    plt.close(fig)
    files["reference"] = "reference.png"

    n = len(results)
    fig, axs = plt.subplots(n, 2, figsize=(11, 2.3 * n + 0.6), sharex=True, squeeze=False)
    for row, (name, r) in enumerate(results.items()):
        _legs(axs[row, 0], r.t, r.leg_error, 1e3, "e [mm]", f"{name}: leg position error (Fig. 7/9)")
        _legs(axs[row, 1], r.t, r.ld - r.ld_ref, 1e3, "de/dt [mm/s]", f"{name}: leg velocity error (Fig. 8/10)")
    for ax in axs[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "tracking_errors.png", dpi=110)
    plt.close(fig)
    files["tracking_errors"] = "tracking_errors.png"

    est = {k: r for k, r in results.items() if "psi_hat" in r.internals and r.psi is not None}
    if est:
        m = len(est)
        fig, axs = plt.subplots(m, 2, figsize=(11, 2.3 * m + 0.6), sharex=True, squeeze=False)
        for row, (name, r) in enumerate(est.items()):
            if "x1_err" in r.internals:
                _legs(
                    axs[row, 0],
                    r.t,
                    r.internals["x1_err"],
                    1e3,
                    "x~1 [mm]",
                    f"{name}: estimation position error (Fig. 11)",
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
        for ax in axs[-1]:
            ax.set_xlabel("t [s]")
        fig.tight_layout()
        fig.savefig(out / "estimation_errors.png", dpi=110)
        plt.close(fig)
        files["estimation_errors"] = "estimation_errors.png"

        fig, axs = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
        for i, ax in enumerate(axs.ravel()):
            r0 = next(iter(est.values()))
            psi = r0.psi
            assert psi is not None  # est holds only runs with the true perturbation recorded
            ax.plot(r0.t, psi[:, i], color="k", lw=1.4, label="true Psi (Fig. 13)")
            for j, (name, r) in enumerate(est.items()):
                ax.plot(
                    r.t,
                    r.internals["psi_hat"][:, i],
                    lw=0.9,
                    ls="--",
                    color=LEG_COLOURS[(j + 1) % 6],
                    label=f"{name} estimate (Fig. 14)",
                )
            ax.set_title(f"leg {i + 1}", fontsize=9)
            ax.set_ylabel("Psi [N]")
            ax.grid(alpha=0.3)
        axs[0, 0].legend(fontsize=7)
        for ax in axs[-1]:
            ax.set_xlabel("t [s]")
        fig.tight_layout()
        fig.savefig(out / "perturbation.png", dpi=110)
        plt.close(fig)
        files["perturbation"] = "perturbation.png"

    fig, axs = plt.subplots(n, 1, figsize=(9, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for row, (name, r) in enumerate(results.items()):
        _legs(axs[row, 0], r.t, r.u, 1.0, "u [V]", f"{name}: valve commands")
    axs[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "commands.png", dpi=110)
    plt.close(fig)
    files["commands"] = "commands.png"
    return files
