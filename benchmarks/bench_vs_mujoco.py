"""MuJoCo against the package on the same mechanism, controller and accuracy, in one process, interleaved.

Usage: python benchmarks/bench_vs_mujoco.py [--quick] [--runs N] [--repeats R]

The mechanism is the package's own MJCF of the reference rig (``stewart_pin.analysis.crosscheck``:
the cylinders' moving mass as the slides' armature, tight loop closures). The controller is the
same leg-space PD with feed-forward on both sides (velocity by differencing the measurement): on
MuJoCo it is compiled (numba) and so is Eq. 20's force law, a native control callback MuJoCo
calls at every RK4 stage; per sample one Python call runs the controller and one
``mj_step(nstep=substeps)``. On the package the controller is a Python object (for a batch,
one object stepping every run's (N, 6) arrays) and the runs go through ``simulate_batch`` (CPU
per run of a batch of ``--runs``), and one ``simulate()`` as the baseline. Accuracy: each engine's largest leg-length error against itself at 100 steps per
sample is printed; MuJoCo's substeps are chosen as the fewest (of 2, 3, 4, 5, 10) that reach the
package's own error at its default steps, so both are compared at the same accuracy.
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic
from stewart_pin.analysis.crosscheck import _Engine
from stewart_pin.analysis.runs import build
from stewart_pin.analysis.scenario import load_scenario
from stewart_pin.control.batching import Batchable

from stewart_pin.simulation import simulate
from stewart_pin.simulation.batch import BatchRun, simulate_batch

KP, KD = 100.0, 5.0  # [V/m], [V s/m]: bench_simulation's PD on the linear plant, smooth (no chattering)


class PD(Batchable):
    """``u = KP (l_d - l) + KD (ld_d - ld) + bias``, ``ld`` by differencing the measurement.

    Batchable (the control layer's batched form): a batch's PDs are one object on (N, 6) arrays.
    """

    def __init__(self, bias: np.ndarray, dt: float) -> None:
        self.bias, self.dt, self.prev = bias, dt, None

    def step(self, t, lengths, ref):  # noqa: ANN001, ANN201
        ld = np.zeros(np.shape(lengths)) if self.prev is None else (lengths - self.prev) / self.dt
        self.prev = lengths.copy()
        return KP * (ref.l - lengths) + KD * (ref.ld - ld) + self.bias


@intrinsic
def _pointer(typingctx, address):  # noqa: ANN001, ANN202
    """A raw address as a ``double*`` (the live buffer of a MuJoCo array)."""
    sig = types.CPointer(types.float64)(types.uintp)

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return sig, codegen


@njit(cache=False)
def _pd(lengths, prev, l_ref, ld_ref, bias, dt, first, u):  # noqa: ANN001, ANN202
    for i in range(6):
        ld = 0.0 if first else (lengths[i] - prev[i]) / dt
        u[i] = KP * (l_ref[i] - lengths[i]) + KD * (ld_ref[i] - ld) + bias[i]
        prev[i] = lengths[i]


class _MuJoCoLoop:
    """MuJoCo's model of the run with the compiled force law as its control callback (compiled once)."""

    def __init__(self, setup, substeps: int, bias: np.ndarray) -> None:  # noqa: ANN001
        self.engine = engine = _Engine(mujoco, setup, substeps)
        self.setup, self.substeps, self.bias = setup, substeps, bias
        d, act = engine.d, setup.actuator
        K = np.ascontiguousarray(np.broadcast_to(np.asarray(act.K_sv, dtype=float), (6,)))
        damp = np.ascontiguousarray(engine.damping)
        fc = np.ascontiguousarray(engine.fc)
        vs, u_max = engine.vs, float(act.u_max)
        slides = engine.slide_v.astype(np.int64)
        self.u = np.zeros(6)
        nv = engine.m.nv
        QV, QF, UA = d.qvel.ctypes.data, d.qfrc_applied.ctypes.data, self.u.ctypes.data  # live for d's lifetime

        @cfunc(types.void(types.voidptr, types.voidptr))
        def forces(model, data):  # noqa: ANN001, ANN202
            qv = carray(_pointer(QV), (nv,))
            qf = carray(_pointer(QF), (nv,))
            uu = carray(_pointer(UA), (6,))
            for i in range(6):
                j = slides[i]
                v = qv[j]
                c = min(max(uu[i], -u_max), u_max)
                qf[j] = K[i] * c - damp[i] * v - fc[i] * np.tanh(v / vs)

        self.forces = forces

    def run(self, n: int, l_ref: np.ndarray, ld_ref: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """One closed-loop run from rest at ``q0``; the leg lengths at each sample [m], shape (n, 6)."""
        engine, u, sub = self.engine, self.u, self.substeps
        engine.assemble(q0)
        m, d = engine.m, engine.d
        d.time = 0.0
        out, prev = np.empty((n, 6)), np.zeros(6)
        home, dt, bias = engine.home_lengths, self.setup.scenario.dt, self.bias
        mujoco.set_mjcb_control(self.forces.ctypes)
        try:
            for k in range(n):
                lengths = home + d.qpos[engine.slide_q]
                out[k] = lengths
                _pd(lengths, prev, l_ref[k], ld_ref[k], bias, dt, k == 0, u)
                mujoco.mj_step(m, d, nstep=sub)
        finally:
            mujoco.set_mjcb_control(None)
        return out


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="2 s runs, one repeat")
    ap.add_argument("--runs", type=int, default=16, help="runs in the package's batch")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    duration = 2.0 if args.quick else 10.0
    repeats = 1 if args.quick else args.repeats
    runs = 4 if args.quick else args.runs
    s = load_scenario("paper").replace(duration=duration, transient=min(1.0, duration / 2))
    setup = build(s)
    plant, ref = setup.plant, setup.reference
    G = setup.platform.cylinder_space_dynamics(setup.platform.home_pose, np.zeros(6)).G
    bias = G / np.broadcast_to(np.asarray(setup.actuator.K_sv, dtype=float), (6,))  # hold the static load
    exact = simulate(plant, PD(bias, s.dt), ref, duration, steps_per_sample=100)
    n, q0 = len(exact.t), exact.q[0]
    l_ref, ld_ref = exact.l_ref, exact.ld_ref
    package_error = float(np.abs(simulate(plant, PD(bias, s.dt), ref, duration).l - exact.l).max())
    mj_exact = _MuJoCoLoop(setup, 100, bias).run(n, l_ref, ld_ref, q0)
    loop, mj_error = None, float("nan")
    for sub in (2, 3, 4, 5, 10):
        loop = _MuJoCoLoop(setup, sub, bias)
        mj_error = float(np.abs(loop.run(n, l_ref, ld_ref, q0) - mj_exact).max())
        if mj_error <= package_error:
            break
    assert loop is not None
    substeps = loop.substeps
    engines = float(np.abs(mj_exact - exact.l).max())

    def cpu(fn) -> float:  # noqa: ANN001
        t0 = time.process_time()
        fn()
        return time.process_time() - t0

    single, batched, mj = [], [], []
    for _ in range(repeats):  # interleaved: a drift of the machine's speed hits all three
        single.append(cpu(lambda: simulate(plant, PD(bias, s.dt), ref, duration)))
        batch = [BatchRun(plant, PD(bias, s.dt), ref) for _ in range(runs)]
        batched.append(cpu(lambda batch=batch: simulate_batch(batch, duration)) / runs)
        mj.append(cpu(lambda: loop.run(n, l_ref, ld_ref, q0)))
    med = {k: statistics.median(v) for k, v in (("single", single), ("batched", batched), ("mujoco", mj))}
    print(f"{duration:g} s of the paper motion, PD at 100 Hz, reference rig, CPU per run, median of {repeats}:")
    print(f"  accuracy: package at its default steps {package_error:.2e} m, MuJoCo at {substeps} substeps "
          f"{mj_error:.2e} m (each against itself at 100 steps); the engines at 100 steps differ by {engines:.2e} m")  # fmt: skip
    print(f"  package, one simulate():           {med['single'] * 1e3:7.1f} ms")
    print(f"  package, a batch of {runs:3d}, per run:  {med['batched'] * 1e3:7.1f} ms")
    print(f"  MuJoCo, compiled PD and force law:  {med['mujoco'] * 1e3:7.1f} ms")
    print(f"  ratio batch / MuJoCo: {med['batched'] / med['mujoco']:.2f} (target <= 1); "
          f"simulate / MuJoCo: {med['single'] / med['mujoco']:.2f}")  # fmt: skip
    return {
        "package_single_ms": med["single"] * 1e3,
        "package_batched_ms_per_run": med["batched"] * 1e3,
        "mujoco_compiled_ms": med["mujoco"] * 1e3,
        "batch_over_mujoco": med["batched"] / med["mujoco"],
        "package_error_m": package_error,
        "mujoco_substeps": float(substeps),
        "mujoco_error_m": mj_error,
        "engines_differ_m": engines,
    }


if __name__ == "__main__":
    main()
