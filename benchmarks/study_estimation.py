"""Perturbation estimation on both plants, judged by the interval-mean target: the table of the README.

Usage: python benchmarks/study_estimation.py [--quick] [--noise | --variants]

For each scenario it runs smc-fan-paper (the paper's learning rate) and smc-fan (the
rate designed per leg), smc-spo-paper (lambda 20, the continuous design) and smc-spo
(its sampled error poles placed on the real nominal model), smc-eso at its default
bandwidth (80 rad/s) and at 130 rad/s, and smc-eso-fan (the network stacked on the ESO,
at three time constants), and prints
tracking, chattering and the three estimation metrics (``psi_nrmse`` and
``psi_skill`` against ``Psi_bar``, ``psi_nrmse_raw`` against the raw sample),
with the best per-leg constant as a reference line. Then the sensor-noise study:
1 um and 10 um RMS noise and a 1 um quantisation, on both plants. ``--quick``
runs 2 s of one scenario, to prove the script runs; ``--noise`` runs only the sensor-noise study,
whose figures ``main`` returns (``benchmarks/records.py --run noise`` keeps them and renders the
sensor-noise table of ``docs/results.md``); ``--variants`` runs only the ESO's variants
(:data:`VARIANT_LABELS`: all three poles at 80 rad/s, a 130 rad/s bandwidth, a 15 Hz estimate
filter, the perturbation pole at 40 rad/s) on the study's scenarios and the roll-pitch cue on the
linear plant, and returns their figures as ``scenario/label/metric -> value``
(``benchmarks/records.py --run eso_variants``: what ``docs/results.md`` says of them).
"""

from __future__ import annotations

import argparse

import numpy as np
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.scenario import BUILTIN, Motion, Scenario
from stewart_pin.control.fuzzy import FANConfig
from stewart_pin.control.gains import ESOGains

from stewart_pin.model.nominal import NominalModel, interval_mean_perturbation
from stewart_pin.simulation.trajectory import Sine

RUNS = {
    "smc-fan-paper": ("smc-fan-paper", {}),
    "smc-fan": ("smc-fan", {}),
    "smc-spo-paper": ("smc-spo-paper", {}),
    "smc-spo": ("smc-spo", {}),
    "smc-eso": ("smc-eso", {}),
    "smc-eso-fan": ("smc-eso-fan", {}),
    "eso-fan tau 0.2": ("smc-eso-fan", {"fan": FANConfig.designed(0.2)}),
    "eso-fan tau 1": ("smc-eso-fan", {"fan": FANConfig.designed(1.0)}),
    "smc-eso 130": ("smc-eso", {"observer": ESOGains(bandwidth=130.0)}),
    "smc-eso 15 Hz": ("smc-eso", {"observer": ESOGains(filter_hz=15.0)}),
    "smc-eso w3 40": ("smc-eso", {"observer": ESOGains(perturbation_bandwidth=40.0)}),
    "smc-eso w3 80": ("smc-eso", {"observer": ESOGains(perturbation_bandwidth=80.0)}),
}
#: The ESO's variants ``--variants`` runs, beside its default.
VARIANT_LABELS = ("smc-eso", "smc-eso w3 80", "smc-eso 130", "smc-eso 15 Hz", "smc-eso w3 40")
#: The metrics the variants keep.
VARIANT_METRICS = ("rms_error_m", "chattering_tv", "hf_fraction", "psi_nrmse", "psi_skill")

#: The sensor-noise study's sensors: (RMS noise [m], quantisation [m]).
SENSORS = ((1e-6, 0.0), (1e-5, 0.0), (0.0, 1e-6))
#: Its controllers: the ESO at its default, with all three poles at 80 rad/s, with the perturbation pole
#: at 40 rad/s, with a 15 Hz estimate filter; the ESO with the network; smc-fan, the paper's and designed.
NOISE_LABELS = ("smc-eso", "smc-eso w3 80", "smc-eso w3 40", "smc-eso 15 Hz", "smc-eso-fan", "smc-fan-paper", "smc-fan")
#: The metrics it keeps.
NOISE_METRICS = ("rms_error_m", "hf_fraction", "psi_nrmse", "psi_skill")


def _scaled(s: Scenario, factor: float, name: str) -> Scenario:
    axes = {
        ax: tuple(Sine(c.amplitude * factor, c.frequency, c.phase) for c in comps)
        for ax, comps in s.motion.axes.items()
    }
    return s.replace(name=name, motion=Motion(s.motion.ramp_time, axes))


def scenarios(quick: bool) -> list[Scenario]:
    paper = BUILTIN["paper"]
    if quick:
        return [paper.replace(duration=2.0)]
    return [
        paper,
        paper.replace(name="paper-hydraulic", plant="hydraulic"),
        _scaled(paper, 0.5, "paper/2-hydraulic-350kg").replace(plant="hydraulic", payload_mass=350.0),
        BUILTIN["roll-pitch"].replace(name="roll-pitch-hydraulic-350kg", plant="hydraulic", payload_mass=350.0),
    ]


