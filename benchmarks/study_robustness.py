"""Robustness to the true machine: the main job's controllers over payload and valve-gain errors.

Usage: python benchmarks/study_robustness.py [--quick]

What ``stewart-pin sweep --robustness`` runs (``analysis.sweep.ROBUSTNESS_GRID``): the paper
scenario, its nominal model built for 250 kg, with a true payload of 0, 250 and 350 kg and a
valve gain ``K_sv`` off by -20 %, 0 and +20 %, every default controller (their gains designed
for the rig), and beside them conventional SMC at the reference tuning (``c = 20``, ``K = 40``,
``Phi = 0.4 m/s``, the ``sliding.*`` parameters of a sweep). Prints each run's RMS leg error
[mm] and command variation [V/s]; returns them as ``LABEL/PAYLOAD/KSV_ERROR/rms_error_m`` and
``.../chattering_tv`` (``LABEL``: the controller, ``smc-reference`` for the reference tuning),
and ``.../completed`` (0: the run failed, and has no metrics),
the figures ``docs/results.md`` quotes ("Robustness"). ``--quick``: 2 s runs of the 250 kg
column only, to prove the script runs.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from stewart_pin.analysis.compare import DEFAULT_CONTROLLERS
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.analysis.sweep import ROBUSTNESS_GRID, sweep, sweep_runs

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine  # noqa: E402

#: Conventional SMC's reference tuning, as a sweep's sliding parameters.
REFERENCE_TUNING = {"sliding.c": [20.0], "sliding.K": [40.0], "sliding.Phi": [0.4]}


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="2 s runs, the 250 kg column only")
    args = ap.parse_args(argv)
    base = BUILTIN["paper"]
    grid = dict(ROBUSTNESS_GRID)
    if args.quick:
        base = base.replace(duration=2.0, transient=0.5)
        grid["payload_mass"] = [250.0]
    runs = sweep_runs(base, grid, DEFAULT_CONTROLLERS)
    reference = sweep_runs(base, {**grid, **REFERENCE_TUNING}, ["smc"])
    with tempfile.TemporaryDirectory() as tmp:
        records = sweep(runs + reference, Path(tmp), summary=False).records
    tuned = {r.key for r in reference}
    figures: dict[str, float] = {}
    m = machine()
    print(f"robustness of the paper scenario's controllers ({base.duration:g} s runs); {m['cores']} cores, {m['cpu']}")
    print(f"  {'controller':<16} {'payload':>8} {'K_sv err':>9} {'RMS e [mm]':>11} {'TV u [V/s]':>11}")
    for r in records:
        label = "smc-reference" if r["key"] in tuned else r["controller"]
        p = r["params"]
        stem = f"{label}/{p['payload_mass']:g}/{p['ksv_error']:g}"
        figures[f"{stem}/completed"] = float(r["status"] == "completed")
        if r["metrics"] is None:  # the run failed: what it says, no metrics
            print(f"  {label:<16} {p['payload_mass']:8g} {p['ksv_error']:9g}   failed: {r['error']}")
            continue
        for metric in ("rms_error_m", "chattering_tv"):
            figures[f"{stem}/{metric}"] = float(r["metrics"][metric])
        print(f"  {label:<16} {p['payload_mass']:8g} {p['ksv_error']:9g} "
              f"{r['metrics']['rms_error_m'] * 1e3:11.3g} {r['metrics']['chattering_tv']:11.3g}")  # fmt: skip
    return figures


if __name__ == "__main__":
    main()
