"""The main job's figures: CPU time to draw and save each, against the six runs they plot.

Usage: python benchmarks/bench_figures.py [--quick] [--repeats R]

Runs the main job's comparison (``stewart-pin compare``'s six controllers on the paper
scenario) in this process, then draws and saves every figure of its report
(:func:`~stewart_pin.analysis.figures.write_figures`) ``R`` times: the median CPU time of each
figure and of all, and, as the baseline measured in the same run, the CPU time of the six runs
themselves. The ratio says how much of the job's work the figures are, on any machine.
``--quick``: a 2 s scenario and one repeat, to prove the script runs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.figures import FIGURES, write_figures
from stewart_pin.analysis.scenario import BUILTIN

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine  # noqa: E402


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="a 2 s scenario, one repeat")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    s = BUILTIN["paper"].replace(duration=2.0, transient=0.5) if args.quick else BUILTIN["paper"]
    repeats = 1 if args.quick else args.repeats
    compare(s.replace(duration=0.2, transient=0.1), workers=1)  # imports and first calls out of the way
    t0 = time.process_time()
    results = compare(s, workers=1).results
    runs = time.process_time() - t0
    per: dict[str, list[float]] = {k: [] for k in FIGURES}
    totals = []
    with tempfile.TemporaryDirectory() as d:
        for _ in range(repeats):
            total = 0.0
            for key in FIGURES:
                t0 = time.process_time()
                write_figures(results, Path(d), keys=(key,))
                dt = time.process_time() - t0
                per[key].append(dt)
                total += dt
            totals.append(total)
    m = machine()
    med = statistics.median(totals)
    print(f"The main job's figures ({len(results)} runs of {s.duration:g} s), CPU, median of {repeats}; "
          f"{m['cores']} cores, {m['cpu']}")  # fmt: skip
    for key, v in per.items():
        print(f"  {key:20s} {statistics.median(v) * 1e3:7.0f} ms")
    print(
        f"  all figures          {med * 1e3:7.0f} ms  (spread of the repeats {(max(totals) - min(totals)) * 1e3:.0f} ms)"
    )
    print(f"  the six runs (baseline, same process) {runs * 1e3:7.0f} ms; ratio figures / runs {med / runs:.2f}")
    out = {f"{k}_ms": statistics.median(v) * 1e3 for k, v in per.items()}
    spread = max(totals) - min(totals)
    out.update(figures_ms=med * 1e3, figures_spread_ms=spread * 1e3, runs_ms=runs * 1e3, figures_over_runs=med / runs)
    return out


if __name__ == "__main__":
    main()
