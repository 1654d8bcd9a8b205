"""Ablation of the paper's controller: which part removes how much of the error and of the chattering.

``smc-fan`` differs from conventional SMC (Eq. 25) in three ways: its sliding gains, the
sliding state observer whose estimates the law of Eq. 17 uses (conventional SMC differences
the measured lengths), and the fuzzy adaptive network's perturbation estimate. The ablation
runs variants that add one part at a time, at the same sliding gains (the full controller's,
designed for the rig) so that each step changes one thing:

=================  ==========================================================================
row                controller
=================  ==========================================================================
``smc-reference``  conventional SMC at the reference tuning (c 20, K 40, Phi 0.4 m/s)
``smc-own``        conventional SMC with the gains designed for it
``smc``            conventional SMC at the full controller's gains
``no-network``     ``smc-fan-no-network``: the observer and Eq. 17, ``Psi^ = 0``
``differenced``    ``smc-fan-differenced``: Eq. 25 less the network's estimate
``full``           the full controller
=================  ==========================================================================

and reports each step's ratio of RMS error and of command variation (:data:`STEPS`), on
each plant. ``stewart-pin compare --ablation`` runs it.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stewart_pin.control import FANConfig, SlidingGains
from tqdm.auto import tqdm

from stewart_pin.atomic import atomic_write, clean_staging, staged_folder
from stewart_pin.errors import InputError
from stewart_pin.kernels import warm_up
from stewart_pin.simulation.results import SimulationResult

from .compare import previous_files, remove_stale, run_job, run_metrics, write_manifest
from .design import designed_options
from .metrics import default_metrics
from .parallel import ProgressPool, available_workers
from .runs import Setup, build, registry
from .scenario import Scenario, scenario_to_dict
from .table import format_table

__all__ = ["ROWS", "STEPS", "FULL", "Ablation", "ablation_runs", "ablate", "attribution"]

#: The controllers the ablation takes apart -> the options its variants share with it.
FULL: dict[str, dict[str, Any]] = {"smc-fan": {}, "smc-fan-paper": {"fan": FANConfig.paper()}}


@dataclass(frozen=True)
class Row:
    """One run of the ablation.

    Attributes:
        label: Its name in the table (and ``run-<plant>-<label>.npz``).
        controller: The registered controller (``None``: the full controller itself).
        gains: ``"full"`` (the full controller's sliding gains), ``"reference"``
            (:meth:`SlidingGains.tuned`) or ``"own"`` (the gains designed for it).
        what: One line for the report.
    """

    label: str
    controller: str | None
    gains: str
    what: str


ROWS = (
    Row("smc-reference", "smc", "reference", "conventional SMC, Eq. 25, at the reference tuning (c 20, K 40, Phi 0.4)"),
    Row("smc-own", "smc", "own", "conventional SMC with the gains designed for it"),
    Row("smc", "smc", "full", "conventional SMC at the full controller's sliding gains"),
    Row("no-network", "smc-fan-no-network", "full", "the sliding state observer and Eq. 17, the network off"),
    Row("differenced", "smc-fan-differenced", "full", "Eq. 25 on the measurement less the network's estimate"),
    Row("full", None, "full", "the full controller"),
)

#: What each step adds: ``(part, without, with)`` rows of :data:`ROWS`.
STEPS = (
    ("sliding gains: reference tuning -> the full controller's", "smc-reference", "smc"),
    ("observer in the law, no network", "smc", "no-network"),
    ("network, observer kept", "no-network", "full"),
    ("network on Eq. 25, no observer", "smc", "differenced"),
    ("observer, network kept", "differenced", "full"),
    ("all of it: reference-tuned smc -> full", "smc-reference", "full"),
)


def ablation_runs(setup: Setup, full: str = "smc-fan") -> dict[str, tuple[str, dict[str, Any]]]:
    """Label -> (registered controller, factory options) of each row of :data:`ROWS` on ``setup``'s rig.

    The full controller's sliding gains are designed once (or taken from the scenario's
    ``[controller.NAME]`` table) and given to every ``"full"`` row.

    Raises:
        InputError: ``full`` is not a controller the ablation can take apart (:data:`FULL`).
    """
    if full not in FULL:
        raise InputError("--ablation", f"takes apart {', '.join(FULL)}; got {full!r}")
    reg = registry()
    designed = designed_options(setup, [full, "smc"], reg)
    table = reg.spec(full).options_from_data(setup.scenario.controller.get(full, {}))
    sliding = designed[full].get("sliding", table.get("sliding"))
    shared = {k: v for k, v in table.items() if k in ("observer", "fan")}
    out: dict[str, tuple[str, dict[str, Any]]] = {}
    for row in ROWS:
        name = row.controller or full
        opts: dict[str, Any] = {}
        if row.gains == "full":
            opts["sliding"] = sliding
        elif row.gains == "reference":
            opts["sliding"] = SlidingGains.tuned()
        else:
            opts = dict(designed["smc"])
        if name.startswith("smc-fan-") and name != full:  # the variants share the network's and observer's set-up
            opts = {**FULL[full], **shared, **opts}
        out[row.label] = (name, opts)
    return out


def attribution(metrics: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """Each step of :data:`STEPS`: the RMS error and command variation without and with the part, and their ratio.

    A ratio is ``without / with`` (above 1: the part helps); ``None`` where a run stopped early.
    """
    out = []
    for part, a, b in STEPS:
        ma, mb = metrics[a], metrics[b]
        row: dict[str, Any] = {"part": part, "without": a, "with": b}
        for key in ("rms_error_m", "chattering_tv"):
            va, vb = ma.get(key), mb.get(key)
            done = ma.get("status") == "completed" and mb.get("status") == "completed"
            row[key] = [va, vb]
            row[f"{key}_ratio"] = va / vb if done and va is not None and vb else None
        out.append(row)
    return out


@dataclass(eq=False)
class Ablation:
    """An ablation's runs and figures, per plant.

    Attributes:
        scenario: The scenario (its plant replaced by each of ``plants``).
        full: The controller taken apart.
        results: Plant -> row label -> run.
        metrics: Plant -> row label -> metrics.
        steps: Plant -> :func:`attribution`.
        files: Written files, when an output folder was given.
    """

    scenario: Scenario
    full: str
    results: dict[str, dict[str, SimulationResult]]
    metrics: dict[str, dict[str, dict[str, Any]]]
    steps: dict[str, list[dict[str, Any]]]
    files: dict[str, str] = field(default_factory=dict)

    def __repr__(self) -> str:
        """One line per plant: the full controller's and conventional SMC's RMS error."""
        parts = []
        for plant, m in self.metrics.items():
            parts.append(f"{plant}: smc {_mm(m['smc'])}, {self.full} {_mm(m['full'])}")
        return f"Ablation({self.full!r} on {self.scenario.name!r}; " + "; ".join(parts) + ")"

    def to_json(self) -> dict[str, Any]:
        """``{"scenario", "full", "rows", "plants": {plant: {"controllers": metrics, "attribution": steps}}}``."""
        return {
            "scenario": scenario_to_dict(self.scenario),
            "full": self.full,
            "rows": [{"label": r.label, "controller": r.controller or self.full, "what": r.what} for r in ROWS],
            "plants": {p: {"controllers": self.metrics[p], "attribution": self.steps[p]} for p in self.metrics},
        }

    def text(self) -> str:
        """The tables: each plant's runs, then what each part removes."""
        lines = [f"ablation of {self.full} on scenario {self.scenario.name!r}:"]
        lines += [f"  {r.label:<14} {r.what}" for r in ROWS]
        for plant, m in self.metrics.items():
            lines += ["", f"{plant} plant:", format_table(m), "", attribution_text(self.steps[plant])]
        return "\n".join(lines)


