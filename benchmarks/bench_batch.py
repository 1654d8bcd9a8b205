"""Monte-Carlo runs batched against the same runs one at a time, in one process, interleaved.

Usage:
    python benchmarks/bench_batch.py [--quick] [--runs N] [--repeats R] [--plant linear|hydraulic]
        [--controller NAME] [--scaling N1,N2,...] [--lockstep N:C1,C2,...] [--tasks N:S1,S2,...]
        [--evaluation] [--parts] [--skip-pairs] [--sweep N [--sweep-workers W,...] [--sweep-baseline M] [--dask] [--identify-ab]]

Prints, for Monte-Carlo runs of the paper scenario (payload, ``K_sv`` error and friction drawn
per run, as ``sweep --monte-carlo`` draws them):

- the CPU time per run of ``run_spec`` (each run alone, its gains designed per run), of
  ``run_batch`` with each run stepping its own controller object, and of ``run_batch`` as it
  runs (the runs in lockstep, the gains designed once, the alike controllers stepped as one
  batched form), each the median of ``R`` repeats, the three interleaved so that the machine's
  drift hits all; their ratios (each given the nominal model identified once before, as a
  sweep gives its tasks);
- the run's floor: its derivative evaluations times Pinocchio's ``crba`` + ``rnea`` measured
  here, and the batch's time as a multiple of it;
- with ``--scaling``, the batch's cost per run at each batch size (it should be flat);
- with ``--lockstep N:C1,C2,...``, the cost per run of one batch of ``N`` runs stepped in chunks
  of ``C1``, ``C2``, ... runs (``stewart_pin.simulation.batch.LOCKSTEP_RUNS``), interleaved, and
  each against the batch in one lockstep (``N`` runs at once), the baseline of the same run;
- with ``--tasks N:S1,S2,...``, the CPU per run of ``N`` runs given to ``run_batch`` in tasks of
  ``S1``, ``S2``, ... runs (as a sweep's tasks, the nominal model identified once before),
  interleaved (every other round in reverse order), the median of ``R`` repeats: what ``analysis.sweep.MAX_TASK_BATCH`` is chosen from;
- with ``--evaluation``, one derivative evaluation of a lockstep of runs, part by part, per run:
  the compiled kinematics, Pinocchio's ``crba`` + ``rnea`` (the floor), the compiled force law
  and solve, and the whole evaluation, interleaved, with the own kernels' multiple of Pinocchio's;
- with ``--parts``, where the CPU of one task of ``MAX_TASK_BATCH`` runs goes: each run's set-up
  (``build``: its platform, reference, nominal model), the lockstep loop (``simulate_batch``),
  what a completed run adds (``finish_run``, of it the gravity share of ``Psi``) and its metrics,
  each timed around its calls (no profiler), the median of ``R`` repeats;
- with ``--sweep N``, the wall time of an N-run Monte-Carlo sweep on 1 and on all workers
  (``--sweep-workers``: on these counts only, ``all`` for every core; with ``--dask`` also on a
  Dask cluster of as many workers on loopback), and the projection to 10,000 runs; with
  ``--sweep-baseline M``, also the sweep of its first ``M`` runs alone just before and just
  after, and the whole sweep's cost per run against theirs (the machine's drift and the cost's
  flatness in the number of runs, measured in the same run); with ``--identify-ab`` too (the hydraulic plant), the sweep on all workers as it
  runs (the nominal model identified once, before the tasks: ``identified_nominals``) against
  the same sweep with each task identifying its own (the baseline), interleaved, ``R`` pairs.

Every figure is CPU time of this process (``time.process_time``), so other processes on the
machine do not count; the machine's own speed still drifts, which the interleaving is for.
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import tempfile
import time
from collections import Counter

import numpy as np
import pinocchio as pin
from stewart_pin.analysis.runs import build
from stewart_pin.analysis.scenario import BUILTIN, scenario_from_dict
from stewart_pin.analysis.sweep import monte_carlo_runs, run_batch, run_spec, sweep

import stewart_pin as sp
import stewart_pin.simulation.batch as batch_module
from stewart_pin.simulation.plants.kernels import batch_kinematics as batch_kinematics_kernel

#: The sweep module itself (``stewart_pin.analysis.sweep`` the attribute is its function of that name).
sweep_module = importlib.import_module("stewart_pin.analysis.sweep")
runs_module = importlib.import_module("stewart_pin.analysis.runs")

RANGES = {"payload_mass": (100.0, 400.0), "ksv_error": (-0.2, 0.2), "friction_scale": (0.5, 2.0)}


def _specs(plant: str, controller: str, n: int, duration: float, seed: int) -> list[dict]:
    base = BUILTIN["paper"].replace(duration=duration, transient=min(1.0, duration / 2), plant=plant)
    return [r.to_dict() for r in monte_carlo_runs(base, RANGES, [controller], n, seed)]  # type: ignore[arg-type]


def _cpu(fn) -> float:  # noqa: ANN001
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def kernel_floor(plant: str, duration: float) -> tuple[float, int]:
    """Pinocchio's ``crba`` + ``rnea`` per evaluation [s] (median of 5 x 2000), and a run's evaluations."""
    platform = sp.StewartPlatform.from_urdf()
    d = platform.dynamics
    work = d.workspace()
    x = np.r_[platform.home_pose, np.full(6, 0.01)]
    work.kinematics(x)
    model, data = d.model, d._data()
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(2000):
            pin.crba(model, data, work.Q)
            pin.rnea(model, data, work.Q, work.Qd, work.bias)
        times.append((time.perf_counter() - t0) / 2000)
    s = BUILTIN["paper"].replace(plant=plant, duration=duration, transient=min(1.0, duration / 2))
    steps = build(s).plant.steps_per_sample(s.dt)
    return statistics.median(times), round(duration / s.dt) * steps * 4


def _sweep_wall(runs: list, workers: int) -> float:  # type: ignore[type-arg]
    """Wall time [s] of the sweep of ``runs`` on a pool of ``workers`` processes, into a fresh folder."""
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        sweep(runs, d, workers=workers, summary=False)
        return time.perf_counter() - t0


def _dask_sweep(runs: list, workers: int) -> float:  # type: ignore[type-arg]
    """Wall time [s] of the sweep on a local Dask cluster of ``workers`` single-threaded processes."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, host="127.0.0.1", dashboard_address=None) as cluster:
        with Client(cluster) as client, tempfile.TemporaryDirectory() as d:
            executor = client.get_executor()
            t0 = time.perf_counter()
            sweep(runs, d, executor=executor, summary=False)
            return time.perf_counter() - t0


