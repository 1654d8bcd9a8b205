"""Every controller tuned by one procedure, on the same constraints: fair baselines (``stewart-pin tune``).

A comparison at one hand-set gain set per controller says little about the controllers: one
may be near its best and another far from it. Here each controller's few physical knobs,
the specifications its gains are designed from (:class:`~stewart_pin.control.synthesis.DesignSpec`
and the network's adaptation time), not raw gains, are searched by the same procedure:

- the candidates are a scrambled Sobol sequence over each knob's range (log-uniform), seeded,
  with the rig's design (the defaults) as candidate 0, so a tuned set is never worse than the
  default on the training scenarios and the search is reproducible from its seed;
- a candidate is scored by its mean RMS leg error over the *training* scenarios, and is
  feasible only if on every one of them its run completes (it stays in the stroke), at most
  :data:`HF_LIMIT` of its command's energy is above 10 Hz (no chattering); every candidate
  has the rig's valve limit (its command is clipped at ``u_max``, the same for all);
- the best feasible candidate is then run on the *held-out* scenarios beside the default.

The tuned gains are written as ``[controller.NAME]`` tables (a scenario's own gains,
:meth:`~stewart_pin.control.registry.ControllerSpec.options_to_data`), which any scenario file
takes; ``stewart-pin compare --gains FILE`` runs a comparison with them.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from stewart_pin.control import FANConfig, PIDGains
from stewart_pin.control.model import state_form
from stewart_pin.control.synthesis import DesignSpec, designed, reaching_gains
from tqdm.auto import tqdm

from stewart_pin.atomic import atomic_write
from stewart_pin.errors import InputError
from stewart_pin.files import FileRefused, read_bounded
from stewart_pin.lazy import lazy_module

from .compare import run_job, run_metrics
from .metrics import default_metrics
from .parallel import ProgressPool, available_workers
from .runs import Setup, build, registry
from .scenario import Scenario, ScenarioError

stats = lazy_module("scipy.stats")  # imported at its first use (stewart_pin.lazy)

__all__ = ["KNOBS", "HF_LIMIT", "Knob", "Trial", "Tuning", "tune", "load_gains", "gains_toml"]

#: Most candidates per controller (each a run per training scenario).
MAX_TRIALS = 4096
#: Most of a command's energy that may lie above 10 Hz (more is chattering).
HF_LIMIT = 0.05


@dataclass(frozen=True)
class Knob:
    """One physical specification a controller's gains are designed from, and the range searched.

    Attributes:
        name: ``DesignSpec`` field or ``adaptation_time``.
        low: Lower end of the range.
        high: Upper end (searched log-uniformly).
        unit: Its unit.
    """

    name: str
    low: float
    high: float
    unit: str = ""


_SLIDING = (
    Knob("surface_per_sample", 0.05, 0.5),  # c T
    Knob("reaching_share", 0.05, 1.0),  # K / (b u_max)
    Knob("reaching_ratio", 0.05, 1.5),  # K T / Phi
)

#: Controller -> the knobs it is tuned by.
KNOBS: dict[str, tuple[Knob, ...]] = {
    "smc": _SLIDING,
    "smc-fan": (*_SLIDING, Knob("adaptation_time", 0.01, 0.5, "s")),
    "smc-eso": (*_SLIDING, Knob("observer_per_sample", 0.2, 1.5)),
    "smc-spo": (*_SLIDING, Knob("observer_per_sample", 0.2, 1.5)),
    "pid": (Knob("pid_per_sample", 0.03, 0.3),),
}


def _options(name: str, values: dict[str, float], setup: Setup) -> dict[str, Any]:
    """The factory options of ``name`` for knob ``values`` on ``setup``'s rig (``{}``: the default design)."""
    if not values:
        return {}
    spec = replace(DesignSpec(), **{k: v for k, v in values.items() if k != "adaptation_time"})
    dt, lim = setup.scenario.dt, setup.limits
    out: dict[str, Any] = {}
    if name == "pid":
        out["gains"] = PIDGains(omega=designed("pid", dt, lim, spec)["omega"])
        return out
    # the spec's own reaching ratio, not the rig's check (factory None): the search picks the ratio
    out["sliding"] = reaching_gains(None, setup.nominal, state_form(setup.nominal), dt, lim, spec)
    if "adaptation_time" in values:
        out["fan"] = FANConfig.designed(values["adaptation_time"])
    if name == "smc-eso":
        out["observer"] = designed("eso", dt, lim, spec)["observer"]
    if name == "smc-spo":
        out["observer"] = designed("spo", dt, lim, spec)["observer"]
    return out


@dataclass(frozen=True)
class Trial:
    """One candidate: its knob values (``{}``: the default design), its score and whether it is feasible.

    Attributes:
        values: Knob name -> value.
        score: Mean RMS leg error over the training scenarios [m] (``inf`` if a run stopped).
        feasible: Whether it met every constraint on every training scenario.
        why: The first constraint it broke ("" if feasible).
    """

    values: dict[str, float]
    score: float
    feasible: bool
    why: str = ""


