"""Hardening, one test per class of failure: runs kept, outputs replaced exactly, hostile text inert, limits checked."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from stewart_pin.analysis.scenario import BUILTIN

import stewart_pin as sp


def _plant_and_ref(platform):
    from stewart_pin.simulation.plants import LinearPlant
    from stewart_pin.simulation.trajectory import Sine, SumOfSines

    return LinearPlant(platform, sp.HydraulicActuator()), SumOfSines(
        tuple(platform.home_pose), {"z": (Sine(0.02, 0.5),)}, 0.5
    )


class _Hold:
    """Holds the legs (a tiny P law) and misbehaves on request."""

    def __init__(self, bad: str = "", at: int = 5):
        self.bad, self.at, self.k = bad, at, 0

    def reset(self, t, lengths):
        if self.bad == "reset":
            raise RuntimeError("reset broke")

    def step(self, t, lengths, reference):
        self.k += 1
        if self.bad == "text" and self.k > self.at:
            return "six volts"
        if self.bad == "mutate":
            reference.l[:] = 0.0  # writes into the reference it was given
        return 50.0 * (np.asarray(reference.l) - lengths) if self.bad != "mutate" else np.zeros(6)

    def report(self):
        if self.bad == "report" and self.k > self.at:
            raise ValueError("report broke")
        return {"k": np.full(6, float(self.k))}


@pytest.mark.parametrize("bad", ["reset", "report", "text"])
def test_a_misbehaving_controller_ends_the_run_with_its_partial_result(platform, bad):
    from stewart_pin.simulation import simulate

    plant, ref = _plant_and_ref(platform)
    with pytest.raises(sp.SimulationError, match="controller") as exc:
        simulate(plant, _Hold(bad), ref, 0.2)
    part = exc.value.partial
    assert part.meta["status"] == "failed" and len(part) == (0 if bad == "reset" else 5)
    for name, arr in part.internals.items():
        assert len(arr) == len(part), name  # every recorded row complete


def test_a_controller_writing_into_its_reference_does_not_change_the_record(platform):
    from stewart_pin.simulation import simulate

    plant, ref = _plant_and_ref(platform)
    res = simulate(plant, _Hold("mutate"), ref, 0.2)
    assert np.all(res.l_ref > 1.0)  # the reference as it was, not the zeros the controller wrote


def test_an_empty_partial_run_cannot_be_animated_and_says_so(platform, tmp_path):
    from stewart_pin.analysis.animation import export_html

    from stewart_pin.simulation import simulate

    plant, ref = _plant_and_ref(platform)
    with pytest.raises(sp.SimulationError) as exc:
        simulate(plant, _Hold("reset"), ref, 0.2)
    with pytest.raises(sp.InputError, match="at least two samples"):
        export_html(exc.value.partial, tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()


def test_hostile_text_in_a_page_is_inert(tmp_path):
    from stewart_pin.analysis.animation import export_html
    from stewart_pin.analysis.runs import run

    res = run(BUILTIN["heave"].replace(duration=2.0), "smc")
    evil = "<img src=x onerror=alert(1)></script><script>alert(2)</script>"
    page = tmp_path / "p.html"
    export_html(res, page, title=evil, labels={"run": evil}, magnify=1.0)
    text = page.read_text(encoding="utf-8")
    assert "<img src=x" not in text and "<script>alert" not in text  # escaped in HTML, `</` escaped in JSON
    assert "&lt;img src=x onerror=alert(1)&gt;" in text
    from stewart_pin.analysis.page import _STAGE_JS

    assert "textContent" in _STAGE_JS and "innerHTML" not in _STAGE_JS  # labels are set as text, never parsed


def test_a_second_comparison_replaces_exactly_the_first_ones_files(tmp_path):
    from stewart_pin.analysis.compare import compare

    s = BUILTIN["heave"].replace(duration=2.0)
    compare(s, ["smc", "pid"], out=tmp_path, workers=1)
    assert (tmp_path / "run-pid.npz").exists()
    mine = tmp_path / "notes.txt"
    mine.write_text("the user's own file")
    (tmp_path / ".comparison.json.x1y2").write_text("a temporary a killed run left")
    compare(s, ["smc"], out=tmp_path, workers=1)
    names = {p.name for p in tmp_path.iterdir()}
    assert "run-pid.npz" not in names and "run-smc.npz" in names  # the first run's stale file is gone
    assert mine.read_text() == "the user's own file" and ".comparison.json.x1y2" not in names
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert set(manifest["files"]) == names - {"manifest.json", "notes.txt"}


def test_the_csv_is_written_atomically(tmp_path):
    from stewart_pin.analysis.runs import run

    res = run(BUILTIN["heave"].replace(duration=2.0), "smc")
    out = tmp_path / "r.csv"
    out.write_text("old")
    res.to_csv(out)
    assert out.read_text().startswith("# stewart-pin") and [p.name for p in tmp_path.iterdir()] == ["r.csv"]


@pytest.mark.parametrize(
    "argv",
    [
        ["decompose", "--samples", "0"],
        ["view", "--seconds", "-1"],
        ["animate", "--fps", "0", "--html", "x.html"],
        ["compare", "--workers", "0"],
        ["sweep", "--workers", "0", "--param", "ksv_error=0"],
        ["sweep", "--monte-carlo", "-3", "--param", "ksv_error=0,1"],
        ["identify", "--samples", "8"],
    ],
)
def test_out_of_range_options_are_one_line_errors(argv, capsys, tmp_path, monkeypatch):
    from stewart_pin.analysis.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("stewart-pin: error: ") and "Traceback" not in err[0]


@pytest.mark.slow
def test_a_sweep_with_a_failing_run_and_a_corrupted_record_finishes_the_rest_and_exits_1(tmp_path, capsys):
    from stewart_pin.analysis.cli import main

    scen = tmp_path / "s.toml"
    scen.write_text('name = "s"\nduration = 2.0\n[motion]\nz = [{amplitude = 0.02, frequency = 0.5}]\n')
    out = tmp_path / "sweep"
    # 15 t of payload: the valve's 20 kN cannot hold it; the run is refused and recorded as failed
    argv = ["sweep", "--scenario", str(scen), "--controllers", "smc", "--param", "payload_mass=0,250,15000"]
    argv += ["--out", str(out), "--no-progress", "--workers", "2"]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "failed run" in err and "15000" in err and "actuator.K_sv" in err
    good = sorted((out / "runs").glob("*.json"))
    assert len(good) == 3
    ok = [p for p in good if json.loads(p.read_text())["status"] == "completed"]
    ok[0].write_text("{ truncated")
    assert main(argv) == 1  # the failed run is still failed; the corrupted record was recomputed
    err = capsys.readouterr().err
    assert "moved aside" in err and ok[0].name in err
    assert json.loads(ok[0].read_text())["status"] == "completed"


@pytest.mark.slow
def test_an_unreachable_dask_scheduler_is_a_one_line_error(capsys):
    pytest.importorskip("distributed")
    from stewart_pin.analysis.cli import main

    argv = ["sweep", "--scheduler", "tcp://127.0.0.1:9", "--param", "ksv_error=0", "--scenario", "heave"]
    assert main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot reach the Dask scheduler" in err[0]


@pytest.mark.slow
@pytest.mark.parametrize("signal_name", ["SIGTERM", "SIGKILL"])
def test_nothing_of_stewart_pin_view_is_left_5_s_after_the_command_is_killed(tmp_path, signal_name):
    import os
    import shutil
    import signal
    import subprocess
    import sys
    import time

    exe = shutil.which("stewart-pin") or str(Path(sys.executable).parent / "stewart-pin")
    cli = subprocess.Popen(
        [exe, "view", "--scenario", "heave", "--seconds", "600", "--no-progress"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        cwd=tmp_path,
    )
    line = cli.stdout.readline()
    assert "meshcat viewer at http://127.0.0.1:" in line, line
    children = Path(f"/proc/{cli.pid}/task/{cli.pid}/children").read_text().split()
    assert children, "the viewer's server is a child of the command"
    cli.send_signal(getattr(signal, signal_name))
    cli.wait(timeout=10)
    deadline = time.monotonic() + 5.0
    alive = set(children)
    while alive and time.monotonic() < deadline:
        alive = {
            p for p in alive if Path(f"/proc/{p}").exists() and Path(f"/proc/{p}/stat").read_text().split()[2] != "Z"
        }
        time.sleep(0.1)
    for p in alive:
        os.kill(int(p), signal.SIGKILL)
    assert not alive, f"left running 5 s after {signal_name}: {alive}"
