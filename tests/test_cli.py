"""The command line, run as a user would (console script in a subprocess) and in-process."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]


def _exe() -> list[str]:
    exe = shutil.which("stewart-pin")
    return [exe] if exe else [sys.executable, "-m", "stewart_pin.analysis.cli"]


def test_info_console_script_prints_the_model_summary(tmp_path):
    out = subprocess.run(
        [*_exe(), "info", "--json", str(tmp_path / "info.json")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert "moving mass            541.0 kg" in out.stdout
    assert "1.3714" in out.stdout
    data = json.loads((tmp_path / "info.json").read_text())
    assert data["total_moving_mass_kg"] == pytest.approx(541.0)
    assert data["single_axis_reach"]["z"][1] > 0.2  # a motion simulator heaves by more than 200 mm


def test_decompose_reports_every_identity_and_passes(tmp_path, capsys):
    path = tmp_path / "dec.json"
    assert main(["decompose", "--samples", "5", "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert len(data["identities"]) == 8 and all(c["passed"] for c in data["identities"])
    kinds = [c["kind"] for c in data["identities"]]
    assert kinds.count("definition") == 2 and kinds.count("evidence") == 6  # the closed-loop run's among them
    assert any("closed loop" in c["name"] for c in data["identities"] if c["kind"] == "evidence")
    budget = data["perturbation_budget"]
    # gravity dominates the perturbation of a platform carrying 400 kg; every part is reported
    assert budget["gravity"] > budget["coriolis"] and set(budget) >= {"inertia", "coupling", "friction", "total"}
    assert "FAIL" not in capsys.readouterr().out


def test_bad_urdf_gives_a_clear_error_and_exit_status(tmp_path, capsys):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot>")
    assert main(["--urdf", str(bad), "info"]) == 2
    assert "not well-formed XML" in capsys.readouterr().err


def test_readme_python_usage_runs(tmp_path, monkeypatch):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    usage = text[text.index("## Usage\n") : text.index("\n## ", text.index("## Usage\n") + 1)]
    blocks = [b.split("```", 1)[0] for b in usage.split("```python\n")[1:]]  # the other sections' have their tests
    assert len(blocks) == 2
    monkeypatch.chdir(tmp_path)
    env: dict = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), env)
    assert (tmp_path / "my_platform.urdf").is_file()
    assert abs(env["q_back"] - env["q"]).max() < 1e-10
    assert env["c"].metrics["smc-fan"]["rms_error_m"] < env["c"].metrics["smc"]["rms_error_m"]
    assert (tmp_path / "out" / "paper" / "report.md").is_file()


def test_main_job_the_paper_comparison_with_no_arguments(tmp_path):
    out = subprocess.run([*_exe(), "compare"], capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "smc-fan" in out.stdout and "RMS e [mm]" in out.stdout
    folder = tmp_path / "stewart-pin-out" / "paper"
    data = json.loads((folder / "comparison.json").read_text())
    assert set(data["controllers"]) == {"smc", "smc-fan-paper", "smc-fan", "smc-eso", "ctc", "pid"}
    assert (folder / "report.html").is_file() and (folder / "report.md").is_file()


def test_urdf_command_writes_a_user_geometry(tmp_path, capsys):
    out = tmp_path / "mine.urdf"
    assert main(["urdf", "--out", str(out), "--set", "base_radius=1.2", "--set", "payload_mass=350"]) == 0
    capsys.readouterr()
    import stewart_pin as sp

    p = sp.StewartPlatform.from_urdf(out)
    assert p.total_moving_mass == pytest.approx(150 + 350 + 6 * 23.5)
    assert abs(p.kinematics.base_joints[0, 0] ** 2 + p.kinematics.base_joints[0, 1] ** 2 - 1.44) < 1e-12
    for argv, message in (
        (["--set", "radius=1"], "unknown geometry field"),
        (["--set", "base_radius=-1"], "base_radius"),
        (["--set", "base_radius=wide"], "not a number"),
    ):
        assert main(["urdf", "--out", str(out), *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("stewart-pin: error: ") and message in err[0]


def test_usage_errors_are_one_line_with_status_2_too(capsys):
    from stewart_pin.analysis.cli import main

    for argv in (["nope"], ["compare", "--workers", "two"], ["compare", "--contr", "smc"], ["sweep", "--param", "x"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("stewart-pin: error: "), (argv, err)


def test_every_package_error_is_one_line_with_status_2(tmp_path, capsys):
    from stewart_pin.analysis.cli import main

    cases = [
        ["compare", "--controllers", "nope", "--out", str(tmp_path / "a")],  # control layer's error
        ["compare", "--controllers", "../../x", "--out", str(tmp_path / "b")],  # a name that would escape
        ["compare", "--controllers", "pid", "--json", str(tmp_path / "missing" / "x.json")],  # checked before running
    ]
    for argv in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("stewart-pin: error: "), err
        assert "Traceback" not in err[0] and not err[0].startswith('stewart-pin: error: "')
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    assert not list(tmp_path.parent.glob("x"))


def test_version_and_module_entry_point(tmp_path):
    import subprocess
    import sys

    import stewart_pin

    # from outside the checkout: inside it, the source folder stewart_pin/ (without the mapped
    # control/ and analysis/) would shadow the installed package on python -m's path
    out = subprocess.run(
        [sys.executable, "-m", "stewart_pin", "--version"], capture_output=True, text=True, cwd=tmp_path
    )
    assert out.returncode == 0 and out.stdout.strip() == f"stewart-pin {stewart_pin.__version__}"


def test_every_command_takes_the_users_urdf(tmp_path, capsys):
    import hashlib

    from stewart_pin.analysis.cli import main

    urdf = tmp_path / "mine.urdf"
    assert main(["urdf", "--out", str(urdf), "--set", "base_radius=1.2", "--set", "rod_mass=12"]) == 0
    capsys.readouterr()
    assert main(["info", "--urdf", str(urdf)]) == 0  # after the subcommand
    assert str(urdf) in capsys.readouterr().out  # the user's platform, not the packaged one
    scenario = tmp_path / "short.toml"
    scenario.write_text('name = "short"\nduration = 2.0\n[motion]\nz = [{amplitude = 0.03, frequency = 0.5}]\n')
    tables = {}
    for label, extra in (("mine", ["--urdf", str(urdf)]), ("reference", [])):
        out = tmp_path / label
        argv = ["compare", "--scenario", str(scenario), "--controllers", "smc-fan", "--out", str(out)]
        assert main([*argv, "--no-animation", "--no-progress", *extra]) == 0
        tables[label] = json.loads((out / "comparison.json").read_text())
    capsys.readouterr()
    mine, ref = tables["mine"], tables["reference"]
    assert mine["rig"]["source"] == {
        "kind": "urdf",
        "file": "mine.urdf",
        "sha256": hashlib.sha256(urdf.read_bytes()).hexdigest(),
    }
    assert ref["rig"]["source"]["kind"] == "geometry" and mine["rig"]["fingerprint"] != ref["rig"]["fingerprint"]
    a, b = mine["controllers"]["smc-fan"]["rms_error_m"], ref["controllers"]["smc-fan"]["rms_error_m"]
    assert abs(a - b) > 1e-3 * b  # another platform, other results
    for argv in (
        ["compare", "--urdf", "/nonexistent.urdf"],
        ["--urdf", "/nonexistent.urdf", "sweep", "--param", "ksv_error=0,0.1"],
        ["animate", "--urdf", "/nonexistent.urdf", "--html", str(tmp_path / "x.html")],
        ["view", "--urdf", "/nonexistent.urdf"],
        ["info", "--urdf", "/nonexistent.urdf"],
        ["decompose", "--urdf", "/nonexistent.urdf"],
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("stewart-pin: error: ") and "nonexistent" in err[0], err


def test_the_console_script_returns_mains_status_and_freezes_what_is_left_for_the_exit(monkeypatch, capsys):
    """``console_main`` is ``main`` between two ``gc.freeze()`` (the collector need not scan what lives as long
    as the process); the status is main's. Only the console script does it: ``main`` leaves the collector alone."""
    import gc

    from stewart_pin.analysis.cli import console_main

    monkeypatch.setattr(sys, "argv", ["stewart-pin", "info", "--rig", "nope"])
    before = gc.get_freeze_count()
    try:
        assert main(["info", "--rig", "nope"]) == 2 and gc.get_freeze_count() == before
        assert console_main() == 2
        assert gc.get_freeze_count() > before
    finally:
        gc.unfreeze()
    assert "stewart-pin: error" in capsys.readouterr().err


