"""smc-fan's velocity input: the reference rig's 0.3 m/s mapped to +-1 on every rig, or a scale that follows the rig?

The network's position input is normalised by the rig (its mid-stroke to 0, its half stroke to
+-1); its velocity input is divided by 0.3 m/s on every rig (``FANConfig.velocity_scale``), the
reference rig's scale. This study runs smc-fan on each zoo rig (``tests/zoo``), on both plants,
with the velocity scale at the fixed 0.3 m/s and at 0.5, 1.2, 1.6, 2 and 3 times the rig's half
stroke per second (1.2 per second is the reference's 0.3 m/s on its 0.25 m half stroke). The
rest of smc-fan's gains are designed as ``compare`` designs them. Per run: the RMS leg error
(``rms_error_m``) as a share of the RMS leg motion, as the zoo's table gives it, the command's
energy above 10 Hz where it is over 5 % (the zoo's chattering line), or ``stopped``. Nothing
here changes a default; it is a measurement. ``--quick``: the bench's linear plant, 2 s runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.runs import build
from stewart_pin.control.fuzzy import FANConfig

sys.path.insert(0, str(Path(__file__).parent))
from study_fan_observer import share  # noqa: E402  (smc-fan's error over the leg motion, the zoo's figure)

ZOO = Path(__file__).resolve().parents[1] / "tests" / "zoo"
RIGS = ("bench", "reference", "shaker", "cockpit")
#: The velocity scales tried: ``("fixed", 0.3)`` in m/s, the others in half strokes per second.
SCALES = (("fixed", 0.3), ("rate", 0.5), ("rate", 1.2), ("rate", 1.6), ("rate", 2.0), ("rate", 3.0))


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the bench's linear plant, 2 s runs")
    args = ap.parse_args(argv)
    cases = [("bench", "linear")] if args.quick else [(r, p) for r in RIGS for p in ("linear", "hydraulic")]
    out: dict[str, float] = {}
    print("| rig | plant | half stroke | 0.3 m/s | " + " | ".join(f"{k:g} x half / s" for _, k in SCALES[1:]) + " |")
    print("|---|---|---|" + "---|" * len(SCALES))
    for rig, plant in cases:
        s = load_scenario(ZOO / f"{rig}.toml").replace(plant=plant)
        if args.quick:
            s = s.replace(duration=2.0, transient=0.5)
        setup = build(s)
        half = setup.limits.stroke_half
        out[f"{rig}/{plant}/half_stroke_m"] = half
        cells = []
        for kind, k in SCALES:
            v = k if kind == "fixed" else k * half
            at = f"{rig}/{plant}/{kind}-{k:g}"
            fan = FANConfig(velocity_scale=v)
            c = compare(s, ["smc-fan"], options={"smc-fan": {"fan": fan}}, workers=1, setup=setup)
            done = c.metrics["smc-fan"].get("status", "completed") == "completed"
            out[f"{at}/completed"] = float(done)
            out[f"{at}/share"] = share(c, s.transient) if done else float("nan")
            out[f"{at}/hf_fraction"] = float(c.metrics["smc-fan"]["hf_fraction"]) if done else float("nan")
            chatter = (
                f", {100 * out[f'{at}/hf_fraction']:.2g} % > 10 Hz" if done and out[f"{at}/hf_fraction"] > 0.05 else ""
            )
            cells.append(f"{100 * out[f'{at}/share']:.3g} %{chatter}" if done else "stopped")
        print(f"| {rig} | {plant} | {half:.3g} m | " + " | ".join(cells) + " |", flush=True)
    return out


if __name__ == "__main__":
    main()
