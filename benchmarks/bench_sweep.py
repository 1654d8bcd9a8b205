"""Sweep throughput and scaling: 16 ten-second runs on 1 and on all worker processes.

Usage: python benchmarks/bench_sweep.py [--quick]

Prints the wall time, runs per second and runs per second per worker for 1 and for
all workers, and the scaling (target >= 0.85 x the number of workers). The runs are
``smc-fan-paper`` (the controller the first release called ``smc-fan``), so the
figures compare with that release's.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.analysis.sweep import sweep, sweep_runs


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    duration = 1.0 if args.quick else 10.0
    base = BUILTIN["paper"].replace(duration=duration, transient=min(1.0, duration / 2))
    grid = {"payload_mass": [0.0, 150.0, 250.0, 350.0], "ksv_error": [-0.2, -0.1, 0.1, 0.2]}
    runs = sweep_runs(base, grid, ["smc-fan-paper"])
    assert len(runs) == 16
    walls = {}
    every = len(os.sched_getaffinity(0))
    for workers in sorted({1, every}):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            sweep(runs, d, workers=workers, summary=False)
            walls[workers] = time.perf_counter() - t0
    print(f"sweep of 16 runs of {duration:.0f} s of smc-fan-paper (process pool)")
    for w, t in walls.items():
        print(f"  {w} worker(s): {t:6.2f} s, {16 / t:5.2f} runs/s, {16 / t / w:5.2f} runs/s per worker")
    if every > 1:
        ratio = walls[1] / walls[every]
        print(f"  scaling ratio {every} vs 1 workers: {ratio:.2f} (target >= {0.85 * every:.2f})")


if __name__ == "__main__":
    main()