def test_plant_duration_and_period_are_changed_for_one_command_without_editing_the_scenario(tmp_path, capsys):
    # the bench hexapod's scenario file names the linear plant, 10 s at 10 ms; the comparison JSON
    # says what ran, and the metrics' transient stays within the shorter run's first half
    out, js = tmp_path / "bench", tmp_path / "bench.json"
    zoo = str(ROOT / "tests" / "zoo" / "bench.toml")
    argv = ["compare", "--scenario", zoo, "--plant", "hydraulic", "--duration", "0.6", "--dt", "0.005",
            "--controllers", "pid", "--no-animation", "--no-progress", "--out", str(out), "--json", str(js)]  # fmt: skip
    assert main(argv) == 0
    ran = json.loads(js.read_text())["scenario"]
    assert (ran["plant"], ran["duration"], ran["dt"], ran["transient"]) == ("hydraulic", 0.6, 0.005, 0.3)
    (record,) = json.loads(js.read_text())["controllers"].values()
    assert record["status"] == "completed"
    capsys.readouterr()
    # the scenario itself is unchanged, and sweep, animate and view take the same options
    assert load_scenario(zoo).plant == "linear" and load_scenario(zoo).duration == 10.0
    for cmd in (["sweep"], ["animate", "--html", "x.html"], ["view"]):
        args = build_parser().parse_args([*cmd, "--plant", "hydraulic", "--duration", "2", "--dt", "0.02"])
        assert (args.plant, args.duration, args.dt) == ("hydraulic", 2.0, 0.02), cmd
    # a period outside the range, or a run that is not a whole number of periods: one line, naming it
    for bad, field in (
        (["--dt", "1"], "dt"),
        (["--duration", "0.015"], "duration"),
        (["--duration", "-1"], "--duration"),
    ):
        assert main(["compare", *bad, "--out", str(tmp_path / "no")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and field in err[0], err
    assert not (tmp_path / "no").exists()


def test_info_of_a_scenario_sizes_its_own_rig_payload_plant_and_motion_as_compare_does(tmp_path, capsys):
    from stewart_pin.analysis.runs import build

    js = tmp_path / "info.json"
    assert main(["info", "--scenario", "paper", "--plant", "hydraulic", "--json", str(js)]) == 0
    out = capsys.readouterr().out
    info = json.loads(js.read_text())
    # the lines compare prints before its runs, word for word: here the reference valve's rated flow
    said = build(load_scenario("paper").replace(plant="hydraulic")).warnings
    assert info["warnings"] == list(said) and any(w.startswith("hydraulics.rated_flow") for w in said)
    assert all(w in out for w in said)
    assert info["scenario"] == {"name": "paper", "plant": "hydraulic", "payload_mass_kg": 250.0}
    # a scenario file's rig: its geometry, payload, actuator and hydraulics, not the reference's
    cockpit = load_scenario(ROOT / "tests" / "zoo" / "cockpit.toml")
    assert main(["info", "--scenario", str(ROOT / "tests" / "zoo" / "cockpit.toml"), "--json", str(js)]) == 0
    info = json.loads(js.read_text())
    own = cockpit.rig.platform(cockpit.payload_mass)
    assert info["total_moving_mass_kg"] == pytest.approx(own.total_moving_mass, rel=1e-12)
    assert info["sizing"] == cockpit.rig.summary(platform=own).to_dict()
    assert "rig 'cockpit' of scenario 'cockpit'" in capsys.readouterr().out
