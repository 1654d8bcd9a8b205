"""Export of an offline HTML animation: 10 s of the paper run at 30 and 60 fps (target < 1 s, < 2 MB at 30).

Usage: python benchmarks/bench_animation.py [--quick]
Baseline in the same run: reading meshcat's viewer script from disk, the part
of every export that does not depend on the trajectory.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import meshcat
from stewart_pin.analysis.animation import export_html
from stewart_pin.analysis.runs import run
from stewart_pin.analysis.scenario import BUILTIN


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    duration, repeats = (2.0, 1) if args.quick else (10.0, 5)
    res = run(BUILTIN["paper"].replace(duration=duration), "smc-fan")
    js = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"
    t0 = time.perf_counter()
    js.read_text(encoding="utf-8")
    base = time.perf_counter() - t0
    print(f"HTML export of {duration:.0f} s of the paper run (median of {repeats}; one core)")
    with tempfile.TemporaryDirectory() as d:
        export_html(res, Path(d) / "warm.html")  # imports, caches
        for fps in (30, 60):
            walls = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                info = export_html(res, Path(d) / f"a{fps}.html", fps=fps)
                walls.append(time.perf_counter() - t0)
            wall = statistics.median(walls)
            print(
                f"  {fps} fps: {info.frames} frames, {info.size_bytes / 1e6:.2f} MB, {wall:.3f} s "
                f"(ratio to reading the viewer script {wall / base:.0f})"
            )


if __name__ == "__main__":
    main()