def variants(quick: bool) -> dict[str, float]:
    """The ESO's variants on the study's scenarios and the linear roll-pitch cue, printed; their figures."""
    cases = scenarios(quick)
    if not quick:
        cases.append(BUILTIN["roll-pitch"].replace(name="roll-pitch"))
    figures: dict[str, float] = {}
    for s in cases:
        print(f"{s.name} ({s.plant} plant, payload {s.true_payload:g} kg): the ESO's variants")
        print(HEAD)
        for label, (m, _) in _compare(s, list(VARIANT_LABELS)).items():
            print(_row(label, m))
            for metric in VARIANT_METRICS:
                if m.get(metric) is not None:
                    figures[f"{s.name}/{label}/{metric}"] = float(m[metric])
    return figures


def _constant_reference(res) -> tuple[float, float]:  # noqa: ANN001
    nom = res.meta["nominal"]
    bar = interval_mean_perturbation(
        NominalModel(nom["M_TL"], nom["C_TL"], nom["K_sv"]), res.u_applied, res.l, res.ld, 0.01
    )
    keep = res.t[1:] >= 1.0
    b = bar[keep]
    raw = res.psi[res.t >= 1.0]
    nrmse = float(np.sqrt(np.mean((b - b.mean(axis=0)) ** 2)) / np.sqrt(np.mean(b**2)))
    raw_nrmse = float(np.sqrt(np.mean((raw - b.mean(axis=0)) ** 2)) / np.sqrt(np.mean(raw**2)))
    return nrmse, raw_nrmse


def _row(label: str, m: dict) -> str:
    f = lambda v, s=1.0, spec=".3f": "-" if v is None else format(v * s, spec)  # noqa: E731
    return (
        f"  {label:<16} {f(m['rms_error_m'], 1e3, '.3f'):>8} {f(m['chattering_tv'], 1, '.2f'):>9} {f(m['hf_fraction']):>7}"
        f" {f(m['psi_nrmse']):>9} {f(m['psi_skill']):>9} {f(m['psi_nrmse_raw']):>9}"
    )


def _compare(s: Scenario, labels: list[str]) -> dict:
    # registry names may repeat with other options: run each label on its own
    out = {}
    for label in labels:
        name, opts = RUNS[label]
        c = compare(s, [name], options={name: opts})
        out[label] = (c.metrics[name], c.results[name])
    return out


def noise_study(quick: bool) -> dict[str, float]:
    """The sensor-noise study, printed; its figures as ``plant/noise_um/quantisation_um/label/metric -> value``."""
    print(
        "sensor noise (smc-eso: default, all three poles at 80 rad/s, the perturbation pole at 40 rad/s, a 15 Hz"
        " estimate filter; smc-eso-fan; smc-fan paper and designed): RMS noise/quantisation"
    )
    print(HEAD)
    figures: dict[str, float] = {}
    plants = ("linear",) if quick else ("linear", "hydraulic")
    for plant in plants:
        for noise, res_q in SENSORS:
            s = BUILTIN["paper"].replace(
                name=f"noise-{plant}", plant=plant, sensor_noise=noise, sensor_resolution=res_q
            )
            if quick:
                s = s.replace(duration=2.0)
            print(f" {plant} plant, {noise * 1e6:g} um RMS noise, {res_q * 1e6:g} um quantisation")
            for label in NOISE_LABELS:
                m = _compare(s, [label])[label][0]
                print(_row(f"{label} {noise * 1e6:g}/{res_q * 1e6:g}um", m))
                for metric in NOISE_METRICS:
                    if m.get(metric) is not None:
                        figures[f"{plant}/{noise * 1e6:g}/{res_q * 1e6:g}/{label}/{metric}"] = float(m[metric])
    return figures


HEAD = f"  {'controller':<16} {'RMS e mm':>8} {'TV V/s':>9} {'u>10Hz':>7} {'Psi NRMSE':>9} {'Psi skill':>9} {'raw NRMSE':>9}"


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    what = ap.add_mutually_exclusive_group()
    what.add_argument("--noise", action="store_true", help="only the sensor-noise study")
    what.add_argument("--variants", action="store_true", help="only the ESO's variants")
    args = ap.parse_args(argv)
    if args.variants:
        return variants(args.quick)
    if not args.noise:
        for s in scenarios(args.quick):
            print(f"{s.name} ({s.plant} plant, payload {s.true_payload:g} kg, nominal for {s.nominal_payload:g} kg)")
            print(HEAD)
            runs = _compare(s, [label for label in RUNS if label != "smc-eso w3 80"])
            for label, (m, _) in runs.items():
                print(_row(label, m))
            nrmse, raw = _constant_reference(runs["smc-eso"][1])
            print(f"  {'constant':<16} {'':>8} {'':>9} {'':>7} {nrmse:9.3f} {1.0:9.3f} {raw:9.3f}")
    return noise_study(args.quick)


if __name__ == "__main__":
    main()
