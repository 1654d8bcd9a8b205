"""Parameter sweeps over scenarios and controllers, on any ``concurrent.futures.Executor``.

A sweep is a list of runs (scenario variant x controller), each identified by a
stable key. Each finished run is written at once to ``out/runs/<key>.json``
(atomically), so an interrupted sweep resumes where it stopped and loses
nothing: runs whose file exists are not recomputed. The executor is a local
process pool by default, or a Dask cluster's (``distributed.Client(address)
.get_executor()``): the same code path either way.

Parameters a grid may vary: the scenario's fields (``payload_mass``,
``ksv_error``, ``friction_scale``, ``sensor_noise``, ``seed``,
``nominal_payload_mass``, ...), the rig's (``geometry.base_radius``,
``actuator.K_sv``, ``hydraulics.supply_pressure``, ...: any field of its
geometry, actuator or hydraulics) and the sliding gains ``sliding.c``,
``sliding.K``, ``sliding.Phi`` of the SMC-type controllers.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import pickle
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from stewart_pin.control import SlidingGains
from tqdm.auto import tqdm

from stewart_pin import StewartPlatform
from stewart_pin.atomic import atomic_path, atomic_write
from stewart_pin.errors import InputError, ParameterError
from stewart_pin.files import read_bounded
from stewart_pin.kernels import warm_up
from stewart_pin.simulation import Sensor
from stewart_pin.simulation.batch import MAX_BATCH, BatchRun, simulate_batch
from stewart_pin.simulation.plants import default_plants
from stewart_pin.simulation.results import optional_module

from .cluster import ClusterError
from .cluster import result as future_result
from .design import designed_options
from .metrics import default_metrics, metrics
from .names import safe_name
from .parallel import available_workers, die_with_parent
from .runs import build, finish_run, identified_key, make_controller, registry, run
from .scenario import SIMPLE_FIELDS, Scenario, ScenarioError, scenario_from_dict, scenario_to_dict

__all__ = [
    "RunSpec",
    "sweep_runs",
    "unused_parameters",
    "monte_carlo_runs",
    "run_spec",
    "identified_nominals",
    "sweep",
    "ROBUSTNESS_GRID",
    "SweepResult",
]

SLIDING_KEYS = ("sliding.c", "sliding.K", "sliding.Phi")
ROBUSTNESS_GRID: dict[str, list[Any]] = {"payload_mass": [0.0, 250.0, 350.0], "ksv_error": [-0.2, 0.0, 0.2]}


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep (plain data, so it pickles to any worker)."""

    key: str
    controller: str
    scenario: dict[str, Any]
    params: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return {"key": self.key, "controller": self.controller, "scenario": self.scenario, "params": self.params}


def _key(controller: str, params: dict[str, Any], base: dict[str, Any]) -> str:
    blob = json.dumps({"c": controller, "p": params, "b": base}, sort_keys=True)
    return f"{safe_name(controller, 'controller')}-" + hashlib.sha256(blob.encode()).hexdigest()[:16]


RIG_PARTS = ("geometry", "actuator", "hydraulics")


def _spec(base: Scenario, controller: str, params: dict[str, Any]) -> RunSpec:

    rig = {k: v for k, v in params.items() if k.partition(".")[0] in RIG_PARTS}
    scen = {k: v for k, v in params.items() if not k.startswith("sliding.") and k not in rig}
    unknown = set(scen) - set(SIMPLE_FIELDS)
    if unknown:
        raise ScenarioError("sweep", f"unknown parameters {sorted(unknown)}")
    sliding = {k.partition(".")[2]: v for k, v in params.items() if k in SLIDING_KEYS}
    if sliding:  # a gain the controller would refuse fails here, before any run
        _sliding_gains(sliding)
    variant = scenario_from_dict({**scenario_to_dict(base), **scen}, "sweep")
    if rig:
        try:
            variant = variant.replace(rig=variant.rig.replace(**rig))
        except ParameterError as exc:
            raise ScenarioError(f"sweep.{exc.field}", exc.allowed) from exc
    data = scenario_to_dict(variant)
    return RunSpec(_key(controller, params, scenario_to_dict(base)), controller, data, dict(params))


def _check_controllers(controllers: Iterable[str]) -> list[str]:
    """Registered, file-safe names, checked before any run (an unknown name is the registry's error)."""
    names = list(controllers)
    reg = registry()
    for name in names:
        safe_name(name, "controller")
        reg.factory(name)
    return names


#: Most runs a sweep or a Monte-Carlo study may ask for (each a record file and a line of the summary):
#: 10^5 ten-second runs is a day on two cores; beyond it, split the study.
MAX_RUNS = 100_000


