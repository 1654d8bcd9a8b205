"""Planted bugs: each one in the working tree in turn, its named unit test run, the file put back.

Usage: python benchmarks/planted_bugs.py [--write] [--controllers]

Each bug is one textual change to a source file (the change must match once); the named test
is run with pytest and must fail; the file is then restored with ``git checkout`` (so run it on
a clean tree). ``--write`` puts the table into docs/testing.md between ``<!-- planted:table -->``
markers. The bugs are the kinds of mistake the tests of the model, the plants, the metrics,
the studies and the page are meant to catch, one per area.

``--controllers``: the controllers' bugs instead (:data:`CONTROL_BUGS`), each with its unit
tests and the figures of record of the paper case that move with it (``tests/anchors.py
--check paper/linear``: each figure outside its tolerance, anchor -> with the bug), written
between ``<!-- planted:controllers -->`` markers.
"""

from __future__ import annotations

import argparse
import contextlib
import subprocess
import sys
from collections.abc import Iterator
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


#: The controllers' bugs: (what, file, text, planted text, unit tests).
CONTROL_BUGS = [
    (
        "SMC-FAN: perturbation compensation `Psi_a^` halved in Eq. 17",
        "control/smc.py",
        "return sliding_command(self.form.a, self._inv_b, self.sliding, obs.x1, obs.x2, x1_rate, comp, psi_a, ref)",
        "return sliding_command(self.form.a, self._inv_b, self.sliding, obs.x1, obs.x2, x1_rate, comp, 0.5 * psi_a, ref)",
        ["tests/test_gains.py::test_smc_fan_cancels_a_learned_perturbation_completely"],
    ),
    (
        "conventional SMC: nominal damping term `a x2` dropped",
        "control/smc.py",
        "return (form.a * x2 - sg.K * sat(s / sg.Phi) - sg.c * ed + ldd_d) / form.b",
        "return (-sg.K * sat(s / sg.Phi) - sg.c * ed + ldd_d) / form.b",
        ["tests/test_gains.py::test_conventional_smc_cancels_the_nominal_damping"],
    ),
    (
        "SPO: observer gain `l2` doubled",
        "control/observer.py",
        "v2 = self.form.b * u + self.x3 - l2 * s",
        "v2 = self.form.b * u + self.x3 - 2 * l2 * s",
        ["tests/test_control.py::test_spo_error_poles_are_a_triple_pole_at_minus_lambda"],
    ),
    (
        "FAN: learning rate `gamma` tripled",
        "control/fuzzy.py",
        "drive = (-dt * self.gamma) * (cfg.w1 * x1_err + cfg.w2 * x2_err)",
        "drive = (-dt * 3 * self.gamma) * (cfg.w1 * x1_err + cfg.w2 * x2_err)",
        ["tests/test_gains.py"],
    ),
    (
        "Eq. 17: sliding-surface slope `c` 20 % low in `s^`",
        "control/smc.py",
        "s_hat = x1_rate - ld_d + c * (x1_hat - l_d)",
        "s_hat = x1_rate - ld_d + 0.8 * c * (x1_hat - l_d)",
        ["tests/test_control.py::test_control_law_makes_the_estimated_surface_obey_the_reaching_law"],
    ),
    (
        "FAN: weight `w2` of the velocity error halved",
        "control/fuzzy.py",
        "drive = (-dt * self.gamma) * (cfg.w1 * x1_err + cfg.w2 * x2_err)",
        "drive = (-dt * self.gamma) * (cfg.w1 * x1_err + 0.5 * cfg.w2 * x2_err)",
        ["tests/test_gains.py"],
    ),
    (
        "SMC-ESO: the innovation dropped from the law's position prediction",
        "control/smc.py",
        "x1_free = obs.x1 + obs._p * obs.x2 + obs._g12 * psi_a + l1 * nu",
        "x1_free = obs.x1 + obs._p * obs.x2 + obs._g12 * psi_a",
        [
            "tests/test_control_parts.py::test_smc_eso_under_an_unknown_perturbation_and_an_accelerating_reference_keeps_the_predicted_surface"
        ],
    ),
    (
        "designed FAN rate: the damping `a` dropped from the time-constant formula",
        "control/design.py",
        "return (L2 + a * L1) / (adaptation_time * (w1 + w2 * L1) * np.asarray(phi_sq, dtype=float))",
        "return L2 / (adaptation_time * (w1 + w2 * L1) * np.asarray(phi_sq, dtype=float))",
        [
            "tests/test_control_parts.py::test_a_designed_learning_rate_solves_the_time_constant_for_each_legs_own_damping"
        ],
    ),
]

