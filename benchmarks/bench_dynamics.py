"""Dynamics timings against the Pinocchio kernels the method cannot avoid.

Usage: python benchmarks/bench_dynamics.py [--quick]

The floor is crba + computeCoriolisMatrix + computeGeneralizedGravity +
computeJointJacobians + computeJointJacobiansTimeVariation on the same tree at
the same state, timed in the same run. Targets: cylinder_space_dynamics
<= 40 us and <= 2.5x the floor; forward_dynamics <= 30 us; batched Eq. 19
< 30 us per state. Also the static leg forces of a batch of poses (Eq. 19's ``G~`` at rest, what a
run's gravity share reads at each of its samples) against the same ``G~`` taken from the full
batched reduction at zero rates, and against Pinocchio's ``computeGeneralizedGravity`` alone.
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
    number, repeats, batch = (50, 3, 20) if args.quick else (3000, 7, 1000)
    p = sp.StewartPlatform.from_urdf()
    qs, qds = sample_states(p, np.random.default_rng(0), batch)
    q, qd = qs[0], qds[0]
    f = np.full(6, 1000.0)
    ts = p.tree_state(q, qd)
    Q, Qd = ts.Q[0], ts.Qd[0]
    m, d = p.model, p.model.createData()
    kernels = {
        "crba": lambda: pin.crba(m, d, Q),
        "computeCoriolisMatrix": lambda: pin.computeCoriolisMatrix(m, d, Q, Qd),
        "computeGeneralizedGravity": lambda: pin.computeGeneralizedGravity(m, d, Q),
        "computeJointJacobians": lambda: pin.computeJointJacobians(m, d, Q),
        "computeJointJacobiansTimeVariation": lambda: pin.computeJointJacobiansTimeVariation(m, d, Q, Qd),
        "rnea": lambda: pin.rnea(m, d, Q, Qd, Qd),
    }
    k = {name: median_time(fn, number, repeats) for name, fn in kernels.items()}
    floor = sum(v for n, v in k.items() if n != "rnea")
    fd_floor = k["crba"] + k["rnea"]
    cyl = median_time(lambda: p.cylinder_space_dynamics(q, qd), number, repeats)
    task = median_time(lambda: p.task_space_dynamics(q, qd), number, repeats)
    fwd = median_time(lambda: p.forward_dynamics(q, qd, f), number, repeats)
    inv = median_time(lambda: p.inverse_dynamics(q, qd, f), number, repeats)
    bat = median_time(lambda: p.cylinder_space_dynamics_batch(qs, qds), 1, repeats) / batch
    rest = np.zeros_like(qs)
    static = median_time(lambda: p.dynamics.static_leg_forces_batch(qs), 1, repeats) / batch
    static_full = median_time(lambda: p.cylinder_space_dynamics_batch(qs, rest).G, 1, repeats) / batch
    print(f"dynamics (median of {repeats} runs of {number} calls; one core)")
    for name, v in k.items():
        print(f"  pinocchio {name:<36} {v * 1e6:8.2f} us")
    print(f"  floor (the five kernels Eq. 19 needs)          {floor * 1e6:8.2f} us")
    print(f"  task_space_dynamics                            {task * 1e6:8.2f} us")
    print(f"  cylinder_space_dynamics                        {cyl * 1e6:8.2f} us   ratio to floor {cyl / floor:.2f}")
    print(
        f"  forward_dynamics                               {fwd * 1e6:8.2f} us   ratio to crba+rnea {fwd / fd_floor:.2f}"
    )
    print(f"  inverse_dynamics                               {inv * 1e6:8.2f} us")
    print(f"  cylinder_space_dynamics_batch per state (N={batch}) {bat * 1e6:8.2f} us")
    print(
        f"  static_leg_forces_batch per pose (N={batch})       {static * 1e6:8.2f} us   "
        f"{static / k['computeGeneralizedGravity']:.2f}x computeGeneralizedGravity; "
        f"the full reduction's G~ {static_full * 1e6:.2f} us ({static_full / static:.1f}x)"
    )
    return {
        "floor_us": floor * 1e6,
        "cylinder_us": cyl * 1e6,
        "ratio": cyl / floor,
        "forward_us": fwd * 1e6,
        "batch_per_state_us": bat * 1e6,
        "static_forces_per_pose_us": static * 1e6,
        "static_forces_to_gravity_kernel": static / k["computeGeneralizedGravity"],
        "full_reduction_G_per_pose_us": static_full * 1e6,
    }


if __name__ == "__main__":
    main()
