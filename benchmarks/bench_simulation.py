"""Simulation speed and accuracy: 10 s of the paper motion under a PD controller at 100 Hz.

Usage: python benchmarks/bench_simulation.py [--quick]

For each plant and integrator it prints the wall time (median of repeats), the
real-time factor, and the largest pose difference from an RK4 reference at
10 kHz computed in the same run. Targets: linear <= 0.5 s, hydraulic <= 1.5 s,
both within 1e-6 m of the reference.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import stewart_pin as sp
from stewart_pin.simulation import simulate
from stewart_pin.simulation.plants import HydraulicPlant, LinearPlant
from stewart_pin.simulation.trajectory import Sine, SumOfSines


class PD:
    def __init__(self, kp: float, kd: float, bias: float) -> None:
        self.kp, self.kd, self.bias, self.prev = kp, kd, bias, None

    def step(self, t, lengths, ref):  # noqa: ANN001, ANN201
        ld = np.zeros(6) if self.prev is None else (lengths - self.prev) / 0.01
        self.prev = lengths
        return self.kp * (ref.l - lengths) + self.kd * (ref.ld - ld) + self.bias


def _kernel_floor(p) -> float:  # noqa: ANN001
    """crba + computeCoriolisMatrix + gravity + joint Jacobians and their rate at one state [s]."""
    import timeit

    import pinocchio as pin

    st = p.state(p.home_pose + 0.01, np.full(6, 0.1))
    m, d, Q, Qd = p.model, p.model.createData(), np.array(st.Q), np.array(st.Qd)

    def kernels() -> None:
        pin.crba(m, d, Q)
        pin.computeCoriolisMatrix(m, d, Q, Qd)
        pin.computeGeneralizedGravity(m, d, Q)
        pin.computeJointJacobians(m, d, Q)
        pin.computeJointJacobiansTimeVariation(m, d, Q, Qd)

    return min(timeit.repeat(kernels, number=500, repeat=5)) / 500


def _evaluation_costs(plant) -> tuple[float, float]:  # noqa: ANN001
    """One derivative evaluation [s]: the simulator's path on a sample workspace, and through a state object."""
    import timeit

    p = plant.platform
    x = plant.initial_state(p.home_pose + 0.01)
    x[6:12] = 0.05
    u = np.full(6, 0.3)
    held = plant.hold(u)
    fast = min(timeit.repeat(lambda: plant.held_derivative(0.0, x, held), number=2000, repeat=7)) / 2000
    slow = min(timeit.repeat(lambda: plant.derivative(0.0, x, u), number=2000, repeat=7)) / 2000
    return fast, slow


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    duration, repeats = (1.0, 1) if args.quick else (10.0, 3)
    p = sp.StewartPlatform.from_urdf()
    ref = SumOfSines(tuple(p.home_pose), {"z": (Sine(0.05, 0.5),), "pitch": (Sine(0.087, 0.3),)}, 1.0)
    cases = [
        ("linear", LinearPlant(p, sp.HydraulicActuator()), (100.0, 5.0, 0.5)),
        ("hydraulic", HydraulicPlant(p), (300.0, 0.0, 0.0)),
    ]
    floor = _kernel_floor(p)
    print(f"{duration:.0f} s of the paper motion, PD at 100 Hz (median of {repeats}; one core)")
    print(f"  kernel floor: the five Pinocchio kernels at one state, measured now: {floor * 1e6:.1f} us")
    out = {"kernel_floor_us": floor * 1e6}
    for name, plant, _ in cases:
        fast, slow = _evaluation_costs(plant)
        print(
            f"  {name:<9} one derivative evaluation: {fast * 1e6:.1f} us on the sample workspace, "
            f"{slow * 1e6:.1f} us through a state object (ratio {slow / fast:.2f})"
        )
        out[f"{name}_evaluation_us"] = fast * 1e6
    linear_wall = None
    for name, plant, gains in cases:
        reference = simulate(plant, PD(*gains), ref, duration, steps_per_sample=100)
        options = [
            ("rk4 default", {}),
            ("rk4 x2 steps", {"steps_per_sample": 2 * plant.rk4_steps_per_sample}),
            ("scipy DOP853 1e-8", {"integrator": "scipy", "rtol": 1e-8, "atol": 1e-10}),
        ]
        for label, kw in options:
            walls, res = [], None
            for _ in range(repeats if "scipy" not in label else 1):
                t0 = time.perf_counter()
                res = simulate(plant, PD(*gains), ref, duration, **kw)
                walls.append(time.perf_counter() - t0)
            wall = statistics.median(walls)
            err = float(np.abs(res.q - reference.q).max())
            steps = res.meta["steps_per_sample"]
            print(
                f"  {name:<9} {label:<18} steps/sample {steps!s:>4}  wall {wall:6.3f} s  "
                f"x{duration / wall:6.1f} real time  max |q - q_ref| {err:.2e} m"
            )
            if label == "rk4 default":
                evals = len(res) * steps * 4
                ratio = wall / (evals * floor)
                out[f"{name}_run_s"] = wall
                out[f"{name}_run_ratio_to_floor"] = ratio
                out[f"{name}_run_error_m"] = err
                target = 2.5 if name == "linear" else None
                line = f"    ratio to (evaluations x floor) {ratio:.2f} ({evals} evaluations)"
                if target is not None:
                    line += f", target <= {target}"
                    linear_wall = wall
                elif linear_wall is not None:
                    line += f"; ratio to the linear plant {wall / linear_wall:.2f}, target <= 2"
                print(line)
    return out


if __name__ == "__main__":
    main()