def check_run_count(n: int, what: str) -> None:
    """Refuse, before any work, a study of more than :data:`MAX_RUNS` runs (naming the count and the limit)."""
    if n > MAX_RUNS:
        raise InputError(what, f"asks for {n} runs; a study may have at most {MAX_RUNS} (split it into several)")


def sweep_runs(base: Scenario, grid: dict[str, list[Any]], controllers: Iterable[str]) -> list[RunSpec]:
    """Every combination of the grid's values, for each controller (at most :data:`MAX_RUNS`)."""
    controllers = _check_controllers(controllers)
    total = len(controllers)
    for values in grid.values():
        total *= max(len(values), 1) if isinstance(values, (list, tuple)) else 1
    check_run_count(total, "--param")
    reg = registry()
    sliding = {c: reg.spec(c).sliding for c in controllers}  # declared with the controller
    names = list(grid)
    for n in names:
        if not isinstance(grid[n], (list, tuple)) or not grid[n]:
            raise ScenarioError(f"sweep.{n}", "needs a non-empty list of values")
    out: list[RunSpec] = []
    seen: set[str] = set()
    for controller in controllers:
        for values in itertools.product(*(grid[n] for n in names)):
            params = dict(zip(names, values))
            if not sliding[controller] and any(k in params for k in SLIDING_KEYS):
                params = {k: v for k, v in params.items() if k not in SLIDING_KEYS}
            spec = _spec(base, controller, params)
            if spec.key not in seen:
                seen.add(spec.key)
                out.append(spec)
    return out


def unused_parameters(base: Scenario, names: Iterable[str]) -> list[str]:
    """Warnings for swept rig fields that the scenario's plant does not use (every run would be the same)."""
    plant = default_plants.get(base.plant)
    return [
        f"{name} is swept but the {base.plant} plant does not use it: its runs differ only in their seeds"
        for name in names
        if name.partition(".")[0] in RIG_PARTS and not plant.uses_field(name)
    ]


def monte_carlo_runs(
    base: Scenario, ranges: dict[str, tuple[float, float]], controllers: Iterable[str], samples: int, seed: int = 0
) -> list[RunSpec]:
    """``samples`` uniform draws of the ranged parameters (seeded), each with its own sensor seed."""
    controllers = _check_controllers(controllers)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise InputError("--monte-carlo", f"a whole number of samples >= 1, got {samples!r}")
    check_run_count(samples * len(controllers), "--monte-carlo")
    rng = np.random.default_rng(seed)
    draws = [
        {**{k: float(rng.uniform(lo, hi)) for k, (lo, hi) in ranges.items()}, "seed": int(i)} for i in range(samples)
    ]
    return [_spec(base, c, d) for c in controllers for d in draws]


def _sliding_gains(changes: dict[str, Any]) -> Any:
    """The tuned sliding gains with some fields changed (the control layer validates them)."""
    base = SlidingGains.tuned()
    return SlidingGains(**{"c": base.c, "K": base.K, "Phi": base.Phi, **changes})


def identified_nominals(specs: Iterable[RunSpec]) -> dict[Any, Any]:
    """The nominal models the specs' builds identify, each identified once: :func:`build`'s ``nominals``.

    A study's runs differ in their true machine (payload, valve error, friction), not in the
    nominal one, so they share one identification (deterministic: the same model bit for bit
    wherever it is made). :func:`sweep` makes them before its tasks and gives them to each, so no
    task identifies again. A spec whose build fails is left to its task, which records why.
    """
    cache: dict[Any, Any] = {}
    out: dict[Any, Any] = {}
    for spec in specs:
        try:
            s = scenario_from_dict(spec.scenario, spec.key)
            key = identified_key(s)
            if key is None or key in out:
                continue
            build(s, nominals=cache)
        except Exception:  # noqa: S112 - its own task builds it again and reports the failure as before
            continue
        out[key] = cache[key]
    return out


def run_spec(spec: dict[str, Any], nominals: dict[Any, Any] | None = None) -> dict[str, Any]:
    """Execute one run (in a worker): returns the record that is written to its JSON file.

    ``nominals``: identified nominal models by :func:`~.runs.identified_key` (:func:`identified_nominals`),
    used instead of identifying again; the record is the same.
    """
    s = scenario_from_dict(spec["scenario"], spec["key"])
    record: dict[str, Any] = {**spec, "rig": s.rig.describe(), "status": "completed", "error": None}
    try:
        setup = build(s, nominals=dict(nominals)) if nominals else None
        res = run(s, spec["controller"], setup=setup, options=_spec_options(spec))
        record["metrics"] = metrics(res, s.transient)
    except Exception as exc:  # a diverging run is a result of the sweep, not its end
        record.update(status="failed", error=f"{type(exc).__name__}: {exc}", metrics=None)
    return record


