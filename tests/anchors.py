"""The figures of record: every result table of the README and ``docs/results.md``, kept in ``tests/anchors.json``.

``python tests/anchors.py --write`` reruns every case, writes ``tests/anchors.json`` and
regenerates the tables from it, in whichever of :data:`DOCUMENTS` holds each (between
``<!-- anchors:NAME -->`` and ``<!-- /anchors:NAME -->``). ``tests/test_anchors.py`` checks that the tables are
what this file renders from the JSON, and reruns the cases against it within
:data:`TOLERANCE`. A change that moves a figure therefore fails the suite until the JSON
is rewritten on purpose, and the diff of the JSON and the README shows what moved.

Cases: the main job (paper scenario, linear plant, the six default controllers); the
estimation study (the paper motion on both plants, the half-amplitude and roll-pitch
motions on the hydraulic plant with 350 kg, each estimator with its gain variants); every
other built-in scenario on both plants for smc, smc-fan and smc-eso; the ablation of smc-fan
(:mod:`stewart_pin.analysis.ablation`) on the paper and roll-pitch scenarios, both plants.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from stewart_pin.analysis.metrics import default_metrics

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from _blocks import blocks, write_blocks  # noqa: E402  (the documents' generated blocks, one writer)

ANCHORS = Path(__file__).resolve().parent / "anchors.json"
README = ROOT / "README.md"
#: The documents the tables are written into (each table in at least one).
DOCUMENTS = (README, ROOT / "docs" / "results.md")

#: The metrics of record and, per metric, the tolerance of a rerun: relative, with an absolute floor.
#: Runs are seeded and deterministic, so on this machine a rerun is bit-identical; the tolerance is
#: for other machines, whose numpy/BLAS may order sums differently (1e-12 differences that a
#: well-damped closed loop does not amplify). 2 % is far below what any of the planted controller
#: bugs moves (20-140 %); the floors keep figures near zero (0.003 of energy above 10 Hz) from
#: failing on noise. A chattering loop (more than a tenth of its command energy above 10 Hz) amplifies
#: the last bit: reordering one sum moved the chattering SMC's RMS by 2.5 %, so those rows get 10 %
#: (:data:`CHATTERING_HF`).
TOLERANCE = default_metrics.tolerances()  # declared with each metric (analysis/metrics.py)
CHATTERING_RELATIVE = 0.10
#: In a chattering row, the figures that are not averages of the whole run: the peak error (one
#: extreme sample of a chaotic trajectory) and the share of command energy above 10 Hz (how much of
#: the run chatters). Between two 2-core AMD EPYC machines of the same kind, running the same code
#: and wheels, they moved by 13.5 % (the differenced ablation row's peak) and 14 % (smc-fan's
#: share on the arm scenario) while the RMS and the command variation stayed within 10 %.
CHATTERING_EXTREMES = {"peak_error_m": 0.25, "hf_fraction": 0.25}
#: A row whose command has more than this share of its energy above 10 Hz counts as chattering (a loop
#: that chatters even in part, as smc-fan on the arm scenario at 22 %, amplifies the last bit too).
CHATTERING_HF = 0.1

#: Label -> (registered controller, factory options): a gain variant that has no registered name runs
#: under a label of its own (none at present: the paper's gains are registered as ``*-paper``).
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    name: (name, {})
    for name in ("smc", "smc-fan", "smc-fan-paper", "smc-spo", "smc-spo-paper", "smc-eso", "smc-eso-fan", "ctc", "pid")
}

ESTIMATORS = ["smc-fan-paper", "smc-fan", "smc-spo-paper", "smc-spo", "smc-eso", "smc-eso-fan"]

#: The main job's controllers (``stewart_pin.analysis.compare.DEFAULT_CONTROLLERS``, checked by a test).
MAIN_JOB = ["smc", "smc-fan-paper", "smc-fan", "smc-eso", "ctc", "pid"]


#: The rig zoo (tests/zoo): four whole scenario files, 0.2 m to 2 m, 2.5 kg to 1.5 t of payload.
ZOO_RIGS = ("bench", "reference", "shaker", "cockpit")
ZOO = Path(__file__).resolve().parent / "zoo"
ZOO_JOB = ["smc", "smc-fan", "smc-eso", "pid"]


#: The ablation (``stewart-pin compare --ablation``): the controller taken apart and the scenarios it is run on.
ABLATED = "smc-fan"
ABLATION_SCENARIOS = ("paper", "roll-pitch")


def _options(spec: dict[str, Any]) -> dict[str, Any]:
    return dict(spec)


def _ablation_rows() -> Any:
    from stewart_pin.analysis.ablation import ROWS

    return ROWS


@functools.lru_cache(maxsize=None)
def _ablation_jobs(case_id: str) -> dict[str, tuple[str, dict[str, Any]]]:
    """An ablation case's rows as (controller, options), designed once per process."""
    from stewart_pin.analysis.ablation import ablation_runs

    case = next(c for c in cases() if c["id"] == case_id)
    return ablation_runs(_setup(case_id), case["ablation"])


