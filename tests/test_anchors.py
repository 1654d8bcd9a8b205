"""The figures of record (``tests/anchors.json``): the README's tables are rendered from them, and a rerun
reproduces them within the tolerance stated in ``tests/anchors.py``."""

from __future__ import annotations

import anchors
import numpy as np
import pytest

#: One worker reruns the figures of record once (``--dist loadgroup`` in pyproject.toml), not each worker.
pytestmark = pytest.mark.xdist_group("anchors")


def test_readme_tables_are_the_anchors():
    rendered = anchors.render(anchors.load())
    held = set()
    for doc, blocks in anchors.document_blocks().items():
        assert set(blocks) <= set(rendered), doc
        for name, text in blocks.items():
            assert text == rendered[name], f"{doc.name} table {name!r} differs: python tests/anchors.py --readme"
        held |= set(blocks)
    assert held == set(rendered)  # every table is shown somewhere


def test_every_case_is_anchored():
    a = anchors.load()
    assert set(a["cases"]) == {c["id"] for c in anchors.cases()}
    for case in anchors.cases():
        assert set(a["cases"][case["id"]]["controllers"]) == set(case["labels"])


def test_docs_testing_gives_the_number_of_anchored_runs():
    text = (anchors.ROOT / "docs" / "testing.md").read_text(encoding="utf-8")
    runs = sum(len(case["labels"]) for case in anchors.cases())
    assert f"the arm scenario: {runs} runs." in " ".join(text.split())


def test_tolerance_rules():
    assert anchors.within("rms_error_m", 1.0e-3, 1.019e-3, False)
    assert not anchors.within("rms_error_m", 1.0e-3, 1.03e-3, False)
    assert anchors.within("rms_error_m", 1.0e-3, 1.09e-3, True)  # a chattering row
    assert not anchors.within("rms_error_m", 1.0e-3, 1.15e-3, True)  # its RMS, an average, held to 10 %
    assert anchors.within("peak_error_m", 0.054, 0.063, True)  # its peak, one extreme sample: 25 %
    assert not anchors.within("peak_error_m", 0.054, 0.063, False)  # not in a smooth row
    assert anchors.within("hf_fraction", 0.003, 0.004, False)  # the floor near zero
    assert not anchors.within("psi_nrmse", None, 0.2, False) and anchors.within("psi_nrmse", None, None, False)


@pytest.fixture(scope="module")
def rerun():
    return anchors.run_all()


def test_the_figures_of_record_reproduce(rerun):
    off = anchors.moved(anchors.load(), rerun)
    assert not off, "figures moved (rewrite on purpose with python tests/anchors.py --write):\n" + "\n".join(off)


HYDRAULIC_ESTIMATION = ["paper/hydraulic", "paper-half/hydraulic/350kg", "roll-pitch/hydraulic/350kg"]


@pytest.mark.parametrize("case", HYDRAULIC_ESTIMATION)
def test_on_the_hydraulic_plant_the_eso_estimates_and_the_designed_fan_beats_a_constant(rerun, case):
    """The estimation claims of the README, on the rerun figures (not the stored ones)."""
    got = rerun["cases"][case]
    m = got["controllers"]
    assert m["smc-eso"]["psi_nrmse"] <= 0.10 and m["smc-eso"]["psi_skill"] <= 0.5
    assert m["smc-fan"]["psi_skill"] < 1.0  # the designed FAN: better than the best per-leg constant
    assert m["smc-fan"]["psi_skill"] < m["smc-fan-paper"]["psi_skill"]  # and than its paper-gain self
    assert m["smc-spo"]["psi_skill"] < m["smc-spo-paper"]["psi_skill"]  # the placed SPO than the classical one
    for label in anchors.ESTIMATORS:
        assert m[label]["hf_fraction"] < 0.05, label  # no estimator chatters
    for label in ("smc-eso", "smc-eso-fan"):  # tracking no worse than the paper's smc-fan
        assert m[label]["rms_error_m"] <= m["smc-fan-paper"]["rms_error_m"], label


def test_on_the_linear_plant_the_designed_estimators_are_at_least_as_good_as_the_papers(rerun):
    m = {**rerun["cases"]["paper/linear"]["controllers"], **rerun["cases"]["paper/linear/estimators"]["controllers"]}
    assert m["smc-fan"]["psi_nrmse_raw"] <= m["smc-fan-paper"]["psi_nrmse_raw"]
    assert m["smc-spo"]["psi_nrmse_raw"] <= m["smc-spo-paper"]["psi_nrmse_raw"]
    papers = min(m["smc-fan-paper"]["psi_nrmse_raw"], m["smc-spo-paper"]["psi_nrmse_raw"])
    for label in ("smc-eso", "smc-eso-fan"):
        assert m[label]["psi_nrmse_raw"] <= papers, label


def test_the_anchored_main_job_is_the_main_jobs_controllers():
    from stewart_pin.analysis.compare import DEFAULT_CONTROLLERS

    assert list(DEFAULT_CONTROLLERS) == anchors.MAIN_JOB


def _chattering(case: dict, label: str) -> bool:
    return (case["controllers"][label]["hf_fraction"] or 0.0) > anchors.CHATTERING_HF


@pytest.mark.parametrize("base", anchors.ABLATION_SCENARIOS)
@pytest.mark.parametrize("plant", ["linear", "hydraulic"])
def test_the_ablation_attribution_reproduces(rerun, base, plant):
    """Each part's ratio within the tolerance its two rows carry: 2 % each (4 % for a ratio), 10 % for a chattering row."""
    want = anchors.load()
    case = want["cases"][f"ablation/{base}/{plant}"]
    for got, ref in zip(anchors.ablation_steps(rerun, base, plant), anchors.ablation_steps(want, base, plant)):
        rel = 0.2 if _chattering(case, got["without"]) or _chattering(case, got["with"]) else 0.04
        for key in ("rms_error_m_ratio", "chattering_tv_ratio"):
            assert got[key] == pytest.approx(ref[key], rel=rel), (got["part"], key)


def test_the_ablation_says_what_the_readme_says(rerun):
    """The headline's causes, on the rerun: the observer removes the chattering, the network the error."""
    for base in anchors.ABLATION_SCENARIOS:
        lin = {(s["without"], s["with"]): s for s in anchors.ablation_steps(rerun, base, "linear")}
        hyd = {(s["without"], s["with"]): s for s in anchors.ablation_steps(rerun, base, "hydraulic")}
        assert lin[("smc", "no-network")]["chattering_tv_ratio"] > 100  # the observer removes the chattering
        assert lin[("no-network", "full")]["chattering_tv_ratio"] < 1.5  # the network removes none of it
        assert lin[("no-network", "full")]["rms_error_m_ratio"] > 3  # but most of the remaining error
        assert lin[("smc", "differenced")]["rms_error_m_ratio"] < 1  # and without the observer it hurts
        # hydraulic: "almost all of the gain is the observer's" (docs/results.md), as a share of the whole
        # factor on a log scale (the factors multiply); the network's own step is small
        observer = hyd[("smc", "no-network")]["rms_error_m_ratio"]
        whole = observer * hyd[("no-network", "full")]["rms_error_m_ratio"]
        assert observer > 1.5 and np.log(observer) / np.log(whole) > 0.8
        assert hyd[("no-network", "full")]["rms_error_m_ratio"] < 1.2
