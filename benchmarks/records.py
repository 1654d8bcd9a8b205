"""The performance figures of record: each benchmark's figures as its script returned them, with the machine.

Usage:
    python benchmarks/records.py --run [NAME ...]   # run benchmarks, store their figures, rewrite the docs
    python benchmarks/records.py --run main_job_against --baseline PYTHON   # against another installation
    python benchmarks/records.py --render           # only rewrite docs/performance.md from records.json
    python benchmarks/records.py --suite-log LOG    # keep the suite's count and time from a .ci/run log

``benchmarks/records.json`` holds, per benchmark, the command, the figures its ``main()`` returned
(the same numbers it prints), the machine (CPU model, cores) and the date. ``docs/performance.md``
shows them between ``<!-- records:NAME -->`` markers, rendered here; ``tests/test_benchmarks.py``
checks that the document holds exactly what this renders, so no figure there is typed by hand.
Figures are timings of a shared machine: each benchmark also prints a baseline measured in the
same run, and the ratios travel between machines better than the seconds.
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import json
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _blocks import write_blocks  # noqa: E402
from _timing import machine  # noqa: E402
from stewart_pin.analysis.plant_check import GROWS  # noqa: E402

RECORDS = HERE / "records.json"
DOC = HERE.parent / "docs" / "performance.md"
README = HERE.parent / "README.md"
#: The documents that hold record blocks (the README its main-job sentence, interop.md the engines',
#: results.md the hydraulic zoo study's, the sensor-noise table and the identities, physics.md the designed gains,
#: your-rig.md the network's input scaling).
DOCUMENTS = (
    DOC,
    README,
    HERE.parent / "docs" / "interop.md",
    HERE.parent / "docs" / "results.md",
    HERE.parent / "docs" / "physics.md",
    HERE.parent / "docs" / "testing.md",
    HERE.parent / "docs" / "your-rig.md",
)

#: An argument that stands for the interpreter of another installation, given as ``--baseline PYTHON``.
BASELINE = "OTHER_PYTHON"

#: name -> (script, arguments, what it measures). The order is the document's.
BENCHMARKS: dict[str, tuple[str, list[str], str]] = {
    "main_job": ("bench_main_job", [], "`stewart-pin compare` from a fresh kernel cache, warm, and with one worker"),
    "kinematics": ("bench_kinematics", [], "leg lengths and Jacobian, one pose and a batch, against Pinocchio"),
    "dynamics": ("bench_dynamics", [], "Eq. 18-19 against the Pinocchio kernels they need"),
    "simulation": ("bench_simulation", [], "10 s of the paper motion on both plants, against the kernel floor"),
    "control": ("bench_control", [], "one control step of each controller, against a numpy subtraction"),
    "animation": ("bench_animation", [], "the offline HTML page of 10 s, one and six platforms"),
    "figures": ("bench_figures", [], "the main job's PNG figures, each drawn and saved, against its six runs"),
    "batch_linear": ("bench_batch", [], "Monte-Carlo runs of smc-fan one at a time and in a batch, linear plant"),
    "batch_hydraulic": ("bench_batch", ["--plant", "hydraulic", "--runs", "8"], "the same, hydraulic plant"),
    "batch_lockstep": (
        "bench_batch",
        ["--skip-pairs", "--duration", "2", "--repeats", "2", "--lockstep", "1024:128,64,32"],
        "1024 linear 2 s runs in one batch: stepped in one lockstep and in chunks of 128, 64 and 32 runs",
    ),
    "batch_scaling": (
        "bench_batch",
        ["--skip-pairs", "--duration", "2", "--scaling", "64,256,1024,4096", "--sweep", "512", "--dask"],
        "2 s linear runs: the cost per run at each batch size; a sweep on 1 and 2 workers and on Dask",
    ),
    "main_job_against": (
        "bench_main_job",
        ["--against", BASELINE],
        "the warm `stewart-pin compare` of this version against the version before the batch work (commit c6008d9,"
        " the commit before `simulate_batch`, installed in a virtual environment of its own: `OTHER_PYTHON`), five"
        " interleaved pairs",
    ),
    "robustness": (
        "study_robustness",
        [],
        "the main job's controllers and conventional SMC at the reference tuning on the paper scenario (nominal model"
        " for 250 kg), over the true payload and the valve gain's error (`stewart-pin sweep --robustness`)",
    ),
    "paper_numbers": (
        "study_paper_numbers",
        [],
        "the paper's own numbers on the reference rig: its observer's boundary layer used as the control's, the"
        " rigid body's modes, the FAN's convergence, the nominal model identified on both plants, CTC on the"
        " hydraulic plant",
    ),
    "eso_variants": (
        "study_estimation",
        ["--variants"],
        "the ESO's variants (all three poles at 80 rad/s, a 130 rad/s bandwidth, a 15 Hz estimate filter, the"
        " perturbation pole at 40 rad/s) beside its default, on the estimation study's scenarios and the linear"
        " roll-pitch cue",
    ),
    "tuning": (
        "study_tuning",
        [],
        "every tunable controller tuned by one procedure (`stewart-pin tune --trials 16`, seed 0) on the paper"
        " scenario and checked on the held-out roll-pitch cue, both plants",
    ),
    "main_job_phases": (
        "bench_main_job",
        ["--phases"],
        "where a warm `stewart-pin compare`'s wall time goes, phase by phase, in fresh interpreters",
    ),
    "sweep_linear": (
        "bench_batch",
        ["--skip-pairs", "--sweep", "1024"],
        "a Monte-Carlo sweep of 1024 ten-second linear runs of smc-fan (payload, K_sv error, friction drawn) on 1 and 2"
        " workers, and the projection to 10,000",
    ),
    "sweep_10k": (
        "bench_batch",
        ["--skip-pairs", "--sweep", "10000", "--sweep-workers", "all", "--sweep-baseline", "1024"],
        "the Monte-Carlo sweep of the target itself: 10,000 ten-second linear runs of smc-fan (payload, K_sv error,"
        " friction drawn) on every core, between two sweeps of its first 1024 runs",
    ),
    "batch_tasks": (
        "bench_batch",
        ["--skip-pairs", "--tasks", "128:32,64,128", "--repeats", "4"],
        "128 ten-second linear Monte-Carlo runs of smc-fan given to run_batch in tasks of 32, 64 and 128 runs",
    ),
    "evaluation_linear": (
        "bench_batch",
        ["--skip-pairs", "--evaluation"],
        "one derivative evaluation of a lockstep of 64 linear runs, part by part, per run",
    ),
    "evaluation_hydraulic": (
        "bench_batch",
        ["--skip-pairs", "--evaluation", "--plant", "hydraulic"],
        "one derivative evaluation of a lockstep of 64 hydraulic runs, part by part, per run",
    ),
    "batch_parts": (
        "bench_batch",
        ["--skip-pairs", "--parts"],
        "where the CPU of one sweep task of 64 ten-second linear runs of smc-fan goes (MAX_TASK_BATCH)",
    ),
    "batch_identify": (
        "bench_batch",
        ["--plant", "hydraulic", "--skip-pairs", "--sweep", "32", "--identify-ab", "--repeats", "3"],
        "a 32-run hydraulic Monte-Carlo sweep (10 s runs, smc-fan) in its default 8 tasks: the nominal model"
        " identified once before the tasks, and once per task",
    ),
    "vs_mujoco": ("bench_vs_mujoco", [], "MuJoCo (compiled PD and force law) against the package, same accuracy"),
    "engines": ("study_engines", [], "MuJoCo's legs against the package's, and the FMU's against simulate() [m]"),
    "hydraulic_zoo": (
        "study_hydraulic_zoo",
        [],
        "the rig zoo on the hydraulic plant at 10 ms and 2 ms: the design, the nominal leg's design alone, capped gains",
    ),
    "identities": (
        "study_identities",
        [],
        "The model identities, as `stewart-pin decompose` checks them on the reference rig",
    ),
    "design": ("study_design", [], "The designed gains on the reference rig at 10 ms"),
    "noise": (
        "study_estimation",
        ["--noise"],
        "sensor noise and quantisation on the paper motion, both plants, the estimators' variants",
    ),
    "shaker": ("study_shaker", [], "what limits the zoo's shaker table on the linear plant"),
    "zoo_limits": ("study_zoo_limits", [], "what limits the rig zoo's hydraulic rows, the designed gains at 10 ms"),
    "fan_observer": (
        "study_fan_observer",
        [],
        "smc-fan on the rig zoo with the paper's sliding state observer and with its poles placed from the rig",
    ),
    "fan_inputs": (
        "study_fan_inputs",
        [],
        "smc-fan on the rig zoo with its velocity input scaled by the fixed 0.3 m/s and by the rig's half stroke",
    ),
    "linearised_loop": (
        "study_linearised_loop",
        [],
        "each controller's sampled loop on the nominal leg and on the hydraulic plant linearised at rest",
    ),
}
#: The identities table's rows: the study's key -> what it checks, and whether it is evidence or a definition.
IDENTITY_ROWS = {
    "constraint_dynamics": (
        "reduced forward dynamics = `pinocchio.constraintDynamics` (six 3-D loop constraints)",
        "evidence",
    ),
    "jacobian": ("`J` = central finite differences", "evidence"),
    "jacobian_dot": ("`Jdot` = central finite differences", "evidence"),
    "skew_task": ("`Mdot_P - 2 C_P` skew (finite-difference `Mdot`)", "evidence"),
    "skew_cylinder": ("`Mdot~ - 2 C~` skew", "evidence"),
    "closed_loop_psi": (
        "a closed-loop run's recorded `Psi` = `constraintDynamics` with Eq. 20 written out (1000 samples)",
        "evidence",
    ),
    "eq19": ("Eq. 19 `M~ ldd + C~ ld + G~ = f`", "definition"),
    "eq22": ("Eq. 22 decomposition identity", "definition"),
}
#: The gain table's rows: the gain, its rule, and its figures' keys with their unit (``r`` rows: the smc-fan and smc ratios).
DESIGN_ROWS = (
    ("surface slope `c`", "`0.2 / T`", "c", "1/s"),
    ("reaching gain `K`", "`0.35 b u_max` (mean `b` over the legs)", "K", "m/s^2"),
    (
        "boundary layer `Phi`",
        "`K T / r`, `r` the largest of 1, 0.8, 0.64, ... whose sampled loop has a spectral radius of at most 0.99"
        " in every rigid-body mode",
        "r",
        "",
    ),
    (
        "ESO bandwidth",
        "`min(0.8 / T, 0.35 w_u)`, lowered by 0.8, 0.64, ... until its sampled loop has a spectral radius of at"
        " most 0.99 in every rigid-body mode",
        "eso_bandwidth",
        "rad/s",
    ),
    ("SPO `lambda`", "`min(0.2 / T, 0.35 w_u)`", "spo_lambda", "1/s"),
    ("`pid`'s triple pole", "`min(0.12 / T, 0.1 w_u)`", "pid_omega", "rad/s"),
    ("`ctc`'s bandwidth", "`min(0.2 / T, 0.1 w_u)`", "ctc_omega", "rad/s"),
    ("FAN learning rate", "the adaptation time, as above", "fan_time", "s"),
)
#: The perturbation's parts in the sentence under the identities, as the budget names them and as the sentence does.
BUDGET_PARTS = {
    "gravity": "gravity",
    "friction": "friction",
    "coupling": "inertial coupling between legs",
    "damping": "damping mismatch",
    "inertia": "own-leg inertia variation",
    "coriolis": "Coriolis",
}
#: The sensor-noise table's controllers, as the study names them, and as the table does.
NOISE_ROWS = {
    "smc-eso": "smc-eso",
    "smc-eso w3 80": "smc-eso, all three poles at 80 rad/s",
    "smc-eso w3 40": "smc-eso, `ESOGains(perturbation_bandwidth=40)`",
    "smc-eso 15 Hz": "smc-eso, `ESOGains(filter_hz=15)`",
    "smc-eso-fan": "smc-eso-fan",
    "smc-fan-paper": "smc-fan-paper",
    "smc-fan": "smc-fan",
}


def load() -> dict[str, Any]:
    return json.loads(RECORDS.read_text(encoding="utf-8")) if RECORDS.exists() else {}


def run(names: list[str], baseline: str | None = None) -> dict[str, Any]:
    """Run the named benchmarks (all without names) and store their figures.

    ``baseline``: the interpreter of the other installation a benchmark compares with
    (:data:`BASELINE` in its arguments); the record keeps the placeholder, not this machine's path.
    """
    records = load()
    for name in names or list(BENCHMARKS):
        script, args, _ = BENCHMARKS[name]
        if BASELINE in args and baseline is None:
            if names:
                raise SystemExit(f"{name} compares with another installation: give --baseline PYTHON")
            print(f"records.py: {name} left as it is (it needs --baseline PYTHON)", file=sys.stderr)
            continue
        figures = importlib.import_module(script).main([baseline if a == BASELINE else a for a in args])
        records[name] = {
            "command": " ".join(["python", f"benchmarks/{script}.py", *args]),
            "figures": {k: float(v) for k, v in figures.items()},
            "machine": machine(),
            "date": datetime.date.today().isoformat(),
        }
        RECORDS.write_text(json.dumps(records, indent=2) + "\n", encoding="utf-8")  # each one kept as it ends
    return records


def _source(r: dict[str, Any]) -> str:
    """Where a record's figures come from: its command, date and machine."""
    m = r["machine"]
    return f"`{r['command']}`, {r['date']}, {m['cores']} cores, {m['cpu']}"


