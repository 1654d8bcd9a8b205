"""Many runs in lockstep: their states in one array, each step of the integrator one compiled call for all.

:func:`simulate_batch` takes N runs that share a control period, a duration and the integrator's
steps (a Monte-Carlo study over payload, valve gain and friction; a sweep's runs of one
controller) and steps them together. Per derivative evaluation it makes one compiled call for
the kinematics of every run (:func:`~.plants.kernels.batch_kinematics`), Pinocchio's ``crba`` and
``rnea`` per run (two calls each, as a single run makes), and one compiled call for the force
laws and Eq. 18's solve of every run (the plant's :meth:`~.plants.Plant.batch_form`); the RK4
stage sums are one call each over the batch. Runs whose controllers are alike (one class and one
``batch_key()``: a Monte-Carlo study's runs of one controller, which share their gains and
nominal model) are stepped through one batched form of it (``batched(n)``: the same code on
(n, 6) arrays, one call per sample for all of them); any other controller (a user's, or one
that cannot be batched) is the run's own object, called in turn. A run stepped through a shared
batched form leaves its own controller object as it was given: its commands and internals are
in its result.

Each run of a batch equals the same run through :func:`~.simulator.simulate` bit for bit: the
same compiled kernels on the same numbers, in the same order (a test checks every registered
controller on both plants, with a run that fails among them). A run that fails (it leaves its
stroke, its state or its controller's output is not finite, its controller raises) leaves the
batch at that sample with its partial result, exactly as ``simulate`` would have stopped it;
the others go on. A run whose plant has no batch form (end stops, a disturbance, switched
payloads, a robot arm) is run alone through ``simulate``, so any list of runs is accepted.
"""

from __future__ import annotations

import contextlib
import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import InputError, SimulationError, StewartError
from ..jit import data_address
from ..model.kinematics import check_stroke
from ..model.nominal import NominalModel, perturbation_rows
from .plants import Plant
from .plants.kernels import batch_kinematics, batch_leg_acceleration, batch_stage, batch_update
from .results import SimulationResult
from .simulator import (
    Controller,
    Sensor,
    _check_run,
    _checked_command,
    _controller_command,
    _controller_failed,
    _Recorder,
    _reference_rows,
    _Stop,
    run_meta,
    simulate,
)
from .trajectory import LegReference, PoseReference

__all__ = ["BatchRun", "BatchResult", "simulate_batch", "batch_derivative", "MAX_BATCH", "LOCKSTEP_RUNS"]

#: Most runs in one batch: each holds its own Pinocchio data and a record of about 0.8 kB per sample.
MAX_BATCH = 100_000

#: Most runs stepped in one lockstep: a larger group of alike runs is stepped in chunks of this
#: many, one after the other, so that the runs' Pinocchio data a stage writes are still in the
#: CPU's cache when the force law reads them: 1024 linear 2 s runs cost 79.5 ms each in one
#: lockstep, 50.2 ms in chunks of 64 (record ``batch_lockstep`` in ``docs/performance.md``).
LOCKSTEP_RUNS = 64


@dataclass(frozen=True)
class BatchRun:
    """One run of a batch: what :func:`~.simulator.simulate` takes for it.

    Attributes:
        plant: The run's plant (its own platform and payload; runs may share one).
        controller: The run's own controller object (never shared: it keeps the run's state;
            alike controllers of several runs are stepped through one batched form of it,
            leaving this object as given).
        reference: The pose reference.
        sensor: Leg-length sensors (``None``: exact).
        seed: Seed of this run's sensor noise (the run's own generator: independent of the batch).
        nominal: If given, ``Psi`` of Eq. 22 with respect to it is recorded.
        q0: Initial pose at rest (default: the reference at ``t = 0``).
    """

    plant: Plant
    controller: Controller
    reference: PoseReference
    sensor: Sensor | None = None
    seed: int = 0
    nominal: NominalModel | None = None
    q0: np.ndarray | None = None