@dataclass(eq=False)
class Tuning:
    """The outcome of :func:`tune`.

    Attributes:
        trials: Controller -> every trial, in the order run (trial 0: the default design).
        best: Controller -> the best feasible trial.
        options: Controller -> the tuned factory options (``{}``: the default was best).
        held_out: Controller -> ``{"default": metrics by scenario, "tuned": ...}`` on the held-out scenarios.
        seed: The search's seed.
    """

    trials: dict[str, list[Trial]]
    best: dict[str, Trial]
    options: dict[str, dict[str, Any]]
    held_out: dict[str, dict[str, dict[str, dict[str, Any]]]] = field(default_factory=dict)
    seed: int = 0

    def text(self) -> str:
        """What was tuned, what it found, and default against tuned on the training and held-out scenarios."""
        lines = [f"tuned by {len(next(iter(self.trials.values())))} candidates each (seed {self.seed}):"]
        for name, best in self.best.items():
            default = self.trials[name][0]
            knobs = ", ".join(f"{k} = {v:.3g}" for k, v in best.values.items()) or "the default design"
            feasible = sum(t.feasible for t in self.trials[name])
            if not feasible:
                lines.append(
                    f"  {name}: no candidate met the constraints (the default: {default.why}); kept the default"
                )
                continue
            lines.append(
                f"  {name}: {knobs}; training RMS e {_mm(default.score)} -> {_mm(best.score)}"
                f" ({feasible} of {len(self.trials[name])} candidates feasible"
                + ("" if default.feasible else f"; the default is not: {default.why}")
                + ")"
            )
        if self.held_out:
            lines.append("held-out scenarios, RMS e [mm] (u > 10 Hz), default -> tuned:")
            for name, by in self.held_out.items():
                for scen in by["default"]:
                    d, t = by["default"][scen], by["tuned"][scen]
                    lines.append(f"  {name:<9} {scen:<16} {_cell(d)} -> {_cell(t)}")
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        """JSON-ready: every trial, the best, the held-out metrics."""
        return {
            "seed": self.seed,
            "trials": {n: [t.__dict__ for t in ts] for n, ts in self.trials.items()},
            "best": {n: t.__dict__ for n, t in self.best.items()},
            "held_out": self.held_out,
        }


def _mm(v: float) -> str:
    return "stopped" if not math.isfinite(v) else f"{v * 1e3:.3f} mm"


def _cell(m: dict[str, Any]) -> str:
    if m.get("status") != "completed" or m.get("rms_error_m") is None:
        return "stopped"
    return f"{m['rms_error_m'] * 1e3:.3f} ({m['hf_fraction']:.3f})"


def _verdict(ms: list[dict[str, Any]]) -> tuple[float, bool, str]:
    """Score and feasibility of one candidate's training runs."""
    for m in ms:
        if m.get("status") != "completed" or m.get("rms_error_m") is None:
            return math.inf, False, f"stopped: {m.get('failure')}"
    score = float(np.mean([m["rms_error_m"] for m in ms]))
    for m in ms:
        if m["hf_fraction"] > HF_LIMIT:
            return score, False, f"chatters ({m['hf_fraction']:.2f} of its command above 10 Hz)"
    return score, True, ""


def candidates(name: str, n: int, seed: int) -> list[dict[str, float]]:
    """The default (``{}``) and ``n - 1`` scrambled-Sobol points over ``name``'s knobs, log-uniform; reproducible from ``seed``."""
    knobs = KNOBS[name]
    out: list[dict[str, float]] = [{}]
    if n > 1:
        # the first n - 1 points of a base-2 Sobol sequence (scrambled, seeded)
        sobol = stats.qmc.Sobol(len(knobs), scramble=True, seed=seed)
        points = sobol.random_base2(math.ceil(math.log2(n - 1)))[: n - 1]
        for p in points:
            out.append(
                {
                    k.name: float(math.exp(math.log(k.low) + x * (math.log(k.high) - math.log(k.low))))
                    for k, x in zip(knobs, p)
                }
            )
    return out


def _score_job(scenario: Scenario, name: str, setup: Setup, values: dict[str, float]) -> dict[str, Any]:
    """One candidate on one scenario: its metrics (run in a worker)."""
    opts = _options(name, values, setup)
    res = run_job(scenario, name, setup, registry(), opts, False)
    return run_metrics(res, scenario, default_metrics)