def _pairs(args: argparse.Namespace, n: int, duration: float, repeats: int) -> dict[str, float]:
    """One at a time, batched with each run's own controller, batched as it runs: interleaved, printed.

    Each is given the nominal model identified once before (as a sweep gives its tasks; the
    hydraulic plant's identification is timed by ``--identify-ab``), so the three time the runs.
    """
    single, own, batched = [], [], []
    known = sweep_module.identified_nominals(
        [sweep_module.RunSpec(**d) for d in _specs(args.plant, args.controller, 1, duration, 0)]
    )
    for r in range(repeats):  # interleaved: a drift of the machine's speed hits all three
        specs = _specs(args.plant, args.controller, n, duration, r)
        single.append(_cpu(lambda specs=specs: [run_spec(s, known) for s in specs]) / n)
        own.append(_cpu(lambda specs=specs: run_batch(specs, share_controllers=False, nominals=known)) / n)
        batched.append(_cpu(lambda specs=specs: run_batch(specs, nominals=known)) / n)
    s_med, o_med, b_med = statistics.median(single), statistics.median(own), statistics.median(batched)
    per_eval, evals = kernel_floor(args.plant, duration)
    floor = per_eval * evals
    print(f"{n} Monte-Carlo runs of {duration:g} s, {args.controller} on the {args.plant} plant, "
          f"CPU per run, median of {repeats} interleaved repeats:")  # fmt: skip
    print(f"  one at a time (run_spec): {s_med * 1e3:7.1f} ms  {[round(x * 1e3, 1) for x in single]}")
    print(f"  batched, own controllers: {o_med * 1e3:7.1f} ms  {[round(x * 1e3, 1) for x in own]}")
    print(f"  batched (run_batch):      {b_med * 1e3:7.1f} ms  {[round(x * 1e3, 1) for x in batched]}")
    print(f"  ratio one at a time / batched: {s_med / b_med:.2f}; "
          f"own controllers / one batched controller: {o_med / b_med:.2f}")  # fmt: skip
    print(f"  floor: {evals} evaluations x {per_eval * 1e6:.2f} us (crba + rnea) = {floor * 1e3:.1f} ms; "
          f"batched at {b_med / floor:.2f}x it, one at a time at {s_med / floor:.2f}x")  # fmt: skip
    return {
        f"{args.plant}_one_at_a_time_ms_per_run": s_med * 1e3,
        f"{args.plant}_batched_ms_per_run": b_med * 1e3,
        f"{args.plant}_batch_gain": s_med / b_med,
        f"{args.plant}_batched_own_controllers_ms_per_run": o_med * 1e3,
        f"{args.plant}_shared_controller_gain": o_med / b_med,
        f"{args.plant}_batched_ratio_to_floor": b_med / floor,
    }