@dataclass(eq=False)
class BatchResult:
    """The runs of a batch, in the order given.

    Attributes:
        results: Each run's :class:`~.results.SimulationResult` (a failed run's partial one, its
            ``meta["status"]`` ``"failed"``).
        errors: Each run's :class:`~stewart_pin.errors.SimulationError` (what ``simulate`` would
            have raised), or ``None`` for a run that completed.
        batched: How many runs went through the batched loop (the rest ran alone).
        wall_time_s: The whole batch's wall time [s].
        vectorised: How many of the batched runs were stepped through a shared batched
            controller (their controllers alike: see the module doc); the others each stepped
            their own.
    """

    results: list[SimulationResult]
    errors: list[SimulationError | None]
    batched: int
    wall_time_s: float
    vectorised: int = 0

    def __len__(self) -> int:
        return len(self.results)

    @property
    def failed(self) -> list[int]:
        """Indices of the runs that stopped early."""
        return [i for i, e in enumerate(self.errors) if e is not None]


def batch_derivative(plants: Sequence[Plant], X: np.ndarray, commands: np.ndarray) -> np.ndarray:
    """``dx/dt`` of every plant ``i`` at state ``X[i]`` under the held command ``commands[i]`` [V], in one batch call.

    Row ``i`` equals ``plants[i].held_derivative(0, X[i], plants[i].hold(commands[i]))`` bit for bit.
    The plants must share one batch form (:meth:`~.plants.Plant.batch_form`) and mechanism layout.

    Raises:
        InputError: A plant without a batch form, plants that cannot share a batch, shapes that disagree.
        StewartError: A state outside the stroke or not finite (the first such run's error).
    """
    plants = list(plants)
    groups, alone = _groups(plants, [1] * len(plants))
    if alone or len(groups) != 1:
        raise InputError("plants", "must all have one batch form and one mechanism layout (Plant.batch_form)")
    X = np.ascontiguousarray(X, dtype=np.float64)
    commands = np.asarray(commands, dtype=float)
    if X.shape != (len(plants), plants[0].n_states) or commands.shape != (len(plants), 6):
        raise InputError("X", f"must be ({len(plants)}, {plants[0].n_states}) with commands ({len(plants)}, 6)")
    bp = _BatchPlant(plants)
    held = np.array([p.hold(u).value for p, u in zip(plants, commands)])
    out = np.zeros_like(X)
    failed = bp._derivative(np.arange(len(plants), dtype=np.int64), X, held, out)
    if failed:
        raise failed[0][1]
    return out


def _groups(plants: Sequence[Plant], steps: list[int]) -> tuple[list[list[int]], list[int]]:
    """The plants the batched loop takes, in groups that share a plant class, a mechanism layout and RK4 steps; the others."""
    keyed: dict[Any, list[int]] = {}
    alone = []
    for i, plant in enumerate(plants):
        form = plant.batch_form()
        if form is None:
            alone.append(i)
            continue
        dyn = plant.platform.dynamics  # type: ignore[attr-defined]
        key = (type(plant), form[0], plant.n_states, steps[i], dyn._nq, dyn._nv, dyn.kernel_rows.tobytes(),
               dyn.support.tobytes(), tuple(a.shape for a in dyn.kernel_tables), tuple(p.shape for p in form[1]))  # fmt: skip
        keyed.setdefault(key, []).append(i)
    return list(keyed.values()), alone


