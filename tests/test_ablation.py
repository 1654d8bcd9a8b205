"""The ablation of smc-fan (``compare --ablation``): its rows, its attribution, its files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from stewart_pin.analysis.ablation import FULL, ROWS, STEPS, ablation_runs, attribution
from stewart_pin.analysis.cli import main
from stewart_pin.analysis.design import designed_options
from stewart_pin.analysis.runs import build, registry
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.control import FANConfig, SlidingGains

from stewart_pin.errors import InputError
from stewart_pin.simulation.results import SimulationResult

SHORT = BUILTIN["paper"].replace(name="short", duration=2.0, transient=0.5)


def test_every_step_names_two_rows_and_each_row_one_controller():
    labels = [r.label for r in ROWS]
    assert len(set(labels)) == len(labels)
    for _, a, b in STEPS:
        assert a in labels and b in labels and a != b


def test_attribution_is_without_over_with():
    m = {r.label: {"rms_error_m": 1.0, "chattering_tv": 10.0, "status": "completed"} for r in ROWS}
    m["full"] = {"rms_error_m": 0.25, "chattering_tv": 1.0, "status": "completed"}
    m["smc"] = {"rms_error_m": 2.0, "chattering_tv": 100.0, "status": "failed"}
    steps = {(s["without"], s["with"]): s for s in attribution(m)}
    s = steps[("no-network", "full")]
    assert s["rms_error_m"] == [1.0, 0.25] and s["rms_error_m_ratio"] == 4.0 and s["chattering_tv_ratio"] == 10.0
    assert steps[("smc", "no-network")]["rms_error_m_ratio"] is None  # a run that stopped has no ratio


@pytest.fixture(scope="module")
def setup():
    return build(SHORT)


def test_the_rows_share_the_full_controllers_gains(setup):
    jobs = ablation_runs(setup)
    reg = registry()
    full = designed_options(setup, ["smc-fan", "smc"], reg)
    for row in ROWS:
        name, opts = jobs[row.label]
        assert name == (row.controller or "smc-fan")
        want = {"full": full["smc-fan"]["sliding"], "reference": SlidingGains.tuned(), "own": full["smc"]["sliding"]}
        assert opts["sliding"] == want[row.gains], row.label
    assert full["smc-fan"]["sliding"] != full["smc"]["sliding"]  # so the rows 'smc' and 'smc-own' differ
    paper = ablation_runs(setup, "smc-fan-paper")
    assert paper["no-network"][1]["fan"] == FANConfig.paper() == FULL["smc-fan-paper"]["fan"]
    with pytest.raises(InputError, match="takes apart"):
        ablation_runs(setup, "smc")


def test_compare_ablation_writes_every_run_and_the_attribution(tmp_path, capsys):
    scen = tmp_path / "short.toml"
    scen.write_text('name = "short"\nduration = 2.0\ntransient = 0.5\n', encoding="utf-8")
    out = tmp_path / "out"
    assert main(["compare", "--ablation", "--scenario", str(scen), "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "observer in the law, no network" in text and "hydraulic plant:" in text
    data = json.loads((out / "ablation.json").read_text())
    assert data["full"] == "smc-fan" and set(data["plants"]) == {"linear", "hydraulic"}
    for plant, part in data["plants"].items():
        assert len(part["attribution"]) == len(STEPS)
        for row in ROWS:
            res = SimulationResult.load(out / f"run-{plant}-{row.label}.npz")
            after = res.t >= 0.5
            rms = float(np.sqrt(np.mean((res.l - res.l_ref)[after] ** 2)))
            assert part["controllers"][row.label]["rms_error_m"] == pytest.approx(rms, rel=1e-9)  # the run's own
    manifest = json.loads((out / "manifest.json").read_text())
    assert len(manifest["files"]) == 2 * len(ROWS) + 2
    assert main(["compare", "--ablation", "--controllers", "smc", "--scenario", str(scen), "--out", str(out)]) == 2
    assert main(["compare", "--ablation", "pid", "--scenario", str(scen)]) == 2  # not a controller it takes apart