def _evaluation(args: argparse.Namespace, repeats: int) -> dict[str, float]:
    """One derivative evaluation of a lockstep of ``LOCKSTEP_RUNS`` runs, part by part, per run [us].

    The parts of ``_BatchPlant._derivative``, each called alone on the same states (home, a small
    rate, each run its own valve command): the compiled tree-state kernel of every run, Pinocchio's
    ``crba`` + ``rnea`` per run (the floor), the compiled force law and Eq. 18's solve of every
    run, and the whole evaluation; each the median of ``repeats`` x 7 rounds of 300 calls.
    """
    n = batch_module.LOCKSTEP_RUNS
    specs = _specs(args.plant, args.controller, n, 2.0, 4000)
    plants = [build(scenario_from_dict(d["scenario"], d["key"])).plant for d in specs]
    bp = batch_module._BatchPlant(plants)
    rng = np.random.default_rng(0)
    X = np.ascontiguousarray([p.initial_state(p.platform.home_pose) for p in plants])
    X[:, 6:12] = rng.normal(0.0, 0.01, (n, 6))
    held = np.ascontiguousarray([p.hold(rng.normal(0.0, 0.5, 6)).value for p in plants])
    out, idx = np.zeros_like(X), np.arange(n, dtype=np.int64)
    kin, law = batch_kinematics_kernel, bp.kernel

    def pinocchio() -> None:
        for model, data, Q, Qd, bias in bp.args:
            pin.crba(model, data, Q)
            pin.rnea(model, data, Q, Qd, bias)

    def force_law() -> None:
        law(idx, bp.M, bp.h, bp.work, bp.nq, bp.nv, bp.rows, bp.support, held, bp.stroke, *bp.params, bp.wrench,
            X, out, bp.status)  # fmt: skip

    parts = {
        "kinematics": lambda: kin(idx, X, bp.floats, bp.ints, bp.work, bp.ok),
        "pinocchio": pinocchio,
        "force_law": force_law,
        "evaluation": lambda: bp._derivative(idx, X, held, out),
    }
    parts["evaluation"]()
    per: dict[str, list[float]] = {name: [] for name in parts}
    for _ in range(7 * repeats):
        for name, fn in parts.items():  # interleaved: a drift of the machine's speed hits all
            t0 = time.perf_counter()
            for _ in range(300):
                fn()
            per[name].append((time.perf_counter() - t0) / 300 / n * 1e6)
    med = {name: statistics.median(v) for name, v in per.items()}
    print(f"  one derivative evaluation of {n} {args.plant} runs, per run (median of {7 * repeats} x 300 calls):")
    for name, v in med.items():
        print(f"    {name:<11} {v:6.2f} us  {v / med['pinocchio']:5.2f} x Pinocchio's")
    out_ = {f"{args.plant}_evaluation_{name}_us": v for name, v in med.items()}
    own = med["kinematics"] + med["force_law"]
    out_[f"{args.plant}_evaluation_own_kernels_over_pinocchio"] = own / med["pinocchio"]
    out_[f"{args.plant}_evaluation_over_pinocchio"] = med["evaluation"] / med["pinocchio"]
    return out_