def cases() -> list[dict[str, Any]]:
    """Every case: an id, the scenario's construction, the labels to run, which table shows it."""
    out = [
        {"id": "paper/linear", "base": "paper", "set": {}, "labels": MAIN_JOB},
        {
            "id": "paper/linear/estimators",
            "base": "paper",
            "set": {},
            "labels": ["smc-spo-paper", "smc-spo", "smc-eso-fan"],
        },
        {"id": "paper/hydraulic", "base": "paper", "set": {"plant": "hydraulic"}, "labels": ESTIMATORS},
        {
            "id": "paper-half/hydraulic/350kg",
            "base": "paper",
            "scale": 0.5,
            "set": {"plant": "hydraulic", "payload_mass": 350.0},
            "labels": ESTIMATORS,
        },
        {
            "id": "roll-pitch/hydraulic/350kg",
            "base": "roll-pitch",
            "set": {"plant": "hydraulic", "payload_mass": 350.0},
            "labels": ESTIMATORS,
        },
    ]
    for base in ABLATION_SCENARIOS:
        for plant in ("linear", "hydraulic"):
            out.append(
                {
                    "id": f"ablation/{base}/{plant}",
                    "base": base,
                    "set": {"plant": plant},
                    "ablation": ABLATED,
                    "labels": [r.label for r in _ablation_rows()],
                }
            )
    for rig in ZOO_RIGS:
        for plant in ("linear", "hydraulic"):
            out.append({"id": f"zoo/{rig}/{plant}", "base": f"zoo:{rig}", "set": {"plant": plant}, "labels": ZOO_JOB})
    out.append({"id": "arm/linear", "base": "arm", "set": {}, "labels": MAIN_JOB})  # the arm rides on the linear plant
    for name in ("heave", "roll-pitch", "payload-step", "washout", "events"):
        for plant in ("linear", "hydraulic"):
            out.append(
                {
                    "id": f"{name}/{plant}",
                    "base": name,
                    "set": {"plant": plant},
                    "labels": ["smc", "smc-fan", "smc-eso"],
                }
            )
    return out


def scenario_of(case: dict[str, Any]) -> Any:
    from stewart_pin.analysis.scenario import BUILTIN, Motion

    from stewart_pin.simulation.trajectory import Sine

    if case["base"].startswith("zoo:"):
        from stewart_pin.analysis.scenario import load_scenario

        s = load_scenario(ZOO / f"{case['base'][4:]}.toml")
    else:
        s = BUILTIN[case["base"]]
    if "scale" in case:
        k = case["scale"]
        axes = {
            ax: tuple(Sine(c.amplitude * k, c.frequency, c.phase) for c in comps) for ax, comps in s.motion.axes.items()
        }
        s = s.replace(motion=Motion(s.motion.ramp_time, axes))
    return s.replace(name=case["id"].replace("/", "-"), **case["set"])


#: What the cases' builds share (``analysis.runs.build``'s ``nominals``): the nominal models identified
#: on the hydraulic plant (one per rig and nominal payload, where there are fourteen hydraulic cases),
#: the nominal machines' platforms and the references. A cached model is the one identified again bit
#: for bit, so a case's figures do not depend on which case built it first.
_SHARED: dict[Any, Any] = {}


