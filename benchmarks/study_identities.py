"""The model's identities and the perturbation's parts on the reference rig: the figures of ``docs/results.md``.

Usage:
    python benchmarks/study_identities.py [--samples N] [--seed S]

The same computation as ``stewart-pin decompose`` (``analysis.decomposition.identity_report``):
the identities over ``N`` random workspace states (default 50, seed 0), the recorded ``Psi`` of
smc-fan's closed-loop run on the paper scenario against ``pinocchio.constraintDynamics`` with
Eq. 20 written out, and the RMS of each part of ``Psi`` over the standard motion relative to the
nominal force. Prints them and returns them as figures (``identity/NAME/worst``, ``.../tolerance``,
``budget/PART``) for ``benchmarks/records.py``, which renders the table of ``docs/results.md``.
Exits non-zero (as ``decompose`` does) if an identity fails its tolerance.
"""

from __future__ import annotations

import argparse
import sys

from stewart_pin.analysis.decomposition import identity_report
from stewart_pin.analysis.scenario import BUILTIN

import stewart_pin as sp

#: Each identity's check name -> its key in the figures (``benchmarks/records.py`` names the rows).
KEYS = {
    "reduced dynamics = pinocchio.constraintDynamics": "constraint_dynamics",
    "J = central finite differences": "jacobian",
    "Jdot = central finite differences": "jacobian_dot",
    "Mdot_P - 2 C_P skew (task space)": "skew_task",
    "Mdot~ - 2 C~ skew (cylinder space)": "skew_cylinder",
    "recorded Psi of a closed loop = constraintDynamics + Eq. 20": "closed_loop_psi",
    "Eq. 19: M~ ldd + C~ ld + G~ = f": "eq19",
    "Eq. 22: K_sv u - M_TL ldd - C_TL ld = sum of parts": "eq22",
}


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    checks, budget, _ = identity_report(
        sp.StewartPlatform.from_urdf(), BUILTIN["paper"], "smc-fan", args.samples, args.seed
    )
    out: dict[str, float] = {"samples": float(args.samples), "seed": float(args.seed)}
    print(f"identities over {args.samples} random workspace states (seed {args.seed}) and one closed-loop run:")
    for c in checks:
        key = KEYS[c.name]  # a renamed check must be named here too (and in records.IDENTITY_ROWS)
        print(f"  {'ok  ' if c.passed else 'FAIL'} {c.name:<60} worst {c.worst:9.2e}  tol {c.tolerance:.0e}")
        out[f"identity/{key}/worst"] = c.worst
        out[f"identity/{key}/tolerance"] = c.tolerance
    print(f"perturbation parts, RMS relative to the nominal force (RMS {budget['nominal_rms_N']:.1f} N):")
    for k, v in budget.items():
        print(f"  {k:<24} {v:9.4g}")
        out[f"budget/{k}"] = float(v)
    if not all(c.passed for c in checks):
        sys.exit("an identity failed its tolerance")
    return out


if __name__ == "__main__":
    main()
