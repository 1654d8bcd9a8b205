"""The plant as an FMI 2.0 co-simulation FMU: pythonfmu builds it, fmpy runs it like any FMI tool.

The FMU holds each communication step's commands as the simulator holds a control period's, and
takes the plant's own RK4 steps, so under the commands a ``simulate()`` run recorded it gives the
same leg lengths. Measured: equal to 7e-16 m over 2 s on both plants (the tolerance, 1e-9 m, is
the issue's; a larger difference would mean the FMU does not integrate what the package does).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")

from stewart_pin.analysis.cli import main  # noqa: E402
from stewart_pin.analysis.fmu import FMUError, build_fmu  # noqa: E402
from stewart_pin.analysis.runs import run  # noqa: E402
from stewart_pin.analysis.scenario import load_scenario  # noqa: E402

from stewart_pin import write_urdf  # noqa: E402
from stewart_pin.model.geometry import StewartGeometry  # noqa: E402

POSE = ("x", "y", "z", "roll", "pitch", "yaw")


def _replay(fmu: Path, res, dt: float, **kw):  # noqa: ANN001, ANN003, ANN202
    """fmpy's co-simulation of ``fmu`` under ``res.u``, started at rest at ``res``'s first pose."""
    n = len(res.t)
    inp = np.zeros(n, dtype=[("time", float)] + [(f"u{i}", float) for i in range(1, 7)])
    inp["time"] = res.t
    for i in range(6):
        inp[f"u{i + 1}"] = res.u[:, i]
    out = fmpy.simulate_fmu(
        str(fmu),
        start_time=0.0,
        stop_time=float(res.t[-1]),
        step_size=dt,
        output_interval=dt,
        input=inp,
        start_values={f"{a}0": float(res.q[0, j]) for j, a in enumerate(POSE)},
        output=[f"l{i}" for i in range(1, 7)] + list(POSE),
        **kw,
    )
    return np.stack([out[f"l{i}"] for i in range(1, 7)], axis=1), np.stack([out[a] for a in POSE], axis=1)


@pytest.mark.parametrize("plant", ["linear", "hydraulic"])
def test_fmpy_runs_the_fmu_to_the_same_legs_as_simulate_under_recorded_commands(tmp_path, plant):
    s = load_scenario("paper").replace(duration=2.0, plant=plant)
    res = run(s, "pid")  # a closed-loop run; its commands are the recorded sequence
    lengths, pose = _replay(build_fmu(s, tmp_path / "plant.fmu"), res, s.dt)
    assert lengths.shape == res.l.shape
    assert np.abs(lengths - res.l).max() < 1e-9
    assert np.abs(pose - res.q).max() < 1e-9
    assert np.ptp(res.l, axis=0).min() > 1e-3  # the legs moved: the agreement is not two rests


def test_a_urdf_rig_is_packed_with_its_file_and_keeps_its_payload_and_errors(tmp_path):
    urdf = write_urdf(tmp_path / "big.urdf", StewartGeometry(base_radius=0.9, platform_radius=0.6, payload_mass=80.0))
    (tmp_path / "big.toml").write_text(
        f'name = "big"\nurdf = "{urdf.name}"\nplant = "linear"\nksv_error = 0.1\nduration = 1.0\ntransient = 0.2\n'
    )
    s = load_scenario(tmp_path / "big.toml")
    fmu = build_fmu(s, tmp_path / "big.fmu")
    names = zipfile.ZipFile(fmu).namelist()
    assert "resources/big.urdf" in names and "resources/plant.toml" in names
    res = run(s, "pid")
    lengths, _ = _replay(fmu, res, s.dt)
    assert np.abs(lengths - res.l).max() < 1e-9
    # the K_sv error is in the FMU: the same commands on the nominal machine move the legs elsewhere
    nominal = build_fmu(s.replace(ksv_error=0.0), tmp_path / "nominal.fmu")
    assert np.abs(_replay(nominal, res, s.dt)[0] - res.l).max() > 1e-5


def test_the_model_description_names_every_variable_with_its_unit(tmp_path):
    md = fmpy.read_model_description(str(build_fmu(load_scenario("paper"), tmp_path / "p.fmu")))
    by = {v.name: v for v in md.modelVariables}
    assert [n for n in by if by[n].causality == "input"] == [f"u{i}" for i in range(1, 7)]
    outputs = {n for n in by if by[n].causality == "output"}
    assert outputs == {f"l{i}" for i in range(1, 7)} | {f"ld{i}" for i in range(1, 7)} | set(POSE)
    assert {n for n in by if by[n].causality == "parameter"} == {f"{a}0" for a in POSE}
    assert "[V]" in by["u1"].description and "[m/s]" in by["ld3"].description and "[rad]" in by["yaw0"].description
    assert float(by["z0"].start) > 0.1  # the start pose defaults to the rig's home, not zero


def test_a_step_the_plant_refuses_ends_the_run_there_with_the_plants_message(tmp_path):
    """doStep reports the failure (fmi2Discard, terminated); fmpy keeps the run up to the last good step."""
    s = load_scenario("paper").replace(duration=3.0, transient=0.5, plant="linear")
    res = run(s, "pid")
    res.u[:] = 10.0  # every valve wide open: the legs run out of their stroke
    messages: list[bytes] = []
    lengths, _ = _replay(
        build_fmu(s, tmp_path / "p.fmu"), res, s.dt, debug_logging=True, logger=lambda *a: messages.append(a[-1])
    )
    assert 2 <= len(lengths) < len(res.t) // 2  # stopped early, the steps before it kept
    assert lengths.max() <= 1.63  # the last kept lengths are inside the reference rig's stroke (1.12-1.62 m)
    assert any(b"outside the stroke" in m for m in messages), messages


def test_a_scenario_with_more_than_the_plant_is_refused():
    with pytest.raises(FMUError, match="arm"):
        build_fmu(load_scenario("arm"), "unused.fmu")


def test_the_command_writes_an_fmu_and_refuses_another_suffix(tmp_path, capsys):
    assert main(["fmu", "--out", str(tmp_path / "p.fmu"), "--plant", "hydraulic"]) == 0
    out = capsys.readouterr().out
    assert "hydraulic plant" in out and "u1..u6 [V]" in out
    assert zipfile.is_zipfile(tmp_path / "p.fmu")
    assert main(["fmu", "--out", str(tmp_path / "p.zip")]) == 2
    assert "ends in .fmu" in capsys.readouterr().err


def test_the_docs_fmu_snippet_runs_on_the_fmu_the_command_writes(tmp_path, monkeypatch):
    text = (Path(__file__).resolve().parents[1] / "docs" / "interop.md").read_text(encoding="utf-8")
    section = text[text.index("## An FMU for Simulink") :]
    snippet = section.split("```python\n", 1)[1].split("\n```", 1)[0]
    monkeypatch.chdir(tmp_path)
    assert main(["fmu", "--out", "plant.fmu", "--plant", "hydraulic"]) == 0
    env: dict = {}
    exec(compile(snippet, "docs/interop.md", "exec"), env)
    result, res = env["result"], env["res"]
    assert len(result) == len(res.t) and np.abs(result["l1"] - res.l[:, 0]).max() < 1e-9