def tune(
    controllers: Sequence[str],
    train: Sequence[Scenario],
    test: Sequence[Scenario] = (),
    *,
    trials: int = 32,
    seed: int = 0,
    workers: int | None = None,
    progress: bool = False,
) -> Tuning:
    """Tune each of ``controllers`` on ``train``, then run default and tuned on ``test`` (see the module doc).

    Raises:
        InputError: A controller without knobs (:data:`KNOBS`), no training scenario, fewer
            than two trials.
        ScenarioError: A scenario that cannot run (before any run).
    """
    for name in controllers:
        if name not in KNOBS:
            raise InputError("--controllers", f"{name!r} has no knobs to tune; tunable: {', '.join(KNOBS)}")
    if not train:
        raise InputError("--train", "at least one training scenario")
    if isinstance(trials, bool) or not isinstance(trials, int) or not 2 <= trials <= MAX_TRIALS:
        raise InputError("--trials", f"from 2 (the default and one candidate) to {MAX_TRIALS}, got {trials!r}")
    setups = {s.name: build(s) for s in (*train, *test)}
    if len(setups) != len(train) + len(test):
        raise ScenarioError("scenario", "training and held-out scenarios need distinct names")
    n_workers = min(available_workers() if workers is None else int(workers), trials * len(controllers) * len(train))
    jobs = [(name, i, s) for name in controllers for i in range(trials) for s in train]
    cands = {name: candidates(name, trials, seed) for name in controllers}
    bar = tqdm(total=len(jobs), unit="run", desc="tune", disable=None) if progress else None

    def each(fn: Callable[..., Any], args: list[tuple[Any, ...]]) -> list[Any]:
        if n_workers <= 1:
            out = []
            for a in args:
                out.append(fn(*a))
                if bar is not None:
                    bar.update(1)
            return out
        with ProgressPool(n_workers) as pool:
            futures = [pool.submit(fn, *a) for a in args]
            done: list[Any] = []
            for f in futures:
                done.append(f.result())
                if bar is not None:
                    bar.update(1)
            return done

    try:
        results = each(_score_job, [(s, name, setups[s.name], cands[name][i]) for name, i, s in jobs])
    finally:
        if bar is not None:
            bar.close()
    by: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for (name, i, _), m in zip(jobs, results):
        by.setdefault((name, i), []).append(m)
    all_trials: dict[str, list[Trial]] = {}
    best: dict[str, Trial] = {}
    options: dict[str, dict[str, Any]] = {}
    ref = setups[train[0].name]
    for name in controllers:
        ts = []
        for i in range(trials):
            score, ok, why = _verdict(by[(name, i)])
            ts.append(Trial(cands[name][i], score, ok, why))
        all_trials[name] = ts
        feasible = [t for t in ts if t.feasible]
        best[name] = min(feasible, key=lambda t: t.score) if feasible else ts[0]  # none: the default, said so
        options[name] = _options(name, best[name].values, ref)
    tuning = Tuning(all_trials, best, options, seed=seed)
    if test:
        tests = [(s, name, setups[s.name], v) for name in controllers for s in test for v in ({}, best[name].values)]
        ms = each(_score_job, tests)
        for (s, name, _, v), m in zip(tests, ms):
            slot = tuning.held_out.setdefault(name, {"default": {}, "tuned": {}})
            slot["tuned" if v else "default"][s.name] = m
            if not best[name].values:  # the default was best: tuned = default
                slot["tuned"][s.name] = m
    return tuning


def gains_toml(tuning: Tuning) -> str:
    """The tuned gains as ``[controller.NAME]`` tables (what a scenario file takes), with the knobs in a comment."""
    reg = registry()
    head = [f"# tuned by stewart-pin tune (seed {tuning.seed}); knobs:"]
    for name, t in tuning.best.items():
        head.append(
            f"#   {name}: " + (", ".join(f"{k} = {v:.6g}" for k, v in t.values.items()) or "the default design")
        )
    data = {"controller": {n: reg.spec(n).options_to_data(o) for n, o in tuning.options.items() if o}}
    return "\n".join(head) + "\n" + tomli_w.dumps(data)


def load_gains(path: str | Path) -> dict[str, dict[str, Any]]:
    """The ``[controller.NAME]`` tables of a gains file (as :func:`gains_toml` writes), checked against the registry.

    Raises:
        ScenarioError: Unreadable, not TOML, keys other than ``controller``, or options a controller refuses.
    """
    p = Path(path)
    try:
        data = tomllib.loads(read_bounded(p, "gains").decode("utf-8"))
    except FileRefused as exc:
        raise ScenarioError(str(p), exc.reason) from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(str(p), f"cannot read a gains file: {exc}") from exc
    if set(data) - {"controller"} or not isinstance(data.get("controller", {}), dict):
        raise ScenarioError(str(p), "a gains file holds [controller.NAME] tables only")
    reg = registry()
    tables = data.get("controller", {})
    for name, table in tables.items():
        if name not in reg:
            raise ScenarioError(f"controller.{name}", f"no such controller; known: {', '.join(reg.names())}")
        reg.spec(name).options_from_data(table)
    return {n: dict(t) for n, t in tables.items()}


def write_tuning(tuning: Tuning, path: str | Path) -> None:
    """Write :func:`gains_toml` atomically."""
    atomic_write(Path(path), gains_toml(tuning))
