"""The ``stewart-pin`` command line.

Subcommands:
    compare     Controller comparison on a scenario (default: the paper's study) -- the main job.
    animate     Simulate and export an offline HTML animation.
    view        Simulate and show the animation in meshcat's live viewer (loopback server).
    sweep       Parameter sweep (grid or Monte Carlo) on a process pool or a Dask cluster.
    info        Model summary: masses, home leg lengths, workspace figures.
    urdf        Write the closed-chain URDF of a geometry (the reference one, or changed fields).
    decompose   Check the dynamics identities and show what the perturbation is made of.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import logging
import math
import os
import re
import sys
import tempfile
from collections.abc import Callable, Sequence
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import NoReturn

import numpy as np
from stewart_pin.control import ControlError
from tqdm.auto import tqdm

from stewart_pin import StewartGeometry, StewartPlatform, __version__, write_urdf
from stewart_pin.atomic import atomic_write
from stewart_pin.errors import InputError, ParameterError, SimulationError, StewartError
from stewart_pin.files import FileRefused, check_readable
from stewart_pin.model.workspace import platform_summary
from stewart_pin.rig import BUILTIN_RIGS, Rig
from stewart_pin.simulation.batch import MAX_BATCH
from stewart_pin.simulation.plants import default_plants

from .ablation import FULL as ABLATED
from .ablation import ablate
from .animation import LiveViewer, check_frames, export_html
from .cluster import connect as connect_scheduler
from .compare import DEFAULT_CONTROLLERS, compare, format_table
from .crosscheck import DEFAULT_SUBSTEPS, crosscheck
from .decomposition import identity_report
from .design import design_text
from .fmu import build_fmu
from .identify import identify, write_identification
from .montecarlo import sensitivity, study, write_study
from .names import safe_name
from .parallel import available_workers
from .runs import Setup, build, registry, run, scenario_sizing
from .scenario import Scenario, ScenarioError, load_scenario
from .sweep import ROBUSTNESS_GRID, monte_carlo_runs, sweep, sweep_runs, unused_parameters
from .tune import KNOBS as TUNABLE
from .tune import load_gains, tune, write_tuning

__all__ = ["main"]


def _platform_file(args: argparse.Namespace) -> tuple[str, Path] | None:
    """``("urdf" | "mjcf", path)`` of the platform option given, checked to exist; ``None`` for neither."""
    given = [(k, Path(v)) for k in ("urdf", "mjcf") if (v := getattr(args, k, None))]
    if len(given) > 1:
        raise InputError("--urdf", "give --urdf or --mjcf, not both")
    if given:
        kind, path = given[0]
        try:
            check_readable(path, kind)  # a regular file of bounded size, before anything parses it
        except FileRefused as exc:
            raise InputError(f"--{kind}", f"{path}: {exc.reason}") from None
    return given[0] if given else None


def _file_rig(chosen: tuple[str, Path], **parts: object):  # noqa: ANN202
    """A rig whose platform is the file of ``--urdf`` / ``--mjcf`` (with the given actuator, hydraulics)."""
    kind, path = chosen
    return Rig(
        name=path.stem,
        urdf=path if kind == "urdf" else None,
        mjcf=path if kind == "mjcf" else None,
        **parts,  # type: ignore[arg-type]
    )


def _platform(args: argparse.Namespace):  # noqa: ANN202

    chosen = _platform_file(args)
    if chosen is not None and chosen[0] == "mjcf":
        return StewartPlatform.from_mjcf(chosen[1])
    return StewartPlatform.from_urdf(None if chosen is None else chosen[1])


def _cmd_info(args: argparse.Namespace) -> int:
    _check_output_paths(None, args.json)
    scenario: Scenario | None = None
    warnings: tuple[str, ...] = ()
    if args.scenario is not None:  # the scenario's rig, payload, plant and motion
        scenario = _scenario(args)
        sized = scenario_sizing(scenario)
        p, sizing, warnings = sized.platform, sized.summary, sized.warnings
    else:
        p = _platform(args)
        chosen = _platform_file(args)
        rig = BUILTIN_RIGS["reference"] if chosen is None else _file_rig(chosen)
        sizing = rig.summary(platform=p)  # with the reference actuator and hydraulics
    s = platform_summary(p)
    s["sizing"] = sizing.to_dict()
    if scenario is not None:
        s["scenario"] = {"name": scenario.name, "plant": scenario.plant, "payload_mass_kg": scenario.true_payload}
        s["warnings"] = list(warnings)
    if args.json:
        atomic_write(args.json, json.dumps(s, indent=2))
    model = s["urdf"] or p.description.file
    if scenario is not None:
        model = f"rig {scenario.rig.name!r} of scenario {scenario.name!r} ({model})"
    print(f"stewart-pin model: {model}")
    print(f"  moving mass            {s['total_moving_mass_kg']:.1f} kg")
    masses = s["body_masses_kg"]
    leg1 = {k: v for k, v in masses.items() if k.startswith("leg1_")}  # type: ignore[union-attr]
    print(f"    {p.description.platform_link:<22} {masses[p.description.platform_link]:8.2f} kg (with fixed payload)")  # type: ignore[index]
    print("    each leg               " + ", ".join(f"{k[5:]} {v:.2f}" for k, v in leg1.items()) + " kg")
    print(f"  home pose              z = {s['home_pose'][2]:.4f} m")  # type: ignore[index]
    print("  home leg lengths       " + " ".join(f"{x:.4f}" for x in s["home_leg_lengths_m"]) + " m")  # type: ignore[union-attr]
    lo, hi = p.stroke_limits[0]
    print(f"  stroke                 [{lo:.3f}, {hi:.3f}] m")
    print(f"  cond(J) at home        {s['home_jacobian_condition']:.3f}")
    print("  single-axis reach from home (stroke, joint limits, conditioning):")
    edges = s["single_axis_reach_at_search_edge"]
    for ax, (a, b) in s["single_axis_reach"].items():  # type: ignore[union-attr]
        lo, hi = ("<=" if edges[ax][0] else "  "), (">=" if edges[ax][1] else "  ")  # type: ignore[index]
        if ax in ("roll", "pitch", "yaw"):
            print(f"    {ax:<6} {lo}{np.degrees(a):+8.2f} .. {hi}{np.degrees(b):+8.2f} deg")
        else:
            print(f"    {ax:<6} {lo}{a * 1000:+8.1f} .. {hi}{b * 1000:+8.1f} mm")
    if any(any(e) for e in edges.values()):  # type: ignore[union-attr]
        print("    (<=, >=: the edge of the search, half a turn or twice the longest leg; the reach is at least that)")
    if scenario is None:
        print("sizing with the reference actuator and hydraulics (info --scenario FILE: a scenario's rig and motion):")
        print(sizing.text())
        return 0
    payload = "the file's" if scenario.true_payload is None else f"{scenario.true_payload:g} kg"
    print(f"sizing with the rig's actuator and hydraulics, payload {payload}:")
    print(sizing.text())
    print(f"on the {scenario.plant} plant and the scenario's motion, before a run:")
    for line in warnings or ("nothing to change",):
        print(f"  {line}")
    return 0


def _cmd_decompose(args: argparse.Namespace) -> int:

    _check_output_paths(None, args.json)
    p = _platform(args)
    scenario = _scenario(args)
    if scenario.plant != "linear":
        print(f"stewart-pin: the closed-loop check runs scenario {scenario.name!r} on the linear plant (Eq. 20)")
    checks, budget, nominal = identity_report(p, scenario, args.controllers or "smc-fan", args.samples, args.seed)
    print(f"identities over {args.samples} random workspace states (seed {args.seed}) and one closed-loop run:")
    for kind, title in (
        ("evidence", "evidence (independent computations)"),
        ("definition", "definitions (the bookkeeping)"),
    ):
        print(f" {title}:")
        for c in checks:
            if c.kind == kind:
                flag = "ok  " if c.passed else "FAIL"
                print(f"  {flag} {c.name:<58} worst {c.worst:9.2e}  tol {c.tolerance:.0e} ({c.reason})")
    print(
        "perturbation parts over the standard motion (scaled with the rig's stroke), RMS relative to the nominal force "
        f"(RMS {budget['nominal_rms_N']:.1f} N):"
    )
    for k, v in budget.items():
        if k not in ("nominal_rms_N", "poses_outside_workspace"):
            print(f"  {k:<12} {v:8.3f}")
    if budget["poses_outside_workspace"]:
        print(
            f"stewart-pin: warning: {budget['poses_outside_workspace']} of the motion's poses leave the workspace "
            "(their perturbation parts are still computed)",
            file=sys.stderr,
        )
    if args.json:
        out = {
            "samples": args.samples,
            "seed": args.seed,
            "nominal": nominal.to_dict(),
            "identities": [
                {
                    "name": c.name,
                    "kind": c.kind,
                    "worst": c.worst,
                    "tolerance": c.tolerance,
                    "reason": c.reason,
                    "passed": c.passed,
                }
                for c in checks
            ],
            "perturbation_budget": budget,
        }
        atomic_write(args.json, json.dumps(out, indent=2))
    return 0 if all(c.passed for c in checks) else 1


def _try_folder(folder: Path) -> None:
    """Make ``folder`` (and its missing parents) and a file in it, then undo all of it: can the run write there?

    Trying is the only test that holds for every user (``os.access`` says yes to root on a
    read-only file system); nothing is left behind, so an error found later leaves no folder.
    """
    made = [p for p in (folder.absolute(), *folder.absolute().parents) if not p.exists()]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=folder, prefix=".stewart-pin-probe.", delete=True)
        probe.close()
    except OSError as exc:
        raise InputError("--out", f"cannot write in {folder}: {exc.strerror}") from None
    finally:
        for p in made:  # deepest first
            with contextlib.suppress(OSError):
                p.rmdir()


def _check_output_paths(folder: Path | None, *files: str | None) -> None:
    """Refuse, before any work, outputs that cannot be written: a folder that is a file, a file in a missing folder."""
    if folder is not None:
        if folder.exists() and not folder.is_dir():
            raise InputError("--out", f"{folder} exists and is not a folder")
        _try_folder(folder)
    for f in files:
        if f is None:
            continue
        p = Path(f)
        if p.is_dir():
            raise InputError("output file", f"{f} is a folder; give a file name")
        if not p.resolve().parent.is_dir():
            raise InputError("output file", f"the folder of {f} does not exist")
        if not os.access(p.resolve().parent, os.W_OK | os.X_OK):
            raise InputError("output file", f"the folder of {f} is not writable")


def _steps(text: str) -> int | str:
    """``--steps-per-sample``: ``auto`` or an integer >= 1."""
    if text == "auto":
        return text
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'auto' or an integer >= 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected 'auto' or an integer >= 1, got {text!r}")
    return n


def _scenario(args: argparse.Namespace):  # noqa: ANN202
    """The scenario of ``--scenario``, with the command's run options, on the rig of ``--urdf``/``--mjcf`` when given.

    The run options are ``--plant``, ``--duration``, ``--dt`` and ``--steps-per-sample``; a
    file's platform keeps the scenario's actuator and hydraulics. A shorter ``--duration``
    keeps the metrics' transient within the run's first half.
    """
    scenario = load_scenario(args.scenario)
    changes: dict[str, object] = {}
    for key in ("plant", "dt", "steps_per_sample"):
        value = getattr(args, key, None)
        if value is not None:
            changes[key] = value
    duration = getattr(args, "duration", None)
    if duration is not None:
        changes["duration"] = duration
        changes["transient"] = min(scenario.transient, duration / 2)
    if changes:
        scenario = scenario.replace(**changes)
    chosen = _platform_file(args)
    if chosen is not None:
        kind, path = chosen
        base = scenario.rig
        if base.file is not None or (base.geometry is not None and base.geometry != StewartGeometry()):
            raise InputError(
                f"--{kind}",
                f"scenario {scenario.name!r} names its own platform (rig {base.name!r}); "
                "change it in the scenario file, or give --urdf with a scenario that does not",
            )
        try:
            rig = _file_rig(chosen, actuator=base.actuator, hydraulics=base.hydraulics)
            rig.platform()  # the file is read and checked before anything runs
            scenario = scenario.replace(rig=rig)
        except ParameterError as exc:
            raise ScenarioError(f"--{kind}", f"{exc.value}: {exc.allowed}") from exc
    return scenario


def _say_warnings(setup) -> None:  # noqa: ANN001

    for w in setup.warnings:
        print(f"stewart-pin: warning: {w}", file=sys.stderr)


def _cmd_ablation(args: argparse.Namespace, scenario: Scenario) -> int:
    """``compare --ablation``: the full controller taken apart, on both plants."""
    if args.controllers:
        raise InputError("--controllers", "not with --ablation, whose rows are fixed (docs/results.md, 'Ablation')")
    name = safe_name(scenario.name, "scenario name")
    out = Path(args.out) if args.out else Path("stewart-pin-out") / f"{name}-ablation"
    _check_output_paths(out, args.json)
    ab = ablate(scenario, args.ablation, out=out, progress=not args.no_progress, workers=args.workers)
    print(ab.text())
    print(f"\nwrote {out}/: " + ", ".join(sorted(ab.files.values())))
    if args.json:
        atomic_write(args.json, json.dumps(ab.to_json(), indent=2))
    return 0


def _cmd_tune(args: argparse.Namespace) -> int:
    """``tune``: each controller's design knobs searched on the training scenarios, checked on the held-out ones."""
    names = _names(args, list(TUNABLE))
    train = [load_scenario(n) for n in args.train.split(",")]
    test = [load_scenario(n) for n in args.test.split(",")] if args.test else []
    if args.plant is not None:
        train, test = ([s.replace(plant=args.plant) for s in group] for group in (train, test))
    _check_output_paths(None, args.out, args.json)
    tuning = tune(
        names, train, test, trials=args.trials, seed=args.seed, workers=args.workers, progress=not args.no_progress
    )
    print(tuning.text())
    write_tuning(tuning, args.out)
    print(f"\nwrote {args.out} (stewart-pin compare --gains {args.out} runs a comparison with these gains)")
    if args.json:
        atomic_write(args.json, json.dumps(tuning.to_json(), indent=2))
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:

    scenario = _scenario(args)
    if args.gains:
        scenario = scenario.replace(controller={**scenario.controller, **load_gains(args.gains)})
    if args.ablation is not None:
        return _cmd_ablation(args, scenario)
    names = _names(args, DEFAULT_CONTROLLERS)
    out = Path(args.out) if args.out else Path("stewart-pin-out") / safe_name(scenario.name, "scenario name")
    _check_output_paths(out, args.json)  # before any simulation
    comp = compare(
        scenario,
        names,
        out=out,
        progress=not args.no_progress,
        animation=not args.no_animation,
        workers=args.workers,
        magnify=args.magnify,
    )
    if args.no_progress:  # with progress, compare says them before the runs
        for w in comp.warnings:
            print(f"stewart-pin: warning: {w}", file=sys.stderr)
    print(format_table(comp.metrics))
    written = sorted(comp.files.values()) + [f"run-{name}.npz" for name in comp.results]
    print(f"\nwrote {out}/: " + ", ".join(written))
    if args.json:
        atomic_write(args.json, json.dumps(comp.to_json(), indent=2))
    return 0


