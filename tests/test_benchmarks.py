"""The benchmark scripts run (quick mode): timing figures live there, never in tests."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def _script(name: str, monkeypatch):  # noqa: ANN001, ANN202
    """A benchmark script loaded as a module of its own; its helpers (``_timing`` and the like) are found
    beside it until the test ends, when ``sys.path`` is given back as it was."""
    monkeypatch.setattr(sys, "path", [str(BENCH), *sys.path])
    spec = importlib.util.spec_from_file_location(f"quick_{Path(name).stem}", BENCH / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _reads(document: str) -> str:
    """A document of ``docs/`` as it reads: one space between words, the comments that name a bound
    figure's source (``benchmarks/prose.py``) left out."""
    sys.path.insert(0, str(BENCH))
    import prose

    raw = (BENCH.parent / "docs" / document).read_text(encoding="utf-8")
    return " ".join(prose.COMMENT.sub("", raw).split())


@pytest.mark.parametrize(
    "script",
    [
        "bench_kinematics.py",
        "bench_dynamics.py",
        "bench_simulation.py",
        "bench_control.py",
        "bench_animation.py",
        "bench_sweep.py",
        "bench_main_job.py",
        "bench_batch.py",
        "bench_figures.py",
        "bench_vs_mujoco.py",
        "study_engines.py",
    ],
)
def test_benchmark_runs_in_quick_mode(script, capsys, monkeypatch):
    """Each script's ``main(["--quick"])``, in this process (its imports and compiled kernels are loaded
    already: a fresh interpreter per script cost about 2 s of CPU each); the ``__main__`` block that
    calls it is checked by :func:`test_every_script_the_documents_name_has_its_entry_point`."""
    _script(script, monkeypatch).main(["--quick"])
    out = capsys.readouterr().out
    assert "ratio" in out or "real time" in out, out


