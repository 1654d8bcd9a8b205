"""Sweep throughput and scaling: 16 ten-second runs on 1 and on all worker processes.

Usage:
    python benchmarks/bench_sweep.py [--quick]
    python benchmarks/bench_sweep.py --against PYTHON [--against-controller NAME] [--pairs N]

Prints the wall time, runs per second and runs per second per worker for 1 and for
all workers, and the scaling (target >= 0.85 x the number of workers). The runs are
``smc-fan-paper`` (the controller the first release called ``smc-fan``), so the
figures compare with that release's.

``--against`` compares with another version of the package (for example the first
release), installed for the interpreter ``PYTHON`` (another virtual environment), on this
machine, whose speed drifts by tens of percent within minutes: it alternates ``--pairs``
pairs of fresh processes, the other version's and this interpreter's, each timing one run
after another in one process (the time a sweep's worker spends per run, without the pool's
start-up), and prints each pair's medians, their ratio, and the median ratio (target >= 2).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.analysis.sweep import sweep, sweep_runs

GRID = {"payload_mass": [0.0, 150.0, 250.0, 350.0], "ksv_error": [-0.2, -0.1, 0.1, 0.2]}

#: What each process of a pair runs: 8 runs of the grid, one after another, after one to warm up.
PER_RUN = """
import statistics, sys, time
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.analysis.sweep import run_spec, sweep_runs
base = BUILTIN["paper"].replace(duration={duration}, transient={transient})
grid = {{"payload_mass": [0.0, 150.0, 250.0, 350.0], "ksv_error": [-0.2, 0.1]}}
specs = [r.to_dict() for r in sweep_runs(base, grid, [sys.argv[1]])]
run_spec(specs[0])
times = []
for s in specs:
    t0 = time.perf_counter()
    run_spec(s)
    times.append(time.perf_counter() - t0)
import stewart_pin
print(stewart_pin.__file__)
print(statistics.median(times))
"""


def _per_run(python: str, controller: str, duration: float) -> tuple[float, str]:
    """Median time of one run [s] in a fresh process of ``python``, and the package file it imported."""
    code = PER_RUN.format(duration=duration, transient=min(1.0, duration / 2))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with tempfile.TemporaryDirectory() as cwd:  # a neutral folder: no checkout shadows the installed package
        out = subprocess.run(
            [python, "-c", code, controller], cwd=cwd, env=env, capture_output=True, text=True, timeout=900, check=True
        )
    lines = out.stdout.strip().splitlines()
    return float(lines[-1]), lines[-2]


def paired(python: str, controller: str, pairs: int, duration: float) -> None:
    """Alternate another installation's per-run time with this one's; print the ratios."""
    ratios = []
    for k in range(pairs):
        theirs, their_file = _per_run(python, controller, duration)
        ours, our_file = _per_run(sys.executable, "smc-fan-paper", duration)
        if k == 0:
            print(f"per run of {duration:.0f} s in one process, alternated in fresh processes:")
            print(f"  theirs: {controller} of {their_file}")
            print(f"  ours:   smc-fan-paper of {our_file}")
        ratios.append(theirs / ours)
        print(f"  pair {k + 1}: theirs {theirs:.3f} s, ours {ours:.3f} s, ratio {theirs / ours:.2f}")
    print(
        f"  median ratio over {pairs} pairs: {statistics.median(ratios):.2f} "
        f"(range {min(ratios):.2f}-{max(ratios):.2f}; target >= 2)"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--against", metavar="PYTHON", help="an interpreter with another version of the package")
    ap.add_argument("--against-controller", default="smc-fan", help="its name for the paper's SMC with FAN")
    ap.add_argument("--pairs", type=int, default=6)
    args = ap.parse_args(argv)
    duration = 1.0 if args.quick else 10.0
    if args.against is not None:
        paired(args.against, args.against_controller, args.pairs, duration)
        return
    base = BUILTIN["paper"].replace(duration=duration, transient=min(1.0, duration / 2))
    runs = sweep_runs(base, GRID, ["smc-fan-paper"])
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