def simulate_batch(
    runs: Sequence[BatchRun],
    duration: float,
    *,
    dt: float | None = None,
    steps_per_sample: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    share_controllers: bool = True,
) -> BatchResult:
    """Run every run of ``runs`` for ``duration`` [s] at the control period ``dt`` [s], in lockstep.

    Args:
        runs: The runs (:class:`BatchRun`).
        duration: Run length [s] (a whole number of periods).
        dt: Control period [s] (``None``: what the controllers declare, else 10 ms; all must agree).
        steps_per_sample: RK4 steps per period (``None``: each run's plant's
            :meth:`~.plants.Plant.steps_per_sample`, as ``simulate`` takes; runs with different
            steps step in separate groups).
        progress: Called as ``progress(k, n)`` after each sample of each group's batched loop
            (a group of more than :data:`LOCKSTEP_RUNS` runs is stepped in chunks, each counting anew).
        share_controllers: ``True``: runs whose controllers are alike are stepped through one
            batched form of them (their own objects left as given); ``False``: every run steps
            its own controller object (slower; for controllers whose final state is wanted).

    Returns:
        A :class:`BatchResult`; nothing is raised for a run that fails (its error is in ``errors``).

    Raises:
        InputError: An empty batch, a bad argument, runs that disagree on their period or steps.
    """
    if not isinstance(runs, Sequence) or len(runs) == 0:
        raise InputError("runs", "give at least one BatchRun")
    if len(runs) > MAX_BATCH:
        raise InputError("runs", f"{len(runs)} runs; a batch may have at most {MAX_BATCH} (split it)")
    for i, r in enumerate(runs):
        if not isinstance(r, BatchRun):
            raise InputError(f"runs[{i}]", f"must be a BatchRun, got {type(r).__name__}")
    if len({id(r.controller) for r in runs}) != len(runs):
        raise InputError(
            "runs", "two runs share one controller object; give each run its own (it keeps the run's state)"
        )
    checked = [_check_run(r.plant, r.controller, duration, dt, "rk4", steps_per_sample) for r in runs]
    dts = {c[0] for c in checked}
    if len(dts) != 1:
        raise InputError("dt", f"the runs' controllers declare different periods {sorted(dts)}; a batch has one")
    dt, n = checked[0][0], checked[0][2]
    steps = [c[1] for c in checked]
    wall0 = _time.perf_counter()
    results: list[SimulationResult | None] = [None] * len(runs)
    errors: list[SimulationError | None] = [None] * len(runs)
    groups, alone = _groups([r.plant for r in runs], steps)
    vectorised = 0
    for group in groups:
        for at in range(0, len(group), LOCKSTEP_RUNS):
            chunk = group[at : at + LOCKSTEP_RUNS]
            lockstep = _Lockstep([runs[i] for i in chunk], duration, dt, n, steps[chunk[0]], share_controllers)
            lockstep.run(progress, results, errors, chunk)
            vectorised += lockstep.vectorised
    for i in alone:
        r = runs[i]
        try:
            results[i] = simulate(r.plant, r.controller, r.reference, duration, dt=dt, steps_per_sample=steps[i],
                                  sensor=r.sensor, seed=r.seed, nominal=r.nominal, q0=r.q0)  # fmt: skip
        except SimulationError as exc:
            results[i], errors[i] = exc.partial, exc
    wall = _time.perf_counter() - wall0
    done = [res for res in results if res is not None]
    assert len(done) == len(runs)
    for res in done:
        res.meta["batch_size"] = len(runs)
    return BatchResult(done, errors, sum(len(g) for g in groups), wall, vectorised)


def _shared_controllers(runs: list[BatchRun]) -> list[_SharedController]:
    """The runs whose controllers are alike (one class, one ``batch_key()``), two or more, each set as one batched form."""
    keyed: dict[Any, list[int]] = {}
    for i, r in enumerate(runs):
        key_of, batched = getattr(r.controller, "batch_key", None), getattr(r.controller, "batched", None)
        if not (callable(key_of) and callable(batched)):
            continue
        try:
            key = key_of()
        except Exception:  # a key that cannot be made: the run steps its own controller
            key = None
        if key is not None:
            keyed.setdefault((type(r.controller), key), []).append(i)
    out = []
    for where in keyed.values():
        if len(where) < 2:
            continue
        try:
            out.append(_SharedController(where, runs[where[0]].controller))
        except Exception:  # a batched form that cannot be built: each run steps its own controller
            continue
    return out


