"""Cost of one control step for all six legs (no target: the control layer is numpy by design).

Usage: python benchmarks/bench_control.py [--quick]
Baselines measured in the same run: one numpy subtraction of two 6-vectors (the
unit cost every line of a numpy controller pays) and the conventional SMC step.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import median_time  # noqa: E402
from stewart_pin.analysis.runs import leg_limits  # noqa: E402
from stewart_pin.control import default_registry  # noqa: E402

from stewart_pin.rig import BUILTIN_RIGS  # noqa: E402


class Nominal:
    M_TL = np.full(6, 281.0)
    C_TL = np.full(6, 4500.0)
    K_sv = np.full(6, 2000.0)


class Ref:
    l = np.full(6, 1.37)
    ld = np.full(6, 0.01)
    ldd = np.zeros(6)


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    number, repeats = (200, 3) if args.quick else (20000, 7)
    y = np.full(6, 1.3705)
    a, b = np.ones(6), np.ones(6)
    unit = median_time(lambda: a - b, number, repeats)
    rig = BUILTIN_RIGS["reference"]
    limits = leg_limits(rig, rig.platform())
    print(f"control step, all six legs (median of {repeats} runs of {number}; one core)")
    print(f"  numpy 6-vector subtraction (unit)      {unit * 1e6:7.2f} us")
    out = {"numpy_6_vector_subtraction_us": unit * 1e6}
    for name in ("smc", "pid", "smc-spo", "smc-fan-paper", "smc-fan", "smc-eso", "smc-eso-fan"):
        c = default_registry.create(name, Nominal(), 0.01, limits=limits)
        c.reset(0.0, y)
        t = median_time(lambda c=c: c.step(0.0, y, Ref), number, repeats)
        print(f"  {name:<13} step                     {t * 1e6:7.2f} us   ratio to unit {t / unit:6.1f}")
        out[f"{name}_step_us"] = t * 1e6
    return out


if __name__ == "__main__":
    main()