def _lockstep(args: argparse.Namespace, duration: float, repeats: int) -> dict[str, float]:
    """One batch of N runs in chunks of each size, against the N runs in one lockstep, interleaved."""
    size, _, chunks = args.lockstep.partition(":")
    n, sizes = int(size), [int(c) for c in chunks.split(",") if c]
    kept = batch_module.LOCKSTEP_RUNS
    per: dict[int, list[float]] = {c: [] for c in [n, *sizes]}
    try:
        for r in range(repeats):
            specs = _specs(args.plant, args.controller, n, duration, 2000 + r)
            for c in per:
                batch_module.LOCKSTEP_RUNS = c
                per[c].append(_cpu(lambda specs=specs: run_batch(specs)) / n)
    finally:
        batch_module.LOCKSTEP_RUNS = kept
    one = statistics.median(per[n])
    print(f"  {n} runs of {duration:g} s in one batch, CPU per run by lockstep size (median of {repeats}):")
    out = {f"{args.plant}_N{n}_one_lockstep_ms_per_run": one * 1e3}
    for c in sizes:
        med = statistics.median(per[c])
        out[f"{args.plant}_N{n}_chunks_of_{c}_ms_per_run"] = med * 1e3
        print(f"    chunks of {c:5d}: {med * 1e3:7.1f} ms; ratio to one lockstep {med / one:.2f}")
    out[f"{args.plant}_N{n}_ratio_default_chunks_to_one_lockstep"] = (
        statistics.median(per[kept]) / one if kept in per else float("nan")
    )
    return out


def _tasks(args: argparse.Namespace, duration: float, repeats: int) -> dict[str, float]:
    """N runs in tasks of each size (``run_batch`` per task, as a sweep's worker runs them), interleaved."""
    size, _, chunks = args.tasks.partition(":")
    n, sizes = int(size), [int(c) for c in chunks.split(",") if c]
    specs = _specs(args.plant, args.controller, n, duration, 3000)
    known = sweep_module.identified_nominals([sweep_module.RunSpec(**d) for d in specs[:1]])
    per: dict[int, list[float]] = {c: [] for c in sizes}
    for r in range(repeats):
        for c in (
            sizes if r % 2 == 0 else sizes[::-1]
        ):  # every other round reversed: a drift of the machine's speed hits all
            per[c].append(_cpu(lambda c=c: [run_batch(specs[k : k + c], nominals=known) for k in range(0, n, c)]) / n)
    print(f"  {n} runs of {duration:g} s in tasks of each size, CPU per run (median of {repeats}, interleaved):")
    out = {}
    for c in sizes:
        med = statistics.median(per[c])
        out[f"{args.plant}_N{n}_tasks_of_{c}_ms_per_run"] = med * 1e3
        print(f"    tasks of {c:4d}: {med * 1e3:7.1f} ms  {[round(v * 1e3, 1) for v in per[c]]}")
    return out


#: What ``--parts`` times in ``run_batch`` (names it calls in ``analysis.sweep``), and inside ``finish_run``.
PARTS = ("build", "simulate_batch", "finish_run", "metrics")


