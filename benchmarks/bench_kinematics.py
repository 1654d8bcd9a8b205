"""Kinematics timings: one pose and a batch of poses (issue targets: <50 us, <2 us per pose).

Usage: python benchmarks/bench_kinematics.py [--quick]
The baseline measured in the same run is one Pinocchio forwardKinematics on
the 25-dof tree, which costs about what the closed form should.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).parent))
from _timing import median_time  # noqa: E402

import stewart_pin as sp  # noqa: E402
from stewart_pin.model.validation import sample_states  # noqa: E402


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="few repeats, to prove the script runs")
    args = ap.parse_args(argv)
    number, repeats, batch = (50, 3, 1000) if args.quick else (2000, 7, 10000)
    p = sp.StewartPlatform.from_urdf()
    q, _ = sample_states(p, np.random.default_rng(0), batch)
    q1 = q[0]
    kin = p.kinematics
    Q = p.configuration(q1)
    data = p.model.createData()
    base = median_time(lambda: pin.forwardKinematics(p.model, data, Q), number, repeats)
    one = median_time(lambda: (kin.leg_lengths(q1), kin.leg_jacobian(q1)), number, repeats)
    fused = median_time(lambda: kin.leg_lengths_and_jacobian(q1), number, repeats)
    nb = max(1, number // 200)
    batched = median_time(lambda: kin.leg_lengths_and_jacobian(q), nb, repeats) / batch
    fk = median_time(lambda: kin.forward_kinematics(kin.leg_lengths(q1)), max(1, number // 10), repeats)
    out = {
        "pinocchio_forwardKinematics_us": base * 1e6,
        "leg_lengths+leg_jacobian_us": one * 1e6,
        "leg_lengths_and_jacobian_us": fused * 1e6,
        f"batched_per_pose_us(N={batch})": batched * 1e6,
        "forward_kinematics_us": fk * 1e6,
    }
    print(f"kinematics (median of {repeats} runs of {number} calls; one core)")
    for k, v in out.items():
        print(f"  {k:<36} {v:9.2f}")
    print(f"  ratio one pose / Pinocchio forwardKinematics: {one / base:.1f}")
    return out


if __name__ == "__main__":
    main()