def _spec_options(spec: dict[str, Any]) -> dict[str, Any]:
    """The controller options a spec's parameters set (its sliding gains)."""
    options: dict[str, Any] = {}
    sl = {k.partition(".")[2]: v for k, v in spec["params"].items() if k in SLIDING_KEYS}
    if sl:
        options["sliding"] = _sliding_gains(sl)
    return options


def run_batch(
    specs: list[dict[str, Any]],
    *,
    progress: Callable[[int, int], None] | None = None,
    share_controllers: bool = True,
    nominals: dict[Any, Any] | None = None,
) -> list[dict[str, Any]]:
    """Execute several runs in one batch (:func:`~stewart_pin.simulation.batch.simulate_batch`): their records.

    Each record equals :func:`run_spec`'s for the same spec (the runs equal their single runs bit for
    bit, a test checks). What a batch saves besides the lockstep loop: a controller's gains are
    designed once for all runs that share its nominal model, limits and options (the design
    checks the sampled loop, about a third of a linear Monte-Carlo run's time when done per run),
    and an identified nominal model once per nominal machine (``build``'s ``nominals``; more than
    a hydraulic run's own time when done per run). The runs of one controller with one design
    then have alike controllers, stepped through one batched form of it (``share_controllers``
    ``False``: each run steps its own, as :func:`run_spec` does; the records are the same).
    ``nominals``: identified nominal models made before (:func:`identified_nominals`), used
    instead of identifying again (copied: the caller's is not changed); the records are the same.
    """
    reg = registry()
    records: list[dict[str, Any]] = []
    runs: list[BatchRun] = []
    placed: list[tuple[int, Scenario, Any, str]] = []
    designed: dict[bytes, dict[str, Any]] = {}
    cache: dict[Any, Any] = dict(nominals or {})  # identified once per nominal machine in the batch
    for spec in specs:
        s = scenario_from_dict(spec["scenario"], spec["key"])
        record: dict[str, Any] = {**spec, "rig": s.rig.describe(), "status": "completed", "error": None}
        records.append(record)
        try:
            setup = build(s, nominals=cache)
            name, options = spec["controller"], _spec_options(spec)
            if not reg.spec(name).needs_model:
                key = pickle.dumps((name, setup.nominal, s.dt, setup.limits, s.controller.get(name, {}), options))
                if key not in designed:
                    designed[key] = designed_options(setup, [name], reg, {name: options})[name]
                options = designed[key]
            ctrl = make_controller(s, name, setup, reg, options)
            runs.append(BatchRun(setup.plant, ctrl, setup.reference, Sensor(s.sensor_noise, s.sensor_resolution),
                                 s.seed, setup.nominal))  # fmt: skip
            placed.append((len(records) - 1, s, setup, name))
        except Exception as exc:  # as run_spec: a run that cannot be built is a failed record
            record.update(status="failed", error=f"{type(exc).__name__}: {exc}", metrics=None)
    if runs:
        together: dict[tuple[float, float, str | int], list[int]] = {}  # one batch per period, length and steps
        for j, (_, s, _, _) in enumerate(placed):
            together.setdefault((s.dt, s.duration, s.steps_per_sample), []).append(j)
        for (dt, duration, steps), js in together.items():
            fixed = None if steps == "auto" else int(steps)
            batch = simulate_batch([runs[j] for j in js], duration, dt=dt, steps_per_sample=fixed, progress=progress,
                                   share_controllers=share_controllers)  # fmt: skip
            for j, res, err in zip(js, batch.results, batch.errors):
                at, s, setup, name = placed[j]
                if err is not None:
                    records[at].update(status="failed", error=f"{type(err).__name__}: {err}", metrics=None)
                    continue
                try:
                    records[at]["metrics"] = metrics(finish_run(res, s, setup, name), s.transient)
                except Exception as exc:  # as run_spec
                    records[at].update(status="failed", error=f"{type(exc).__name__}: {exc}", metrics=None)
    return records