def _parts(args: argparse.Namespace, duration: float, repeats: int) -> dict[str, float]:
    """Where the CPU of one task of ``MAX_TASK_BATCH`` runs goes, each part timed around its calls."""
    n = sweep_module.MAX_TASK_BATCH
    specs = _specs(args.plant, args.controller, n, duration, 4000)
    known = sweep_module.identified_nominals([sweep_module.RunSpec(**d) for d in specs[:1]])
    spent: Counter[str] = Counter()

    def timed(fn, name):  # noqa: ANN001, ANN202
        def call(*a, **k):  # noqa: ANN002, ANN003, ANN202
            t0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                spent[name] += time.process_time() - t0

        return call

    originals = {name: getattr(sweep_module, name) for name in PARTS}
    share = runs_module.gravity_share
    totals: list[float] = []
    shares: dict[str, list[float]] = {name: [] for name in (*PARTS, "gravity_share")}
    try:
        for name, fn in originals.items():
            setattr(sweep_module, name, timed(fn, name))
        runs_module.gravity_share = timed(share, "gravity_share")
        for _ in range(repeats):
            spent.clear()
            totals.append(_cpu(lambda: run_batch(specs, nominals=known)) / n)
            for name in shares:
                shares[name].append(spent[name] / n)
    finally:
        for name, fn in originals.items():
            setattr(sweep_module, name, fn)
        runs_module.gravity_share = share
    total = statistics.median(totals)
    print(f"  one task of {n} runs of {duration:g} s, CPU per run by part (median of {repeats}): {total * 1e3:.1f} ms")
    out = {f"{args.plant}_task_ms_per_run": total * 1e3}
    for name, values in shares.items():
        med = statistics.median(values)
        out[f"{args.plant}_task_{name}_ms_per_run"] = med * 1e3
        inside = " (inside finish_run)" if name == "gravity_share" else ""
        print(f"    {name:<15} {med * 1e3:7.1f} ms  {med / total:6.1%}{inside}")
    return out


def main(argv: list[str] | None = None) -> dict[str, float]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="2 s runs, 8 per repeat, 2 repeats")
    ap.add_argument("--runs", type=int, default=32)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--plant", default="linear")
    ap.add_argument("--controller", default="smc-fan")
    ap.add_argument("--scaling", default="", help="batch sizes to time, comma-separated")
    ap.add_argument("--duration", type=float, default=None, help="run length [s] (default 10, --quick 2)")
    ap.add_argument("--lockstep", default="", help="N:C1,C2,...: N runs in chunks of C1, C2, ... runs")
    ap.add_argument("--tasks", default="", help="N:S1,S2,...: N runs given to run_batch in tasks of S1, S2, ... runs")
    ap.add_argument("--evaluation", action="store_true", help="one derivative evaluation of a lockstep, part by part")
    ap.add_argument("--parts", action="store_true", help="where the CPU of one task of MAX_TASK_BATCH runs goes")
    ap.add_argument(
        "--skip-pairs", action="store_true", help="only the scaling, lockstep, tasks, parts and sweep figures"
    )
    ap.add_argument("--sweep", type=int, default=0, help="time a Monte-Carlo sweep of this many runs")
    ap.add_argument("--sweep-workers", default="1,all", help="with --sweep: the worker counts, comma-separated")
    ap.add_argument(
        "--sweep-baseline", type=int, default=0, help="with --sweep: its first N runs swept alone before and after"
    )
    ap.add_argument("--dask", action="store_true", help="with --sweep: also on a Dask cluster on loopback")
    ap.add_argument(
        "--identify-ab", action="store_true", help="with --sweep: identified once against once per task, in pairs"
    )
    args = ap.parse_args(argv)
    duration = args.duration if args.duration is not None else (2.0 if args.quick else 10.0)
    n = 8 if args.quick else args.runs
    repeats = 2 if args.quick else args.repeats
    warm = _specs(args.plant, args.controller, 2, duration, 99)
    run_spec(warm[0])
    run_batch(warm)
    out: dict[str, float] = {}
    if not args.skip_pairs:
        out.update(_pairs(args, n, duration, repeats))
    if args.scaling:
        print("  batch size -> CPU per run:")
        for size in [int(v) for v in args.scaling.split(",")]:
            specs = _specs(args.plant, args.controller, size, duration, 1000 + size)
            per = _cpu(lambda specs=specs: run_batch(specs)) / size
            out[f"{args.plant}_ms_per_run_at_N{size}"] = per * 1e3
            print(f"    N = {size:5d}: {per * 1e3:7.1f} ms")
    if args.evaluation:
        out.update(_evaluation(args, repeats))
    if args.lockstep:
        out.update(_lockstep(args, duration, repeats))
    if args.tasks:
        out.update(_tasks(args, duration, repeats))
    if args.parts:
        out.update(_parts(args, duration, repeats))
    if args.sweep:
        base = BUILTIN["paper"].replace(duration=duration, transient=min(1.0, duration / 2), plant=args.plant)
        runs = monte_carlo_runs(base, RANGES, [args.controller], args.sweep, 5)  # type: ignore[arg-type]
        every = len(os.sched_getaffinity(0))
        counts = [every if w == "all" else int(w) for w in args.sweep_workers.split(",")]
        for workers in sorted(set(counts)):
            if args.sweep_baseline:  # the machine's speed now, and the flatness of the cost per run in N
                before = _sweep_wall(runs[: args.sweep_baseline], workers)
            wall = _sweep_wall(runs, workers)
            out[f"{args.plant}_sweep_ms_per_run_{workers}_workers"] = wall / args.sweep * 1e3
            print(f"  sweep of {args.sweep} runs on {workers} worker(s): {wall:.1f} s wall, "
                  f"{wall / args.sweep * 1e3:.0f} ms per run; 10,000 runs would take {wall / args.sweep * 1e4 / 60:.1f} min")  # fmt: skip
            if args.sweep_baseline:
                after = _sweep_wall(runs[: args.sweep_baseline], workers)
                base_ms = (before + after) / 2 / args.sweep_baseline * 1e3
                ratio = wall / args.sweep * 1e3 / base_ms
                out[f"{args.plant}_sweep_baseline_ms_per_run_{workers}_workers"] = base_ms
                out[f"{args.plant}_sweep_ratio_to_baseline_{workers}_workers"] = ratio
                print(f"  its first {args.sweep_baseline} runs alone, before and after: {before:.1f} s and {after:.1f} s,"
                      f" {base_ms:.0f} ms per run; the whole sweep's cost per run is {ratio:.2f} times theirs")  # fmt: skip
        if args.dask:
            wall = _dask_sweep(runs, every)
            out[f"{args.plant}_sweep_ms_per_run_dask_{every}_workers"] = wall / args.sweep * 1e3
            print(f"  sweep of {args.sweep} runs on a {every}-worker Dask cluster (loopback): {wall:.1f} s wall, "
                  f"{wall / args.sweep * 1e3:.0f} ms per run; 10,000 runs would take {wall / args.sweep * 1e4 / 60:.1f} min")  # fmt: skip
        if args.identify_ab:
            out.update(_identify_ab(args, runs, every, repeats))
    return out