class _SharedController:
    """Runs of one lockstep group whose controllers are alike, stepped through one batched form.

    The batched form (the controller's ``batched(n)``) takes the runs' measurements and references
    as (n, 6) arrays; row ``r`` of its command and report is run ``where[r]``'s, equal to what the
    run's own controller would compute. A row its controller fails (``row_errors``) stops that run
    with the error its own controller would have raised; the others go on.
    """

    def __init__(self, where: list[int], template: Controller) -> None:
        self.where = where
        self.row = {i: r for r, i in enumerate(where)}
        self.ctrl = template.batched(len(where))  # type: ignore[attr-defined]
        self.Y = np.zeros((len(where), 6))
        self.R = np.zeros((4, len(where), 6))  # the reference rows: q, l, ld, ldd
        self.has_report = callable(getattr(self.ctrl, "report", None))
        self.internals: dict[str, np.ndarray] = {}  # each reported name's rows of every run, (n, samples, ...)
        self._quiet = False  # a row has failed: its non-finite state may warn, which is that run's, not the others'

    def rows(self, live: list[int]) -> np.ndarray:
        """The batched form's rows of the runs ``live``."""
        return np.array([self.row[i] for i in live], dtype=np.int64)

    def step(self, t: float, first: bool, live: list[int]) -> tuple[list[int], np.ndarray, list[tuple[int, _Stop]]]:
        """One step of the batched form (reset before the first): the runs it commands, their commands, the others' stops."""
        if not live:
            return [], np.zeros((0, 6)), []
        ctrl, R = self.ctrl, self.R
        with np.errstate(all="ignore") if self._quiet else contextlib.nullcontext():
            if first and callable(getattr(ctrl, "reset", None)):
                try:
                    ctrl.reset(t, self.Y.copy())
                except Exception as exc:  # as a run's own reset failing: each run stops with it
                    halt = _Stop(f"controller reset failed: {type(exc).__name__}: {exc}", exc)
                    return [], np.zeros((0, 6)), [(i, halt) for i in live]
            try:
                U = ctrl.step(t, self.Y, LegReference(R[1], R[2], R[3], R[0]))
            except Exception as exc:  # not one run's failure: the batched form's own, each run stops with it
                halt = _controller_failed(exc)
                return [], np.zeros((0, 6)), [(i, halt) for i in live]
        errors = getattr(ctrl, "row_errors", {})
        if not errors and type(U) is np.ndarray and U.dtype == np.float64 and U.shape == (len(self.where), 6):
            block = U[self.rows(live)]
            if math.isfinite(block.sum()):  # every row six finite numbers: what _checked_command passes
                return live, block, []
        ok: list[int] = []
        commands: list[np.ndarray] = []
        stops: list[tuple[int, _Stop]] = []
        for i in live:  # row by row, each run's own check and message
            r = self.row[i]
            try:
                if r in errors:
                    raise _controller_failed(errors[r])
                commands.append(_checked_command(U[r]))
                ok.append(i)
            except _Stop as halt:
                self._quiet = True
                stops.append((i, halt))
        return ok, np.array(commands).reshape(-1, 6), stops

    def record_report(self, k: int, live: list[int], recs: list[_Recorder], n: int) -> None:
        """Sample ``k`` of the batched form's report into the records of the runs ``live`` (views of one array per name).

        Raises:
            InputError: A reported value that is not one row per run, or whose shape changed.
        """
        reported = dict(self.ctrl.report())
        rows = self.rows(live)
        size = len(self.where)
        for name, value in reported.items():
            if type(value) is not np.ndarray or value.dtype != np.float64:
                value = np.asarray(value, dtype=float)
            if value.ndim == 0 or value.shape[0] != size:
                raise InputError(f"report[{name!r}]", f"has shape {value.shape}, not one row for each of {size} runs")
            arr = self.internals.get(name)
            if arr is None:
                arr = self.internals[name] = np.full((size, n, *value.shape[1:]), np.nan)
                for i, r in zip(live, rows.tolist()):  # each live run's record: its row, a view
                    recs[i].internals[name] = arr[r]
            if value.shape[1:] != arr.shape[2:]:
                raise InputError(f"report[{name!r}]", f"has shape {value.shape[1:]}, earlier samples {arr.shape[2:]}")
            arr[rows, k] = value[rows]


