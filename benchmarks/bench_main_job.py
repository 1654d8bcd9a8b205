"""The main job, `stewart-pin compare`, timed as a user runs it: cold (first run) and warm.

Usage: python benchmarks/bench_main_job.py [--quick] [--against PYTHON] [--phases]

Cold: a fresh, empty numba cache directory (``NUMBA_CACHE_DIR``), as on the first
run after ``pip install .``; the kernels compile. Warm: the same cache, already
filled. Each run is a separate ``stewart-pin compare`` process writing to a
temporary folder (``--quick``: a 2 s heave scenario instead of the paper's 10 s, which proves
the script runs in a third of the time; its figures are not the main job's). The baseline, measured in the same run, is the warm job with
``--workers 1`` (everything in one process): the ratio shows what the process
pool buys on this machine. Targets: cold <= 20 s, warm <= 5 s. ``--against PYTHON`` times
instead the warm job of this installation and of another (an earlier version in a virtual
environment of its own), interleaved, and their ratio. ``--phases`` times instead where a warm job's
wall time goes, in fresh interpreters (median of 3; ``--quick``: 1): importing the package and its
dependencies, the set-up (the kernels checked and loaded, the platform and reference built, the gains
designed, the sampled-data checks), the runs on the pool, and the outputs (figures, page, files),
each phase timed around the calls of ``stewart_pin.analysis.compare`` that make it.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine  # noqa: E402

#: What ``--quick`` runs: the main job's six controllers on a short heave, to prove the script runs.
QUICK_SCENARIO = """name = "quick-heave"
duration = 2.0
transient = 0.5
[motion]
z = [{amplitude = 0.02, frequency = 0.5}]
"""


#: The calls of ``analysis.compare`` that make a job's set-up, in the order ``compare`` makes them.
SETUP_CALLS = ("_compile_kernels", "build", "designed_options", "loop_checks", "plant_loop_checks", "warm_up")

#: One warm job in this interpreter, its phases timed (wall time: the runs are on the pool's workers).
PHASES_SCRIPT = """
import importlib, json, sys, time
t0 = time.perf_counter()
cli = importlib.import_module("stewart_pin.analysis.cli")
compare_module = importlib.import_module("stewart_pin.analysis.compare")
imported = time.perf_counter() - t0
spans = {{}}
def timed(fn, name):
    def call(*a, **k):
        start = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            spans.setdefault(name, []).append((start, time.perf_counter()))
    return call
for name in {names!r}:
    setattr(compare_module, name, timed(getattr(compare_module, name), name))
start = time.perf_counter()
assert cli.main(["compare", "--out", sys.argv[1], "--no-progress"]) == 0
end = time.perf_counter()
setup = sum(b - a for name in {setup!r} for a, b in spans.get(name, []))
outputs_from = spans["_write_outputs"][0][0]
print(json.dumps({{"import_s": imported, "setup_s": setup, "runs_s": outputs_from - spans["warm_up"][-1][1],
                  "outputs_s": end - outputs_from, "job_s": end - start}}))