def _parse_grid(items: list[str]) -> dict[str, list[object]]:
    grid: dict[str, list[object]] = {}
    for item in items:
        if "=" not in item:
            raise InputError("--param", f"expects NAME=V1,V2,..., got {item!r}")
        name, values = item.split("=", 1)
        if name in grid:
            raise InputError("--param", f"{name} is given twice; give all its values in one --param {name}=V1,V2,...")
        vals: list[object] = []
        for v in values.split(","):
            try:
                vals.append(int(v) if name == "seed" else float(v))
            except ValueError:
                raise InputError("--param", f"{name}: {v!r} is not a number") from None
        grid[name] = vals
    return grid


def _cmd_sweep(args: argparse.Namespace) -> int:

    base = _scenario(args)
    names = _names(args, DEFAULT_CONTROLLERS)
    if args.robustness:
        grid = dict(ROBUSTNESS_GRID)
    else:
        grid = _parse_grid(args.param or [])
    if args.monte_carlo:
        ranges = {k: (min(v), max(v)) for k, v in grid.items()}  # type: ignore[type-var]
        runs = monte_carlo_runs(base, ranges, names, args.monte_carlo, args.seed)  # type: ignore[arg-type]
    else:
        if not grid:
            raise InputError("--param", "give --param NAME=V1,V2,... or --robustness")
        runs = sweep_runs(base, grid, names)
    _say_warnings(build(base))  # the rig's sizing lines, said once for the base scenario
    for w in unused_parameters(base, grid):
        print(f"stewart-pin: warning: {w}", file=sys.stderr)
    for w in build(base).warnings:  # what the rig cannot do on the base scenario, said before the runs
        print(f"stewart-pin: warning: base scenario: {w}", file=sys.stderr)
    out = Path(args.out) if args.out else Path("stewart-pin-out") / f"sweep-{base.name}"
    _check_output_paths(out)
    executor = None
    client = None
    if args.scheduler:
        client, notes = connect_scheduler(args.scheduler)
        # distributed logs its reconnect attempts with tracebacks; the CLI says a lost cluster in one line
        for name in ["distributed", *logging.root.manager.loggerDict]:  # its loggers set their own levels
            if name.split(".")[0] == "distributed":
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
        for w in notes:
            print(f"stewart-pin: warning: {w}", file=sys.stderr)
        executor = client.get_executor()
    try:
        res = sweep(
            runs,
            out,
            executor=executor,
            workers=args.workers,
            progress=not args.no_progress,
            retry_failed=args.retry_failed,
            batch=args.batch,
        )
    finally:
        if client is not None:
            client.close()
    for bad in res.quarantined:
        print(
            f"stewart-pin: warning: unreadable record moved aside to {bad}; its run was computed again", file=sys.stderr
        )
    print(f"{len(res.records)} runs ({res.computed} computed, {res.reused} reused) in {out}/")
    w = max([10] + [len(r["controller"]) for r in res.records])  # the name column fits the longest name
    header = f"{'controller':<{w}} " + " ".join(f"{k:>14}" for k in grid) + f" {'RMS e [mm]':>11} {'TV u [V/s]':>11}"
    print(header)
    for r in res.records:
        m = r["metrics"]
        vals = " ".join(f"{r['params'].get(k, float('nan')):>14.4g}" for k in grid)
        tail = "   failed" if m is None else f" {m['rms_error_m'] * 1e3:>11.3f} {m['chattering_tv']:>11.2f}"
        print(f"{r['controller']:<{w}} {vals}{tail}")
    if args.monte_carlo:  # the statistics with their intervals, and how far the integrator moves them
        again = sensitivity(res.records, args.sensitivity) if args.sensitivity else []
        st = study(res.records, sensitivity_records=again, seed=args.seed)
        files = write_study(st, out)
        print(st.text())
        print(f"wrote {out}/: " + ", ".join(files.values()))
    failed = [r for r in res.records if r.get("status") != "completed"]
    for r in failed:
        print(
            f"stewart-pin: failed run {r['key']} ({r['controller']}, {r['params']}): {r.get('error')}", file=sys.stderr
        )
    if failed or res.quarantined:  # every valid run is done and written; say the bad ones by exit status too
        print(
            f"stewart-pin: {len(failed)} failed run(s), {len(res.quarantined)} unreadable record(s); "
            "rerun with --retry-failed to try the failed ones again",
            file=sys.stderr,
        )
        return 1
    return 0


