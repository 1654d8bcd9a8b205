"""MJCF input: the reference platform written as MJCF reads back, through Pinocchio's parser, as the URDF model."""

from __future__ import annotations

import numpy as np
import pytest

import stewart_pin as sp
from stewart_pin.errors import URDFError
from stewart_pin.model.mjcf_writer import write_mjcf


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    path = write_mjcf(tmp_path_factory.mktemp("mjcf") / "reference.xml")
    return sp.StewartPlatform.from_urdf(), sp.StewartPlatform.from_mjcf(path), path


def test_the_file_is_mjcf_with_six_connect_closures(pair):
    import xml.etree.ElementTree as ET

    root = ET.parse(pair[2]).getroot()
    assert root.tag == "mujoco" and len(root.findall("./equality/connect")) == 6
    assert len(root.findall(".//freejoint")) == 1 and len(root.findall(".//joint[@type='slide']")) == 6


def test_mjcf_model_equals_the_urdf_model(pair, rng):
    """M, C, G, J of the task space and M~, C~, G~ of the cylinder space, 30 random states, to 1e-10 relative."""
    urdf, mjcf, _ = pair
    np.testing.assert_allclose(mjcf.stroke_limits, urdf.stroke_limits, atol=1e-12)
    assert mjcf.total_moving_mass == pytest.approx(urdf.total_moving_mass, rel=1e-14)
    worst = 0.0
    for _ in range(30):
        q = urdf.home_pose + rng.normal(0.0, [0.03, 0.03, 0.03, 0.05, 0.05, 0.05])
        qd = rng.normal(0.0, 0.2, 6)
        a, b = urdf.task_space_dynamics(q, qd), mjcf.task_space_dynamics(q, qd)
        c, d = urdf.cylinder_space_dynamics(q, qd), mjcf.cylinder_space_dynamics(q, qd)
        for x, y in ((a.M, b.M), (a.C, b.C), (a.G, b.G), (a.J, b.J), (c.M, d.M), (c.C, d.C), (c.G, d.G)):
            worst = max(worst, float(np.abs(x - y).max() / np.abs(x).max()))
    assert worst < 1e-10, worst  # measured 2.4e-15: the same model up to round-off in the written decimals


def test_an_mjcf_rig_runs_and_names_its_file(pair):
    from stewart_pin.analysis.compare import compare
    from stewart_pin.analysis.scenario import BUILTIN

    rig = sp.Rig(name="from-mjcf", mjcf=pair[2])
    c = compare(BUILTIN["heave"].replace(duration=2.0, rig=rig), ["smc-fan"], workers=1)
    ref = compare(BUILTIN["heave"].replace(duration=2.0), ["smc-fan"], workers=1)
    assert c.to_json()["rig"]["source"]["kind"] == "mjcf" and c.to_json()["rig"]["source"]["file"] == "reference.xml"
    # the same mechanism: the same closed loop, up to the round-off of the written file
    a, b = c.metrics["smc-fan"]["rms_error_m"], ref.metrics["smc-fan"]["rms_error_m"]
    assert a == pytest.approx(b, rel=1e-6)


def _broken(tmp_path, path, old, new, name, count=1):
    text = path.read_text()
    assert old in text
    out = tmp_path / name
    out.write_text(text.replace(old, new, count))
    return out


def test_unsupported_or_broken_mjcf_is_refused_clearly(pair, tmp_path):
    path = pair[2]
    root_text = path.read_text()
    first_connect = root_text[root_text.index("<connect") : root_text.index("/>", root_text.index("<connect")) + 2]
    cases = [
        (_broken(tmp_path, path, first_connect, "", "five.xml"), "six <connect> closures"),
        (_broken(tmp_path, path, 'type="slide"', 'type="ball"', "ball.xml"), "JointModelSpherical is not supported"),
        (tmp_path / "missing.xml", "no such file"),
    ]
    bad_xml = tmp_path / "bad.xml"
    bad_xml.write_text("<mujoco><worldbody><body name='a'>")
    cases.append((bad_xml, "not well-formed XML"))  # refused by the package before Pinocchio sees it
    for f, message in cases:
        with pytest.raises(sp.URDFError, match=message):
            sp.StewartPlatform.from_mjcf(f)


def test_the_cli_takes_mjcf(pair, capsys):
    from stewart_pin.analysis.cli import main

    assert main(["info", "--mjcf", str(pair[2])]) == 0
    assert "reference.xml" in capsys.readouterr().out
    assert main(["--mjcf", "/nonexistent.xml", "info"]) == 2
    assert main(["info", "--mjcf", str(pair[2]), "--urdf", str(pair[2])]) == 2


def test_both_layouts_read_back_to_the_same_dynamics_and_a_misplaced_top_level_body_is_refused(tmp_path):
    top = sp.StewartPlatform.from_mjcf(write_mjcf(tmp_path / "top.xml"))
    nested = sp.StewartPlatform.from_mjcf(write_mjcf(tmp_path / "nested.xml", free_body_at_top=False))
    q, qd = top.home_pose + 0.01, np.full(6, 0.1)
    a, b = top.cylinder_space_dynamics(q, qd), nested.cylinder_space_dynamics(q, qd)
    np.testing.assert_array_equal(a.M, b.M)  # the same tree once nested: the same numbers
    np.testing.assert_array_equal(a.G, b.G)
    text = (tmp_path / "top.xml").read_text()
    moved = tmp_path / "moved.xml"
    moved.write_text(text.replace('<body name="base">', '<body name="base" pos="0 0 0.1">', 1))
    with pytest.raises(URDFError, match="at the world's origin"):
        sp.StewartPlatform.from_mjcf(moved)
    bound = tmp_path / "bound.xml"
    bound.write_text(text.replace('<freejoint name="platform_joint"/>', "", 1))
    with pytest.raises(URDFError, match="must be free"):
        sp.StewartPlatform.from_mjcf(bound)