def _value(x: float) -> str:
    return f"{x:.3g}"


def _table(lead: str, header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """``lead``, a blank line, and a Markdown table of ``header`` and ``rows`` (each a row's cells)."""
    lines = [lead, "", "| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _figures_table(r: dict[str, Any], what: str) -> str:
    """A record as one figure per row: the rendering of every record without a table of its own."""
    return _table(f"{what}: {_source(r)}.", ("figure", "value"), [(k, _value(v)) for k, v in r["figures"].items()])


def render(records: dict[str, Any]) -> dict[str, str]:
    """Block name -> its Markdown: one table per recorded benchmark."""
    out = {}
    for name, (_, _, what) in BENCHMARKS.items():
        r = records.get(name)
        if r is None:
            out[name] = f"Not recorded yet (`python benchmarks/records.py --run {name}`)."
            continue
        if name in TABLES:  # a study with a table of its own
            out[name] = TABLES[name](r, what)
            continue
        out[name] = _figures_table(r, what)
    out["readme_main_job"] = _main_job_sentence(records.get("main_job"))
    out["readme_suite"] = _suite_sentence(records.get("suite"), readme=True)
    out["suite"] = _suite_sentence(records.get("suite"), readme=False)
    return out


def _shaker_table(r: dict[str, Any], what: str) -> str:
    """The shaker study as one row per case: each controller's RMS leg error as a share of the RMS leg
    motion (``psi_skill`` in brackets for the estimators; the command's energy above 10 Hz where over 5 %)."""
    f = r["figures"]
    labels = list(dict.fromkeys(k.split("/")[0] for k in f))
    names = ("smc", "smc-fan", "smc-eso", "pid")
    rows = []
    for label in labels:
        cells = []
        for n in names:
            key = f"{label}/{n}"
            if f"{key}/share" not in f:
                cells.append("-")
            elif f[f"{key}/completed"] != 1.0:
                cells.append("failed")
            else:
                cell = f"{100 * f[f'{key}/share']:.3g} %"
                skill, hf = f.get(f"{key}/skill"), f.get(f"{key}/hf")
                if skill is not None and skill == skill:  # not nan: an estimator
                    cell += f" ({skill:.2f})"
                if hf is not None and hf > 0.05:
                    cell += f", {100 * hf:.2g} % > 10 Hz"
                cells.append(cell)
        rows.append([label, *cells])
    lead = (
        f"{what}: {_source(r)}. RMS leg error as a share of the RMS leg motion (`psi_skill` in brackets;"
        " the command's energy above 10 Hz where over 5 %; `failed`: the run left the stroke):"
    )
    return _table(lead, ("case", *names), rows)


def _linearised_loop_table(r: dict[str, Any], what: str) -> str:
    """The linearised-loop study as one row per rig and period: each controller's spectral radius on the
    nominal leg, on the plant at rest and in motion, and the slowest oil column (``benchmarks/study_linearised_loop.py``)."""
    f = r["figures"]
    names = ("smc", "smc-fan", "smc-eso", "pid")
    lines = [
        f"{what}: {_source(r)}. Each controller, at the nominal leg's design, its spectral radius on the nominal leg / on the plant at rest /"
        f" on the plant in motion (Coulomb friction's slope left out), bold where above {GROWS} (a response that"
        " grows: the warning's threshold); the slowest oil column's frequency and damping at rest and in motion:",
        "",
        "| rig | T [s] | " + " | ".join(names) + " | slowest oil column |",
        "|---" * (len(names) + 3) + "|",
    ]
    cases = list(dict.fromkeys(tuple(k.split("/")[:2]) for k in f))
    for rig, dt in cases:
        cells = []
        for n in names:
            vals = [f[f"{rig}/{dt}/{p}/{n}"] for p in ("nominal", "at rest", "in motion")]
            cells.append(" / ".join(f"**{v:.4f}**" if v > GROWS else f"{v:.3f}" for v in vals))
        oil = (
            f"{f[f'{rig}/{dt}/at rest/w_u']:.4g} rad/s, {f[f'{rig}/{dt}/at rest/zeta']:.3f} / "
            f"{f[f'{rig}/{dt}/in motion/zeta']:.3f}"
        )
        lines.append(f"| {rig} | {float(dt):g} | " + " | ".join(cells) + f" | {oil} |")
    return "\n".join(lines)


def _zoo_limits_table(r: dict[str, Any], what: str) -> str:
    """The zoo-limits study as one row per rig and controller (``benchmarks/study_zoo_limits.py``)."""
    f = r["figures"]
    lines = [
        f"{what}: {_source(r)}. The RMS leg error as a share of the RMS leg motion, on all legs, on the worst"
        " leg and on the other five; the time any command is at the valve limit; the error's energy above"
        " 10 Hz; the share of its mean square a per-leg fit on the reference's leg velocity and acceleration"
        " removes (a lag, an inertia). A rig's `valve sized` row: its rated flow raised to what the sizing"
        " check asks for the motion:",
        "",
        "| rig | controller | of the leg motion | worst leg | the other five | at u_max [s] | e > 10 Hz | lag and inertia |",
        "|---|---|---|---|---|---|---|---|",
    ]
    last = None
    for key in [k for k in f if k.endswith("/share") and k.count("/") == 2]:
        case, n, _ = key.split("/")
        g = {
            w: f[f"{case}/{n}/{w}"]
            for w in ("share", "worst_leg", "worst_share", "others_share", "saturation_s", "error_hf", "lag_inertia")
        }
        head = case if case != last else ""
        if head.endswith(", valve sized"):
            head += f" ({f[case.split(',')[0] + '/sized_flow']:.2g} m^3/s)"
        last = case
        lines.append(
            f"| {head} | {n} | {100 * g['share']:.3g} % | {100 * g['worst_share']:.3g} % (leg {int(g['worst_leg'])}) "
            f"| {100 * g['others_share']:.3g} % | {g['saturation_s']:.2f} | {g['error_hf']:.3f} | {100 * g['lag_inertia']:.0f} % |"
        )
    return "\n".join(lines)


def _zoo_periods(r: dict[str, Any], what: str) -> str:
    """The hydraulic zoo study as one row per rig: smc-fan's share of the leg motion per period and gains,
    the command's energy above 10 Hz in brackets where it is over 5 %, and smc-eso's runs that fail."""
    f = r["figures"]
    cols = [("0.01", "designed"), ("0.002", "nominal"), ("0.002", "designed"), ("0.002", "capped")]
    label = {"designed": "designed", "nominal": "the nominal leg's design", "capped": "capped"}
    lines = [
        f"{what}: {_source(r)}. smc-fan's RMS leg error as a share"
        " of the RMS leg motion (its command's energy above 10 Hz in brackets where over 5 %); smc-eso's runs:",
        "",
        "| rig | " + " | ".join(f"{float(T) * 1e3:g} ms, {label[g]}" for T, g in cols) + " | smc-eso at 2 ms |",
        "|---" * (len(cols) + 2) + "|",
    ]
    for rig in ("bench", "reference", "shaker", "cockpit"):
        cells = []
        for T, g in cols:
            share, hf = f.get(f"{rig}/{T}/{g}/smc-fan/share"), f.get(f"{rig}/{T}/{g}/smc-fan/hf")
            if share is None:
                cells.append("-")
                continue
            cells.append(f"{100 * share:.3g} %" + (f" ({100 * hf:.0f} %)" if hf is not None and hf > 0.05 else ""))
        eso = [g for g in ("designed", "capped") if f.get(f"{rig}/0.002/{g}/smc-eso/completed") == 1.0]
        stable = [g for g in eso if f.get(f"{rig}/0.002/{g}/smc-eso/hf", 1.0) <= 0.05]
        cells.append(
            "stable, no chattering: " + " and ".join(stable) if stable else "chatters or fails, designed and capped"
        )
        lines.append(f"| {rig} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _design_table(r: dict[str, Any], what: str) -> str:
    """Each default gain's rule and its value on the reference rig at 10 ms, per plant (``stewart-pin design``)."""
    f = r["figures"]
    lines = [
        f"{what} (`stewart-pin design`, the paper scenario on each plant): {_source(r)}.",
        "",
        "| gain | rule | linear plant | hydraulic plant |",
        "|---|---|---|---|",
    ]
    for gain, rule, key, unit in DESIGN_ROWS:
        cells = []
        for plant in ("linear", "hydraulic"):
            if key == "r":
                fan, smc = f[f"{plant}/r_smc_fan"], f[f"{plant}/r_smc"]
                cells.append(f"`r` = {fan:.3g}" + ("" if smc == fan else f", conventional SMC's {smc:.2g}"))
            else:
                cells.append(f"{f[f'{plant}/{key}']:.3g} {unit}")
        lines.append(f"| {gain} | {rule} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _identities_table(r: dict[str, Any], what: str) -> str:
    """The identities (worst relative residual against its tolerance) and the perturbation's parts, from the study."""
    f = r["figures"]
    lines = [
        f"{what} ({f['samples']:.0f} random workspace states, seed {f['seed']:.0f}, and the closed-loop run of smc-fan"
        f" on the paper scenario; `decompose` exits non-zero if one fails its tolerance): {_source(r)}.",
        "",
        "| identity | kind | worst | tolerance |",
        "|---|---|---|---|",
    ]
    for key, (text, kind) in IDENTITY_ROWS.items():
        lines.append(f"| {text} | {kind} | {f[f'identity/{key}/worst']:.2g} | {f[f'identity/{key}/tolerance']:.0e} |")
    parts = ", ".join(f"{label} {f[f'budget/{key}']:.2g}" for key, label in BUDGET_PARTS.items())
    lines += [
        "",
        "Over a standard motion cue the perturbation is mostly the static load: RMS of each part relative to the"
        f" nominal force `M_TL ldd + C_TL ld` ({f['budget/nominal_rms_N']:.0f} N RMS) is {parts}.",
    ]
    return "\n".join(lines)


def _noise_table(r: dict[str, Any], what: str) -> str:
    """The sensor-noise study as a table: per plant and sensor, each controller's tracking, chattering and estimate
    (a command's energy above 10 Hz over 5 %, chattering, in bold)."""
    f = r["figures"]
    lines = [
        f"{what}: {_source(r)}:",
        "",
        "| plant | sensor | controller | RMS e [mm] | u > 10 Hz | Psi NRMSE | Psi skill |",
        "|---|---|---|---|---|---|---|",
    ]
    keys = [k.split("/") for k in f if k.endswith("/rms_error_m")]
    plants = list(dict.fromkeys(k[0] for k in keys))
    for plant in plants:
        sensors = list(dict.fromkeys((k[1], k[2]) for k in keys if k[0] == plant))
        for j, (noise, quant) in enumerate(sensors):
            sensor = f"{noise} um RMS" if float(noise) > 0 else f"{quant} um quantisation"
            labels = [k[3] for k in keys if k[0] == plant and (k[1], k[2]) == (noise, quant)]
            for i, label in enumerate(labels):
                at = f"{plant}/{noise}/{quant}/{label}/"
                hf = f[at + "hf_fraction"]
                cells = [
                    plant if i == 0 and j == 0 else "",
                    sensor if i == 0 else "",
                    NOISE_ROWS.get(label, label),
                    f"{1e3 * f[at + 'rms_error_m']:.3f}",
                    f"**{hf:.3f}**" if hf > 0.05 else f"{hf:.3f}",
                    f"{f[at + 'psi_nrmse']:.3f}" if at + "psi_nrmse" in f else "-",
                    f"{f[at + 'psi_skill']:.3f}" if at + "psi_skill" in f else "-",
                ]
                lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _fan_observer_table(r: dict[str, Any], what: str) -> str:
    """The observer study as one row per rig and plant (``benchmarks/study_fan_observer.py``)."""
    f = r["figures"]
    lines = [
        f"{what}: {_source(r)}. smc-fan's RMS leg error as a share of the RMS leg motion (`stopped`: the"
        " run left the stroke):",
        "",
        "| rig | plant | the paper's observer (the default) | poles placed at the designed bandwidth |",
        "|---|---|---|---|",
    ]
    for case in dict.fromkeys(k.rsplit("/", 2)[0] for k in f):
        cells = []
        for key in ("paper", "placed"):
            at = f"{case}/{key}"
            if f[f"{at}/placeable"] != 1.0:
                cells.append("not placeable")
            elif f[f"{at}/completed"] != 1.0:
                cells.append("stopped")
            else:
                cells.append(f"{100 * f[f'{at}/share']:.3g} %")
        rig, plant = case.split("/")
        lines.append(f"| {rig} | {plant} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _fan_inputs_table(r: dict[str, Any], what: str) -> str:
    """The velocity-scale study as one row per rig and plant (``benchmarks/study_fan_inputs.py``)."""
    f = r["figures"]
    scales = list(dict.fromkeys(k.split("/")[2] for k in f if k.endswith("/share")))  # "fixed-0.3", "rate-1.2", ...
    head = ["0.3 m/s" if s == "fixed-0.3" else f"{s.split('-')[1]} x half stroke / s" for s in scales]
    lines = [
        f"{what}: {_source(r)}. smc-fan's RMS leg error as a share of the RMS leg motion (`stopped`: the"
        " run left the stroke; the command's energy above 10 Hz where over 5 %; 0.3 m/s is the default):",
        "",
        "| rig | plant | half stroke | " + " | ".join(head) + " |",
        "|---|---|---|" + "---|" * len(head),
    ]
    for case in dict.fromkeys(k.rsplit("/", 1)[0] for k in f if k.endswith("/half_stroke_m")):
        cells = []
        for s in scales:
            at = f"{case}/{s}"
            hf = f[f"{at}/hf_fraction"]
            chatter = f", {100 * hf:.2g} % > 10 Hz" if hf > 0.05 else ""
            cells.append(f"{100 * f[at + '/share']:.3g} %{chatter}" if f[f"{at}/completed"] == 1.0 else "stopped")
        rig, plant = case.split("/")
        lines.append(f"| {rig} | {plant} | {f[case + '/half_stroke_m']:.3g} m | " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: The main job's target against the version before the batch work: at most this share of its time.
AGAINST_TARGET = 0.60


def _against_table(r: dict[str, Any], what: str) -> str:
    """The A/B of the main job against another installation, and whether the target holds."""
    f = r["figures"]
    verdict = "met" if f["ratio"] <= AGAINST_TARGET else "not met"
    return (
        f"{_figures_table(r, what)}\n\nThis version's warm job takes {f['ratio']:.2f} of that version's time: "
        f"the target of at most {AGAINST_TARGET:.2f} is {verdict}."
    )


def _robustness_table(r: dict[str, Any], what: str) -> str:
    """The robustness runs as one row per controller: RMS leg error [mm] (command variation [V/s]) per case."""
    f = r["figures"]
    keys = [k.rsplit("/", 1)[0] for k in f if k.endswith("/completed")]
    labels = list(dict.fromkeys(k.split("/")[0] for k in keys))
    cases = list(dict.fromkeys(tuple(k.split("/")[1:]) for k in keys))
    head = [f"{float(p):g} kg, K_sv {float(e) * 100:+g} %" for p, e in cases]
    rows = []
    for label in labels:
        cells = []
        for p, e in cases:
            stem = f"{label}/{p}/{e}"
            if stem + "/rms_error_m" in f:
                cells.append(f"{f[stem + '/rms_error_m'] * 1e3:.3g} ({f[stem + '/chattering_tv']:.3g})")
            else:
                cells.append("failed" if stem + "/completed" in f else "")
        rows.append([label, *cells])
    lead = (
        f"{what}: {_source(r)}. RMS leg error [mm] (command variation [V/s] in brackets; `failed`: the run"
        " stopped, a leg out of its stroke):"
    )
    return _table(lead, ("controller", *head), rows)


def _eso_variants_table(r: dict[str, Any], what: str) -> str:
    """The ESO's variants as one row per scenario and variant."""
    f = r["figures"]
    rows = list(dict.fromkeys(k.rsplit("/", 1)[0] for k in f))
    cols = (("rms_error_m", "RMS e [mm]", 1e3), ("chattering_tv", "TV u [V/s]", 1.0), ("hf_fraction", "u > 10 Hz", 1.0),
            ("psi_nrmse", "Psi NRMSE", 1.0), ("psi_skill", "Psi skill", 1.0))  # fmt: skip
    cells = [
        [*row.rsplit("/", 1), *(f"{f[f'{row}/{k}'] * scale:.3g}" if f"{row}/{k}" in f else "-" for k, _, scale in cols)]
        for row in rows
    ]
    return _table(f"{what}: {_source(r)}.", ("scenario", "ESO", *(c[1] for c in cols)), cells)


def _tuning_table(r: dict[str, Any], what: str) -> str:
    """The tuning study as one row per controller: RMS leg error [mm], default design -> tuned, per plant and scenario."""
    f = r["figures"]
    names = list(dict.fromkeys(k.split("/")[1] for k in f if k.startswith("linear/")))
    rows = []
    for name in names:
        cells = []
        for plant in ("linear", "hydraulic"):
            stem = f"{plant}/{name}"
            best = " (the default was best)" if f[f"{stem}/default_was_best"] else ""
            cells.append(
                f"{f[stem + '/train_default_rms_m'] * 1e3:.3g} -> {f[stem + '/train_tuned_rms_m'] * 1e3:.3g}{best}"
            )
            cells.append(
                f"{f[stem + '/held_out_default_rms_m'] * 1e3:.3g} -> {f[stem + '/held_out_tuned_rms_m'] * 1e3:.3g}"
            )
        rows.append([name, *cells])
    head = ("controller", "linear: paper (training)", "roll-pitch (held out)", "hydraulic: paper (training)",
            "roll-pitch (held out)")  # fmt: skip
    return _table(f"{what}: {_source(r)}. RMS leg error [mm], the default design -> tuned:", head, rows)


#: The records rendered as a table of their own (the others as one figure per row), by name.
TABLES: dict[str, Callable[[dict[str, Any], str], str]] = {
    "tuning": _tuning_table,
    "eso_variants": _eso_variants_table,
    "robustness": _robustness_table,
    "main_job_against": _against_table,
    "hydraulic_zoo": _zoo_periods,
    "noise": _noise_table,
    "shaker": _shaker_table,
    "zoo_limits": _zoo_limits_table,
    "fan_observer": _fan_observer_table,
    "fan_inputs": _fan_inputs_table,
    "linearised_loop": _linearised_loop_table,
    "design": _design_table,
    "identities": _identities_table,
}


def _main_job_sentence(r: dict[str, Any] | None) -> str:
    """The README's sentence on the main job's time, from its record."""
    if r is None:
        return "Its time is not recorded yet (`python benchmarks/records.py --run main_job`)."
    f, m = r["figures"], r["machine"]
    return (
        f"It takes {f['warm_s']:.1f} s ({f['serial_s']:.1f} s with `--workers 1`) on a {m['cores']}-core "
        f"{m['cpu']} machine, and {f['cold_s']:.0f} s on the first run after installing, which compiles the "
        f"numerical kernels once and says so (`python benchmarks/records.py --run main_job`, {r['date']})."
    )


def _minutes(seconds: float) -> str:
    m, s = divmod(round(seconds), 60)
    return f"{m} min {s} s" if m else f"{s} s"


def _suite_sentence(r: dict[str, Any] | None, readme: bool) -> str:
    """The README's and docs/testing.md's sentence on the suite's time, from the ``suite`` record."""
    if r is None:
        return "The suite's time is not recorded yet (`python benchmarks/records.py --suite-log LOG`)."
    f, m = r["figures"], r["machine"]
    source = f"`{r['command']}` on the log of `.ci/run`, {r['date']}"
    if readme:
        return (
            f"On a {m['cores']}-core {m['cpu']} machine the suite ({f['tests']:.0f} tests) took "
            f"{_minutes(f['suite_s'])} on {f['workers']:.0f} workers, the whole of `.ci/run` "
            f"{_minutes(f['ci_run_s'])}; its quick tier (`pytest -m quick`) {f['quick_tests']:.0f} tests, "
            f"{f['quick_test_s']:.1f} s of test time summed over the workers ({source})."
        )
    return (
        f"In the last recorded `.ci/run` ({source}; {m['cores']} cores, {m['cpu']}): the suite's "
        f"{f['tests']:.0f} tests in {_minutes(f['suite_s'])} on {f['workers']:.0f} workers, the whole run "
        f"{_minutes(f['ci_run_s'])}; the quick tier's {f['quick_tests']:.0f} tests {f['quick_test_s']:.1f} s of "
        f"test time summed over the workers, the other {f['rest_tests']:.0f} tests {f['rest_test_s']:.0f} s."
    )


def record_suite(log: str) -> dict[str, Any]:
    """Read a ``.ci/run`` log (``benchmarks/suite_log.py``) and keep its figures as the ``suite`` record."""
    figures = importlib.import_module("suite_log").main([log])
    records = load()
    records["suite"] = {
        "command": "python benchmarks/suite_log.py LOG",
        "figures": {k: float(v) for k, v in figures.items()},
        "machine": machine(),
        "date": datetime.date.today().isoformat(),
    }
    RECORDS.write_text(json.dumps(records, indent=2) + "\n", encoding="utf-8")
    return records


def write(records: dict[str, Any]) -> None:
    """Rewrite every block in the documents that hold it; a block none holds is an error."""
    write_blocks(DOCUMENTS, "records", render(records))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--run", nargs="*", metavar="NAME", help=f"run these benchmarks (default all: {', '.join(BENCHMARKS)})"
    )
    ap.add_argument("--render", action="store_true", help="only rewrite the document from records.json")
    ap.add_argument("--baseline", metavar="PYTHON", help=f"the other installation's interpreter ({BASELINE})")
    ap.add_argument(
        "--suite-log", metavar="LOG", help="keep the suite's figures of this .ci/run log (the `suite` record)"
    )
    args = ap.parse_args(argv)
    if args.run is None and not args.render and args.suite_log is None:
        ap.error("give --run [NAME ...], --suite-log LOG or --render")
    if args.suite_log is not None:
        records = record_suite(args.suite_log)
    else:
        records = run(args.run, args.baseline) if args.run is not None else load()
    write(records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