@functools.lru_cache(maxsize=None)
def _setup(case_id: str) -> Any:
    """A case's setup (platform, plant, nominal model: identified on the hydraulic plant), once per process."""
    from stewart_pin.analysis.runs import build

    return build(scenario_of(next(c for c in cases() if c["id"] == case_id)), nominals=_SHARED)


def _significant(v: Any) -> float | None:
    return None if v is None else float(f"{float(v):.6g}")


def _batches(case: dict[str, Any]) -> list[tuple[str, ...]]:
    """A case's labels in batches whose registered controllers are distinct (a batch runs each name once)."""
    out: list[tuple[list[str], set[str]]] = []  # each batch's labels and their controllers
    for label in case["labels"]:
        name = _job(case, label)[0]
        free = next((b for b in out if name not in b[1]), None)
        if free is None:
            out.append(([label], {name}))
        else:
            free[0].append(label)
            free[1].add(name)
    return [tuple(labels) for labels, _ in out]


def _job(case: dict[str, Any], label: str) -> tuple[str, dict[str, Any]]:
    """A label's registered controller and its factory options."""
    return _ablation_jobs(case["id"])[label] if "ablation" in case else VARIANTS[label]


def _run(job: tuple[dict[str, Any], tuple[str, ...]]) -> list[tuple[str, str, dict[str, Any], Any]]:
    """One batch of a case's labels, stepped together (each run equals its single run bit for bit)."""
    from stewart_pin.analysis.compare import compare

    case, labels = job
    named = {label: _job(case, label) for label in labels}
    s = scenario_of(case)
    c = compare(
        s,
        [name for name, _ in named.values()],
        options={name: _options(spec) for name, spec in named.values()},
        workers=1,
        setup=_setup(case["id"]),
    )
    out = []
    for label, (name, _) in named.items():
        m = c.metrics[name]
        record: dict[str, Any] = {k: _significant(m.get(k)) for k in TOLERANCE}
        record["status"] = m.get("status", "completed")
        if case["base"].startswith("zoo:"):  # the RMS leg motion the error is compared with, and what limits it
            r = c.results[name]
            ref = r.l_ref[r.t >= s.transient]
            record["leg_motion_m"] = _significant(np.sqrt(np.mean((ref - ref.mean(axis=0)) ** 2)))
            record["saturation_s"] = _significant(m.get("saturation_s"))
            record["error_hf_fraction"] = _significant(m.get("error_hf_fraction"))
        const = _constant_reference(c.results[name], s.transient) if label == constant_from(case) else None
        out.append((case["id"], label, record, const))
    return out


def constant_from(case: dict[str, Any]) -> str:
    """Whose run the best-constant reference line is computed on (its recorded perturbation)."""
    for label in ("smc-eso", "smc-fan", "smc-spo"):
        if label in case["labels"]:
            return label
    return ""


def _constant_reference(res: Any, transient: float) -> dict[str, float] | None:
    """The best per-leg constant estimate's scores (the reference line of the estimation tables)."""
    from stewart_pin.model.nominal import NominalModel, interval_mean_perturbation

    nom = res.meta.get("nominal")
    if not nom or res.psi is None:
        return None
    bar = interval_mean_perturbation(
        NominalModel(nom["M_TL"], nom["C_TL"], nom["K_sv"]), res.u_applied, res.l, res.ld, float(res.meta["dt"])
    )
    b = bar[res.t[1:] >= transient]
    raw = res.psi[res.t >= transient]
    return {
        "psi_nrmse": _significant(np.sqrt(np.mean((b - b.mean(axis=0)) ** 2)) / np.sqrt(np.mean(b**2))),
        "psi_skill": 1.0,
        "psi_nrmse_raw": _significant(np.sqrt(np.mean((raw - b.mean(axis=0)) ** 2)) / np.sqrt(np.mean(raw**2))),
    }


def _cost(job: tuple[dict[str, Any], tuple[str, ...]]) -> float:
    """A batch's rough cost for ordering the pool's jobs: its runs' samples, the hydraulic plant's at 5x."""
    case, labels = job
    s = scenario_of(case)
    return len(labels) * s.duration / s.dt * (5.0 if s.plant == "hydraulic" else 1.0)


