"""Sweep scaling: 16 ten-second runs on 1 and on 2 worker processes (target: >= 1.7x on 2).

Usage: python benchmarks/bench_sweep.py [--quick]
"""

from __future__ import annotations

import argparse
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
    runs = sweep_runs(base, grid, ["smc-fan"])
    assert len(runs) == 16
    walls = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            sweep(runs, d, workers=workers, summary=False)
            walls[workers] = time.perf_counter() - t0
    print(f"sweep of 16 runs of {duration:.0f} s (process pool)")
    for w, t in walls.items():
        print(f"  {w} worker(s): {t:6.2f} s")
    print(f"  speed-up ratio 2 vs 1 workers: {walls[1] / walls[2]:.2f}")


if __name__ == "__main__":
    main()
