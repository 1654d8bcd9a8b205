"""Planted bugs: each one in the working tree in turn, its named unit test run, the file put back.

Usage: python benchmarks/planted_bugs.py [--write]

Each bug is one textual change to a source file (the change must match once); the named test
is run with pytest and must fail; the file is then restored with ``git checkout`` (so run it on
a clean tree). ``--write`` puts the table into docs/testing.md between ``<!-- planted:table -->``
markers. The bugs are the kinds of mistake the tests of the model, the plants, the metrics,
the studies and the page are meant to catch, one per area.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUGS = [
    (
        "a flow-law sign (B's orifice flow into the chamber instead of out)",
        "stewart_pin/simulation/plants/kernels.py",
        "QB = -K * x * dB",
        "QB = K * x * dB",
        "tests/test_hydraulic_law.py::test_an_open_spool_fills_the_cap_side_from_supply_and_drains_the_rod_side_to_return",
    ),
    (
        "an RMS over the wrong window (the transient kept)",
        "analysis/metrics.py",
        "return float(rms(res.leg_error[res.t >= transient]).mean())",
        "return float(rms(res.leg_error).mean())",
        "tests/test_metrics.py::test_the_tracking_rms_and_peak_ignore_the_transient_exactly",
    ),
    (
        "a psi_nrmse normalisation (by the std of the perturbation, not its RMS)",
        "analysis/metrics.py",
        '"psi_nrmse": float(rms(err[keep], None) / ref)',
        '"psi_nrmse": float(rms(err[keep], None) / float(np.std(bar[keep])))',
        "tests/test_metrics.py::test_estimation_metrics_are_the_error_against_the_interval_mean_over_its_rms",
    ),
    (
        "a payload default from the wrong rig field (the platform's mass)",
        "stewart_pin/rig.py",
        "return None if self.geometry is None else float(self.geometry.payload_mass)",
        "return None if self.geometry is None else float(self.geometry.platform_mass)",
        "tests/test_rig.py::test_the_default_payload_is_the_geometrys_payload_not_another_mass",
    ),
    (
        "a seed reused across Monte-Carlo runs",
        "analysis/sweep.py",
        '"seed": int(i)} for i in range(samples)',
        '"seed": int(seed)} for i in range(samples)',
        "tests/test_montecarlo.py::test_each_monte_carlo_run_has_its_own_seed_and_draws_that_depend_only_on_the_study_seed",
    ),
    (
        "a magnification formula off by one (K + 1 times the deviation)",
        "analysis/animation.py",
        "out[:, :3] = q_ref[:, :3] + magnify * (q[:, :3] - q_ref[:, :3])",
        "out[:, :3] = q_ref[:, :3] + (magnify + 1) * (q[:, :3] - q_ref[:, :3])",
        "tests/test_animation.py::test_magnified_poses_scale_the_pose_difference",
    ),
]


def plant(what: str, f: str, old: str, new: str, test: str) -> str:
    """One table row: the bug, its file, the test and whether the test failed with it."""
    p = ROOT / f
    text = p.read_text(encoding="utf-8")
    if text.count(old) != 1:
        raise SystemExit(f"{f}: the text to change is not there exactly once: {old!r}")
    p.write_text(text.replace(old, new), encoding="utf-8")
    try:
        r = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", test],
            cwd=ROOT, capture_output=True, text=True, timeout=600,
        )  # fmt: skip
    finally:
        subprocess.run(["git", "checkout", "--", f], cwd=ROOT, check=True)
    name = test.split("::", 1)[1]
    return f"| {what} | `{f}` | `{test.split('::')[0]}::{name}` | {'fails' if r.returncode else '**passes**'} |"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="put the table into docs/testing.md")
    args = ap.parse_args(argv)
    rows = ["| planted bug | file | unit test | with the bug |", "|---|---|---|---|"]
    for bug in BUGS:
        rows.append(plant(*bug))
        print(rows[-1], flush=True)
    if args.write:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from _blocks import write_blocks

        write_blocks([ROOT / "docs" / "testing.md"], "planted", {"table": "\n".join(rows)})
    return 0 if all(r.endswith("| fails |") for r in rows[2:]) else 1


if __name__ == "__main__":
    sys.exit(main())