def _identify_ab(args: argparse.Namespace, runs: list, workers: int, repeats: int) -> dict[str, float]:  # type: ignore[type-arg]
    """CPU of the whole sweep (this process and its workers), identified once (as it runs) and once
    per task (the baseline), interleaved; and its wall time."""
    cpu: dict[str, list[float]] = {"once": [], "per_task": []}
    wall: dict[str, list[float]] = {"once": [], "per_task": []}
    real = sweep_module.identified_nominals
    for _ in range(repeats):
        for key, which in (("once", real), ("per_task", lambda specs: {})):
            sweep_module.identified_nominals = which
            try:
                with tempfile.TemporaryDirectory() as d:
                    t0, c0 = time.perf_counter(), os.times()
                    sweep(runs, d, workers=workers, summary=False)
                    c1 = os.times()
                    wall[key].append(time.perf_counter() - t0)
                    cpu[key].append(c1.user + c1.system + c1.children_user + c1.children_system
                                    - (c0.user + c0.system + c0.children_user + c0.children_system))  # fmt: skip
            finally:
                sweep_module.identified_nominals = real
    a, b = statistics.median(cpu["once"]), statistics.median(cpu["per_task"])
    print(f"  sweep of {len(runs)} runs on {workers} workers, CPU of it and its workers, median of {repeats} pairs: "
          f"identified once {a:.1f} s ({statistics.median(wall['once']):.1f} s wall), once per task {b:.1f} s "
          f"({statistics.median(wall['per_task']):.1f} s wall, the baseline); ratio {a / b:.2f}")  # fmt: skip
    return {
        f"{args.plant}_sweep_identified_once_cpu_s": a,
        f"{args.plant}_sweep_identified_per_task_cpu_s": b,
        f"{args.plant}_sweep_identified_once_ratio": a / b,
    }


if __name__ == "__main__":
    main()