def _mm(m: dict[str, Any]) -> str:
    v = m.get("rms_error_m")
    return "-" if v is None else f"{v * 1e3:.3g} mm"


def _ratio(v: float | None) -> str:
    return "-" if v is None else f"{v:.3g} x"


def attribution_text(steps: list[dict[str, Any]]) -> str:
    """What each part removes, as a fixed-width table (ratios ``without / with``)."""
    w = max(len(s["part"]) for s in steps)
    head = f"{'part added':<{w}}  {'RMS e without -> with [mm]':>27}  {'ratio':>8}  {'TV u without -> with [V/s]':>27}  {'ratio':>8}"
    lines = [head, "-" * len(head)]
    for s in steps:
        e, tv = s["rms_error_m"], s["chattering_tv"]
        e_txt = "-" if None in e else f"{e[0] * 1e3:.3g} -> {e[1] * 1e3:.3g}"
        tv_txt = "-" if None in tv else f"{tv[0]:.3g} -> {tv[1]:.3g}"
        lines.append(
            f"{s['part']:<{w}}  {e_txt:>27}  {_ratio(s['rms_error_m_ratio']):>8}  {tv_txt:>27}  {_ratio(s['chattering_tv_ratio']):>8}"
        )
    return "\n".join(lines)


def ablate(
    scenario: Scenario,
    full: str = "smc-fan",
    plants: Sequence[str] = ("linear", "hydraulic"),
    *,
    out: str | Path | None = None,
    progress: bool = False,
    workers: int | None = None,
) -> Ablation:
    """Run the ablation of ``full`` on ``scenario`` with each of ``plants``; with ``out``, write it.

    Written: ``ablation.json``, ``ablation.md`` (the tables), every run as
    ``run-<plant>-<label>.npz`` and ``manifest.json``, each atomically.

    Raises:
        InputError: An unknown ``full`` or no plant.
        ScenarioError: The scenario cannot run on one of the plants (before any run).
    """
    if not plants:
        raise InputError("plants", "at least one plant")
    setups = {p: build(scenario.replace(plant=p)) for p in plants}  # every refusal before any run
    jobs = {p: ablation_runs(setups[p], full) for p in plants}
    n_jobs = sum(len(j) for j in jobs.values())
    n_workers = min(n_jobs, available_workers()) if workers is None else min(int(workers), n_jobs)
    if n_workers < 1:
        raise InputError("workers", f"must be >= 1, got {workers!r}")
    if progress:
        for p, s in setups.items():
            for w in s.warnings:
                print(f"stewart-pin: warning: {p} plant: {w}", file=sys.stderr)
    for s in setups.values():
        warm_up(s.platform)  # loaded before forking: the workers inherit the kernels
    reg = registry()
    n = round(scenario.duration / scenario.dt)
    bar = tqdm(total=n * n_jobs, unit="sample", desc="ablation", disable=None) if progress else None
    done: dict[str, int] = {}

    def advance(job: str, k: int) -> None:
        if bar is not None:
            bar.update(k - done.get(job, 0))
        done[job] = k

    results: dict[str, dict[str, SimulationResult]] = {p: {} for p in plants}
    try:
        if n_workers > 1:
            with ProgressPool(n_workers) as pool:
                futures = {
                    (p, label): pool.submit(run_job, setups[p].scenario, name, setups[p], reg, opts, progress)
                    for p in plants
                    for label, (name, opts) in jobs[p].items()
                }
                pool.wait(futures.values(), advance)
                for (p, label), f in futures.items():
                    results[p][label] = f.result()
        else:
            for p in plants:
                for label, (name, opts) in jobs[p].items():

                    def cb(k: int, total: int, job: str = f"{p}/{label}") -> None:
                        advance(job, k)

                    results[p][label] = run_job(setups[p].scenario, name, setups[p], reg, opts, False, cb)
    finally:
        if bar is not None:
            bar.close()
    metrics = {
        p: {lb: run_metrics(r, setups[p].scenario, default_metrics) for lb, r in rs.items()}
        for p, rs in results.items()
    }
    steps = {p: attribution(m) for p, m in metrics.items()}
    ab = Ablation(scenario, full, results, metrics, steps)
    if out is not None:
        ab.files = _write(ab, Path(out))
    return ab


def _write(ab: Ablation, folder: Path) -> dict[str, str]:
    """Write the ablation's JSON, Markdown and runs into ``folder``, whole or not at all; the files written."""
    folder.mkdir(parents=True, exist_ok=True)
    previous = previous_files(folder)
    clean_staging(folder)
    files: dict[str, str] = {}
    with staged_folder(folder, last=("manifest.json",)) as stage:
        for plant, runs in ab.results.items():
            for label, r in runs.items():
                name = f"run-{plant}-{label}.npz"
                r.save(stage / name)
                files[f"run-{plant}-{label}"] = name
        atomic_write(stage / "ablation.json", json.dumps(ab.to_json(), indent=2))
        atomic_write(stage / "ablation.md", "# Ablation\n\n```\n" + ab.text() + "\n```\n")
        files.update(json="ablation.json", report="ablation.md")
        write_manifest(stage, files, ab.scenario, prune=False)
    remove_stale(folder, previous, set(files.values()) | {"manifest.json"})
    files["manifest"] = "manifest.json"
    return files
