"""Scripted controller comparisons: run, measure, tabulate, plot and report.

``compare(scenario, controllers=[...])`` runs each controller on the same
scenario (same plant, reference, nominal model and sensor seed), computes the
metrics of :mod:`stewart_pin.analysis.metrics`, and, given ``out``, writes the
JSON, the PNG figures, a Markdown report and every run's ``.npz``.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from dataclasses import dataclass, field, replace
from html import escape
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from stewart_pin import StewartPlatform, __version__
from stewart_pin.atomic import atomic_write, clean_staging, clean_temporaries, staged_folder
from stewart_pin.display import html_table
from stewart_pin.errors import InputError, SimulationError, StewartError
from stewart_pin.files import read_bounded
from stewart_pin.kernels import COMPILE_SECONDS, needs_compiling, warm_up
from stewart_pin.simulation.results import SimulationResult

from .animation import check_magnify, export_html, magnification_note, stewart_stage
from .design import designed_options, loop_checks, plant_loop_checks
from .figures import FIGURES, write_figures
from .metrics import MetricRegistry, default_metrics, metrics
from .names import safe_name
from .parallel import ProgressPool, available_workers, report_progress
from .report import html_report, markdown_report
from .runs import Setup, build, check_controller_tables, registry, run, run_together
from .scenario import Scenario, scenario_to_dict
from .table import format_table, table_cells, table_columns

__all__ = [
    "Comparison",
    "compare",
    "format_table",
    "table_cells",
    "table_columns",
    "DEFAULT_CONTROLLERS",
    "run_job",
    "run_jobs",
    "run_metrics",
    "write_manifest",
    "previous_files",
    "remove_stale",
]

#: The default comparison: the registered controllers that declare a ``default_rank``, in its order.
DEFAULT_CONTROLLERS = registry().defaults()


@dataclass(eq=False)
class Comparison:
    """Results of a comparison.

    Attributes:
        scenario: The scenario.
        results: Controller name -> run.
        metrics: Controller name -> metrics.
        files: Written files (key -> path), when an output folder was given.
        warnings: What the rig cannot do on this scenario (said before the runs).
    """

    scenario: Scenario
    results: dict[str, SimulationResult]
    metrics: dict[str, dict[str, Any]]
    files: dict[str, str] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    _pages: dict[float, str] = field(default_factory=dict, init=False, repr=False)

    def __repr__(self) -> str:
        """One line per controller: its RMS error and status (not the runs' arrays)."""
        rows = ", ".join(
            f"{n} {m['rms_error_m'] * 1e3:.3f} mm"
            + ("" if m.get("status", "completed") == "completed" else " (stopped)")
            for n, m in self.metrics.items()
        )
        return f"Comparison(scenario {self.scenario.name!r} on rig {self.scenario.rig.name!r}: {rows})"

    def animation_page(self, fps: float = 30.0) -> str:
        """The runs' animated platforms and synchronised plot as one self-contained HTML page (made once per ``fps``)."""
        if fps not in self._pages:
            drawn = {n: r for n, r in self.results.items() if len(r) >= 2}
            if not drawn:
                raise InputError("animation", "no run has two samples to animate")
            s = self.scenario
            platform = s.rig.platform(s.payload_mass)  # as build() makes it (a file rig's scenario has none)
            with tempfile.TemporaryDirectory(prefix="stewart-pin-page-") as tmp:
                page = Path(tmp) / "animation.html"
                export_html(drawn, page, fps, platform=platform, transient=s.transient, title=f"stewart-pin: {s.name}")
                self._pages[fps] = page.read_text(encoding="utf-8")
        return self._pages[fps]

    def _repr_html_(self) -> str:
        """A notebook's view: the comparison's table, its warnings, and the animation inline (an ``iframe``)."""
        rows, notes = table_cells(self.metrics)
        header = [h for h, _ in table_columns()]
        caption = f"scenario {self.scenario.name!r} on rig {self.scenario.rig.name!r}"
        out = html_table(caption, header, rows, [*notes, *(f"warning: {w}" for w in self.warnings)])
        try:
            page = self.animation_page()
        except StewartError as exc:  # nothing to draw: the table alone, and why
            return out + f"<p>no animation: {escape(str(exc))}</p>"
        frame = escape(page, quote=True)
        return out + f'<iframe srcdoc="{frame}" style="width:100%;height:620px;border:0" title="animation"></iframe>'

    def to_json(self) -> dict[str, Any]:
        """``{"scenario", "rig" (name, file and sha256, parameters), "warnings", "controllers": {name: metrics}}``."""
        return {
            "scenario": scenario_to_dict(self.scenario),
            "rig": self.scenario.rig.describe(),
            "warnings": list(self.warnings),
            "controllers": self.metrics,
        }


def run_metrics(r: SimulationResult, s: Scenario, registry: MetricRegistry) -> dict[str, Any]:
    """Metrics plus the run's status; a run that stopped early is measured up to where it stopped."""
    status = {"status": r.meta.get("status", "completed"), "failure": r.meta.get("message") or None}
    if status["status"] != "completed":
        status["failed_at_s"] = float(r.t[-1]) + float(r.meta["dt"]) if len(r) else 0.0
    if int((r.t >= s.transient).sum()) < 2:
        return {**{k: None for k in registry.keys()}, **status}
    return {**metrics(r, s.transient, registry=registry), **status}


def previous_files(folder: Path) -> dict[str, str]:
    """The files the last comparison in ``folder`` wrote (its manifest): name -> the sha256 it recorded."""
    try:
        data = json.loads(read_bounded(folder / "manifest.json", "record").decode("utf-8"))
        files = data.get("files", {})
        return {
            str(n): str(e.get("sha256", ""))
            for n, e in files.items()
            if isinstance(e, dict) and "/" not in str(n) and "\\" not in str(n) and not str(n).startswith(".")
        }
    except (InputError, ValueError, AttributeError):
        return {}


def _written_by_us(path: Path, sha256: str) -> bool:
    """Whether ``path`` is a regular file whose content is what the manifest recorded (an edited manifest deletes nothing)."""
    if path.is_symlink() or not path.is_file() or not sha256:
        return False
    return hashlib.sha256(path.read_bytes()).hexdigest() == sha256


def remove_stale(folder: Path, previous: dict[str, str], kept: set[str]) -> None:
    """Remove the files of ``previous`` (name -> sha256, an earlier manifest) not in ``kept``, if still as written."""
    for stale, sha in previous.items():
        if stale not in kept and _written_by_us(folder / stale, sha):
            (folder / stale).unlink()


def write_manifest(folder: Path, files: dict[str, str], scenario: Scenario, *, prune: bool = True) -> None:
    """``manifest.json``: every file the comparison wrote, with its size and sha256, the rig and the version.

    With ``prune``, files the previous comparison in the folder wrote and this one did
    not (another set of controllers) are removed, so the folder holds one comparison; nothing
    else is touched. (:func:`compare` writes in a staging folder and removes them after the move.)
    """
    if prune:
        remove_stale(folder, previous_files(folder), set(files.values()))

    entries = {}
    for key, name in files.items():
        data = (folder / name).read_bytes()
        entries[name] = {"key": key, "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    manifest = {
        "stewart_pin_version": __version__,
        "scenario": scenario.name,
        "rig": {"name": scenario.rig.name, "fingerprint": scenario.rig.fingerprint()},
        "files": entries,
    }
    atomic_write(folder / "manifest.json", json.dumps(manifest, indent=1))


#: The figures in three parts of about equal drawing time (``benchmarks/bench_figures.py``): two
#: drawn on the pool's workers, the third by the parent once it has written the page's stage.
FIGURE_PARTS = (
    ("tracking_errors", "reference"),
    ("commands", "perturbation"),
    ("error_envelopes", "estimation_errors", "estimation_spectra"),
)


def _write_outputs(
    comp: Comparison,
    setup: Setup,
    folder: Path,
    pool: ProgressPool | None,
    animation: bool,
    magnify: float | None,
    advance: Any,
) -> dict[str, str]:
    """Every file of a comparison but its manifest, in ``folder``: figures, runs, page, JSON, report.

    With a pool, the figures are drawn in three parts of about equal time: two on its workers,
    while this process writes the runs and the page's stage, and the third here after that.
    Returns key -> file name.
    """
    scenario, results, m = comp.scenario, comp.results, comp.metrics
    figures = None
    if pool is not None:
        figures = [pool.submit(_save_figures, results, folder, keys) for keys in FIGURE_PARTS[:2]]
    else:
        files = _save_figures(results, folder)
        advance("figures", 1)
    for name, r in results.items():
        r.save(folder / f"run-{name}.npz")
    stage, K = None, 1.0
    drawn = {n: r for n, r in results.items() if len(r) >= 2}  # a run that failed at once has no motion
    if animation and drawn:
        labels = {n: f"RMS e {default_metrics.get('rms_error_m').format(mm)} mm" for n, mm in m.items()}
        stage, K = stewart_stage(
            drawn, setup.platform, magnify=magnify, labels=labels, transient=scenario.transient, arm=setup.arm
        )
    if animation:
        advance("animation", 1)
    if figures is not None:
        files = _save_figures(results, folder, FIGURE_PARTS[2])
        for fut in figures:
            files.update(fut.result())
        files = {k: files[k] for k in FIGURES if k in files}  # report order
        advance("figures", 1)
    first = next(iter(results.values()))
    source = (first.meta.get("nominal") or {}).get("source", scenario.nominal)
    page = html_report(scenario, source, m, files, folder, stage, magnification_note(K), setup.warnings)
    atomic_write(folder / "report.html", page)
    files["report_html"] = "report.html"
    table = format_table(m)
    comp.files = {**files, "json": "comparison.json", "report": "report.md"}
    atomic_write(folder / "comparison.json", json.dumps(comp.to_json(), indent=2))
    atomic_write(folder / "report.md", markdown_report(scenario, source, table, files, setup.warnings))
    advance("report", 1)
    return dict(comp.files)


def run_job(
    scenario: Scenario,
    name: str,
    setup: Setup,
    reg: Any,
    options: dict[str, Any] | None,
    report: bool,
    cb: Any = None,
) -> SimulationResult:
    """One controller's run; a run that fails is a result too (its partial run, with the failure in ``meta``).

    Progress goes to ``cb(k, n)`` if given, else (``report``) to the pool's queue, every 2 % of the run.
    """
    if cb is None and report:
        step = max(1, round(scenario.duration / scenario.dt) // 50)

        def cb(k: int, n: int) -> None:
            if k % step == 0 or k == n:
                report_progress(name, k)

    try:
        return run(scenario, name, setup=setup, controllers=reg, options=options, progress=cb)
    except SimulationError as exc:  # a controller that fails is a result: keep what it did
        res = exc.partial
        res.meta["controller"] = name
        return res


def run_jobs(
    scenario: Scenario,
    names: tuple[str, ...],
    setup: Setup,
    reg: Any,
    options: dict[str, Any] | None,
    report: bool,
    cb: Any = None,
) -> dict[str, SimulationResult]:
    """Several controllers' runs in one batch (:func:`~.runs.run_together`): each the result :func:`run_job` gives.

    Progress goes to ``cb(name, k)`` if given, else (``report``) to the pool's queue, every 2 % of the run.
    """
    progress = None
    if cb is not None or report:
        step = max(1, round(scenario.duration / scenario.dt) // 50)
        tell = cb if cb is not None else report_progress

        def progress(k: int, n: int) -> None:
            if cb is not None or k % step == 0 or k == n:
                for name in names:
                    tell(name, k)

    opts = {name: (options or {}).get(name) for name in names}
    results, errors = run_together(scenario, names, setup=setup, controllers=reg, options=opts, progress=progress)
    for name in errors:  # a controller that fails is a result: keep what it did
        results[name].meta["controller"] = name
    return results


def _save_figures(
    results: dict[str, SimulationResult], out: Path, keys: tuple[str, ...] | None = None
) -> dict[str, str]:

    return write_figures(results, out, keys=keys)


def _compile_kernels(progress: bool) -> None:
    """On a cold kernel cache, compile the kernels now, saying so and showing each step (with ``progress``)."""
    if not (progress and needs_compiling()):
        return

    print(
        f"stewart-pin: compiling numerical kernels, once (about {COMPILE_SECONDS} s; later runs load them from the cache)",
        file=sys.stderr,
    )
    with tqdm(desc="compile", unit="step", leave=False, disable=None) as bar:

        def step(done: int, total: int, what: str) -> None:
            bar.total = total  # warm_up says how many steps there are, and how many are done
            bar.n = done
            bar.set_postfix_str(what[:40])  # refreshes

        warm_up(StewartPlatform.from_urdf(), step)


def compare(
    scenario: Scenario,
    controllers: list[str] | tuple[str, ...] = DEFAULT_CONTROLLERS,
    *,
    out: str | Path | None = None,
    progress: bool = False,
    options: dict[str, dict[str, Any]] | None = None,
    animation: bool = False,
    setup: Setup | None = None,
    workers: int | None = None,
    magnify: float | None = None,
) -> Comparison:
    """Run several controllers on one scenario and compare them.

    The controllers run in batches (:func:`~.runs.run_together`), one per worker of a process
    pool, the controllers dealt round (every result equals its single run's bit for bit); with
    ``out``, two parts of the figures are drawn on the pool's workers while this process writes
    the runs and the animation, and the third here after.

    Args:
        scenario: The scenario.
        controllers: Registered controller names.
        out: Folder for JSON, figures, report and runs (``None``: write nothing).
        progress: Show a progress bar on the terminal (simulations, figures, animation).
        options: Controller name -> factory options (gains, presets).
        animation: Put the animated platforms and their synchronised plot in ``report.html``
            (needs ``out``; without it the HTML report holds the table and figures only).
        setup: A prebuilt setup of the scenario.
        workers: Processes to use (``None``: one per controller, at most the cores available;
            1: everything in this process).
        magnify: The animation's deviation magnification ``K`` (``None``: chosen so the worst
            run's error shows at about 5 cm; see :func:`~stewart_pin.analysis.animation.auto_magnification`).
    """
    check_magnify(magnify)
    if len(controllers) == 0:
        raise InputError("controllers", "give at least one controller to compare")
    reg = registry()
    check_controller_tables(scenario, reg)
    for name in controllers:
        safe_name(name, "controller")  # names become file names (run-<name>.npz)
        reg.spec(name).options_from_data(scenario.controller.get(name, {}))  # unknown names, bad gains: before any run

    _compile_kernels(progress)  # first, so a cold start is announced before anything compiles
    setup = setup if setup is not None else build(scenario)
    options = designed_options(setup, controllers, reg, options)  # designed once, passed to every run
    checks = loop_checks(setup, controllers, reg, options=options, modes=False)  # the modes warn of nothing
    loop = tuple(c.warning for c in checks if c.warning is not None)
    loop += tuple(c.warning for c in plant_loop_checks(setup, controllers, reg, options) if c.warning is not None)
    setup = replace(setup, warnings=setup.warnings + loop)  # sampled-data check: before any run
    if progress:
        for w in setup.warnings:
            print(f"stewart-pin: warning: {w}", file=sys.stderr)
    # never more processes than jobs (the controllers, and the two parts of the figures on the workers)
    n_workers = (
        min(len(controllers), available_workers()) if workers is None else min(int(workers), len(controllers) + 2)
    )
    if n_workers < 1:
        raise InputError("workers", f"must be >= 1, got {workers!r}")
    warm_up(setup.platform)  # loads every kernel before forking: the workers inherit them
    n = round(scenario.duration / scenario.dt)
    phases = (2 if out is not None else 0) + (1 if out is not None and animation else 0)
    bar = None
    if progress:
        bar = tqdm(total=n * len(controllers) + phases, unit="sample", desc="compare", leave=True, disable=None)
    done: dict[str, int] = {}

    def advance(job: str, k: int) -> None:
        if bar is not None:
            bar.update(k - done.get(job, 0))
            bar.set_postfix_str(job)
        done[job] = k

    results: dict[str, SimulationResult] = {}
    pool = ProgressPool(n_workers) if n_workers > 1 else None
    try:
        names = tuple(dict.fromkeys(controllers))
        if pool is not None:  # one batch per worker, the controllers dealt round
            parts = [names[i::n_workers] for i in range(min(n_workers, len(names)))]
            futures = [pool.submit(run_jobs, scenario, part, setup, reg, options, progress) for part in parts]
            pool.wait(futures, advance)
            done_runs = {name: r for f in futures for name, r in f.result().items()}
        else:
            done_runs = run_jobs(scenario, names, setup, reg, options, False, advance)
        results = {name: done_runs[name] for name in names}  # the order asked for
        m = {name: run_metrics(r, scenario, default_metrics) for name, r in results.items()}
        comp = Comparison(scenario, results, m, warnings=setup.warnings)
        if out is not None:
            outp = Path(out)
            outp.mkdir(parents=True, exist_ok=True)
            # temporaries a killed earlier comparison left behind (its files' own hidden names, its staging folder)
            previous = previous_files(outp)
            clean_temporaries(outp, set(previous) | {"manifest.json", "comparison.json", "report.md"})
            clean_staging(outp)
            with staged_folder(outp, last=("manifest.json",)) as stage:  # the whole set lands, or none of it
                files = _write_outputs(comp, setup, stage, pool, animation, magnify, advance)
                runs = {f"run-{name}": f"run-{name}.npz" for name in results}
                write_manifest(stage, {**files, **runs}, scenario, prune=False)
            remove_stale(outp, previous, set(files.values()) | set(runs.values()) | {"manifest.json"})
            comp.files = {**files, "manifest": "manifest.json"}
    finally:
        if pool is not None:
            pool.__exit__(None, None, None)
        if bar is not None:
            bar.close()
    return comp