def _simulate_for_view(args: argparse.Namespace) -> tuple[dict[str, object], Setup]:

    scenario = _scenario(args)
    check_frames(scenario.duration, args.fps)  # before any run
    setup = build(scenario)
    _say_warnings(setup)
    names = _names(args, ["smc-fan"])
    for n in names:
        safe_name(n, "controller")
        registry().factory(n)  # unknown names fail before any run
    n_samples = round(scenario.duration / scenario.dt)
    bar = None
    if not getattr(args, "no_progress", False):
        bar = tqdm(total=n_samples * len(names), unit="sample", desc=args.command, leave=False, disable=None)
    results = {}
    try:
        for i, n in enumerate(names):

            def cb(k: int, total: int, i: int = i) -> None:
                if bar is not None and (k % 20 == 0 or k == total):
                    bar.n = i * n_samples + k
                    bar.refresh()

            try:
                results[n] = run(scenario, n, setup=setup, progress=cb)
            except SimulationError as exc:  # as compare does: the partial run is shown, up to where it stopped
                if exc.partial is None or len(exc.partial) < 2:
                    raise
                results[n] = exc.partial
                print(
                    f"stewart-pin: warning: {n} stopped at t = {exc.time:.3f} s ({exc}); its partial run is shown",
                    file=sys.stderr,
                )
    finally:
        if bar is not None:
            bar.close()
    return results, setup


