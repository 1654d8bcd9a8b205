"""What limits the rig zoo's hydraulic rows: the valve, the legs' own oscillation, or the loop.

The zoo's hydraulic rows miss the 1 % target (``docs/results.md``, "The rig zoo"). This study takes
each rig's runs apart, on the hydraulic plant at the scenario's period with the designed gains
(as ``compare`` runs them), per controller:

- the RMS leg error's share of the RMS leg motion, on the worst leg and on the other five;
- the time any leg's command is at the valve limit (``saturation_s``);
- the error's energy above 10 Hz (``error_hf_fraction``): the legs oscillating at an oil column;
- how much of the error a lag and an inertia would explain: the share of its mean square that a
  least-squares fit per leg on the reference's leg velocity and acceleration removes;

and reruns the reference rig with its valve's rated flow raised to what the package's own sizing
check asks for the motion (``SizingProblem.suggested``: the figure ``compare`` prints in its
warning), to show what the reference's row measures once the valve can follow the motion.
``--quick``: the reference only, 4 s runs. Nothing here changes a default; it is a measurement.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.runs import build

from stewart_pin.simulation.trajectory import pose_samples

ZOO = Path(__file__).resolve().parents[1] / "tests" / "zoo"
CONTROLLERS = ("smc", "smc-fan", "smc-eso", "pid")
RIGS = ("bench", "reference", "shaker", "cockpit")


def sized_flow(setup) -> float | None:  # noqa: ANN001
    """The rated flow [m^3/s] the package's sizing check suggests for the scenario's motion, or ``None`` if it suffices."""
    s = setup.scenario
    t = np.arange(0.0, s.duration + 1e-9, s.dt)
    poses, rates, _ = pose_samples(setup.reference, t)
    speeds = np.einsum("nij,nj->ni", setup.platform.leg_jacobian(poses), rates)
    problems = s.rig.summary(platform=setup.platform).speed_problems(speeds)
    return problems[0].suggested if problems else None


def explained_by_lag_and_inertia(e: np.ndarray, v: np.ndarray, a: np.ndarray) -> float:
    """Share of ``mean(e^2)`` a per-leg least-squares fit ``e ~ alpha v + beta a`` removes (0 to 1)."""
    left = 0.0
    for j in range(e.shape[1]):
        A = np.column_stack([v[:, j], a[:, j]])
        coef, *_ = np.linalg.lstsq(A, e[:, j], rcond=None)
        left += float(np.sum((e[:, j] - A @ coef) ** 2))
    total = float(np.sum(e**2))
    return 1.0 - left / total if total > 0 else 0.0


def rows(case: str, s) -> list[dict]:  # noqa: ANN001
    """Per controller of ``s`` on the hydraulic plant: the figures listed in the module doc."""
    c = compare(s, list(CONTROLLERS), workers=1)
    out = []
    for n in CONTROLLERS:
        r, m = c.results[n], c.metrics[n]
        keep = r.t >= s.transient
        ref, e = r.l_ref[keep], (r.l - r.l_ref)[keep]
        motion = float(np.sqrt(np.mean((ref - ref.mean(axis=0)) ** 2)))
        per_leg = np.sqrt(np.mean(e**2, axis=0))
        worst = int(np.argmax(per_leg))
        v = np.gradient(r.l_ref, s.dt, axis=0)
        a = np.gradient(v, s.dt, axis=0)
        out.append(
            {
                "case": case, "controller": n, "status": m.get("status", "completed"),
                "share": m["rms_error_m"] / motion, "worst_leg": worst + 1,
                "worst_share": per_leg[worst] / motion,
                "others_share": float(np.delete(per_leg, worst).mean()) / motion,
                "saturation_s": m.get("saturation_s"), "error_hf": m.get("error_hf_fraction"),
                "lag_inertia": explained_by_lag_and_inertia(e, v[keep], a[keep]),
            }
        )  # fmt: skip
    return out


def figures(all_rows: list[dict]) -> dict[str, float]:
    """The record's figures, keyed ``case/controller/what`` (and ``rig/sized_flow`` [m^3/s] where the valve was resized)."""
    out: dict[str, float] = {
        f"{r['case'].split(',')[0]}/sized_flow": r["sized_flow"] for r in all_rows if "sized_flow" in r
    }
    for r in all_rows:
        for k in ("share", "worst_leg", "worst_share", "others_share", "saturation_s", "error_hf", "lag_inertia"):
            out[f"{r['case']}/{r['controller']}/{k}"] = float("nan") if r[k] is None else float(r[k])
    return out


def table(all_rows: list[dict]) -> str:
    lines = [
        "| rig | controller | of the leg motion | worst leg | the other five | at u_max [s] | e > 10 Hz | lag and inertia |",
        "|---|---|---|---|---|---|---|---|",
    ]
    last = None
    for r in all_rows:
        head = r["case"] if r["case"] != last else ""
        last = r["case"]
        lines.append(
            f"| {head} | {r['controller']} | {100 * r['share']:.3g} % | {100 * r['worst_share']:.3g} % (leg {r['worst_leg']}) "
            f"| {100 * r['others_share']:.3g} % | {r['saturation_s']:.2f} | {r['error_hf']:.3f} | {100 * r['lag_inertia']:.0f} % |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the reference only, 4 s runs")
    args = ap.parse_args(argv)
    rigs = ("reference",) if args.quick else RIGS
    all_rows: list[dict] = []
    for rig in rigs:
        s = load_scenario(ZOO / f"{rig}.toml").replace(plant="hydraulic")
        if args.quick:
            s = s.replace(duration=4.0)
        all_rows += rows(rig, s)
        flow = sized_flow(build(s))
        if flow is not None:
            print(
                f"{rig}: the sizing check asks hydraulics.rated_flow = {flow:.3g} m^3/s for the motion", file=sys.stderr
            )
            sized = s.replace(rig=s.rig.replace(**{"hydraulics.rated_flow": flow}))
            all_rows += [{**r, "sized_flow": flow} for r in rows(f"{rig}, valve sized", sized)]
    print(table(all_rows))
    return figures(all_rows)


if __name__ == "__main__":
    main()