#: How many moved figures a row of the controllers' table lists (the rest are counted).
SHOWN = 3


def _moved(lines: list[str]) -> str:
    """The anchors check's lines ``case label metric: got (anchor want)`` as ``label metric want -> got``."""
    out = []
    for line in lines:
        head, _, tail = line.partition(": ")
        parts = head.split()
        if len(parts) != 3 or "(anchor " not in tail:
            continue
        got, want = tail.split(" (anchor ", 1)
        want = want.rstrip(")")

        def fmt(v: str) -> str:
            try:
                return f"{float(v):.3g}"
            except ValueError:
                return v

        out.append(f"{parts[1]} {parts[2]} {fmt(want)} -> {fmt(got)}")
    if not out:
        return "none"
    more = f" (+{len(out) - SHOWN} more)" if len(out) > SHOWN else ""
    return "; ".join(out[:SHOWN]) + more


@contextlib.contextmanager
def _planted(f: str, old: str, new: str) -> Iterator[None]:
    """``old`` replaced by ``new`` in file ``f`` (which must hold it exactly once), put back with ``git checkout`` after."""
    p = ROOT / f
    text = p.read_text(encoding="utf-8")
    if text.count(old) != 1:
        raise SystemExit(f"{f}: the text to change is not there exactly once: {old!r}")
    p.write_text(text.replace(old, new), encoding="utf-8")
    try:
        yield
    finally:
        subprocess.run(["git", "checkout", "--", f], cwd=ROOT, check=True)


def plant_control(what: str, f: str, old: str, new: str, tests: list[str]) -> str:
    """One row of the controllers' table: the bug, its unit tests' outcome and the figures of record that moved."""
    with _planted(f, old, new):
        r = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *tests],
            cwd=ROOT, capture_output=True, text=True, timeout=900,
        )  # fmt: skip
        a = subprocess.run(
            [sys.executable, "tests/anchors.py", "--check", "paper/linear"],
            cwd=ROOT, capture_output=True, text=True, timeout=1800,
        )  # fmt: skip
    named = ", ".join(f"`{t}`" for t in tests)
    return f"| {what} | {named} | {'fails' if r.returncode else '**passes**'} | {_moved(a.stdout.splitlines())} |"


def plant(what: str, f: str, old: str, new: str, test: str) -> str:
    """One table row: the bug, its file, the test and whether the test failed with it."""
    with _planted(f, old, new):
        r = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", test],
            cwd=ROOT, capture_output=True, text=True, timeout=600,
        )  # fmt: skip
    name = test.split("::", 1)[1]
    return f"| {what} | `{f}` | `{test.split('::')[0]}::{name}` | {'fails' if r.returncode else '**passes**'} |"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="put the table into docs/testing.md")
    ap.add_argument("--controllers", action="store_true", help="the controllers' bugs, with the figures that moved")
    args = ap.parse_args(argv)
    if args.controllers:
        return _controllers(args.write)
    rows = ["| planted bug | file | unit test | with the bug |", "|---|---|---|---|"]
    for bug in BUGS:
        rows.append(plant(*bug))
        print(rows[-1], flush=True)
    if args.write:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from _blocks import write_blocks

        write_blocks([ROOT / "docs" / "testing.md"], "planted", {"table": "\n".join(rows)})
    return 0 if all(r.endswith("| fails |") for r in rows[2:]) else 1


def _controllers(write: bool) -> int:
    rows = [
        "| planted bug | unit tests | with the bug | figures of record that moved (anchor -> with the bug) |",
        "|---|---|---|---|",
    ]
    for bug in CONTROL_BUGS:
        rows.append(plant_control(*bug))
        print(rows[-1], flush=True)
    if write:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from _blocks import write_blocks

        write_blocks([ROOT / "docs" / "testing.md"], "planted", {"controllers": "\n".join(rows)})
    return 0 if all("| fails |" in r for r in rows[2:]) else 1


if __name__ == "__main__":
    sys.exit(main())