def test_the_fan_observer_study_runs_both_observers_in_quick_mode():
    """Its quick run gives the reference's linear row, both observers' runs completed (a percentage each)."""
    out = subprocess.run(
        [sys.executable, str(BENCH / "study_fan_observer.py"), "--quick"], capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr
    (row,) = [line for line in out.stdout.splitlines() if line.startswith("| reference | linear |")]
    cells = [c.strip() for c in row.strip("|").split("|")][2:]
    assert len(cells) == 2 and all(c.endswith(" %") and float(c[:-2]) > 0 for c in cells), row


def test_the_fan_inputs_study_runs_every_velocity_scale_in_quick_mode(capsys, monkeypatch):
    """Its quick run gives the bench's linear row: the half stroke and one share of the leg motion per scale."""
    module = _script("study_fan_inputs.py", monkeypatch)
    figures = module.main(["--quick"])
    (row,) = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| bench | linear |")]
    cells = [c.strip() for c in row.strip("|").split("|")][3:]
    assert len(cells) == len(module.SCALES) and all(c.split(" %")[0].replace(".", "").isdigit() for c in cells), row
    assert (
        figures["bench/linear/half_stroke_m"] == pytest.approx(0.05, rel=1e-12)
        and figures["bench/linear/fixed-0.3/completed"] == 1.0
    )


def test_the_robustness_study_runs_every_controller_and_the_reference_tuning_in_quick_mode(capsys, monkeypatch):
    """Its quick run: every default controller and the reference-tuned SMC at 250 kg and each valve error,
    a figure of each run's error and command variation, and the reference tuning chattering where the
    designed SMC does not (the difference the study exists to show)."""
    figures = _script("study_robustness.py", monkeypatch).main(["--quick"])
    from stewart_pin.analysis.compare import DEFAULT_CONTROLLERS

    for label in (*DEFAULT_CONTROLLERS, "smc-reference"):
        for e in ("-0.2", "0", "0.2"):
            assert figures[f"{label}/250/{e}/completed"] == 1.0, (label, e)
            assert figures[f"{label}/250/{e}/rms_error_m"] > 0 and figures[f"{label}/250/{e}/chattering_tv"] > 0
    assert figures["smc-reference/250/0/chattering_tv"] > 100 * figures["smc/250/0/chattering_tv"]
    assert "smc-reference" in capsys.readouterr().out


def test_the_paper_numbers_study_runs_in_quick_mode(monkeypatch):
    """Its quick run gives every figure it documents: the boundary-layer runs chattering, the modes, the
    identified and capped nominal models (the cap lowers the pole and keeps the damping), CTC's error."""
    f = _script("study_paper_numbers.py", monkeypatch).main(["--quick"])
    for name in ("smc-fan-paper", "smc"):
        assert f[f"eps/{name}/hf_fraction"] > 0.5 and 0 < f[f"eps/{name}/stopped_s"] <= 2.0
    assert 0 < f["modes/mass_factor_min"] < 1 < f["modes/mass_factor_max"]
    assert f["hydraulic/capped/a_per_s"] < f["hydraulic/identified/a_per_s"]
    assert f["hydraulic/capped/C_TL_Ns_per_m"] == pytest.approx(f["hydraulic/identified/C_TL_Ns_per_m"], rel=1e-12)
    assert f["hydraulic/capped/M_TL_kg"] > f["hydraulic/identified/M_TL_kg"]
    assert 0 < f["hydraulic/fit_error"] < 1 and 0 < f["linear/validation_nrmse"] < 1
    assert f["hydraulic/ctc/rms_error_m"] > 0 and f.get("convergence/smc-fan-paper_s", 0.0) >= 0  # 2 s: unsettled
    # the paper's gains on the two legs: the valve-controlled leg's damping slows the paper's FAN, the same
    # 0.05 s asks a larger gamma there, and the classical SPO keeps a slow root on it
    assert f["fan/tau_paper_hydraulic_s"] > f["fan/tau_paper_linear_s"] > 0.05
    assert f["fan/gamma_designed_hydraulic"] > f["fan/gamma_designed_linear"] > 0.95
    assert 0.9 < f["spo/continuous_radius_hydraulic"] < 1 and f["observer/sampled_radius_linear"] < 1
    assert f["observer/continuous_pole_real"] < 0 < f["observer/continuous_pole_imag"]


def test_the_eso_variants_study_runs_every_variant_in_quick_mode(monkeypatch):
    """Its quick run (2 s of the paper scenario) gives each variant's figures; the variants are not the default
    (each changes the loop: every one moves the tracking error), and the 130 rad/s ESO chatters on this plant."""
    module = _script("study_estimation.py", monkeypatch)
    f = module.main(["--quick", "--variants"])
    rms = {label: f[f"paper/{label}/rms_error_m"] for label in module.VARIANT_LABELS}
    assert set(rms) == set(module.VARIANT_LABELS) and all(v > 0 for v in rms.values())
    assert rms["smc-eso w3 80"] != rms["smc-eso"] and rms["smc-eso 15 Hz"] != rms["smc-eso"]
    assert f["paper/smc-eso 130/hf_fraction"] > 0.5 > f["paper/smc-eso/hf_fraction"]


def test_the_tuning_study_tunes_every_controller_on_both_plants_in_quick_mode(monkeypatch):
    """Its quick run (2 s, two candidates: the default and one): every controller on both plants, the tuned
    design never worse than the default on the training scenario (the default is a candidate), and a knob
    recorded exactly where the default was beaten."""
    module = _script("study_tuning.py", monkeypatch)
    f = module.main(["--quick"])
    for plant in ("linear", "hydraulic"):
        for name in module.CONTROLLERS:
            stem = f"{plant}/{name}"
            assert 0 < f[f"{stem}/train_tuned_rms_m"] <= f[f"{stem}/train_default_rms_m"], stem
            assert f[f"{stem}/held_out_default_rms_m"] > 0 and f[f"{stem}/held_out_tuned_rms_m"] > 0
            knobs = [k for k in f if k.startswith(f"{stem}/knob/")]
            assert bool(knobs) == (f[f"{stem}/default_was_best"] == 0.0), stem


def test_the_sweep_benchmark_compares_with_another_checkout_in_pairs():
    """``--against`` alternates fresh processes of two installations (here this one twice) and prints their ratio."""
    cmd = [sys.executable, str(BENCH / "bench_sweep.py"), "--quick", "--pairs", "1"]
    cmd += ["--against", sys.executable, "--against-controller", "smc-fan-paper"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "pair 1:" in out.stdout and "median ratio over 1 pairs" in out.stdout, out.stdout


def test_the_documents_performance_figures_are_the_records_rendered():
    """docs/performance.md and the README's main-job sentence hold what benchmarks/records.py renders, nothing typed."""
    sys.path.insert(0, str(BENCH))
    import records

    rendered = records.render(records.load())
    from _blocks import blocks

    held = {}
    for doc in records.DOCUMENTS:
        held.update(blocks(doc.read_text(encoding="utf-8"), "records"))
    assert set(held) == set(rendered)
    for name, text in rendered.items():
        assert held[name] == text.strip("\n"), f"{name}: run python benchmarks/records.py --render"


def test_the_main_jobs_ab_record_says_whether_its_target_holds_and_keeps_no_machines_path():
    """The A/B against another installation is judged against the 60 % target as the record stands (met at
    0.55, not at 0.65), and its stored command names the placeholder, not the baseline's interpreter."""
    sys.path.insert(0, str(BENCH))
    import records

    def rendered(ratio: float) -> str:
        r = {"command": "python benchmarks/bench_main_job.py --against OTHER_PYTHON", "date": "2026-12-25",
             "machine": {"cores": 2, "cpu": "x"}, "figures": {"warm_s": 1.0, "other_warm_s": 1.0, "ratio": ratio}}  # fmt: skip
        return records.TABLES["main_job_against"](r, "what")

    assert rendered(0.55).endswith("the target of at most 0.60 is met.")
    assert rendered(0.65).endswith("the target of at most 0.60 is not met.")
    stored = records.load()["main_job_against"]["command"]
    assert stored.endswith("--against OTHER_PYTHON") and records.BASELINE in records.BENCHMARKS["main_job_against"][1]
    with pytest.raises(SystemExit, match="give --baseline PYTHON"):
        records.run(["main_job_against"])  # refused before it runs anything


def test_the_mutation_table_of_docs_testing_is_the_records_rendered():
    sys.path.insert(0, str(BENCH))
    import mutation
    from _blocks import blocks

    held = blocks(mutation.TESTING.read_text(encoding="utf-8"), "mutation")
    assert held["table"] == mutation.render_table(), "run python benchmarks/mutation.py --render"


def test_every_equivalent_mutant_named_is_still_in_the_code_and_among_a_records_survivors():
    """An explanation of a survivor as equivalent holds for that line's code: if the line changed or the
    mutant is now killed (or was never recorded surviving), the entry is stale and must go. What the line
    was (``was``, a rewrite that leaves the mutation's effect as it was) must be gone from the code and
    have survived in a record made on it."""
    sys.path.insert(0, str(BENCH))
    import json

    import mutation

    entries = mutation.equivalents()
    survivors = set()
    for path in mutation.RECORDS.glob("*.json"):
        for r in json.loads(path.read_text(encoding="utf-8"))["rows"]:
            if r["fate"] == "survived" and "code" in r:
                survivors.add((r["file"], r["code"], r["what"]))
    root = BENCH.parent
    for e in entries:
        code = {line.strip() for line in (root / e["file"]).read_text(encoding="utf-8").splitlines()}
        assert e["code"] in code, f"equivalent.toml: {e['file']} no longer has the line {e['code']!r}"
        assert (e["file"], e["code"], e["what"]) in survivors, f"equivalent.toml: no record has it surviving: {e}"
        for was in e.get("was", []):  # the line's earlier code: rewritten since, and surviving in a record of it
            assert was not in code, f"equivalent.toml: {e['file']} still has {was!r}, given as what the line was"
            assert (e["file"], was, e["what"]) in survivors, f"equivalent.toml: no record has {was!r} surviving"
        assert len(e["why"]) > 20, e  # a reason, not a placeholder
    assert len({(e["file"], e["code"], e["what"]) for e in entries}) == len(entries), "an entry given twice"


def test_the_mutation_counts_docs_testing_quotes_in_its_prose_are_its_records():
    """The kill counts the text of ``docs/testing.md`` quotes for re-recorded runs are the records' own."""
    import json

    text = _reads("testing.md")
    for record, phrase in (("kinematics", "{k} of {n} killed."), ("metrics-after", "with that test): {k} of {n};")):
        rows = json.loads((BENCH / "mutation" / f"{record}.json").read_text(encoding="utf-8"))["rows"]
        k, n = sum(r["fate"] != "survived" for r in rows), len(rows)
        assert phrase.format(k=k, n=n) in text, (record, phrase.format(k=k, n=n))


def _has_entry_point(path: Path) -> bool:
    """Whether the module ends in ``if __name__ == "__main__":`` calling something (read, not run)."""
    import ast

    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.If) and isinstance(node.test, ast.Compare):
            names = {getattr(n, "id", None) for n in ast.walk(node.test)} | {
                getattr(n, "value", None) for n in ast.walk(node.test)
            }
            if "__name__" in names and "__main__" in names and any(isinstance(n, ast.Call) for n in ast.walk(node)):
                return True
    return False


def test_every_script_the_documents_name_has_its_entry_point():
    """A script whose ``__main__`` block went missing would do nothing, silently, and exit 0."""
    scripts = [p for p in BENCH.glob("*.py") if not p.name.startswith("_")]
    scripts.append(BENCH.parent / "tests" / "anchors.py")
    missing = [p.name for p in scripts if not _has_entry_point(p)]
    assert not missing, f"no __main__ entry point: {missing}"


def test_the_mutation_runner_answers_on_its_command_line():
    out = subprocess.run(
        [sys.executable, str(BENCH / "mutation.py"), "--help"], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0 and "usage:" in out.stdout.lower() and "--record" in out.stdout, out.stderr


_LOG = """\
created: 2/2 workers
2 workers [955 items]
........
quick tier (pytest -m quick): 560 tests, 44.2 s of test time summed over the workers
the rest of the suite: 395 tests, 970.4 s of test time summed over the workers
================= 955 passed, 3 warnings in 530.12s (0:08:50) =================
.ci/run: 618 s
"""


def test_the_suite_record_reads_a_passing_logs_count_and_times_and_refuses_any_other_log(tmp_path):
    """``benchmarks/suite_log.py``: the README's suite sentence comes from these figures, so a failed run,
    a log cut short or one without a tier line must not give any."""
    sys.path.insert(0, str(BENCH))
    import suite_log

    assert suite_log.read_log(_LOG) == {
        "tests": 955.0, "suite_s": 530.12, "workers": 2.0, "quick_tests": 560.0, "quick_test_s": 44.2,
        "rest_tests": 395.0, "rest_test_s": 970.4, "ci_run_s": 618.0,
    }  # fmt: skip
    failed = _LOG.replace("955 passed", "2 failed, 953 passed")
    for text, why in ((failed, "did not pass: 2 failed"), (_LOG.split("=====")[0], "no pytest summary"),
                      (_LOG.replace("quick tier", "quick"), "lacks the quick tier's line"),
                      (_LOG.replace(".ci/run: 618 s", ""), "lacks `.ci/run: S s`"),
                      (_LOG.replace("955 passed", "1 error, 955 passed"), "did not pass")):  # fmt: skip
        with pytest.raises(suite_log.LogError, match=why):
            suite_log.read_log(text)
    log = tmp_path / "ci.log"
    log.write_text(failed)
    with pytest.raises(SystemExit, match="did not pass"):
        suite_log.main([str(log)])


def test_the_reference_valves_figures_in_docs_results_are_the_sizing_checks_and_the_zoo_limits_records():
    """docs/results.md, "The reference's valve": the speeds and flows the sizing check gives before a hydraulic
    run of the paper scenario, and the shares and valve-limit times of the zoo-limits record, as written there."""
    import json

    from stewart_pin.analysis.runs import build
    from stewart_pin.analysis.scenario import BUILTIN

    text = _reads("results.md")
    bullet = text[text.index("**The reference's valve.**") : text.index("**smc-fan's structure.**")]
    (warning,) = [w for w in build(BUILTIN["paper"].replace(plant="hydraulic")).warnings if "rated_flow" in w]
    need, have = warning.split("retract at ")[1].split(" m/s")[0], warning.split("the valve gives ")[1].split(" m/s")[0]
    assert f"leg 1 must retract at {need} m/s" in bullet and f"gives {have} m/s" in bullet
    assert warning.split(" needed")[0] + " needed" in bullet  # the check's own words
    f = json.loads((BENCH / "records.json").read_text(encoding="utf-8"))["zoo_limits"]["figures"]
    at_limit = [f[f"reference/{n}/saturation_s"] for n in ("smc", "smc-fan", "smc-eso")]
    assert f"for {min(at_limit):.3g}-{max(at_limit):.3g} s of the 10 s" in bullet
    assert f"smc-eso is at {100 * f['reference/smc-eso/others_share']:.2f} %" in bullet
    assert f"smc-fan at {100 * f['reference/smc-fan/others_share']:.2f} %" in bullet
    assert f"smc-fan's error is {100 * f['reference, valve sized/smc-fan/share']:.2f} %" in bullet
    assert f"smc-eso's {100 * f['reference, valve sized/smc-eso/share']:.2f} %" in bullet


def test_the_zoo_limits_structure_and_oil_column_figures_in_docs_results_are_the_records():
    """docs/results.md, "smc-fan's structure" and "The cockpit's oil column": the shares of the error a lag and
    an inertia explain, smc-eso's error against smc-fan's (the zoo-limits record) and the cockpit's energies
    above 10 Hz (the anchors), as written there."""
    import json

    text = _reads("results.md")
    f = json.loads((BENCH / "records.json").read_text(encoding="utf-8"))["zoo_limits"]["figures"]
    followed = ("bench", "reference, valve sized", "shaker", "cockpit")  # the rigs whose valve follows the motion
    fan = [100 * f[f"{c}/smc-fan/lag_inertia"] for c in followed]
    eso = [100 * f[f"{c}/smc-eso/lag_inertia"] for c in followed]
    ratio = [f[f"{c}/smc-fan/share"] / f[f"{c}/smc-eso/share"] for c in followed[:3]]
    assert f"follows the motion, {min(fan):.0f}-{max(fan):.0f} % of smc-fan's error" in text
    assert f"leaves less of it ({min(eso):.0f}-{max(eso):.0f} %)" in text
    assert f"its error is {min(ratio):.2g}-{max(ratio):.2g} times smaller than smc-fan's" in text
    a = json.loads((BENCH.parent / "tests" / "anchors.json").read_text(encoding="utf-8"))
    m = a["cases"]["zoo/cockpit/hydraulic"]["controllers"]["smc-eso"]
    assert f"smc-eso's error on the hydraulic cockpit is {100 * m['error_hf_fraction']:.0f} % above 10 Hz" in text
    assert f"the command, dominated by the motion's own energy, shows {100 * m['hf_fraction']:.2g} % above" in text


def test_what_docs_results_says_of_smc_fans_observer_placed_from_the_rig_is_what_its_record_holds():
    """docs/results.md, after "smc-fan's structure": placed at the designed bandwidth, its observer tracks worse
    on every linear rig and on the hydraulic cockpit, a few per cent worse on the hydraulic bench and reference
    (the figures bound to the record), better only on the hydraulic shaker, where both are about a third of the
    motion (the fan_observer record)."""
    import json

    text = _reads("results.md")
    assert (
        "tracked worse on every linear rig and on the hydraulic cockpit, 2.4 % and 0.3 % worse on the hydraulic" in text
    )
    f = json.loads((BENCH / "records.json").read_text(encoding="utf-8"))["fan_observer"]["figures"]
    share = {k.rsplit("/", 1)[0]: v for k, v in f.items() if k.endswith("/share")}
    for rig in ("bench", "reference", "shaker", "cockpit"):
        assert share[f"{rig}/linear/placed"] > share[f"{rig}/linear/paper"], rig
    assert share["cockpit/hydraulic/placed"] > share["cockpit/hydraulic/paper"]
    for rig in ("bench", "reference"):
        assert 1 < share[f"{rig}/hydraulic/placed"] / share[f"{rig}/hydraulic/paper"] < 1.03, rig  # worse, by little
    assert share["shaker/hydraulic/placed"] < share["shaker/hydraulic/paper"]
    assert all(0.25 < share[f"shaker/hydraulic/{k}"] < 0.4 for k in ("paper", "placed"))


def test_what_docs_results_says_of_the_hydraulic_zoo_at_2_ms_and_capped_is_what_its_record_holds():
    """docs/results.md, after the hydraulic zoo's table: each share and energy above 10 Hz it names, from the
    hydraulic_zoo record (keys ``rig/T/gains/controller/share|hf``), in the words it is written in."""
    import json

    text = _reads("results.md")
    f = json.loads((BENCH / "records.json").read_text(encoding="utf-8"))["hydraulic_zoo"]["figures"]

    def pc(rig: str, dt: str, gains: str, name: str, what: str) -> float:
        return 100 * f[f"{rig}/{dt}/{gains}/{name}/{what}"]

    chatter = [pc(r, "0.002", "nominal", "smc-fan", "hf") for r in ("reference", "shaker", "cockpit")]
    assert f"smc-fan chatters on three rigs ({min(chatter):.0f}-{max(chatter):.0f} % of its command's" in text
    assert pc("bench", "0.002", "nominal", "smc-fan", "hf") < 5  # the fourth does not
    assert (
        f"({pc('shaker', '0.002', 'designed', 'smc-fan', 'share'):.2g} % of the leg motion instead of "
        f"{pc('shaker', '0.002', 'nominal', 'smc-fan', 'share'):.3g} %, no chattering; conventional SMC, lowered too, "
        f"{pc('shaker', '0.002', 'designed', 'smc', 'share'):.3g} % instead of {pc('shaker', '0.002', 'nominal', 'smc', 'share'):.0f} %)"
    ) in text
    ref, cock = (pc(r, "0.002", "designed", "smc-fan", "hf") for r in ("reference", "cockpit"))
    assert (
        f"({ref:.0f} % and {cock:.0f} % of the command's energy above 10 Hz, from {chatter[0]:.0f} % and {chatter[2]:.0f} %)"
        in text
    )
    assert (
        f"Capped, smc-fan chatters only on the cockpit ({pc('cockpit', '0.002', 'capped', 'smc-fan', 'hf'):.0f} %)"
        in text
    )
    smc = [pc(r, "0.002", "nominal", "smc", "hf") for r in ("bench", "reference", "shaker", "cockpit")]
    capped = [pc(r, "0.002", "capped", "smc", "hf") for r in ("bench", "reference", "shaker")]
    assert (
        f"leg's design ({min(smc):.0f}-{max(smc):.0f} %) and on all but the cockpit capped ({min(capped):.0f}-{max(capped):.0f} %)"
        in text
    )
    assert f"capped at 10 ms on the cockpit too ({pc('cockpit', '0.01', 'capped', 'smc', 'hf'):.0f} %)" in text
    eso = [
        pc(r, "0.002", g, "smc-eso", "hf")
        for r in ("reference", "shaker", "cockpit")
        for g in ("nominal", "designed", "capped")
    ]
    assert f"with every gain set ({min(eso):.0f}-{max(eso):.0f} %; it is fine on the bench)" in text
    assert (
        f"bring the cockpit's smc-fan to {pc('cockpit', '0.01', 'capped', 'smc-fan', 'share'):.2f} % and smc-eso to "
        f"{pc('cockpit', '0.01', 'capped', 'smc-eso', 'share'):.2f} % ({pc('cockpit', '0.01', 'designed', 'smc-fan', 'share'):.2f} % "
        f"and {pc('cockpit', '0.01', 'designed', 'smc-eso', 'share'):.2f} % designed)"
    ) in text


def test_what_docs_performance_says_against_the_monte_carlo_targets_is_what_the_batch_records_hold():
    """docs/performance.md, "Against the Monte-Carlo targets": a batched linear run's CPU and its multiple of the
    floor, Pinocchio's kernels per evaluation (the floor over the run's evaluations), the 1024-run sweep's wall
    time per run on two workers and its projection to 10,000 runs, the 10,000-run sweep's minutes against the
    10, its baseline sweeps and whether the target is said met or missed as the records say, the hydraulic
    batch's multiple of its floor, and the evaluation's parts that hold the hydraulic target out of reach."""
    import json

    from stewart_pin.analysis.runs import build
    from stewart_pin.analysis.scenario import BUILTIN

    text = _reads("performance.md")
    para = text[text.index("Against the Monte-Carlo targets") : text.index("## Against MuJoCo")]
    para = re.sub(r"<!--= .*? -->", "", para)  # the figures' bindings (checked by benchmarks/prose.py)
    para = " ".join(para.split())
    rec = json.loads((BENCH / "records.json").read_text(encoding="utf-8"))
    lin, hyd = rec["batch_linear"]["figures"], rec["batch_hydraulic"]["figures"]
    per_run, ratio = lin["linear_batched_ms_per_run"], lin["linear_batched_ratio_to_floor"]
    s = BUILTIN["paper"]
    evaluations = round(s.duration / s.dt) * build(s).plant.steps_per_sample(s.dt) * 4  # RK4: four a step
    assert f"a linear run in a batch costs {per_run:.0f} ms of CPU" in para
    assert f"{ratio:.2g} times its floor of Pinocchio's kernels at {per_run / ratio / evaluations * 1e3:.2g} us" in para
    two = rec["sweep_linear"]["figures"]["linear_sweep_ms_per_run_2_workers"]
    assert f"took {two:.3g} ms of wall time per run on two workers" in para
    assert f"10,000 runs in {two * 1e4 / 6e4:.1f} minutes, " + ("within the 10" if two <= 60 else "not 10") in para
    big = rec["sweep_10k"]["figures"]
    minutes = big["linear_sweep_ms_per_run_2_workers"] * 1e4 / 6e4
    assert f"The 10,000-run sweep itself (`sweep_10k`) took {minutes:.1f} minutes" in para
    if minutes > 10:  # the text says by how much it missed, and why the two sweeps differ
        assert f"missed by {100 * (minutes / 10 - 1):.0f} % at the speed it had for `sweep_10k`" in para
        assert big["linear_sweep_baseline_ms_per_run_2_workers"] > two  # the machine was slower then
    assert f"{big['linear_sweep_ratio_to_baseline_2_workers']:.2g} times the short ones' (flat" in para
    assert f"The hydraulic batch is {hyd['hydraulic_batched_ratio_to_floor']:.2g} times its floor" in para
    own = rec["evaluation_hydraulic"]["figures"]["hydraulic_evaluation_own_kernels_over_pinocchio"]
    assert own > 0.5  # what the text concludes from: these kernels alone leave no room within 1.5 x the floor
    assert f"and {own:.2g} times on the hydraulic one" in para


def test_what_docs_performance_says_of_the_batch_against_mujoco_is_what_the_vs_mujoco_record_holds():
    """docs/performance.md, "Against MuJoCo": the batch run costs less than MuJoCo's compiled-callback run (the
    vs_mujoco record's ``batch_over_mujoco`` below 1) and the package's error is within MuJoCo's substeps' reach."""
    import json

    text = _reads("performance.md")
    f = json.loads((BENCH / "records.json").read_text(encoding="utf-8"))["vs_mujoco"]["figures"]
    assert "in the record above the batch run costs less than MuJoCo's" in text
    assert f["batch_over_mujoco"] < 1.0
    assert f["package_batched_ms_per_run"] < f["mujoco_compiled_ms"]
    assert f["mujoco_error_m"] <= f["package_error_m"]  # the fewest substeps that reach the package's error


def test_what_docs_performance_says_of_the_main_jobs_phases_is_what_the_main_job_phases_record_holds():
    """docs/performance.md, "The main job": which phase of a warm job is the largest, in the words written
    there; the whole is the import and the job."""
    import json

    text = _reads("performance.md")
    f = json.loads((BENCH / "records.json").read_text(encoding="utf-8"))["main_job_phases"]["figures"]
    names = {"import_s": "the import", "setup_s": "the set-up", "runs_s": "the runs", "outputs_s": "the outputs"}
    largest = max(names, key=lambda k: f[k])
    assert f"In the record above the largest phase is {names[largest]}." in text, largest
    assert abs(f["whole_s"] - f["import_s"] - f["job_s"]) < 1e-9  # the whole is the import and the job


def test_what_docs_performance_says_of_the_main_jobs_targets_is_what_the_main_job_record_holds():
    """docs/performance.md, "The main job": which of the two targets (warm at most 5 s, cold at most 20 s) the
    main_job record meets, in the words written there."""
    import json

    text = _reads("performance.md")
    f = json.loads((BENCH / "records.json").read_text(encoding="utf-8"))["main_job"]["figures"]
    warm = "met" if f["warm_s"] <= 5 else "not met"
    cold = "met" if f["cold_s"] <= 20 else "not"
    words = {("met", "not"): "the warm one is met and the cold one not", ("met", "met"): "both are met",
             ("not met", "not"): "neither is met", ("not met", "met"): "the cold one is met and the warm one not"}  # fmt: skip
    assert f"in the record above {words[warm, cold]}" in text
