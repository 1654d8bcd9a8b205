"""What a notebook or a terminal shows: short reprs, the usage for a bare command, no progress spam in a log."""

from __future__ import annotations

import subprocess
import sys

from stewart_pin.analysis import compare, load_scenario
from stewart_pin.analysis.cli import main

import stewart_pin as sp


def test_reprs_are_one_line_and_say_what_the_object_is():
    p = sp.StewartPlatform.from_urdf()
    assert repr(p) == "StewartPlatform(stewart_platform.urdf: moving mass 541.0 kg, stroke [1.120, 1.620] m)"
    summary = sp.Rig(name="mine").summary()
    assert repr(summary) == summary.text() and summary._repr_html_().startswith("<pre>rig mine")
    c = compare(load_scenario("paper").replace(duration=1.5, transient=0.5), ["smc", "pid"], workers=1)
    assert repr(c).startswith("Comparison(scenario 'paper' on rig 'reference': smc ") and len(repr(c)) < 200
    assert "<pre>controller" in c._repr_html_()
    r = c.results["pid"]
    assert repr(r) == "SimulationResult(pid on the linear plant: 150 samples, 0-1.49 s, completed)"


def test_a_bare_command_prints_the_usage(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: stewart-pin") and "compare" in err and "design" in err


def test_progress_bars_stay_off_a_log_and_the_wrote_line_names_the_runs(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "stewart_pin", "compare", "--scenario", "heave", "--controllers", "smc,pid",
         "--out", str(tmp_path / "o"), "--no-animation"],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,  # not the checkout: the installed package
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "\r" not in out.stderr and len(out.stderr) < 2000, out.stderr[:500]  # stderr is a pipe, not a terminal
    wrote = [line for line in out.stdout.splitlines() if line.startswith("wrote ")]
    assert wrote and "run-smc.npz" in wrote[0] and "run-pid.npz" in wrote[0]


def test_the_urdf_command_lists_its_fields_with_units_and_takes_no_platform(capsys, tmp_path):
    import pytest

    with pytest.raises(SystemExit):
        main(["urdf", "--help"])
    out = " ".join(capsys.readouterr().out.split())  # the help's line wrapping undone
    assert "--urdf" not in out and "--mjcf" not in out
    assert "base_radius [m] = 1" in out and "base_pair_angle [rad] = 0.3491" in out and "payload_mass [kg] = 250" in out
    assert main(["--urdf", "x.urdf", "urdf", "--out", str(tmp_path / "y.urdf")]) == 2
    assert "reads none" in capsys.readouterr().err and not (tmp_path / "y.urdf").exists()