def run_all(workers: int | None = None, only: str = "") -> dict[str, Any]:
    """Rerun every case (or those whose id starts with ``only``) on a process pool; the JSON-ready figures."""
    chosen = [case for case in cases() if case["id"].startswith(only)]
    # a case's runs in batches (fewer, longer jobs: the batch shares one compiled loop per sample),
    # the longest first so that the pool's last job is a short one
    jobs = [(case, batch) for case in chosen for batch in _batches(case)]
    jobs.sort(key=lambda job: -_cost(job))
    import multiprocessing as mp

    n = workers or len(os.sched_getaffinity(0))
    # every case's setup (and an ablation case's rows) built here, once, before the pool forks: the
    # workers inherit them instead of each identifying the nominal models of the cases it is given
    for case in chosen:
        _setup(case["id"])
        if "ablation" in case:
            _ablation_jobs(case["id"])
    with ProcessPoolExecutor(n, mp_context=mp.get_context("fork")) as pool:
        done = [row for rows in pool.map(_run, jobs) for row in rows]
    out: dict[str, Any] = {"cases": {}}
    for case in chosen:
        out["cases"][case["id"]] = {"controllers": {}, "constant": None}
    for cid, label, record, const in done:
        out["cases"][cid]["controllers"][label] = record
        if const is not None:
            out["cases"][cid]["constant"] = const
    return out


def moved(want: dict[str, Any], got: dict[str, Any]) -> list[str]:
    """Every figure of ``got`` outside the tolerance of its anchor in ``want``, as lines of text."""
    off = []
    for cid, case in got["cases"].items():
        for label, m in case["controllers"].items():
            a = want["cases"][cid]["controllers"][label]
            if m["status"] != a["status"]:
                off.append(f"{cid} {label} status: {m['status']} (anchor {a['status']})")
            chattering = (a["hf_fraction"] or 0.0) > CHATTERING_HF
            for metric in TOLERANCE:
                if not within(metric, m[metric], a[metric], chattering):
                    off.append(f"{cid} {label} {metric}: {m[metric]} (anchor {a[metric]})")
        for metric, v in (case["constant"] or {}).items():
            ref = (want["cases"][cid]["constant"] or {}).get(metric)
            if ref is None or not within(metric, v, ref, False):
                off.append(f"{cid} constant {metric}: {v} (anchor {ref})")
    return off


def within(metric: str, got: float | None, want: float | None, chattering: bool) -> bool:
    """Whether a rerun's figure agrees with the anchor (:data:`TOLERANCE`)."""
    if got is None or want is None:
        return got is None and want is None
    rel, floor = TOLERANCE[metric]
    if chattering:
        rel = max(rel, CHATTERING_EXTREMES.get(metric, CHATTERING_RELATIVE))
    return abs(got - want) <= max(rel * abs(want), floor)


# ------------------------------------------------------------------ README tables, from the JSON alone
def _f(v: float | None, scale: float = 1.0, spec: str = ".3f") -> str:
    return "-" if v is None else format(v * scale, spec)