def _read_record(path: Path, key: str) -> dict[str, Any] | None:
    """A record file read back, or ``None`` if it is not one this sweep wrote for ``key``."""
    try:
        rec = json.loads(read_bounded(path, "record").decode("utf-8"))
    except (InputError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if (
        not isinstance(rec, dict)
        or rec.get("key") != key
        or not {"controller", "params", "status", "metrics"} <= set(rec)
    ):
        return None
    if not isinstance(rec["params"], dict) or not (rec["metrics"] is None or isinstance(rec["metrics"], dict)):
        return None  # a record edited into another shape is quarantined like a corrupt one
    return rec


def _write(path: Path, record: dict[str, Any]) -> None:
    atomic_write(path, json.dumps(record, indent=1))


@dataclass(eq=False)
class SweepResult:
    """All records of a sweep (loaded from its folder) and where the summary went."""

    records: list[dict[str, Any]]
    computed: int
    reused: int
    files: dict[str, str]
    quarantined: tuple[str, ...] = ()

    def table(self, metric: str = "rms_error_m") -> list[dict[str, Any]]:
        """One row per run: controller, parameters, metric (``None`` if the run failed)."""
        return [
            {
                "controller": r["controller"],
                **r["params"],
                metric: None if r["metrics"] is None else r["metrics"][metric],
            }
            for r in self.records
        ]

    def to_dataframe(self) -> Any:
        """A pandas ``DataFrame``, one row per run: key, controller, parameters, status, rig, scalar metrics.

        Needs the ``pandas`` extra.
        """
        pd = optional_module("pandas", "pandas")
        rows = []
        for r in self.records:
            row: dict[str, Any] = {"key": r["key"], "controller": r["controller"], **r["params"]}
            row["status"] = r.get("status")
            row["rig_fingerprint"] = (r.get("rig") or {}).get("fingerprint")
            for k, v in (r.get("metrics") or {}).items():
                if isinstance(v, (int, float)) or v is None:
                    row[k] = v
            rows.append(row)
        return pd.DataFrame(rows).set_index("key")


def sweep(
    runs: list[RunSpec],
    out: str | Path,
    *,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    summary: bool = True,
    retry_failed: bool = False,
    batch: int | None = None,
) -> SweepResult:
    """Run every spec not yet on disk, writing each result as it finishes.

    Args:
        runs: From :func:`sweep_runs` or :func:`monte_carlo_runs`.
        out: Sweep folder (``runs/`` inside holds one JSON per run).
        executor: Any ``concurrent.futures.Executor`` (a Dask client's too);
            default a process pool of ``workers`` processes.
        workers: Size of the default pool.
        progress: Progress bar on the terminal.
        on_record: Called with each record as it is written.
        summary: Write ``summary.json``, ``summary.csv`` and plots at the end.
        retry_failed: Run again the runs whose record says they failed.
        batch: Runs per task, stepped in lockstep (:func:`run_batch`); ``1``: each run alone
            (:func:`run_spec`); ``None``: :func:`default_batch`. A record is written when its task
            ends, so a killed sweep loses at most the tasks under way. The records do not depend
            on it (nor on the workers): each run is the same bit for bit, its seed its own.

    A record file that cannot be read back (truncated, hand-edited, another run's) is moved
    aside to ``<key>.json.corrupt`` (kept, never deleted) and its run computed again; the
    result's ``quarantined`` lists them.
    """
    if batch is not None:
        _check_batch(batch)  # before anything is made
    outp = Path(out)
    (outp / "runs").mkdir(parents=True, exist_ok=True)
    if (outp / "runs").is_symlink():  # the records are written only inside the output folder
        raise InputError(
            "--out", f"{outp / 'runs'} is a symbolic link; the sweep writes its records only in a folder of its own"
        )
    quarantined: list[str] = []
    todo = []
    for s in runs:
        path = outp / "runs" / f"{s.key}.json"
        if not path.exists():
            todo.append(s)
            continue
        rec = _read_record(path, s.key)
        if rec is None:
            bad = path.with_name(path.name + ".corrupt")
            n = 1
            while bad.exists() or bad.is_symlink():  # every quarantined copy kept: a second one gets its own name
                bad = path.with_name(f"{path.name}.corrupt.{n}")
                n += 1
            path.replace(bad)
            quarantined.append(str(bad))
            todo.append(s)
        elif retry_failed and rec.get("status") != "completed":
            todo.append(s)
    own = executor is None and todo
    if own:  # every kernel loaded here, before the pool forks: the workers inherit them instead of each loading them
        warm_up(StewartPlatform.from_urdf())

    # the pool's workers end with this process, even after a SIGKILL (no orphan left computing)
    ex = (
        ProcessPoolExecutor(max_workers=min(workers, len(todo)) if workers else None, initializer=die_with_parent)
        if own
        else executor
    )
    bar = None
    if progress:
        bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run", desc="sweep", disable=None)
    try:
        if todo:
            assert ex is not None
            size = default_batch(len(todo), workers) if batch is None else _check_batch(batch)
            chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
            known = identified_nominals(todo) if len(chunks) > 1 else {}  # once here, not once per task
            futures: dict[Any, list[RunSpec]] = {
                (
                    ex.submit(run_spec, c[0].to_dict(), known)
                    if size == 1
                    else ex.submit(run_batch, [s.to_dict() for s in c], nominals=known)
                ): c
                for c in chunks
            }
            written = 0
            for fut in as_completed(futures):
                chunk = futures[fut]
                what = f"{chunk[0].key} ({chunk[0].controller})" + (
                    f" and {len(chunk) - 1} more" if len(chunk) > 1 else ""
                )
                try:
                    out_ = future_result(fut, what)
                except ClusterError as exc:  # what finished is on disk; the same call resumes from it
                    raise ClusterError(
                        f"{exc}; {written} of the {len(todo)} runs to compute finished and are kept in "
                        f"{outp / 'runs'}, run the same sweep again to compute the rest"
                    ) from exc
                for rec in out_ if isinstance(out_, list) else [out_]:
                    _write(outp / "runs" / f"{rec['key']}.json", rec)
                    written += 1
                    if on_record is not None:
                        on_record(rec)
                    if bar is not None:
                        bar.update(1)
    finally:
        if own and ex is not None:
            ex.shutdown(cancel_futures=True)
        if bar is not None:
            bar.close()
    records = [json.loads(read_bounded(outp / "runs" / f"{s.key}.json", "record")) for s in runs]
    result = SweepResult(records, len(todo), len(runs) - len(todo), {}, tuple(quarantined))
    if summary:
        result.files = write_summary(result, outp)
    return result


#: Most runs in one task of a sweep: one lockstep (``LOCKSTEP_RUNS``), small enough that a killed
#: sweep loses little and the tasks spread evenly over the workers (four per worker from 512 runs
#: on two). Tasks of 32, 64 and 128 runs cost the same per run within this machine's drift (record
#: ``batch_tasks``), so the size follows the lockstep.
MAX_TASK_BATCH = 64


def default_batch(runs: int, workers: int | None = None) -> int:
    """Runs per task for ``runs`` runs: at least four tasks per worker, at most :data:`MAX_TASK_BATCH` runs each."""
    w = workers if workers else max(1, available_workers())
    return max(1, min(MAX_TASK_BATCH, runs // (4 * w)))


def _check_batch(batch: object) -> int:
    if not (isinstance(batch, int) and not isinstance(batch, bool) and 1 <= batch <= MAX_BATCH):
        raise InputError("batch", f"must be an integer from 1 to {MAX_BATCH}, got {batch!r}")
    return batch


def write_summary(result: SweepResult, out: Path) -> dict[str, str]:
    """``summary.json``, ``summary.csv`` and one plot per varied parameter (metric vs value, mean +- std)."""
    summary_keys = default_metrics.summary_keys()  # and a user's metric declared with summary=True
    rows = []
    for r in result.records:
        m = r["metrics"] or {}
        row = {"controller": r["controller"], **r["params"], "status": r["status"]}
        row.update({k: m.get(k) for k in summary_keys})
        rows.append(row)
    atomic_write(out / "summary.json", json.dumps(rows, indent=1))
    cols: list[str] = []
    for row in rows:
        cols += [c for c in row if c not in cols]
    with atomic_path(out / "summary.csv", suffix=".csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
    files = {"json": "summary.json", "csv": "summary.csv"}
    params = sorted({k for r in result.records for k in r["params"] if k != "seed"})
    if params:
        for p in params:
            fig = Figure(figsize=(6, 4))
            ax = fig.subplots()
            for c in sorted({r["controller"] for r in rows}):
                pts: dict[float, list[float]] = {}
                for row in rows:
                    if row["controller"] == c and row.get(p) is not None and row["rms_error_m"] is not None:
                        pts.setdefault(float(row[p]), []).append(row["rms_error_m"] * 1e3)
                if pts:
                    xs = sorted(pts)
                    mean = [float(np.mean(pts[x])) for x in xs]
                    std = [float(np.std(pts[x])) for x in xs]
                    ax.errorbar(xs, mean, yerr=std, marker="o", capsize=3, label=c)
            ax.set_xlabel(p)
            ax.set_ylabel("RMS leg error [mm] (mean +- std)")
            ax.set_yscale("log")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            name = f"sweep_{p.replace('.', '_')}.png"
            with atomic_path(out / name, suffix=".png") as tmp:  # never through a link planted at the name
                fig.savefig(tmp, dpi=110, format="png")
            files[p] = name
    return files
