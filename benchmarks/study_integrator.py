"""The hydraulic plant's "auto" RK4 steps against a tight reference, on rigs of four sizes.

For each rig of the zoo (``tests/zoo``) one closed loop (``pid``, the scenario's motion) runs
with the steps "auto" derives from the plant's fastest mode, with one step fewer than that, and
with eight times as many (the reference); it prints the largest pose error against the reference
[m], relative to the rig's stroke, and whether the run stayed stable. ``--quick``: 2 s runs.

The loop is a smooth one on purpose: a loop near chattering (an SMC at its margin) amplifies any
difference of 1e-12 m to millimetres whatever the integrator, which measures the loop, not the steps.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.runs import build, registry

from stewart_pin.errors import SimulationError
from stewart_pin.simulation import Sensor, simulate

ZOO = Path(__file__).resolve().parents[1] / "tests" / "zoo"


def pose_error(rig: str, duration: float, controller: str = "pid") -> dict:
    s = load_scenario(ZOO / f"{rig}.toml").replace(plant="hydraulic", duration=duration, nominal="analytic")
    setup = build(s)
    auto = setup.plant.steps_per_sample(s.dt)
    runs = {}
    for label, steps in (("auto", auto), ("auto-1", max(1, auto - 1)), ("reference", 8 * auto)):
        ctrl = registry().create(controller, setup.nominal, s.dt, limits=setup.limits)
        try:
            runs[label] = simulate(setup.plant, ctrl, setup.reference, s.duration, dt=s.dt, sensor=Sensor(),
                                   steps_per_sample=steps)  # fmt: skip
        except SimulationError as exc:
            runs[label] = exc.partial
    ref = runs["reference"]
    stroke = float(np.mean(np.diff(setup.platform.stroke_limits, axis=1)))
    out = {"rig": rig, "steps": auto, "stroke_m": stroke, "fastest_hz": setup.plant.fastest_mode() / (2 * np.pi)}
    for label in ("auto", "auto-1"):
        r = runs[label]
        n = min(len(r), len(ref))
        out[label] = float(np.abs(r.q[:n, :3] - ref.q[:n, :3]).max()) if r.completed else float("inf")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    duration = 2.0 if args.quick else 10.0
    print(f"{'rig':<10} {'fastest [Hz]':>12} {'steps':>6} {'auto err [m]':>13} {'/ stroke':>9} {'auto-1 err [m]':>15}")
    for rig in ("bench", "shaker", "reference", "cockpit"):
        r = pose_error(rig, duration)
        print(
            f"{r['rig']:<10} {r['fastest_hz']:>12.0f} {r['steps']:>6d} {r['auto']:>13.2e} {r['auto'] / r['stroke_m']:>9.1e} {r['auto-1']:>15.2e}"
        )


if __name__ == "__main__":
    main()
