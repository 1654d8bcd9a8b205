"""The cross-engine and FMU agreement figures of docs/interop.md: MuJoCo against the package, the FMU against simulate().

Usage: python benchmarks/study_engines.py [--quick]

``crosscheck`` (closed loop, pid, 2 s) on the reference, the 0.2 m bench and the 2 m cockpit of the
rig zoo, with the package at 30 RK4 steps per sample and at its default steps; the FMU of each
plant run by fmpy under a closed-loop run's recorded commands. The tests assert bounds on the same
quantities (``tests/test_crosscheck.py``, ``tests/test_fmu.py``); this script measures them.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
from stewart_pin.analysis.crosscheck import crosscheck
from stewart_pin.analysis.fmu import build_fmu
from stewart_pin.analysis.runs import run
from stewart_pin.analysis.scenario import load_scenario

ZOO = Path(__file__).resolve().parents[1] / "tests" / "zoo"
POSE = ("x", "y", "z", "roll", "pitch", "yaw")


def _scenario(rig: str, duration: float):  # noqa: ANN202
    s = load_scenario(rig if rig == "paper" else ZOO / f"{rig}.toml")
    return s.replace(duration=duration, transient=min(s.transient, duration / 2), plant="linear")


def _fmu_difference(plant: str, duration: float) -> float:
    import fmpy

    s = load_scenario("paper").replace(duration=duration, transient=min(1.0, duration / 2), plant=plant)
    res = run(s, "pid")
    u = np.zeros(len(res.t), dtype=[("time", float)] + [(f"u{i}", float) for i in range(1, 7)])
    u["time"] = res.t
    for i in range(6):
        u[f"u{i + 1}"] = res.u[:, i]
    with tempfile.TemporaryDirectory() as d:
        fmu = build_fmu(s, Path(d) / "p.fmu")
        out = fmpy.simulate_fmu(str(fmu), stop_time=float(res.t[-1]), step_size=s.dt, output_interval=s.dt, input=u,
                                start_values={f"{a}0": float(v) for a, v in zip(POSE, res.q[0])},
                                output=[f"l{i}" for i in range(1, 7)])  # fmt: skip
    lengths = np.stack([out[f"l{i}"] for i in range(1, 7)], axis=1)
    return float(np.abs(lengths - res.l).max())


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="0.5 s runs on the reference rig only")
    args = ap.parse_args(argv)
    duration = 0.5 if args.quick else 2.0
    rigs = ("paper",) if args.quick else ("paper", "bench", "cockpit")
    out: dict[str, float] = {}
    print(f"MuJoCo against the package, closed loop, pid, {duration:g} s:")
    for rig in rigs:
        c = crosscheck(_scenario(rig, duration).replace(steps_per_sample=30), "pid")
        name = "reference" if rig == "paper" else rig
        out[f"{name}_legs_differ_m"] = c.length_difference
        out[f"{name}_mujoco_violation_m"] = float(c.violation.max())
        print(f"  {name:<9} at 30 package steps: legs {c.length_difference:.2e} m, violation {c.violation.max():.1e} m")
    c = crosscheck(_scenario("paper", duration), "pid")
    out["reference_default_steps_legs_differ_m"] = c.length_difference
    print(f"  reference at the package's default steps: legs {c.length_difference:.2e} m "
          f"(ratio to 30 steps {c.length_difference / out['reference_legs_differ_m']:.0f})")  # fmt: skip
    for plant in ("linear", "hydraulic"):
        out[f"fmu_{plant}_legs_differ_m"] = _fmu_difference(plant, duration)
        print(f"  the FMU of the {plant} plant against simulate(): {out[f'fmu_{plant}_legs_differ_m']:.1e} m")
    return out


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