def _cmd_animate(args: argparse.Namespace) -> int:

    _check_output_paths(None, args.html)  # before any simulation
    results, setup = _simulate_for_view(args)
    info = export_html(
        results,  # type: ignore[arg-type]
        args.html,
        fps=args.fps,
        platform=setup.platform,
        magnify=args.magnify,
        transient=setup.scenario.transient,
        arm=setup.arm,
    )
    print(f"wrote {info.path} ({info.size_bytes / 1e6:.2f} MB, {info.frames} frames, {info.duration:.2f} s)")
    return 0


def _cmd_view(args: argparse.Namespace) -> int:

    results, setup = _simulate_for_view(args)
    with LiveViewer(results, fps=args.fps, platform=setup.platform, arm=setup.arm) as viewer:
        print(
            f"meshcat viewer at {viewer.url} (loopback only); open it in a browser. "
            f"Stopping after {args.seconds:g} s or Ctrl-C."
        )
        viewer.wait(args.seconds)
    print("viewer stopped")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    scenario = _scenario(args)
    names = _names(args, DEFAULT_CONTROLLERS)
    _check_output_paths(None, args.json)
    reg = registry()
    for name in names:
        reg.spec(name)  # an unknown name: before the build
    setup = build(scenario)
    _say_warnings(setup)
    text, data = design_text(setup, names, reg)
    if args.json:
        atomic_write(args.json, json.dumps({"scenario": scenario.name, "controllers": data}, indent=2))
    print(text)
    return 0


def _cmd_crosscheck(args: argparse.Namespace) -> int:
    """``crosscheck``: the scenario's run on the package and on MuJoCo, and their difference."""
    scenario = _scenario(args)  # a shorter --duration keeps the metrics' transient inside the run
    if scenario.plant != "linear":
        print(f"stewart-pin: note: crosscheck runs the linear plant (scenario {scenario.name!r} names "
              f"{scenario.plant!r}): MuJoCo models the rigid body, Eq. 20's force law is shared", file=sys.stderr)  # fmt: skip
        scenario = scenario.replace(plant="linear")
    _check_output_paths(None, args.json)
    registry().spec(args.controller)  # an unknown name: before the build
    setup = build(scenario)
    _say_warnings(setup)
    check = crosscheck(scenario, args.controller, loop=args.loop, substeps=args.substeps, setup=setup)
    data = {**check.to_dict(), "tolerance_m": args.tolerance, "agrees": check.length_difference <= args.tolerance}
    if args.json:
        atomic_write(args.json, json.dumps(data, indent=2))
    print(check.text())
    if not data["agrees"]:
        print(f"stewart-pin: the engines differ by more than --tolerance {args.tolerance:g} m", file=sys.stderr)
        return 1
    print(f"  agrees within --tolerance {args.tolerance:g} m")
    return 0