"""


def phases(repeats: int) -> dict[str, float]:
    """Where a warm job's wall time goes: each phase's median over ``repeats`` fresh interpreters [s]."""
    code = PHASES_SCRIPT.format(names=(*SETUP_CALLS, "_write_outputs"), setup=SETUP_CALLS)
    exe = shutil.which("stewart-pin")
    python = str(Path(exe).with_name("python")) if exe else sys.executable
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with tempfile.TemporaryDirectory() as tmp:
        _run(None, Path(tmp) / "first")  # the installed kernel cache warm
        rows = []
        for i in range(repeats):
            out = subprocess.run(
                [python, "-c", code, str(Path(tmp) / f"job{i}")],
                cwd=tmp, env=env, capture_output=True, text=True, timeout=900, check=True,
            )  # fmt: skip
            rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    m = machine()
    print(f"where a warm stewart-pin compare's wall time goes, median of {repeats}; {m['cores']} cores, {m['cpu']}")
    whole = med["import_s"] + med["job_s"]
    for key, what in (("import_s", "importing the package and its dependencies"),
                      ("setup_s", "set-up: kernels, platform, reference, gains, sampled-data checks"),
                      ("runs_s", "the runs on the pool"), ("outputs_s", "the outputs: figures, page, files")):  # fmt: skip
        print(f"  {what:<66} {med[key]:6.2f} s  {med[key] / whole:6.1%}")
    print(f"  {'the whole (import and job)':<66} {whole:6.2f} s")
    return {**med, "whole_s": whole}


def _run(cache: Path | None, out: Path, *extra: str, python: str | None = None) -> float:
    env = dict(os.environ) if cache is None else dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    if python is not None:  # another installation's interpreter (--against)
        cmd = [python, "-m", "stewart_pin"]
    else:
        exe = shutil.which("stewart-pin") or sys.executable
        cmd = [exe] if exe.endswith("stewart-pin") else [exe, "-m", "stewart_pin"]
    t0 = time.perf_counter()
    subprocess.run(
        [*cmd, "compare", "--out", str(out), "--no-progress", *extra],
        env=env,
        check=True,
        capture_output=True,
        cwd=out.parent,  # not a source tree: ``python -m`` puts its working folder first on the path
    )
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="one warm run each, to prove the script runs")
    ap.add_argument("--phases", action="store_true", help="where a warm job's time goes, phase by phase")
    ap.add_argument(
        "--against",
        metavar="PYTHON",
        default=None,
        help="also time the warm job of another installation (its interpreter, e.g. an earlier version's venv), interleaved",
    )
    args = ap.parse_args(argv)
    if args.phases:
        return phases(1 if args.quick else 3)
    if args.against is not None:
        return _against(args.against, 1 if args.quick else 5)
    repeats = 1 if args.quick else 3
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        # --quick proves the script runs: it uses the installed kernel cache (compiling a cold one is
        # tests/test_kernels.py's), so its "cold" figure is not one
        cache = None if args.quick else root / "numba-cache"
        extra: tuple[str, ...] = ()
        if args.quick:
            (root / "quick.toml").write_text(QUICK_SCENARIO, encoding="utf-8")
            extra = ("--scenario", str(root / "quick.toml"))
        cold = _run(cache, root / "cold", *extra)
        warm = statistics.median(_run(cache, root / f"warm{i}", *extra) for i in range(repeats))
        serial = statistics.median(_run(cache, root / f"serial{i}", "--workers", "1", *extra) for i in range(repeats))
    m = machine()
    job = "a 2 s heave (--quick), not the main job's figures" if args.quick else "the main job"
    print(f"stewart-pin compare ({job}), {m['cores']} cores, {m['cpu']}; median of {repeats}")
    what = ("first (installed cache)" if args.quick else "cold (empty kernel cache)").ljust(30)
    verdict = (lambda t, target: "") if args.quick else (lambda t, target: f"   target <= {target:2d} s   " + ("ok" if t <= target else "NOT MET"))  # fmt: skip
    print(f"  {what} {cold:6.2f} s{verdict(cold, 20)}")
    print(f"  warm                           {warm:6.2f} s{verdict(warm, 5)}")
    print(f"  warm, --workers 1 (baseline)   {serial:6.2f} s   ratio serial / pool {serial / warm:.2f}")
    return {"cold_s": cold, "warm_s": warm, "serial_s": serial}


def _against(python: str, repeats: int) -> dict[str, float]:
    """This installation's warm main job and another's, interleaved (each warm: a first run of each is not timed)."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        _run(None, root / "first-this")
        _run(None, root / "first-other", python=python)
        this, other = [], []
        for i in range(repeats):
            this.append(_run(None, root / f"this{i}"))
            other.append(_run(None, root / f"other{i}", python=python))
    m = machine()
    a, b = statistics.median(this), statistics.median(other)
    print(f"stewart-pin compare, warm, interleaved, median of {repeats}; {m['cores']} cores, {m['cpu']}")
    print(f"  this installation   {a:6.2f} s  {[round(x, 2) for x in this]}")
    print(f"  {python}: {b:6.2f} s  {[round(x, 2) for x in other]}")
    print(f"  ratio this / other  {a / b:.2f}")
    return {"warm_s": a, "other_warm_s": b, "ratio": a / b}


if __name__ == "__main__":
    main()