def _main_table(a: dict[str, Any]) -> str:
    case = a["cases"]["paper/linear"]
    lines = [
        "| controller | RMS e [mm] | peak e [mm] | TV u [V/s] | u energy > 10 Hz | Psi NRMSE | Psi skill | raw NRMSE "
        "| Psi gravity share |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, m in case["controllers"].items():
        tv = m["chattering_tv"]
        cells = [
            _f(m["rms_error_m"], 1e3, ".2f"),
            _f(m["peak_error_m"], 1e3, ".2f"),
            _f(tv, 1, ".0f" if tv is not None and tv >= 100 else ".2f"),
            _f(m["hf_fraction"]),
            _f(m["psi_nrmse"], 1, ".2f"),
            _f(m["psi_skill"], 1, ".2f"),
            _f(m["psi_nrmse_raw"], 1, ".2f"),
            _f(m["psi_gravity_share"], 1, ".2f"),
        ]
        if label in ("smc-fan-paper", "smc-fan"):
            lines.append(
                f"| **{label}** | " + " | ".join(f"**{c}**" if i < 3 else c for i, c in enumerate(cells)) + " |"
            )
        else:
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
    const = case["constant"]
    lines.append(
        f"| *best constant per leg (reference)* | | | | | {const['psi_nrmse']:.2f} | {const['psi_skill']:.2f} "
        f"| {const['psi_nrmse_raw']:.2f} | |"
    )
    return "\n".join(lines)


_ESTIMATION_ROWS = [
    (
        "paper, linear",
        [
            ("paper/linear", "smc-fan-paper"),
            ("paper/linear", "smc-fan"),
            ("paper/linear/estimators", "smc-spo-paper"),
            ("paper/linear/estimators", "smc-spo"),
            ("paper/linear", "smc-eso"),
            ("paper/linear/estimators", "smc-eso-fan"),
        ],
        "paper/linear",
    ),
    ("paper, hydraulic", [("paper/hydraulic", lab) for lab in ESTIMATORS], "paper/hydraulic"),
    (
        "paper at half amplitude, hydraulic, 350 kg (nominal 250 kg)",
        [("paper-half/hydraulic/350kg", lab) for lab in ESTIMATORS],
        "paper-half/hydraulic/350kg",
    ),
    (
        "roll-pitch, hydraulic, 350 kg",
        [("roll-pitch/hydraulic/350kg", lab) for lab in ESTIMATORS],
        "roll-pitch/hydraulic/350kg",
    ),
]


def _estimation_table(a: dict[str, Any]) -> str:
    lines = [
        "| scenario | controller | RMS e [mm] | u > 10 Hz | Psi NRMSE | Psi skill | raw NRMSE |",
        "|---|---|---|---|---|---|---|",
    ]
    for title, rows, const_case in _ESTIMATION_ROWS:
        for i, (cid, label) in enumerate(rows):
            m = a["cases"][cid]["controllers"][label]
            cells = [
                _f(m["rms_error_m"], 1e3),
                _f(m["hf_fraction"]),
                _f(m["psi_nrmse"]),
                _f(m["psi_skill"]),
                _f(m["psi_nrmse_raw"]),
            ]
            lines.append(f"| {title if i == 0 else ''} | {label} | ".replace("|  |", "| |") + " | ".join(cells) + " |")
        c = a["cases"][const_case]["constant"]
        lines.append(f"| | constant | | | {c['psi_nrmse']:.3f} | {c['psi_skill']:.3f} | {c['psi_nrmse_raw']:.3f} |")
    return "\n".join(lines)


def _builtin_table(a: dict[str, Any]) -> str:
    lines = [
        "| scenario | plant | controller | RMS e [mm] | peak e [mm] | TV u [V/s] | u > 10 Hz | Psi NRMSE | Psi skill "
        "| Psi gravity share |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cid, case in a["cases"].items():
        name, plant = cid.split("/")[:2]
        if name.startswith("paper") or name == "zoo" or len(cid.split("/")) != 2:
            continue
        for i, (label, m) in enumerate(case["controllers"].items()):
            cells = [
                _f(m["rms_error_m"], 1e3),
                _f(m["peak_error_m"], 1e3),
                _f(m["chattering_tv"], 1, ".2f"),
                _f(m["hf_fraction"]),
                _f(m["psi_nrmse"]),
                _f(m["psi_skill"]),
                _f(m["psi_gravity_share"], 1, ".2f"),
            ]
            stopped = "" if m["status"] == "completed" else " (stopped)"
            head = f"{name} | {plant}" if i == 0 else "|"
            lines.append(f"| {head} | {label}{stopped} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _zoo_table(a: dict[str, Any]) -> str:
    lines = [
        "| rig | plant | controller | RMS e [mm] | of the leg motion | u > 10 Hz | e > 10 Hz | at u_max [s] | Psi skill | status |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cid, case in a["cases"].items():
        if not cid.startswith("zoo/"):
            continue
        _, rig, plant = cid.split("/")
        for i, (label, m) in enumerate(case["controllers"].items()):
            share = None if not m.get("leg_motion_m") else m["rms_error_m"] / m["leg_motion_m"]
            cells = [
                _f(m["rms_error_m"], 1e3),
                _f(share, 100, ".2f") + (" %" if share is not None else ""),
                _f(m["hf_fraction"]),
                _f(m.get("error_hf_fraction")),
                _f(m.get("saturation_s"), 1, ".2f"),
                _f(m["psi_skill"], 1, ".2f"),
                m["status"],
            ]
            head = f"{rig} | {plant}" if i == 0 else "|"
            lines.append(f"| {head} | {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _zoo_summary(a: dict[str, Any]) -> str:
    """The zoo against its targets, one row per rig and plant; a figure that misses its target is marked ✗."""
    lines = [
        "| rig | plant | smc-fan, of the leg motion (<= 1 %) | smc / smc-fan (>= 2) | pid / smc-fan (>= 1) "
        "| u > 10 Hz, smc-fan / smc-eso (< 0.05) | best Psi skill (<= 0.5) | smc-fan's (< 1) | runs completed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def mark(text: str, ok: bool) -> str:
        return text if ok else f"{text} ✗"

    for rig, plant, c in _zoo_rows(a):
        fan = c["smc-fan"]
        share = _share(fan)
        to_smc, to_pid = c["smc"]["rms_error_m"] / fan["rms_error_m"], c["pid"]["rms_error_m"] / fan["rms_error_m"]
        hf = (fan["hf_fraction"], c["smc-eso"]["hf_fraction"])
        skills = [m["psi_skill"] for m in c.values() if m.get("psi_skill") is not None]
        done = sum(m["status"] == "completed" for m in c.values())
        cells = [
            mark(f"{100 * share:.2f} %", share <= 0.01),
            mark(f"{to_smc:.1f}", to_smc >= 2.0),
            mark(f"{to_pid:.1f}", to_pid >= 1.0),
            mark(f"{hf[0]:.3f} / {hf[1]:.3f}", max(hf) < 0.05),
            mark(f"{min(skills):.2f}", min(skills) <= 0.5),
            mark(f"{fan['psi_skill']:.2f}", fan["psi_skill"] < 1.0),
            mark(f"{done} of {len(c)}", done == len(c)),
        ]
        lines.append(f"| {rig} | {plant} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _zoo_rows(a: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    return [(*cid.split("/")[1:], case["controllers"]) for cid, case in a["cases"].items() if cid.startswith("zoo/")]


def _share(m: dict[str, Any]) -> float:
    return m["rms_error_m"] / m["leg_motion_m"]


def _places(items: list[str]) -> str:
    return "none" if not items else items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _zoo_findings(a: dict[str, Any]) -> str:
    """The zoo's findings against its targets, each figure computed from the anchors (the bullets under the table)."""
    rows = _zoo_rows(a)
    runs = [(rig, plant, name, m) for rig, plant, c in rows for name, m in c.items()]
    done = sum(m["status"] == "completed" for *_, m in runs)
    est = [
        (m["hf_fraction"], f"{name} on the {plant} {rig}")
        for rig, plant, name, m in runs
        if name in ("smc-fan", "smc-eso")
    ]
    worst_hf, worst_at = max(est)
    chatter = [at for hf, at in est if hf >= 0.05]
    lin = [(rig, c["smc"]["rms_error_m"] / c["smc-fan"]["rms_error_m"]) for rig, plant, c in rows if plant == "linear"]
    lin_ratios, lin_not = [r for _, r in lin], [f"{rig} ({r:.1f} x)" for rig, r in lin if r < 2.0]
    hyd = [
        (rig, c["smc"]["rms_error_m"] / c["smc-fan"]["rms_error_m"]) for rig, plant, c in rows if plant == "hydraulic"
    ]
    half = [f"{rig} ({r:.1f} x)" for rig, r in hyd if r >= 2.0]
    not_half = [f"{rig} ({r:.1f} x)" for rig, r in hyd if r < 2.0]
    pid_worse = [
        f"the {plant} {rig}" for rig, plant, c in rows if c["smc-fan"]["rms_error_m"] > c["pid"]["rms_error_m"]
    ]
    within = [
        f"the {plant} {rig} ({100 * _share(c['smc-fan']):.2f} %)"
        for rig, plant, c in rows
        if _share(c["smc-fan"]) <= 0.01
    ]
    beyond = [
        f"the {plant} {rig} ({100 * _share(c['smc-fan']):.2g} %)"
        for rig, plant, c in rows
        if _share(c["smc-fan"]) > 0.01
    ]
    eso_in = [f"the {plant} {rig}" for rig, plant, c in rows if _share(c["smc-eso"]) <= 0.01]
    eso_out = [
        f"the {plant} {rig} ({100 * _share(c['smc-eso']):.2g} %)"
        for rig, plant, c in rows
        if _share(c["smc-eso"]) > 0.01
    ]
    smc_lin = [1e3 * c["smc"]["rms_error_m"] for _, plant, c in rows if plant == "linear"]
    best = [
        (min(m["psi_skill"] for m in c.values() if m.get("psi_skill") is not None), rig, plant)
        for rig, plant, c in rows
    ]
    skill_out = [f"the {plant} {rig} ({b:.2f})" for b, rig, plant in best if b > 0.5]
    fan_out = [
        f"the {plant} {rig} ({c['smc-fan']['psi_skill']:.2f})"
        for rig, plant, c in rows
        if c["smc-fan"]["psi_skill"] >= 1.0
    ]
    lines = [
        f"- {done} of {len(runs)} runs complete. "
        + (f"smc-fan or smc-eso chatters on {_places(chatter)}" if chatter else "No smc-fan or smc-eso run chatters")
        + f" (the most: {worst_at}, {100 * worst_hf:.1f} % of its command's energy above 10 Hz).",
        "- smc-fan's error is at most half smc's on the linear plant of "
        + ("every rig" if not lin_not else f"every rig but {_places(lin_not)}")
        + f" ({min(lin_ratios):.1f} to {max(lin_ratios):.0f} x lower than smc's)",
        f"  and on the hydraulic {_places(half)}; not on the hydraulic {_places(not_half)}. It is no worse than pid's "
        + ("everywhere." if not pid_worse else f"everywhere but on {_places(pid_worse)}."),
        f"- smc-fan's error is within 1 % of the leg motion on {_places(within)}; beyond it on {_places(beyond)}.",
        f"  smc-eso is within 1 % on {_places(eso_in)}; beyond it on {_places(eso_out)}.",
        f"- Conventional SMC's error is {min(smc_lin):.1f}-{max(smc_lin):.1f} mm on every rig on the linear plant: without an",
        "  estimate its surface settles where the reaching term balances the perturbation",
        "  (`e = Psi_a T / (r c)`), and `Psi_a` is mostly gravity, the same on every rig.",
        "- The best estimator's skill is at most 0.5 on every rig and plant"
        + (f" but {_places(skill_out)}" if skill_out else "")
        + "; smc-fan's is below 1 everywhere"
        + (f" but on {_places(fan_out)}." if fan_out else "."),
    ]
    return "\n".join(lines)


def ablation_steps(a: dict[str, Any], base: str, plant: str) -> list[dict[str, Any]]:
    """The attribution of an anchored ablation case (:func:`stewart_pin.analysis.ablation.attribution`)."""
    from stewart_pin.analysis.ablation import attribution

    return attribution(a["cases"][f"ablation/{base}/{plant}"]["controllers"])


def _ablation_table(a: dict[str, Any]) -> str:
    lines = [
        "| scenario | part added | linear: RMS e [mm] | ratio | TV u [V/s] | ratio "
        "| hydraulic: RMS e [mm] | ratio | TV u [V/s] | ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    def pair(v: list[float | None], scale: float) -> str:
        return "-" if None in v else f"{v[0] * scale:.3g} → {v[1] * scale:.3g}"

    for base in ABLATION_SCENARIOS:
        steps = {p: ablation_steps(a, base, p) for p in ("linear", "hydraulic")}
        for i, part in enumerate(s["part"] for s in steps["linear"]):
            cells = []
            for p in ("linear", "hydraulic"):
                st = steps[p][i]
                cells += [
                    pair(st["rms_error_m"], 1e3),
                    _f(st["rms_error_m_ratio"], 1, ".3g") + " x",
                    pair(st["chattering_tv"], 1),
                    _f(st["chattering_tv_ratio"], 1, ".3g") + " x",
                ]
            lines.append(f"| {base if i == 0 else ''} | {part} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _ablation_summary(a: dict[str, Any]) -> str:
    """The headline, in words, from the anchored ablation of the paper scenario."""
    lin = {st["with"] + "<" + st["without"]: st for st in ablation_steps(a, "paper", "linear")}
    hyd = {st["with"] + "<" + st["without"]: st for st in ablation_steps(a, "paper", "hydraulic")}
    m = a["cases"]["ablation/paper/linear"]["controllers"]

    def r(st: dict[str, Any], key: str) -> str:
        return f"{st[key + '_ratio']:.3g} x"

    whole, obs, net, diff = (
        lin["full<smc-reference"],
        lin["no-network<smc"],
        lin["full<no-network"],
        lin["differenced<smc"],
    )
    own = m["smc-own"]["rms_error_m"] / m["full"]["rms_error_m"]
    return (
        f"On the paper scenario (linear plant) smc-fan has {r(whole, 'rms_error_m')} lower RMS error and "
        f"{r(whole, 'chattering_tv')} less command variation than conventional SMC at the reference tuning "
        f"(which chatters), and {own:.3g} x lower RMS error than SMC designed for the rig (which does not). "
        f"The ablation says where that comes from: at the same sliding gains, the sliding state observer's "
        f"estimates in the law remove the chattering (command variation {obs['chattering_tv'][0]:.3g} → "
        f"{obs['chattering_tv'][1]:.3g} V/s, {r(obs, 'chattering_tv')}) and cut the RMS error {r(obs, 'rms_error_m')}; "
        f"the network then cuts it a further {r(net, 'rms_error_m')} ({net['rms_error_m'][0] * 1e3:.3g} → "
        f"{net['rms_error_m'][1] * 1e3:.3g} mm) and removes no chattering ({r(net, 'chattering_tv')}). The network "
        f"without the observer, on the differenced law, makes the error worse ({diff['rms_error_m'][0] * 1e3:.3g} → "
        f"{diff['rms_error_m'][1] * 1e3:.3g} mm). On the hydraulic plant, where no variant chatters, the whole "
        f"controller gains {r(hyd['full<smc-reference'], 'rms_error_m')} in RMS error: the observer "
        f"{r(hyd['no-network<smc'], 'rms_error_m')}, the network {r(hyd['full<no-network'], 'rms_error_m')}."
    )


TABLES = {
    "ablation": _ablation_table,
    "ablation_summary": _ablation_summary,
    "main": _main_table,
    "estimation": _estimation_table,
    "builtin": _builtin_table,
    "zoo": _zoo_table,
    "zoo_summary": _zoo_summary,
    "zoo_findings": _zoo_findings,
}


def render(a: dict[str, Any]) -> dict[str, str]:
    """Table name -> its Markdown, from the anchors alone."""
    return {name: f(a) for name, f in TABLES.items()}


def readme_blocks(text: str) -> dict[str, str]:
    """Table name -> what the document holds between its markers."""
    return blocks(text, "anchors")


def document_blocks() -> dict[Path, dict[str, str]]:
    """Each document -> its tables (name -> what it holds between the markers)."""
    return {doc: readme_blocks(doc.read_text(encoding="utf-8")) for doc in DOCUMENTS}


def write_readme(a: dict[str, Any]) -> None:
    """Rewrite every table in the documents that hold it; a table none holds is an error."""
    write_blocks(DOCUMENTS, "anchors", render(a))


def load() -> dict[str, Any]:
    return json.loads(ANCHORS.read_text(encoding="utf-8"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rerun every case, rewrite anchors.json and the README")
    ap.add_argument("--readme", action="store_true", help="only regenerate the README's tables from anchors.json")
    ap.add_argument(
        "--check",
        metavar="PREFIX",
        default=None,
        help="rerun the cases whose id starts with PREFIX ('' for all) and list the figures that moved",
    )
    args = ap.parse_args(argv)
    if args.check is not None:
        off = moved(load(), run_all(only=args.check))
        print("\n".join(off) if off else "every figure within its tolerance")
        return 1 if off else 0
    if args.write:
        a = {"note": "figures of record; rewrite with: python tests/anchors.py --write", **run_all()}
        ANCHORS.write_text(json.dumps(a, indent=1) + "\n", encoding="utf-8")
    if args.write or args.readme:
        write_readme(load())
        return 0
    for name, table in render(load()).items():
        print(f"## {name}\n{table}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
