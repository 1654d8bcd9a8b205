"""What limits the fast shaker table of the rig zoo: its friction, the control period, the network's adaptation time.

On the zoo's shaker (``tests/zoo/shaker.toml``: 0.5 m, 60 kg, 2-3 Hz cues, a 200 Hz valve)
smc-fan's RMS leg error is about 10 % of the RMS leg motion on the linear plant at 10 ms and
its estimate barely beats a constant (``psi_skill`` near 1), where the zoo's target is 1 %.
This study runs the shaker on the linear plant and measures, per case and controller, the error's
share of the leg motion, the command's energy above 10 Hz and ``psi_skill``:

- ``10 ms``: the zoo's scenario as it is;
- ``10 ms, no friction``: the same with the actuator's Coulomb and viscous friction set to zero
  (is the friction, which no smooth estimator follows through a velocity reversal, the cause?);
- ``2 ms``: the control period a fifth (the designed gains follow the period);
- ``2 ms, adaptation A s``: smc-fan only, with the network's adaptation time ``A`` instead of the
  default 0.05 s (five samples at 10 ms, 25 at 2 ms).

``--quick``: 3 s runs, the 10 ms cases only. Nothing here changes a default; it is a measurement.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.compare import compare
from stewart_pin.control.fuzzy import FANConfig

sys.path.insert(0, str(Path(__file__).parent))
from study_hydraulic_zoo import controller_rows  # noqa: E402

ZOO = Path(__file__).resolve().parents[1] / "tests" / "zoo"
CONTROLLERS = ("smc", "smc-fan", "smc-eso", "pid")
ADAPTATION = (0.01, 0.02, 0.1)


def cases(quick: bool) -> list[tuple[str, float, bool, float | None, tuple[str, ...]]]:
    """``(label, dt, friction, adaptation time, controllers)`` of each case."""
    out = [("10 ms", 0.01, True, None, CONTROLLERS), ("10 ms, no friction", 0.01, False, None, CONTROLLERS)]
    if not quick:
        out.append(("2 ms", 0.002, True, None, CONTROLLERS))
        out += [(f"2 ms, adaptation {a:g} s", 0.002, True, a, ("smc-fan",)) for a in ADAPTATION]
    return out


def run_case(
    dt: float, friction: bool, adaptation: float | None, names: tuple[str, ...], duration: float
) -> list[dict]:
    """One case's runs on the linear plant: per controller its status, error share, energy above 10 Hz and skill."""
    s = load_scenario(ZOO / "shaker.toml").replace(plant="linear", dt=dt, duration=duration)
    if not friction:
        s = s.replace(rig=s.rig.replace(**{"actuator.coulomb_friction": 0.0, "actuator.viscous_friction": 0.0}))
    opts = {"smc-fan": {"fan": FANConfig(adaptation_time=adaptation)}} if adaptation is not None else {}
    c = compare(s, list(names), options=opts, workers=1)
    nan = float("nan")
    return [
        {
            **row,
            "share": nan if row["share"] is None else row["share"],
            "hf": nan if row["hf"] is None else float(row["hf"]),
            "skill": nan if row["skill"] is None else float(row["skill"]),
        }
        for row in controller_rows(c, names)
    ]


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="3 s runs, the 10 ms cases only")
    args = ap.parse_args(argv)
    duration = 3.0 if args.quick else 10.0
    print(f"{'case':<24} {'controller':<8} {'of motion':>9} {'u > 10 Hz':>9} {'skill':>6}  status")
    figures: dict[str, float] = {}
    for label, dt, friction, adaptation, names in cases(args.quick):
        for r in run_case(dt, friction, adaptation, names, duration):
            key = f"{label}/{r['controller']}"
            figures[f"{key}/share"] = r["share"]
            figures[f"{key}/hf"] = r["hf"]
            figures[f"{key}/skill"] = r["skill"]
            figures[f"{key}/completed"] = float(r["status"] == "completed")
            print(f"{label:<24} {r['controller']:<8} {100 * r['share']:>8.2f}% {r['hf']:>9.3f} {r['skill']:>6.2f}  "
                  f"{r['status']}", flush=True)  # fmt: skip
    return figures


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