class _BatchPlant:
    """The plants of runs that share one batch form, evaluated together (see the module doc)."""

    def __init__(self, plants: list[Plant]) -> None:
        N = len(plants)
        self.plants = plants
        forms = [p.batch_form() for p in plants]
        self.kernel = forms[0][0]  # type: ignore[index]
        self.params = [np.ascontiguousarray(np.stack([f[1][j] for f in forms])) for j in range(len(forms[0][1]))]  # type: ignore[index]
        dyns = [p.platform.dynamics for p in plants]
        d0 = dyns[0]
        self.nq, self.nv = d0._nq, d0._nv
        self.rows, self.support = d0.kernel_rows, d0.support
        self.floats = np.ascontiguousarray(np.stack([d.kernel_tables[0] for d in dyns]))
        self.ints = np.ascontiguousarray(np.stack([d.kernel_tables[1] for d in dyns]))
        self.stroke = np.ascontiguousarray(np.stack([p.stroke for p in plants]))  # type: ignore[attr-defined]
        self.models = [d.model for d in dyns]
        # each run its own Pinocchio data (runs may share a platform), and the addresses of the mass matrix
        # and the bias Pinocchio writes into it: the kernel reads them where they are, nothing is copied
        # out (``self.datas`` keeps them alive as long as the addresses are used)
        self.datas = [d.model.createData() for d in dyns]
        nq, nv = self.nq, self.nv
        self.M = np.array([data_address(data.M, (nv, nv), "F") for data in self.datas], dtype=np.int64)
        self.h = np.array([data_address(data.tau, (nv,), "C") for data in self.datas], dtype=np.int64)
        W = nq + 14 * nv + 18
        self.work = np.zeros((N, W))
        # each run's Pinocchio model and data and its views of Q, Qd and the tree bias in ``work``
        self.args = [
            (self.models[i], self.datas[i], self.work[i, :nq], self.work[i, nq : nq + nv],
             self.work[i, nq + 13 * nv : nq + 14 * nv])
            for i in range(N)
        ]  # fmt: skip
        self.ok = np.zeros(N, dtype=np.bool_)
        self.status = np.full(N, -1, dtype=np.int64)
        self.wrench = np.zeros(6)

    # -------------------------------------------------------------- one evaluation for the active runs
    def _derivative(
        self, idx: np.ndarray, X: np.ndarray, held: np.ndarray, out: np.ndarray, kinematics: bool = True
    ) -> list[tuple[int, StewartError]]:
        """``out[i]`` for each active run at ``X[i]``; the runs whose evaluation failed, with the error ``simulate`` raises.

        ``kinematics`` false: the tree states in ``work`` are already those of ``X[idx]`` (all finite).
        """
        ok = self.ok
        bad = batch_kinematics(idx, X, self.floats, self.ints, self.work, ok) if kinematics else 0
        failed: list[tuple[int, StewartError]] = []
        order = idx.tolist()
        if bad:
            for i in [i for i in order if not ok[i]]:
                try:
                    self.plants[i].refuse_non_finite(X[i])  # names the entry, as the single path does
                except StewartError as exc:
                    failed.append((i, exc))
            order = [i for i in order if ok[i]]
        crba, rnea, args = pin.crba, pin.rnea, self.args
        for i in order:  # Pinocchio's two calls per run, as a single run makes them (into the run's data: M, tau)
            model, data, Q, Qd, bias = args[i]
            crba(model, data, Q)
            rnea(model, data, Q, Qd, bias)
        live_idx = np.array(order, dtype=np.int64) if len(order) != len(idx) else idx
        outside = self.kernel(live_idx, self.M, self.h, self.work, self.nq, self.nv, self.rows, self.support, held, self.stroke,
                              *self.params, self.wrench, X, out, self.status)  # fmt: skip
        for i in live_idx[self.status[live_idx] >= 0].tolist() if outside else ():
            legs = self.work[i, -18:].reshape(3, 6)
            try:
                check_stroke(legs[0], self.stroke[i])  # raises, naming the leg
            except StewartError as exc:
                failed.append((i, exc))
        return failed


