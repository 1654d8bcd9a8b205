"""Fair baselines: every tunable controller tuned by one procedure, on both plants.

Usage: python benchmarks/study_tuning.py [--quick]

What ``stewart-pin tune --trials 16`` (and ``--plant hydraulic``) does (``analysis.tune.tune``):
each controller's design knobs searched by the same seeded Sobol search (seed 0, 16
candidates, the default design among them) under the same constraints on the paper scenario,
then the default and the tuned design run on the held-out roll-pitch cue. Returns, per plant and
controller, the RMS leg error of the default and of the tuned design on the training scenario
(``PLANT/NAME/train_default_rms_m``, ``.../train_tuned_rms_m``) and on the held-out one
(``.../held_out_default_rms_m``, ``.../held_out_tuned_rms_m``), ``.../default_was_best`` (1 when
no candidate beat the default) and each tuned knob (``.../knob/KNOB``), the figures
``docs/results.md`` quotes ("Fair baselines"). ``--quick``: 2 s runs and 2 candidates, to prove
the script runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.analysis.tune import tune

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine  # noqa: E402

#: The controllers the study tunes, in the table's order.
CONTROLLERS = ("smc", "smc-fan", "smc-eso", "smc-spo", "pid")


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="2 s runs, 2 candidates")
    args = ap.parse_args(argv)
    trials = 2 if args.quick else 16
    out: dict[str, float] = {}
    m = machine()
    print(f"every controller tuned by one procedure, {trials} candidates, seed 0; {m['cores']} cores, {m['cpu']}")
    for plant in ("linear", "hydraulic"):
        train, test = BUILTIN["paper"].replace(plant=plant), BUILTIN["roll-pitch"].replace(plant=plant)
        if args.quick:
            train, test = (s.replace(duration=2.0, transient=0.5) for s in (train, test))
        t = tune(CONTROLLERS, [train], [test], trials=trials, seed=0)
        for name in CONTROLLERS:
            default, best = t.trials[name][0], t.best[name]
            stem = f"{plant}/{name}"
            out[f"{stem}/train_default_rms_m"] = float(default.score)
            out[f"{stem}/train_tuned_rms_m"] = float(best.score)
            out[f"{stem}/default_was_best"] = float(not best.values)
            held = t.held_out[name]
            out[f"{stem}/held_out_default_rms_m"] = float(held["default"][test.name]["rms_error_m"])
            out[f"{stem}/held_out_tuned_rms_m"] = float(held["tuned"][test.name]["rms_error_m"])
            for knob, value in best.values.items():
                out[f"{stem}/knob/{knob}"] = float(value)
            print(f"  {plant:<9} {name:<8} paper {default.score * 1e3:.3g} -> {best.score * 1e3:.3g} mm, "
                  f"roll-pitch {out[f'{stem}/held_out_default_rms_m'] * 1e3:.3g} -> "
                  f"{out[f'{stem}/held_out_tuned_rms_m'] * 1e3:.3g} mm  {best.values or 'the default was best'}")  # fmt: skip
    return out


if __name__ == "__main__":
    main()
