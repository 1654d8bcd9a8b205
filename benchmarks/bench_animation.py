"""Export of an offline HTML page: 10 s of the paper run, one platform and all of the main job's.

Usage: python benchmarks/bench_animation.py [--quick]
Targets: the main job's platforms (five when the target was set, six now) at 30 fps under 1 s and 3 MB. Baseline in the same run: reading
meshcat's viewer script from disk, the part of every export that does not depend on the
trajectory.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import meshcat
from stewart_pin.analysis.animation import export_html
from stewart_pin.analysis.compare import DEFAULT_CONTROLLERS
from stewart_pin.analysis.runs import build, run
from stewart_pin.analysis.scenario import BUILTIN


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    duration, repeats = (2.0, 1) if args.quick else (10.0, 5)
    scenario = BUILTIN["paper"].replace(duration=duration)
    setup = build(scenario)
    every = {n: run(scenario, n, setup=setup) for n in DEFAULT_CONTROLLERS}
    js = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"
    t0 = time.perf_counter()
    js.read_text(encoding="utf-8")
    base = time.perf_counter() - t0
    print(f"HTML export of {duration:.0f} s of the paper run (median of {repeats}; one core)")
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as d:
        export_html(every["smc-fan"], Path(d) / "warm.html", platform=setup.platform)  # imports, caches
        cases = [
            ("one platform", {"smc-fan": every["smc-fan"]}, 30),
            ("one platform", {"smc-fan": every["smc-fan"]}, 60),
        ]
        cases.append((f"{len(every)} platforms", every, 30))
        for what, source, fps in cases:
            walls = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                info = export_html(source, Path(d) / f"a{fps}.html", fps=fps, platform=setup.platform)
                walls.append(time.perf_counter() - t0)
            wall = statistics.median(walls)
            target = "  (target < 1 s, < 3 MB)" if len(source) == 5 else ""
            print(
                f"  {what}, {fps} fps: {info.frames} frames, {info.size_bytes / 1e6:.2f} MB, {wall:.3f} s "
                f"(ratio to reading the viewer script {wall / base:.0f}){target}"
            )
            out[f"{what}_{fps}fps_s"] = wall
            out[f"{what}_{fps}fps_MB"] = info.size_bytes / 1e6
    return out


if __name__ == "__main__":
    main()