def _cmd_fmu(args: argparse.Namespace) -> int:
    """``fmu``: the scenario's plant as a co-simulation FMU."""
    scenario = _scenario(args)
    out = Path(args.out)
    if out.suffix != ".fmu":
        raise InputError("--out", f"an FMU's file name ends in .fmu, got {out.name!r}")
    _check_output_paths(None, str(out))
    path = build_fmu(scenario, out)
    print(
        f"wrote {path} ({path.stat().st_size // 1024} KiB): the {scenario.plant} plant of rig {scenario.rig.name!r}, "
        "FMI 2.0 co-simulation; inputs u1..u6 [V], outputs l1..l6 [m], ld1..ld6 [m/s], x y z [m], roll pitch yaw "
        "[rad]; parameters x0..yaw0 (start pose, default home)"
    )
    return 0


def _cmd_identify(args: argparse.Namespace) -> int:

    scenario = _scenario(args)
    try:
        legs = tuple(int(x) - 1 for x in args.legs.split(","))
    except ValueError:
        raise InputError("--legs", f"expected numbers 1-6 separated by commas, got {args.legs!r}") from None
    if not legs or any(not 0 <= i < 6 for i in legs) or len(set(legs)) != len(legs):
        raise InputError("--legs", f"expected distinct legs 1-6, got {args.legs!r}")
    if not 64 <= args.samples <= 65536:
        raise InputError("--samples", f"must lie in [64, 65536], got {args.samples}")
    out = (
        Path(args.out)
        if args.out
        else Path("stewart-pin-out") / f"identify-{safe_name(scenario.name, 'scenario name')}"
    )
    _check_output_paths(out)
    print(
        f"identifying {len(legs)} leg(s) on the {scenario.plant} plant of rig {scenario.rig.name!r} ...",
        file=sys.stderr,
    )
    bar = None
    if not args.no_progress:
        bar = tqdm(total=2 * len(legs), unit="experiment", desc="identify", leave=False, disable=None)
    try:
        res = identify(scenario, legs, N=args.samples, progress=None if bar is None else lambda k, n: bar.update(1))
    finally:
        if bar is not None:
            bar.close()
    files = write_identification(res, out)
    n = res.nominal
    print(f"{'leg':>3} {'M_TL [kg]':>10} {'C_TL [N s/m]':>13} {'K_sv [N/V]':>10} {'fit error':>9} {'validation':>10}")
    for i in range(6):
        mark = "" if i in legs else "  (copied from leg %d)" % (legs[0] + 1)
        print(
            f"{i + 1:>3} {np.asarray(n.M_TL)[i]:>10.2f} {np.asarray(n.C_TL)[i]:>13.4g} {np.asarray(n.K_sv)[i]:>10.1f} "
            f"{res.fit_error[i]:>9.3%} {res.validation_nrmse[i]:>10.3%}{mark}"
        )
    print(f"wrote {out}/: " + ", ".join(files.values()))
    return 0


def geometry_fields_help() -> str:
    """``name [unit] = reference value`` for each field of :class:`StewartGeometry`, units from its docstring."""
    doc = StewartGeometry.__doc__ or ""
    units = dict(re.findall(r"^\s{8}(\w+): (?:[^\[]|\n)*?\[([^\]]+)\]", doc, flags=re.M))
    ref = StewartGeometry()
    parts = []
    for name in StewartGeometry.__dataclass_fields__:
        value = getattr(ref, name)
        shown = ",".join(f"{v:g}" for v in value) if isinstance(value, tuple) else f"{value:.4g}"
        parts.append(f"{name} [{units.get(name, '-')}] = {shown}")
    return "; ".join(parts)


def _cmd_urdf(args: argparse.Namespace) -> int:
    if getattr(args, "urdf", None) or getattr(args, "mjcf", None):
        raise InputError("--urdf/--mjcf", "the urdf command writes a platform from --set fields; it reads none")

    changes: dict[str, object] = {}
    fields = StewartGeometry.__dataclass_fields__
    for item in args.set or []:
        name, _, value = item.partition("=")
        if name not in fields:
            raise InputError("--set", f"unknown geometry field {name!r}; known: {', '.join(fields)}")
        try:
            parsed = tuple(float(v) for v in value.split(",")) if name == "payload_size" else float(value)
        except ValueError:
            raise InputError("--set", f"{name}: {value!r} is not a number") from None
        changes[name] = parsed
    try:
        geometry = StewartGeometry(**changes)  # type: ignore[arg-type]
    except ValueError as exc:
        raise InputError("--set", str(exc)) from None
    _check_output_paths(None, args.out)
    path = write_urdf(args.out, geometry)
    p = StewartPlatform.from_urdf(path)  # the file loads back and checks out
    print(f"wrote {path}: home leg length {geometry.home_leg_length:.4f} m, moving mass {p.total_moving_mass:.1f} kg")
    return 0


def _version() -> str:

    return __version__


MAGNIFY_HELP = (
    "draw each platform's deviation from its reference K times (0: the reference, 1: the true pose; "
    "default 'auto': the worst run's error shows at about 5 cm)"
)


def _magnify(text: str) -> float | None:
    """``auto`` or a number in [0, 1e4] (argparse type)."""
    if text.strip().lower() == "auto":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'auto' or a number, got {text!r}") from None
    if not (0.0 <= value <= 1e4):
        raise argparse.ArgumentTypeError(f"must lie in [0, 1e4], got {text!r}")
    return value