class _Lockstep(_BatchPlant):
    """The batched loop over runs whose plants share one batch form (see the module doc)."""

    def __init__(self, runs: list[BatchRun], duration: float, dt: float, n: int, steps: int, share: bool) -> None:
        super().__init__([r.plant for r in runs])
        self.share = share
        self.runs, self.duration, self.dt, self.n, self.steps = runs, duration, dt, n, steps
        ns = self.plants[0].n_states
        self.K = [np.zeros((len(runs), ns)) for _ in range(4)]
        self.stage = np.zeros((len(runs), ns))

    def run(
        self,
        progress: Callable[[int, int], None] | None,
        results: list[SimulationResult | None],
        errors: list[SimulationError | None],
        where: list[int],
    ) -> None:
        """Step every run to the end or to its failure; fill ``results``/``errors`` at the runs' places ``where``.

        Per sample, everything that is the same arithmetic for every run is one array operation
        over the batch: the kinematics the sensors read (reused by the first RK4 stage), the
        records, the shared controllers' commands, the held commands
        (:meth:`~.plants.Plant.batch_hold_form`), ``Psi`` and the reports; what may differ per
        run (a noisy sensor's generator, a run's own controller, a failure's message) is the run's own.
        """
        runs, plants, dt, n, steps = self.runs, self.plants, self.dt, self.n, self.steps
        N = len(runs)
        wall0 = _time.perf_counter()
        sensors = [r.sensor if r.sensor is not None else Sensor() for r in runs]
        exact = [s.noise == 0 and s.resolution == 0 for s in sensors]
        rngs = [np.random.default_rng(r.seed) for r in runs]
        X = np.zeros((N, plants[0].n_states))
        # every run's record: a view of one array per recorded quantity
        store = {name: np.full((N, n, 6), np.nan) for name in _Recorder.NAMES}
        T, PSI = np.full((N, n), np.nan), np.full((N, n, 6), np.nan)
        recs, refs = [], []
        ref_fails: dict[int, list[int]] = {}  # sample -> the runs whose reference fails there
        ref_errors: list[StewartError | None] = []
        # the leg-space reference depends on the pose reference and the geometry only (not the masses):
        # runs that share both (a Monte-Carlo study's) share its rows, computed once
        leg_refs: dict[tuple[int, bytes, bytes], tuple[np.ndarray, StewartError | None]] = {}
        for i, r in enumerate(runs):
            q0 = r.reference.pose(0.0)[0] if r.q0 is None else r.q0
            X[i] = plants[i].initial_state(np.asarray(q0, dtype=float))
            meta = run_meta(
                plants[i], r.controller, "rk4", steps, None, dt, self.duration, r.seed, sensors[i], r.nominal
            )
            rec = _Recorder(n, meta, r.nominal is not None, ({k: a[i] for k, a in store.items()}, T[i], PSI[i]))
            key = (id(r.reference), self.floats[i].tobytes(), self.ints[i].tobytes())
            if key not in leg_refs:
                leg_refs[key] = _reference_rows(plants[i].platform, r.reference, np.arange(n) * dt)
            rows, ref_error = leg_refs[key]
            for j, name in enumerate(("q_ref", "l_ref", "ld_ref", "ldd_ref")):
                rec.arrays[name][: rows.shape[0]] = rows[:, j]
            if ref_error is not None:
                ref_fails.setdefault(rows.shape[0], []).append(i)
            recs.append(rec)
            refs.append(rows)
            ref_errors.append(ref_error)
        reports = [getattr(r.controller, "report", None) for r in runs]
        shared = _shared_controllers(runs) if self.share else []
        members = {i: cg for cg in shared for i in cg.where}
        self.vectorised = len(members)
        own = [i for i in range(N) if i not in members]
        hold_rows = type(plants[0]).batch_hold_form(plants)
        # each run's nominal K_sv, M_TL, C_TL as rows (N, 6) (zeros without a nominal model: no Psi recorded)
        nom = np.zeros((3, N, 6))
        for i, r in enumerate(runs):
            if r.nominal is not None:
                for j, v in enumerate((r.nominal.K_sv, r.nominal.M_TL, r.nominal.C_TL)):
                    nom[j, i] = np.broadcast_to(np.asarray(v, dtype=float), (6,))
        U, held, LDD = np.zeros((N, 6)), np.zeros((N, 6)), np.zeros((N, 6))
        active = list(range(N))
        stopped: dict[int, tuple[str, BaseException | None, float, np.ndarray]] = {}
        h = dt / steps
        half = 0.5 * h
        K1, K2, K3, K4 = self.K
        S = self.stage
        nq, nv = self.nq, self.nv

        def stop(i: int, message: str, cause: BaseException | None, t: float, state: np.ndarray) -> None:
            stopped[i] = (message, cause, t, np.array(state))

        for k in range(n):
            t = k * dt
            leaving: set[int] = set()

            def during(err: BaseException, t: float = t) -> str:
                """The message simulate() gives a plant failure inside the interval from ``t``."""
                return f"plant failed during [{t:.4f}, {t + dt:.4f}] s: {err}"

            # the state: its kinematics for every run at once (the legs the sensors read, the first stage's tree state)
            for i in ref_fails.get(k, ()):
                exc = ref_errors[i]
                stop(i, f"plant or reference failed: {exc}", exc, t, X[i])
                leaving.add(i)
            idx = np.array(active, dtype=np.int64)
            if batch_kinematics(idx, X, self.floats, self.ints, self.work, self.ok):
                for i in active:
                    if not self.ok[i] and i not in leaving:
                        try:
                            plants[i].legs(X[i])  # refuses the non-finite state, naming the entry
                        except StewartError as exc:
                            stop(i, f"plant or reference failed: {exc}", exc, t, X[i])
                        else:  # pragma: no cover - the kinematics fail only on a non-finite state
                            stop(i, "plant or reference failed: the state's kinematics failed", None, t, X[i])
                        leaving.add(i)
            live = [i for i in active if i not in leaving] if leaving else active
            li = np.array(live, dtype=np.int64)
            Xl, legs = X[li], self.work[li, -18:-6]
            lengths = legs[:, :6]
            T[li, k] = t
            store["q"][li, k], store["qd"][li, k] = Xl[:, :6], Xl[:, 6:12]
            store["l"][li, k], store["ld"][li, k] = lengths, legs[:, 6:]
            measured = lengths.copy()
            for j, i in enumerate(live):
                if not exact[i]:
                    measured[j] = sensors[i].measure(lengths[j], rngs[i])
            store["l_measured"][li, k] = measured
            # the commands: each shared controller's in one step, each own controller's in turn
            at = dict(zip(live, range(len(live)))) if own or shared else {}
            for i in own:
                if i not in at:
                    continue
                row = refs[i][k]
                ref = LegReference(row[1].copy(), row[2].copy(), row[3].copy(), row[0].copy())
                try:
                    U[i] = _controller_command(runs[i].controller, t, measured[at[i]].copy(), ref, k == 0)
                except _Stop as halt:
                    stop(i, halt.message, halt.cause, t, X[i])
                    leaving.add(i)
            for cg in shared:
                mine = [i for i in cg.where if i in at]
                if not mine:
                    continue
                rows = cg.rows(mine)
                cg.Y[rows] = measured[[at[i] for i in mine]]
                first_ref = refs[mine[0]]
                if all(refs[i] is first_ref for i in mine):  # one reference (a Monte-Carlo study's): one copy
                    cg.R[:, rows] = first_ref[k][:, None, :]
                else:
                    for i, r in zip(mine, rows.tolist()):
                        cg.R[:, r] = refs[i][k]
                ok, block, stops = cg.step(t, k == 0, mine)
                if ok:
                    U[ok] = block
                for i, why in stops:
                    stop(i, why.message, why.cause, t, X[i])
                    leaving.add(i)
            active = [i for i in live if i not in leaving] if leaving else live
            idx = np.array(active, dtype=np.int64)
            # what the valve sees and what the plant holds over the sample, for every run at once
            store["u"][idx, k] = U[idx]
            try:
                applied, held_rows = hold_rows(idx, U)
            except StewartError:  # one run's plant refuses its command: each run's own, naming the failure
                applied, held_rows = self._hold_each(idx, U, X, t, stop, leaving)
            store["u_applied"][idx, k] = applied
            held[idx] = held_rows
            if leaving:
                active = [i for i in active if i not in leaving]
                idx = np.array(active, dtype=np.int64)
            # the first RK4 stage at t_k of every run (the single path's first evaluation, reused by its RK4)
            first_failed = dict(self._derivative(idx, X, held, K1, kinematics=False))
            with_psi = [i for i in active if recs[i].psi is not None]
            for i in with_psi:
                if i in first_failed:  # simulate evaluates before the row is counted
                    stop(i, during(first_failed[i]), first_failed[i], t, X[i])
                    leaving.add(i)
            psi_idx = np.array([i for i in with_psi if i not in leaving], dtype=np.int64)
            if psi_idx.shape[0]:
                batch_leg_acceleration(psi_idx, self.work, nq, nv, self.rows, K1, LDD)
                PSI[psi_idx, k] = perturbation_rows(
                    nom[0, psi_idx], nom[1, psi_idx], nom[2, psi_idx],
                    store["u_applied"][psi_idx, k], self.work[psi_idx, -12:-6], LDD[psi_idx],
                )  # fmt: skip
            for cg in shared:
                mine = [i for i in cg.where if i in active and i not in leaving]
                if not cg.has_report or not mine:
                    continue
                try:
                    cg.record_report(k, mine, recs, n)
                except Exception as exc:  # as the single path: the run so far is kept
                    failure = f"controller report failed: {type(exc).__name__}: {exc}"
                    for i in mine:
                        stop(i, failure, exc, t, X[i])
                        leaving.add(i)
            for i in own:
                if i in leaving or not callable(reports[i]) or i not in at:
                    continue
                try:
                    recs[i].record_internals(k, dict(reports[i]()))  # type: ignore[misc]
                except Exception as exc:  # as the single path: the run so far is kept
                    stop(i, f"controller report failed: {type(exc).__name__}: {exc}", exc, t, X[i])
                    leaving.add(i)
            for i in active:
                if i in leaving:
                    continue
                recs[i].n += 1
                if i in first_failed:  # without a nominal model simulate counts the row, then fails in the interval
                    stop(i, during(first_failed[i]), first_failed[i], t, X[i])
                    leaving.add(i)
            if leaving:
                active = [i for i in active if i not in leaving]
                idx = np.array(active, dtype=np.int64)
            X0 = X.copy()  # the state at t_k: a run that fails inside the interval ends with it, as in simulate
            Xk = X  # updated in place, step by step, on the active rows
            for step in range(steps):
                if idx.shape[0] == 0:
                    break
                # the stages: k1 at x (reused at the first step), then k2, k3, k4 at x + a k_prev
                stages = ((None, 0.0, K1), (K1, half, K2), (K2, half, K3), (K3, h, K4))
                for prev, coef, K in stages[1:] if step == 0 else stages:
                    at_x = Xk
                    if prev is not None:
                        batch_stage(idx, Xk, coef, prev, S)
                        at_x = S
                    for i, err in self._derivative(idx, at_x, held, K):
                        stop(i, during(err), err, t, X0[i])
                        idx = idx[idx != i]
                batch_update(idx, Xk, h / 6.0, K1, K2, K3, K4)
            finite = np.isfinite(X[idx]).all(axis=1)
            for i in idx[~finite].tolist():
                stop(i, "the plant state became non-finite", None, t, X[i])
            active = idx[finite].tolist()
            if progress is not None:
                progress(k + 1, n)
            if not active:
                break
        wall = (_time.perf_counter() - wall0) / N
        for i in range(N):
            if i in stopped:
                message, cause, t, state = stopped[i]
                res = recs[i].result("failed", message, state)
                res.meta["wall_time_s"] = wall
                err = SimulationError(message, t, state=np.array(state), partial=res)
                err.__cause__ = cause
                results[where[i]], errors[where[i]] = res, err
            else:
                res = recs[i].result("completed", "", X[i])
                res.meta["wall_time_s"] = wall
                results[where[i]] = res

    def _hold_each(
        self,
        idx: np.ndarray,
        U: np.ndarray,
        X: np.ndarray,
        t: float,
        stop: Callable[[int, str, BaseException | None, float, np.ndarray], None],
        leaving: set[int],
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each run's own ``applied_command`` and ``hold`` (a plant refused one): its stop names the failure."""
        applied, held = np.full((idx.shape[0], 6), np.nan), np.zeros((idx.shape[0], 6))
        for j, i in enumerate(idx.tolist()):
            applied[j] = self.plants[i].applied_command(U[i])
            try:
                held[j] = self.plants[i].hold(U[i]).value
            except StewartError as exc:
                message = f"plant failed to hold the command at {t:.4f} s: {exc}"
                stop(i, message, exc, t, X[i])
                leaving.add(i)
        return applied, held
