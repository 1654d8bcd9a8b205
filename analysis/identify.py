"""Identification of a rig's nominal leg model by signal compression, as a command and an API.

``identify(scenario)`` runs :func:`~stewart_pin.simulation.identification.identify_nominal`
on the scenario's rig and plant (the nominal payload, the nominal valve: what a controller
designer would measure), and :func:`write_identification` saves the result as JSON and a
Bode figure of the measured frequency response with the fitted zero-order-hold model.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from stewart_pin.atomic import atomic_path, atomic_write
from stewart_pin.simulation.identification import IdentificationResult, identify_nominal, zoh_model

from .runs import nominal_plant
from .scenario import Scenario

__all__ = ["identify", "bode_figure", "write_identification", "identification_to_dict"]


def identify(
    scenario: Scenario, legs: tuple[int, ...] = (0, 1, 2, 3, 4, 5), N: int = 512, progress: Any = None
) -> IdentificationResult:
    """Identify ``M_TL``, ``C_TL`` per leg on the scenario's rig and plant (no disturbance, nominal valve).

    ``progress(k, n)`` is called after each experiment (two per leg).
    """
    rig = scenario.rig
    platform = rig.platform(scenario.nominal_payload_mass)
    plant = nominal_plant(scenario, platform)
    return identify_nominal(
        plant, rig.actuator.K_sv, N=N, legs=tuple(legs), dt=scenario.dt, u_max=rig.u_max, progress=progress
    )


def identification_to_dict(res: IdentificationResult) -> dict[str, Any]:
    """JSON-ready: the nominal model, fit and validation errors per leg, settings, and the measured FRF."""
    return {
        "nominal": res.nominal.to_dict(),
        "fit_error": res.fit_error.tolist(),
        "validation_nrmse": res.validation_nrmse.tolist(),
        "meta": res.meta,
        "frequencies_hz": res.frequencies.tolist(),
        "frf_real": res.frf.real.tolist(),
        "frf_imag": res.frf.imag.tolist(),
    }


def bode_figure(res: IdentificationResult, legs: tuple[int, ...] | None = None) -> Any:
    """Bode plot of the measured ``l/u`` (dots) and the fitted ZOH model (lines), per identified leg."""
    legs = tuple(res.meta.get("legs", range(6))) if legs is None else legs
    dt = float(res.meta["dt"])
    f = res.frequencies
    w = 2 * np.pi * f
    fig = Figure(figsize=(9, 6))
    mag, ph = fig.subplots(2, 1, sharex=True)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.93, bottom=0.09, hspace=0.12)
    colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
    for i in legs:
        M, C, K = (float(np.asarray(getattr(res.nominal, k))[i]) for k in ("M_TL", "C_TL", "K_sv"))
        fit = zoh_model(M, C, K, w, dt)
        c = colours[i % 6]
        mag.loglog(f, np.abs(res.frf[i]) * 1e3, ".", ms=3, color=c)
        mag.loglog(f, np.abs(fit) * 1e3, "-", lw=1, color=c, label=f"leg {i + 1}: M_TL {M:.1f} kg, C_TL {C:.3g} N s/m")
        ph.semilogx(f, np.degrees(np.unwrap(np.angle(res.frf[i]))), ".", ms=3, color=c)
        ph.semilogx(f, np.degrees(np.unwrap(np.angle(fit))), "-", lw=1, color=c)
    mag.set_ylabel("|l/u| [mm/V]")
    ph.set_ylabel("phase [deg]")
    ph.set_xlabel("f [Hz]")
    mag.set_title("Measured frequency response (dots) and the fitted nominal leg, ZOH at the control period")
    mag.legend(fontsize=7)
    for ax in (mag, ph):
        ax.grid(alpha=0.3, which="both")
    return fig


def write_identification(res: IdentificationResult, out: str | Path) -> dict[str, str]:
    """Write ``identification.json`` and ``identification_bode.png`` into ``out``; returns key -> file name."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write(folder / "identification.json", json.dumps(identification_to_dict(res), indent=1))
    with atomic_path(folder / "identification_bode.png") as tmp:
        bode_figure(res).savefig(tmp, dpi=90, format="png")
    return {"json": "identification.json", "bode": "identification_bode.png"}