class _UsageError(Exception):
    """A command line argparse refuses (raised instead of argparse's exit, printed as one line)."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors raised, so they print in the same one-line format as the package's."""

    def error(self, message: str) -> NoReturn:  # type: ignore[override]
        """Raise instead of printing the usage and exiting."""
        raise _UsageError(f"{self.prog}: {message}")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option's default shown (unless its help says it); descriptions printed as written (plain text)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if "default" in text or "None:" in text or action.default in (None, False, argparse.SUPPRESS):
            return text
        return super()._get_help_string(action)


_SCENARIO_HELP = "built-in name (paper, heave, roll-pitch, payload-step, washout) or a TOML file"
_EPILOG = """The platform: --urdf FILE or --mjcf FILE, before or after the command (default: the reference rig).
Errors are one line on stderr with exit status 2 (--debug shows the traceback).
Run 'stewart-pin COMMAND --help' for a command's options."""


#: Most worker processes a command starts: four per core this process may use (more only thrash).
MAX_WORKERS = 4 * available_workers()


def _count(minimum: int, maximum: int | None = None, what: str = "") -> Callable[[str], int]:
    """Argparse type: an integer in ``[minimum, maximum]`` (the limit and why named in the refusal)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"at most {maximum}{what}, got {value}")
        return value

    return parse


def _names(args: argparse.Namespace, default: Sequence[str]) -> list[str]:
    """``--controllers``: the names given (an empty one refused), else ``default``."""
    if args.controllers is None:
        return list(default)
    names = [n.strip() for n in args.controllers.split(",")]
    if not all(names):
        raise InputError(
            "--controllers", f"an empty name in {args.controllers!r}; give registered names, comma-separated"
        )
    return names


def _positive(text: str) -> float:
    """Argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    ap = _Parser(
        prog="stewart-pin",
        description="Exact closed-chain dynamics and sliding mode control of hydraulic Stewart platforms.",
        epilog=_EPILOG,
        formatter_class=_HelpFormatter,
        allow_abbrev=False,
    )
    ap.add_argument("--urdf", default=None, help="closed-chain URDF of the platform (default: the reference rig's)")
    ap.add_argument("--mjcf", default=None, help="MJCF file of the platform, read by Pinocchio (instead of --urdf)")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error instead of one line")
    ap.add_argument("--version", action="version", version=f"stewart-pin {_version()}")
    # the global options are accepted after the subcommand too (SUPPRESS: no default there to mask the top level's)
    common = _Parser(add_help=False, allow_abbrev=False)
    common.add_argument("--urdf", default=argparse.SUPPRESS, help="closed-chain URDF (as before the command)")
    common.add_argument("--mjcf", default=argparse.SUPPRESS, help="MJCF file of the platform (as before the command)")
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    _add = sub.add_parser

    def add_parser(name: str, **kw: object) -> argparse.ArgumentParser:
        return _add(name, parents=[common], formatter_class=_HelpFormatter, allow_abbrev=False, **kw)  # type: ignore[arg-type]

    sub.add_parser = add_parser  # type: ignore[method-assign]

    def controllers(p: argparse.ArgumentParser, default: str | None, what: str) -> None:
        p.add_argument("--controllers", "--controller", dest="controllers", default=default, metavar="NAMES", help=what)

    def plant_option(p: argparse.ArgumentParser) -> None:
        p.add_argument("--plant", choices=default_plants.names(), default=None, help="override the scenario's plant")

    def run_options(p: argparse.ArgumentParser) -> None:
        """The scenario's plant, run length and control period, changed for this command."""
        plant_option(p)
        p.add_argument(
            "--duration",
            type=_positive,
            default=None,
            help="run length [s] (default: the scenario's; the metrics' transient kept within its first half)",
        )
        p.add_argument("--dt", type=_positive, default=None, help="control period [s] (default: the scenario's)")

    def no_progress(p: argparse.ArgumentParser) -> None:
        p.add_argument("--no-progress", action="store_true", help="no progress bar")
        p.add_argument(
            "--steps-per-sample",
            type=_steps,
            default=None,
            metavar="N|auto",
            help="RK4 steps per control period (default: the scenario's, 'auto': from the plant's fastest mode)",
        )

    p_cmp = sub.add_parser("compare", help="compare controllers on a scenario (default: the paper's study)")
    p_cmp.add_argument("--scenario", default="paper", help=_SCENARIO_HELP)
    run_options(p_cmp)
    controllers(p_cmp, None, "comma-separated registered names (default: " + ",".join(DEFAULT_CONTROLLERS) + ")")
    p_cmp.add_argument("--out", default=None, help="output folder (default: stewart-pin-out/<scenario>)")
    p_cmp.add_argument("--json", default=None, help="also write the comparison JSON here")
    no_progress(p_cmp)
    p_cmp.add_argument("--no-animation", action="store_true", help="leave the animated platforms out of report.html")
    p_cmp.add_argument("--magnify", type=_magnify, default=None, metavar="K", help=MAGNIFY_HELP)
    p_cmp.add_argument(
        "--gains", default=None, metavar="FILE", help="[controller.NAME] gain tables to run with (as tune writes)"
    )
    p_cmp.add_argument(
        "--ablation",
        nargs="?",
        const="smc-fan",
        choices=tuple(ABLATED),
        default=None,
        metavar="FULL",
        help="take FULL (default: smc-fan; or smc-fan-paper) apart on both plants: conventional SMC, the observer"
        " without the network, the network without the observer, the whole; writes <out>/ablation.json and .md",
    )
    p_cmp.add_argument(
        "--workers",
        type=_count(1, MAX_WORKERS, " (four per core)"),
        default=None,
        help="processes for the controllers and figures (default: one per controller, at most the cores; 1: serial)",
    )
    p_cmp.set_defaults(func=_cmd_compare)
    for cmd, func, hlp in (
        ("animate", _cmd_animate, "simulate and export an offline HTML page (animation and synchronised plot)"),
        ("view", _cmd_view, "simulate and open meshcat's live viewer on loopback"),
    ):
        p = sub.add_parser(cmd, help=hlp)
        p.add_argument("--scenario", default="paper", help=_SCENARIO_HELP)
        run_options(p)
        controllers(p, "smc-fan", "one name, or several comma-separated (side by side)")
        p.add_argument("--fps", type=_positive, default=30.0, help="frames per second of the animation")
        no_progress(p)
        if cmd == "animate":
            p.add_argument("--html", required=True, help="output HTML file (replaced atomically)")
            p.add_argument("--magnify", type=_magnify, default=None, metavar="K", help=MAGNIFY_HELP)
        else:
            p.add_argument("--seconds", type=_positive, default=600.0, help="how long to keep the server up [s]")
        p.set_defaults(func=func)
    p_sw = sub.add_parser("sweep", help="parameter sweep on a process pool or a Dask cluster")
    p_sw.add_argument("--scenario", default="paper", help=_SCENARIO_HELP)
    run_options(p_sw)
    controllers(p_sw, None, "comma-separated registered names (default: " + ",".join(DEFAULT_CONTROLLERS) + ")")
    p_sw.add_argument(
        "--param",
        action="append",
        metavar="NAME=V1,V2,...",
        help="a scenario field (payload_mass, ksv_error, ...), a rig field (geometry.base_radius, actuator.K_sv, "
        "hydraulics.supply_pressure, ...) or sliding.c/K/Phi; repeat --param for each",
    )
    p_sw.add_argument("--robustness", action="store_true", help="payload 0/250/350 kg x K_sv error -20/0/+20 %%")
    p_sw.add_argument(
        "--monte-carlo", type=_count(0), default=0, help="N uniform draws between each --param's min and max"
    )
    p_sw.add_argument("--seed", type=_count(0), default=0, help="seed of the Monte Carlo draws")
    p_sw.add_argument(
        "--sensitivity",
        type=_count(0, 1000),
        default=4,
        help="with --monte-carlo: runs per controller repeated at twice the RK4 steps (0: none; default 4)",
    )
    p_sw.add_argument(
        "--workers",
        type=_count(1, MAX_WORKERS, " (four per core)"),
        default=None,
        help="local process pool size (default: all cores)",
    )
    p_sw.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    p_sw.add_argument(
        "--out",
        default=None,
        help="sweep folder; an interrupted sweep resumes from it (default: stewart-pin-out/sweep-<scenario>)",
    )
    p_sw.add_argument("--retry-failed", action="store_true", help="run again the runs whose record says they failed")
    p_sw.add_argument(
        "--batch",
        type=_count(1, MAX_BATCH),
        default=None,
        help="runs per task, stepped in lockstep (1: each run alone; default: up to 32, four tasks per worker)",
    )
    no_progress(p_sw)
    p_sw.set_defaults(func=_cmd_sweep)
    p_tune = sub.add_parser(
        "tune",
        help="tune each controller's design knobs by one procedure on training scenarios, check on held-out ones",
    )
    controllers(p_tune, None, "comma-separated tunable names (default: " + ",".join(TUNABLE) + ")")
    p_tune.add_argument("--train", default="paper", help="comma-separated training scenarios (names or files)")
    p_tune.add_argument("--test", default="roll-pitch", help="comma-separated held-out scenarios ('' for none)")
    p_tune.add_argument(
        "--plant", default=None, choices=default_plants.names(), help="run every scenario on this plant"
    )
    p_tune.add_argument(
        "--trials", type=_count(2, 4096), default=32, help="candidates per controller, the default among them"
    )
    p_tune.add_argument("--seed", type=_count(0), default=0, help="seed of the candidates (the result is reproducible)")
    p_tune.add_argument("--out", default="tuned.toml", help="where the tuned [controller.NAME] tables are written")
    p_tune.add_argument("--json", default=None, help="also write every trial to this JSON file")
    p_tune.add_argument(
        "--workers",
        type=_count(1, MAX_WORKERS, " (four per core)"),
        default=None,
        help="processes (default: the cores available)",
    )
    no_progress(p_tune)
    p_tune.set_defaults(func=_cmd_tune)
    p_id = sub.add_parser("identify", help="identify the nominal leg model by signal compression")
    p_id.add_argument("--scenario", default="paper", help=_SCENARIO_HELP + " (its rig, plant and period)")
    plant_option(p_id)
    p_id.add_argument(
        "--legs", default="1,2,3,4,5,6", help="legs to excite, 1-6 comma-separated (the others copy the first)"
    )
    p_id.add_argument("--samples", type=_count(64), default=512, help="period of the time-stretched pulse [samples]")
    p_id.add_argument("--out", default=None, help="output folder (default: stewart-pin-out/identify-<scenario>)")
    no_progress(p_id)
    p_id.set_defaults(func=_cmd_identify)
    p_design = sub.add_parser(
        "design", help="the gains each controller gets on a scenario's rig, their rules and the sampled-data check"
    )
    p_design.add_argument("--scenario", default="paper", help=_SCENARIO_HELP + " (its rig, plant and period)")
    plant_option(p_design)
    p_design.add_argument(
        "--controllers", default=None, help="comma-separated registered names (default: the comparison's)"
    )
    p_design.add_argument("--json", default=None, help="also write the gains and checks to this JSON file")
    p_design.set_defaults(func=_cmd_design)
    p_cc = sub.add_parser(
        "crosscheck", help="run a scenario on MuJoCo from the package's MJCF and report the difference (mujoco extra)"
    )
    p_cc.add_argument("--engine", choices=("mujoco",), default="mujoco", help="the other engine")
    p_cc.add_argument("--scenario", default="paper", help=_SCENARIO_HELP + " (run on its linear plant)")
    p_cc.add_argument("--controller", default="pid", metavar="NAME", help="a registered controller (a smooth one)")
    p_cc.add_argument(
        "--loop",
        choices=("closed", "open"),
        default="closed",
        help="closed: each engine's controller reads its own legs; open: MuJoCo replays the package's commands",
    )
    p_cc.add_argument("--duration", type=_positive, default=None, help="run length [s] (default: the scenario's)")
    p_cc.add_argument(
        "--substeps", type=_count(1, 10_000), default=DEFAULT_SUBSTEPS, help="MuJoCo's RK4 steps per control period"
    )
    p_cc.add_argument(
        "--steps-per-sample",
        type=_steps,
        default=None,
        metavar="N|auto",
        help="the package's RK4 steps per control period (default: the scenario's)",
    )
    p_cc.add_argument("--tolerance", type=_positive, default=1e-5, help="largest leg-length difference that agrees [m]")
    p_cc.add_argument("--json", default=None, help="also write the figures to this JSON file")
    p_cc.set_defaults(func=_cmd_crosscheck)
    p_fmu = sub.add_parser("fmu", help="write the rig's plant as a co-simulation FMU (FMI 2.0; the fmu extra)")
    p_fmu.add_argument("--out", required=True, help="FMU file to write, *.fmu (replaced atomically)")
    p_fmu.add_argument("--scenario", default="paper", help=_SCENARIO_HELP + " (its rig, plant, payload and errors)")
    plant_option(p_fmu)
    p_fmu.add_argument(
        "--steps-per-sample",
        type=_steps,
        default=None,
        metavar="N|auto",
        help="RK4 steps per communication step (default: the scenario's; 'auto': from the plant's fastest mode)",
    )
    p_fmu.set_defaults(func=_cmd_fmu)
    p_info = sub.add_parser("info", help="model summary and sizing")
    p_info.add_argument(
        "--scenario",
        default=None,
        help=_SCENARIO_HELP + ": its rig, payload, plant and motion (default: the reference rig, or --urdf/--mjcf,"
        " with the reference actuator and hydraulics)",
    )
    plant_option(p_info)
    p_info.add_argument("--json", default=None, help="also write the summary to this JSON file")
    p_info.set_defaults(func=_cmd_info)
    # urdf writes a platform rather than reading one: --urdf and --mjcf mean nothing after it
    p_urdf = _add("urdf", help="write the URDF of a geometry", formatter_class=_HelpFormatter, allow_abbrev=False)
    p_urdf.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    p_urdf.add_argument("--out", required=True, help="URDF file to write (replaced atomically)")
    p_urdf.add_argument(
        "--set",
        action="append",
        metavar="FIELD=VALUE",
        help="a field of StewartGeometry, e.g. base_radius=1.2 (repeat --set for each field); the fields, "
        "their units and reference values: " + geometry_fields_help(),
    )
    p_urdf.set_defaults(func=_cmd_urdf)
    p_dec = sub.add_parser("decompose", help="check the dynamics identities and the perturbation split")
    p_dec.add_argument(
        "--samples", type=_count(1, 10_000, " (each a few ms of checks)"), default=50, help="random workspace states"
    )
    p_dec.add_argument("--seed", type=_count(0), default=0, help="seed of the random states")
    p_dec.add_argument("--json", default=None, help="also write the results to this JSON file")
    p_dec.add_argument(
        "--scenario", default="paper", help="the closed-loop run whose recorded Psi is checked (on the linear plant)"
    )
    controllers(p_dec, "smc-fan", "the controller of the closed-loop run (default: smc-fan)")
    p_dec.set_defaults(func=_cmd_decompose)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``stewart-pin``; returns the exit status (0 done, 1 a check failed, 2 a usage or input error)."""
    parser = build_parser()
    if not (sys.argv[1:] if argv is None else list(argv)):  # a bare command: the usage, not an error line
        parser.print_help(sys.stderr)
        return 2
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:  # argparse's own errors in the package's one-line format
        print(f"stewart-pin: error: {exc} (see stewart-pin --help)", file=sys.stderr)
        return 2

    try:
        return int(args.func(args))
    except (StewartError, ControlError) as exc:  # the package's own errors: one line, exit status 2
        if getattr(args, "debug", False):
            raise
        print(f"stewart-pin: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a reader that stopped (head): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:  # Ctrl-C: what was written stays (every file is written whole or not at all)
        print("stewart-pin: interrupted (files already written are complete; a sweep resumes where it stopped)",
              file=sys.stderr)  # fmt: skip
        return 130
    except BrokenProcessPool as exc:  # a worker killed from outside (the OOM killer, kill -9)
        if getattr(args, "debug", False):
            raise
        print(f"stewart-pin: error: a worker process died before finishing its job ({exc}); rerun, or use --workers 1",
              file=sys.stderr)  # fmt: skip
        return 2
    except OSError as exc:  # the disk full, a file-size limit, a folder made read-only mid-run: one line
        if getattr(args, "debug", False):
            raise
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"stewart-pin: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2


def console_main() -> int:
    """The ``stewart-pin`` console script and ``python -m stewart_pin``: :func:`main`, then a quick exit.

    ``gc.freeze()`` before the command: what the imports made lives as long as the process, so
    Python's cyclic collector need not scan it in each full collection during the command (one of
    five fewer in a comparison, about 0.2 s). And after it: what the command leaves is freed by the
    interpreter's exit, and the collector need not scan it all once more on the way out (about 1 s
    after a comparison; every file is already written and closed, and objects are still freed by
    reference counting). Only for a process that ends here: :func:`main` itself, called in a
    long-lived process (a notebook, the tests), leaves the collector alone.
    """
    gc.freeze()
    status = main()
    gc.freeze()
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console_main())
