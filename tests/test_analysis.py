"""Scenarios, metrics, comparisons, sweeps (process pool and Dask) and the compare CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.metrics import convergence_time, high_frequency_fraction, metrics, rms, total_variation_rate
from stewart_pin.analysis.runs import build, run, run_together
from stewart_pin.analysis.scenario import (
    BUILTIN,
    Motion,
    ScenarioError,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
    scenario_to_toml,
)
from stewart_pin.analysis.sweep import sweep, sweep_runs
from stewart_pin.control import SlidingGains

from stewart_pin.errors import InputError, SimulationError
from stewart_pin.simulation.trajectory import Sine

SHORT = BUILTIN["paper"].replace(duration=3.0)


# ------------------------------------------------------------------ metrics
def test_metrics_on_synthetic_signals():
    dt = 0.01
    t = np.arange(0, 2.0, dt)
    x = np.column_stack([np.sin(2 * np.pi * 1.0 * t)] * 6)
    assert rms(x)[0] == pytest.approx(1 / math.sqrt(2), rel=1e-12)  # whole periods
    # a triangle wave of amplitude 1 at 1 Hz varies by 4 per period
    tri = np.column_stack([2 / np.pi * np.arcsin(np.sin(2 * np.pi * t))] * 6)
    assert total_variation_rate(tri, dt)[0] == pytest.approx(4.0, rel=0.02)
    # 1 Hz and 20 Hz tones of equal amplitude: half the energy above 10 Hz
    two = np.sin(2 * np.pi * 1.0 * t) + np.sin(2 * np.pi * 20.0 * t)
    assert high_frequency_fraction(two[:, None], dt)[0] == pytest.approx(0.5, abs=1e-9)
    err = np.where(t[:, None] < 0.7, 1.0, 0.01) * np.ones((1, 6))
    assert convergence_time(t, err, 0.1, window=0.1) == pytest.approx(0.8, abs=0.011)


def test_metrics_of_a_run_match_hand_computation(platform):
    res = run(SHORT, "smc-fan")
    m = metrics(res, 1.0)
    keep = res.t >= 1.0
    e = (res.l - res.l_ref)[keep]
    assert m["rms_error_m"] == pytest.approx(np.mean(np.sqrt(np.mean(e**2, axis=0))), rel=1e-12)
    assert m["peak_error_m"] == pytest.approx(np.abs(e).max(), rel=1e-12)
    tv = np.abs(np.diff(res.u[keep], axis=0)).sum(axis=0) / ((keep.sum() - 1) * 0.01)
    assert m["chattering_tv"] == pytest.approx(tv.mean(), rel=1e-12)
    assert 0 < m["psi_nrmse"] < 1 and m["x1_err_rms_m"] > 0


# ------------------------------------------------------------------ comparison
def test_short_paper_comparison_end_to_end(tmp_path):
    c = compare(SHORT, ["smc", "smc-fan", "smc-spo", "ctc", "pid"], out=tmp_path)
    data = json.loads((tmp_path / "comparison.json").read_text())
    assert set(data) == {"scenario", "rig", "warnings", "controllers"}
    assert data["rig"]["name"] == "reference" and data["rig"]["source"]["kind"] == "geometry"
    assert len(data["rig"]["fingerprint"]) == 64 and data["warnings"] == []
    for name in ("smc", "smc-fan", "smc-spo", "ctc", "pid"):
        m = data["controllers"][name]
        assert {"rms_error_m", "peak_error_m", "chattering_tv", "psi_nrmse"} <= set(m)
    assert data["controllers"]["smc"]["psi_nrmse"] is None and data["controllers"]["smc-fan"]["psi_nrmse"] > 0
    for f in (
        "reference.png",
        "tracking_errors.png",
        "estimation_errors.png",
        "perturbation.png",
        "commands.png",
        "report.md",
        "run-smc-fan.npz",
    ):
        assert (tmp_path / f).stat().st_size > 1000
    report = (tmp_path / "report.md").read_text()
    assert "smc-fan" in report and "![perturbation](perturbation.png)" in report
    assert c.results["ctc"].completed
    # the manifest lists every file written, each with its size and hash, and the rig
    import hashlib

    manifest = json.loads((tmp_path / "manifest.json").read_text())
    written = {p.name for p in tmp_path.iterdir()} - {"manifest.json"}
    assert set(manifest["files"]) == written
    for name, entry in manifest["files"].items():
        data = (tmp_path / name).read_bytes()
        assert entry["bytes"] == len(data) and entry["sha256"] == hashlib.sha256(data).hexdigest()
    assert (
        manifest["rig"]["fingerprint"] == json.loads((tmp_path / "comparison.json").read_text())["rig"]["fingerprint"]
    )


@pytest.mark.slow
def test_on_the_paper_scenario_smc_fan_beats_conventional_smc():
    from stewart_pin.control import SlidingGains

    reference_tuning = {"smc": {"sliding": SlidingGains.tuned()}}  # c 20, K 40, Phi 0.4: deadbeat, chatters
    c = compare(BUILTIN["paper"], ["smc", "smc-fan"], options=reference_tuning)
    smc, fan = c.metrics["smc"], c.metrics["smc-fan"]
    # the paper's claim, against SMC at the reference tuning: smaller errors and less chattering
    # (measured: 22x and 550x)
    assert fan["rms_error_m"] < smc["rms_error_m"]
    assert fan["chattering_tv"] < smc["chattering_tv"]
    assert fan["peak_error_m"] < smc["peak_error_m"]
    # against SMC designed for the rig (its boundary layer widened until every rigid-body mode of
    # its sampled loop is stable) the chattering is gone, and smc-fan's error is still 10x lower
    designed = compare(BUILTIN["paper"], ["smc"]).metrics["smc"]
    assert designed["hf_fraction"] < 0.05 < smc["hf_fraction"]
    assert fan["rms_error_m"] < designed["rms_error_m"] / 5


def test_paper_gains_chatter_at_10ms():
    from stewart_pin.control import SlidingGains

    c = compare(SHORT, ["smc-fan"], options={"smc-fan": {"sliding": SlidingGains.paper()}})
    tuned = compare(SHORT, ["smc-fan"])
    # K T / Phi = 200 with the paper's boundary layer: the command switches at the sample rate
    assert c.metrics["smc-fan"]["hf_fraction"] > 10 * tuned.metrics["smc-fan"]["hf_fraction"]


# ------------------------------------------------------------------ scenarios
def test_toml_round_trip_is_lossless(tmp_path):
    for s in BUILTIN.values():
        p = tmp_path / f"{s.name}.toml"
        p.write_text(scenario_to_toml(s))
        back = load_scenario(p)
        assert scenario_to_dict(back) == scenario_to_dict(s)
        assert scenario_to_toml(back) == scenario_to_toml(s)


def test_the_documented_example_file_loads(tmp_path):
    p = tmp_path / "my.toml"
    p.write_text(
        'name = "my-case"\nduration = 10.0\npayload_mass = 250.0\nplant = "linear"\n[motion]\nramp_time = 1.0\n'
        "z = [{amplitude = 0.05, frequency = 0.5, phase = 0.0}]\npitch = [{amplitude = 0.087, frequency = 0.3}]\n"
    )
    s = load_scenario(p)
    assert s.motion.axes["pitch"][0] == Sine(0.087, 0.3, 0.0) and s.plant == "linear"


@pytest.mark.parametrize(
    "data, where",
    [
        ({"name": "x", "durration": 10.0}, "scenario"),
        ({"name": "x", "duration": "ten"}, "duration"),
        ({"name": "x", "plant": "pneumatic"}, "plant"),
        ({"name": "x", "motion": {"surge": []}}, "motion"),
        ({"name": "x", "motion": {"z": [{"amplitude": 0.05}]}}, "motion.z[0]"),
        ({"name": "x", "motion": {"z": [{"amplitude": 0.05, "frequency": -1.0}]}}, "motion.z[0].frequency"),
        ({"name": "x", "seed": 1.5}, "seed"),
        ({"name": "x", "disturbance": {"axis": "w"}}, "disturbance.axis"),
        ({"name": "x", "payload_mass": -1.0}, "payload_mass"),
    ],
)
def test_bad_scenario_data_names_the_key(data, where):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert info.value.where.startswith(where)


def test_malformed_toml_and_unknown_names(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("name = \n")
    with pytest.raises(ScenarioError, match="cannot read TOML"):
        load_scenario(p)
    with pytest.raises(ScenarioError, match="built-in"):
        load_scenario("no-such-scenario")


def test_unreachable_motion_is_refused_before_the_run():
    s = BUILTIN["heave"].replace(motion=Motion(1.0, {"z": (Sine(0.4, 0.5),)}))
    with pytest.raises(ScenarioError, match="leaves the workspace at t = .* leg"):
        build(s)


@pytest.mark.parametrize("name", ["heave", "roll-pitch", "payload-step", "washout"])
def test_builtin_scenarios_run(name):
    s = BUILTIN[name]
    s = s.replace(duration=min(s.duration, 3.0))
    res = run(s, "smc-fan")
    assert res.completed and np.abs(res.leg_error[100:]).max() < 0.02


def test_payload_step_changes_the_plant_mid_run():
    s = BUILTIN["payload-step"].replace(
        duration=3.0, payload_step=BUILTIN["payload-step"].payload_step.__class__(1.5, 350.0)
    )
    res = run(s, "smc-fan")
    # the true perturbation jumps with the extra 100 kg (about 100 * 9.81 / 6 / cos(29 deg) per leg)
    before = res.psi[(res.t > 1.2) & (res.t < 1.5)].mean()
    after = res.psi[(res.t > 1.5) & (res.t < 1.8)].mean()
    assert after - before > 100.0


# ------------------------------------------------------------------ sweeps
def _eight():
    base = BUILTIN["paper"].replace(duration=1.0, transient=0.5)
    return sweep_runs(base, {"payload_mass": [0.0, 350.0], "ksv_error": [-0.2, 0.2]}, ["smc", "smc-fan"])


@pytest.mark.slow
def test_sweep_is_identical_on_a_process_pool_and_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    base = BUILTIN["paper"].replace(duration=1.0, transient=0.5)
    # rig fields vary like scenario fields: the platform's geometry and the actuator of Eq. 20
    grid = {"payload_mass": [0.0, 350.0], "geometry.base_radius": [1.0, 1.1], "actuator.K_sv": [1800.0]}
    runs = sweep_runs(base, grid, ["smc", "smc-fan"])
    assert len(runs) == 8
    assert {r.scenario["rig"]["geometry"]["base_radius"] for r in runs} == {1.0, 1.1}
    assert {r.scenario["rig"]["actuator"]["K_sv"] for r in runs} == {1800.0}
    a = sweep(runs, tmp_path / "pool", workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cl:
        with distributed.Client(cl) as client:
            b = sweep(runs, tmp_path / "dask", executor=client.get_executor())
    assert a.computed == b.computed == 8
    ma = {r["key"]: r["metrics"] for r in a.records}
    mb = {r["key"]: r["metrics"] for r in b.records}
    assert ma == mb  # bit for bit: same seeds, same arithmetic, JSON round trip of floats is exact
    assert (tmp_path / "pool" / "summary.csv").is_file() and (tmp_path / "pool" / "sweep_payload_mass.png").is_file()
    by_radius = {}
    for r in a.records:
        key = (r["controller"], r["params"]["payload_mass"])
        by_radius.setdefault(key, set()).add(r["metrics"]["rms_error_m"])
    assert all(len(v) == 2 for v in by_radius.values())  # another base radius, another result
    df = a.to_dataframe()  # the summary for the analysis stack
    assert len(df) == 8 and set(df["geometry.base_radius"]) == {1.0, 1.1} and df["rms_error_m"].notna().all()
    # each record names its rig: parameters and a fingerprint that tells the two radii apart
    assert len({r["rig"]["fingerprint"] for r in a.records}) == 2
    assert {r["rig"]["geometry"]["base_radius"] for r in a.records} == {1.0, 1.1}


@pytest.mark.slow
def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    runs = _eight()
    seen = []

    def stop_after_three(rec):
        seen.append(rec["key"])
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(runs, tmp_path, workers=2, on_record=stop_after_three, summary=False)
    done = sorted(p.name for p in (tmp_path / "runs").glob("*.json"))
    assert len(done) == 3
    stamps = {p: (tmp_path / "runs" / p).stat().st_mtime_ns for p in done}
    res = sweep(runs, tmp_path, workers=2)
    assert res.reused == 3 and res.computed == 5 and len(res.records) == 8
    assert all((tmp_path / "runs" / p).stat().st_mtime_ns == stamps[p] for p in done)
    # a truncated record and another run's record are moved aside (kept) and computed again
    first, second = (tmp_path / "runs" / done[0]), (tmp_path / "runs" / done[1])
    first.write_text(first.read_text()[:40])
    second.write_text((tmp_path / "runs" / done[2]).read_text())
    again = sweep(runs, tmp_path, workers=2, summary=False)
    assert again.computed == 2 and sorted(Path(q).name for q in again.quarantined) == sorted(
        [done[0] + ".corrupt", done[1] + ".corrupt"]
    )
    assert all(Path(q).exists() for q in again.quarantined) and len(again.records) == 8


def test_a_sweep_refuses_unknown_controllers_before_any_run_and_retries_failed_ones(tmp_path):
    from stewart_pin.control import UnknownControllerError

    base = BUILTIN["paper"].replace(duration=1.0, transient=0.5)
    with pytest.raises(UnknownControllerError, match="nope"):
        sweep_runs(base, {"ksv_error": [0.0]}, ["smc", "nope"])
    # a gain the controller refuses is refused before any run, not by a worker
    from stewart_pin.control import GainError

    with pytest.raises(GainError, match="Phi"):
        sweep_runs(base, {"sliding.Phi": [-1.0, 0.4]}, ["smc"])
    runs = sweep_runs(base, {"ksv_error": [0.0, 0.1]}, ["smc"])
    res = sweep(runs, tmp_path, workers=2, summary=False)
    assert res.computed == 2
    rec_path = tmp_path / "runs" / f"{runs[0].key}.json"
    rec = json.loads(rec_path.read_text())
    rec.update(status="failed", metrics=None, error="SimulationError: (as a failed run records it)")
    rec_path.write_text(json.dumps(rec))
    assert sweep(runs, tmp_path, workers=2, summary=False).computed == 0  # failed records are kept by default
    again = sweep(runs, tmp_path, workers=2, summary=False, retry_failed=True)
    assert again.computed == 1 and again.reused == 1
    assert json.loads(rec_path.read_text())["status"] == "completed"


# ------------------------------------------------------------------ CLI
def test_compare_cli_on_a_scenario_file(tmp_path):
    from stewart_pin.analysis.cli import main

    p = tmp_path / "short.toml"
    p.write_text(scenario_to_toml(BUILTIN["heave"].replace(name="short", duration=2.0)))
    out = tmp_path / "out"
    code = main(
        [
            "compare",
            "--scenario",
            str(p),
            "--controllers",
            "smc,smc-fan",
            "--out",
            str(out),
            "--json",
            str(tmp_path / "c.json"),
            "--no-progress",
            "--no-animation",
        ]
    )
    assert code == 0
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["scenario"]["name"] == "short" and set(data["controllers"]) == {"smc", "smc-fan"}
    assert (out / "report.md").is_file()


def test_a_controller_that_fails_is_recorded_and_the_comparison_goes_on(tmp_path):
    from stewart_pin.control import SlidingGains

    c = compare(
        BUILTIN["paper"], ["smc-fan", "pid"], options={"smc-fan": {"sliding": SlidingGains.paper()}}, out=tmp_path
    )
    fan, pid = c.metrics["smc-fan"], c.metrics["pid"]
    # with the paper's boundary layer at 10 ms the loop chatters until a leg leaves its stroke (measured 6.07 s;
    # the moment moves with round-off in a chattering loop, hence the wide window)
    assert fan["status"] == "failed" and 0 < fan["failed_at_s"] < 10 and "stroke" in fan["failure"]
    assert pid["status"] == "completed"
    assert len(c.results["smc-fan"]) > 100  # the partial run is kept
    assert json.loads((tmp_path / "comparison.json").read_text())["controllers"]["smc-fan"]["status"] == "failed"


@pytest.mark.slow
def test_hydraulic_plant_comparison_with_an_identified_nominal_model():
    s = BUILTIN["heave"].replace(name="heave-hydraulic", plant="hydraulic", duration=4.0)
    c = compare(s, ["smc-fan", "pid"])
    nominal = c.results["smc-fan"].meta["nominal"]
    assert nominal["source"].startswith("identified, pole capped at")
    # a valve-controlled cylinder looks like a strongly damped mass: C/M of hundreds per second,
    # at most the slowest oil column (236 rad/s on the reference rig; docs/physics.md)
    assert 100 < nominal["C_TL"][0] / nominal["M_TL"][0] <= 236.5
    for name in ("smc-fan", "pid"):
        assert c.metrics[name]["status"] == "completed" and c.metrics[name]["rms_error_m"] < 0.01


def test_scenarios_that_cannot_be_run_as_asked_are_refused(tmp_path):
    from stewart_pin.analysis.runs import build

    from stewart_pin.simulation.trajectory import Sine

    paper = BUILTIN["paper"]
    with pytest.raises(ScenarioError, match="samples; at most"):
        paper.replace(duration=1e5)  # 10^7 samples
    with pytest.raises(ScenarioError, match="dt"):
        paper.replace(dt=1e-7, duration=1e-3, transient=0.0)
    with pytest.raises(ScenarioError, match=r"motion\.z\[0\]\.frequency.*Nyquist"):
        paper.replace(motion=Motion(1.0, {"z": (Sine(0.001, 30.0),)}))  # above a quarter of the 100 Hz rate
    # just below that bound the workspace check samples finely enough to see the peaks it reaches
    fast = paper.replace(motion=Motion(0.1, {"z": (Sine(0.35, 24.0),)}), duration=1.0, transient=0.5)
    with pytest.raises(ScenarioError, match="leaves the workspace"):
        build(fast)
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    with pytest.raises(ScenarioError, match="needs a name"):
        load_scenario(empty)


def _same_run(a, b) -> None:
    """Two results of one controller equal bit for bit (every recorded array and the meta but the wall time)."""
    assert len(a) == len(b)
    for k in ("t", "q", "l", "ld", "u", "u_applied", "leg_error", "psi"):
        x, y = getattr(a, k), getattr(b, k)
        assert (x is None and y is None) or np.array_equal(x, y), k
    assert a.internals.keys() == b.internals.keys()
    for k in a.internals:
        assert np.array_equal(a.internals[k], b.internals[k]), k
    drop = {"wall_time_s"}
    assert {k: v for k, v in a.meta.items() if k not in drop} == {k: v for k, v in b.meta.items() if k not in drop}


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_compares_batched_runs_equal_each_single_run_with_a_failed_run_among_them(workers):
    """``compare`` steps its controllers in batches (one per worker); each run is its single run's.

    smc-fan with the paper's boundary layer leaves the stroke at about 6 s: its partial run is kept,
    named, and equals the partial run ``run`` raises with; the others play to the end.
    """
    s = BUILTIN["paper"].replace(duration=6.5, transient=0.5)
    setup = build(s)
    names = ["smc", "smc-fan", "pid"]
    layer = {"smc-fan": {"sliding": SlidingGains.paper()}}
    c = compare(s, names, options=layer, workers=workers, setup=setup)
    assert list(c.results) == names
    fails = c.results["smc-fan"]
    assert fails.meta["status"] == "failed" and fails.meta["controller"] == "smc-fan" and fails.t[-1] < 6.4
    with pytest.raises(SimulationError) as info:
        run(s, "smc-fan", setup=setup, options=layer["smc-fan"])
    single = info.value.partial
    single.meta["controller"] = "smc-fan"
    _same_run(fails, single)
    for name in ("smc", "pid"):  # run() designs the same gains compare designs once for all
        assert c.results[name].meta["status"] == "completed"
        _same_run(c.results[name], run(s, name, setup=setup))


def test_run_together_refuses_a_controller_named_twice():
    with pytest.raises(InputError, match="each controller once"):
        run_together(SHORT, ["smc", "smc"])
