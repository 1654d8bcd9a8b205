"""The reference URDF, its generator, and the loader's refusals."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import stewart_pin as sp
from stewart_pin.model.urdf_loader import parse_urdf

REPO = Path(__file__).resolve().parents[1]


def test_committed_urdf_is_what_the_generator_writes():
    committed = (REPO / "urdf" / "stewart_platform.urdf").read_text(encoding="utf-8")
    assert committed == sp.generate_urdf(), "regenerate with stewart_pin.write_urdf('urdf/stewart_platform.urdf')"


def test_packaged_urdf_is_found_through_importlib_resources(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # never relative to the working directory
    p = sp.reference_urdf_path()
    assert p.is_file() and p.read_text() == sp.generate_urdf()
    platform = sp.StewartPlatform.from_urdf()
    assert platform.urdf_path == p.resolve()
    assert platform.model.nq == 25 and platform.model.nv == 24


def test_reference_platform_summary(platform):
    np.testing.assert_allclose(platform.home_pose, [0, 0, 1.2, 0, 0, 0], atol=1e-14)
    assert platform.home_pose.shape == (6,)
    np.testing.assert_array_equal(platform.stroke_limits, np.tile([1.12, 1.62], (6, 1)))
    # 150 kg platform + 250 kg payload + 6 legs of 23.5 kg, all in the Pinocchio model
    assert platform.total_moving_mass == pytest.approx(541.0, abs=1e-9)
    masses = platform.body_masses()
    assert masses["platform"] == pytest.approx(400.0) and masses["leg3_rod"] == pytest.approx(8.0)


def test_user_geometry_round_trips_through_a_file(tmp_path):
    g = sp.StewartGeometry(
        base_radius=1.2,
        platform_radius=0.5,
        home_height=1.3,
        payload_mass=100.0,
        stroke_min=1.2,
        stroke_max=1.8,
        rod_length=1.0,
    )
    path = sp.write_urdf(tmp_path / "mine.urdf", g)
    p = sp.StewartPlatform.from_urdf(path)
    np.testing.assert_allclose(p.home_pose, g.home_pose, atol=1e-12)
    np.testing.assert_allclose(p.kinematics.base_joints, g.base_joints(), atol=1e-15)
    np.testing.assert_allclose(p.leg_lengths(p.home_pose), g.home_leg_length, atol=1e-12)
    assert p.total_moving_mass == pytest.approx(g.moving_mass + 6 * g.leg_mass)
    q = sp.StewartPlatform.from_geometry(g)
    assert q.total_moving_mass == pytest.approx(p.total_moving_mass)


def _reference_text() -> str:
    return sp.generate_urdf()


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.urdf"
    p.write_text(text)
    return p


def test_missing_loop_closure_is_refused(tmp_path):
    text = re.sub(r'  <loop_joint name="leg4_spherical".*?</loop_joint>\n', "", _reference_text(), flags=re.S)
    with pytest.raises(sp.URDFError, match="six spherical loop closures, found 5") as info:
        sp.StewartPlatform.from_urdf(_write(tmp_path, text))
    assert info.value.file.endswith("bad.urdf") and info.value.element == "loop_joint"


def test_loop_closure_naming_a_missing_link_is_refused(tmp_path):
    text = _reference_text().replace('<link1 link="leg2_rod"', '<link1 link="leg2_piston"')
    with pytest.raises(sp.URDFError, match="'leg2_piston', which does not exist") as info:
        sp.StewartPlatform.from_urdf(_write(tmp_path, text))
    assert "leg2_spherical" in info.value.element


def test_joint_naming_a_missing_link_is_refused(tmp_path):
    text = _reference_text().replace('<parent link="leg5_cross"/>', '<parent link="leg5_crosss"/>')
    with pytest.raises(sp.URDFError, match="leg5_crosss"):
        sp.StewartPlatform.from_urdf(_write(tmp_path, text))


def test_malformed_xml_is_refused(tmp_path):
    text = _reference_text().replace("</robot>", "")
    with pytest.raises(sp.URDFError, match="not well-formed XML"):
        sp.StewartPlatform.from_urdf(_write(tmp_path, text))


def test_external_entity_is_refused_and_never_resolved(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET")
    text = (
        _reference_text()
        .replace(
            '<?xml version="1.0"?>\n',
            f'<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY xxe SYSTEM "file://{secret}">]>\n',
        )
        .replace('<robot name="stewart_platform">', '<robot name="&xxe;">')
    )
    with pytest.raises(sp.UnsafeURDFError, match="entities") as info:
        sp.StewartPlatform.from_urdf(_write(tmp_path, text))
    assert "TOP-SECRET" not in str(info.value)
    assert isinstance(info.value, sp.URDFError) and isinstance(info.value, ValueError)


def test_missing_file_is_a_urdf_error(tmp_path):
    with pytest.raises(sp.URDFError, match="cannot read"):
        sp.StewartPlatform.from_urdf(tmp_path / "nope.urdf")


def test_leg_with_wrong_joint_axis_is_refused():
    text = _reference_text().replace(
        '<child link="leg1_rod"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>',
        '<child link="leg1_rod"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>\n    <axis xyz="0 1 0"/>',
    )
    with pytest.raises(sp.URDFError, match="axis must be"):
        parse_urdf(text)


def test_yourdfpy_validates_the_tree():
    yourdfpy = pytest.importorskip("yourdfpy")
    import io

    u = yourdfpy.URDF.load(io.StringIO(_reference_text()), build_scene_graph=False, load_meshes=False)
    assert u.validate()
    assert len(u.robot.links) == 1 + 1 + 18 + 2  # world, base, legs, platform, payload


def _example_robot_data_urdf(relative: str) -> Path:
    from importlib.metadata import distribution

    root = Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return root / relative


def test_a_real_serial_robot_urdf_is_refused_with_a_clear_reason():
    # example-robot-data ships real robot descriptions: a UR5 is well-formed and safe, but no 6-UPS platform
    path = _example_robot_data_urdf("ur_description/urdf/ur5_robot.urdf")
    assert path.is_file()
    with pytest.raises(sp.URDFError, match="six spherical loop closures, found 0") as info:
        sp.StewartPlatform.from_urdf(path)
    assert info.value.file == str(path)


# ------------------------------------------------------------------ physically impossible bodies, other encodings
@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('<mass value="8.0"/>', '<mass value="-8.0"/>', "mass must be a finite number in"),
        ('<mass value="8.0"/>', '<mass value="nan"/>', "mass must be a finite number in"),
        ('<mass value="8.0"/>', '<mass value="heavy"/>', "mass must be a finite number in"),
        ('izz="0.0025000000000000005"', 'izz="5.0"', "triangle inequality"),
        ('ixy="0" ixz="0" iyy="0.54125"', 'ixy="3" ixz="0" iyy="0.54125"', "not positive semi-definite"),
        ('izz="0.0025000000000000005"', 'izz="inf"', "inertia entries must be finite"),
    ],
)
def test_physically_impossible_bodies_are_refused(old, new, message):
    from stewart_pin.model.urdf_loader import parse_urdf
    from stewart_pin.model.urdf_writer import generate_urdf

    text = generate_urdf()
    assert old in text
    with pytest.raises(sp.URDFError, match=message) as exc:
        parse_urdf(text.replace(old, new, 1), "bad.urdf")
    assert "leg1_rod" in str(exc.value)  # the message names the body


def test_other_encodings_are_refused_before_any_parser_expands_anything():
    from stewart_pin.model.urdf_loader import parse_urdf
    from stewart_pin.model.urdf_writer import generate_urdf

    text = generate_urdf()
    evil = text.replace(
        '<?xml version="1.0"?>', '<?xml version="1.0" encoding="UTF-16"?>\n<!DOCTYPE r [<!ENTITY e "x">]>'
    )
    for data in (evil.encode("utf-16"), text.encode("utf-16"), text.encode("latin-1") + "é".encode("latin-1")):
        with pytest.raises(sp.URDFError, match="UTF-8|DOCTYPE"):
            parse_urdf(data, "enc.urdf")
    # an internal entity in UTF-8 is refused by the parser itself too, not only by the byte check
    from stewart_pin.model import urdf_loader

    with pytest.raises(sp.UnsafeURDFError):
        urdf_loader.read_urdf_text(text.replace("<robot", '<!DOCTYPE robot [<!ENTITY a "b">]>\n<robot', 1))
