"""A sweep's list of runs, before any run: combinations, keys, seeds, refusals, the records it resumes from.

Quick tier: nothing here simulates. What the runs then compute is checked in
``tests/test_analysis.py`` (resume, Dask), ``tests/test_batch.py`` and ``tests/test_hardening.py``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from stewart_pin.analysis.scenario import BUILTIN, ScenarioError
from stewart_pin.analysis.sweep import (
    MAX_RUNS,
    ROBUSTNESS_GRID,
    _read_record,
    _spec_options,
    check_run_count,
    monte_carlo_runs,
    sweep_runs,
    unused_parameters,
)

from stewart_pin.errors import InputError

BASE = BUILTIN["paper"].replace(duration=1.0, transient=0.5)


def test_every_combination_once_per_controller_with_its_own_key():
    runs = sweep_runs(BASE, {"payload_mass": [200.0, 300.0], "ksv_error": [-0.1, 0.0, 0.1]}, ["smc", "pid"])
    assert len(runs) == 12
    assert len({r.key for r in runs}) == 12
    smc = [r.params for r in runs if r.controller == "smc"]
    assert smc[0] == {"payload_mass": 200.0, "ksv_error": -0.1} and smc[-1] == {"payload_mass": 300.0, "ksv_error": 0.1}
    assert all(r.key.startswith(f"{r.controller}-") and len(r.key) == len(r.controller) + 17 for r in runs)
    r = runs[0]
    assert r.scenario["payload_mass"] == 200.0 and r.scenario["ksv_error"] == -0.1
    assert r.to_dict() == {"key": r.key, "controller": "smc", "scenario": r.scenario, "params": r.params}


def test_keys_are_stable_and_depend_on_the_run_not_on_the_grid_around_it():
    a = sweep_runs(BASE, {"payload_mass": [200.0, 300.0]}, ["smc"])
    b = sweep_runs(BASE, {"payload_mass": [300.0, 400.0]}, ["smc"])
    assert a[1].key == b[0].key  # the same run in two grids: one record, reused
    assert sweep_runs(BASE.replace(duration=2.0), {"payload_mass": [300.0]}, ["smc"])[0].key != b[0].key


def test_sliding_gains_reach_the_sliding_controllers_only_and_duplicates_collapse():
    runs = sweep_runs(BASE, {"sliding.c": [10.0, 20.0]}, ["smc", "pid"])
    assert [r.params for r in runs if r.controller == "smc"] == [{"sliding.c": 10.0}, {"sliding.c": 20.0}]
    assert [r.params for r in runs if r.controller == "pid"] == [{}]  # pid has no surface: one run, not two
    opts = _spec_options(runs[0].to_dict())
    assert opts["sliding"].c == 10.0
    assert _spec_options({"params": {"payload_mass": 1.0}}) == {}


def test_rig_fields_in_a_grid_change_the_rig():
    (r,) = sweep_runs(BASE, {"actuator.K_sv": [2500.0]}, ["smc"])
    assert np.all(np.asarray(r.scenario["rig"]["actuator"]["K_sv"]) == 2500.0)
    with pytest.raises(ScenarioError) as info:
        sweep_runs(BASE, {"actuator.K_sw": [1.0]}, ["smc"])
    assert "actuator.K_sw" in info.value.where
    with pytest.raises(ScenarioError, match="unknown parameters"):
        sweep_runs(BASE, {"payload": [1.0]}, ["smc"])
    with pytest.raises(ScenarioError, match="non-empty list"):
        sweep_runs(BASE, {"payload_mass": []}, ["smc"])
    with pytest.raises(ScenarioError, match="non-empty list"):
        sweep_runs(BASE, {"payload_mass": 3.0}, ["smc"])


def test_a_field_the_plant_ignores_is_named():
    (w,) = unused_parameters(BASE, ["hydraulics.rated_flow", "payload_mass", "actuator.K_sv"])
    assert w.startswith("hydraulics.rated_flow is swept but the linear plant does not use it")
    assert unused_parameters(BASE.replace(plant="hydraulic"), ["hydraulics.rated_flow"]) == []


def test_the_run_count_limit_is_checked_before_any_spec_is_built():
    check_run_count(MAX_RUNS, "x")
    with pytest.raises(InputError, match=f"at most {MAX_RUNS}"):
        check_run_count(MAX_RUNS + 1, "x")
    assert MAX_RUNS == 100_000
    big = {"seed": list(range(400)), "payload_mass": list(range(300))}  # 120,000 x 1 controller
    with pytest.raises(InputError, match="120000 runs"):
        sweep_runs(BASE, big, ["smc"])
    with pytest.raises(InputError, match="--monte-carlo"):
        monte_carlo_runs(BASE, {}, ["smc", "pid"], 50_001)
    for bad in (0, -1, 2.0, True):
        with pytest.raises(InputError, match="whole number of samples"):
            monte_carlo_runs(BASE, {}, ["smc"], bad)


def test_monte_carlo_draws_are_uniform_in_their_ranges_and_each_run_has_its_sample_index_as_seed():
    runs = monte_carlo_runs(BASE, {"payload_mass": (100.0, 400.0)}, ["smc"], 400, seed=9)
    draws = np.array([r.params["payload_mass"] for r in runs])
    assert [r.params["seed"] for r in runs] == list(range(400))
    assert draws.min() >= 100.0 and draws.max() <= 400.0
    # uniform on [100, 400]: mean 250 and std 300 / sqrt(12) = 86.6, within sampling error of 400 draws
    assert abs(draws.mean() - 250.0) < 4 * 86.6 / 20 and abs(draws.std() - 86.6) < 8.0
    rng = np.random.default_rng(9)
    np.testing.assert_array_equal(draws, [rng.uniform(100.0, 400.0) for _ in range(400)])


def test_a_record_is_read_back_only_if_it_is_this_runs(tmp_path):
    good = {"key": "smc-1", "controller": "smc", "params": {}, "status": "completed", "metrics": {"rms_error_m": 1.0}}
    p = tmp_path / "r.json"
    p.write_text(json.dumps(good), encoding="utf-8")
    assert _read_record(p, "smc-1") == good
    assert _read_record(p, "smc-2") is None  # another run's file
    for broken in (
        {**good, "metrics": [1.0]},
        {**good, "params": []},
        {k: v for k, v in good.items() if k != "status"},
        [good],
    ):
        p.write_text(json.dumps(broken), encoding="utf-8")
        assert _read_record(p, "smc-1") is None, broken
    p.write_text(json.dumps({**good, "metrics": None, "status": "failed"}), encoding="utf-8")
    assert _read_record(p, "smc-1")["status"] == "failed"  # a failed run is a record too
    p.write_text("{not json", encoding="utf-8")
    assert _read_record(p, "smc-1") is None
    assert _read_record(tmp_path / "missing.json", "smc-1") is None


def test_the_robustness_grid():
    assert ROBUSTNESS_GRID == {"payload_mass": [0.0, 250.0, 350.0], "ksv_error": [-0.2, 0.0, 0.2]}


def test_a_value_that_is_not_a_list_is_refused_as_such_not_counted_as_runs():
    many = list(range(60_000))  # 60,000 runs: within the limit, so the grid's own error is the one raised
    with pytest.raises(ScenarioError, match="non-empty list"):
        sweep_runs(BASE, {"payload_mass": 3.0, "seed": many}, ["smc"])
    with pytest.raises(ScenarioError, match="non-empty list"):
        sweep_runs(BASE, {"payload_mass": [], "seed": many}, ["smc"])


def test_one_monte_carlo_sample_and_the_default_study_seed():
    (one,) = monte_carlo_runs(BASE, {"ksv_error": (-0.1, 0.1)}, ["smc"], 1)
    assert one.params["seed"] == 0
    assert one.params["ksv_error"] == np.random.default_rng(0).uniform(-0.1, 0.1)  # the study seed defaults to 0
