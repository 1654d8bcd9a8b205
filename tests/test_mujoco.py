"""The MJCF the package writes loads in MuJoCo, and MuJoCo agrees with the package's static leg load.

A cross-engine check, not a self-consistency one: MuJoCo builds its own model from the file,
closes the loops with its own (soft) equality constraints and solves its own dynamics.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import stewart_pin as sp  # noqa: E402
from stewart_pin.model.mjcf_writer import write_mjcf  # noqa: E402

#: Tight constraints: time constant 2 ms, impedance 0.9999 (MuJoCo's default 0.02 s, 0.9-0.95 lets a
#: loaded platform sag at several percent of g).
SOLREF = (0.002, 1.0)
SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


def _model(path):  # noqa: ANN001, ANN202
    m = mujoco.MjModel.from_xml_path(str(path))
    m.eq_solref[:] = SOLREF
    m.eq_solimp[:] = SOLIMP
    return m


def test_mujoco_loads_the_written_file_assembled_with_its_six_loops_closed(tmp_path):
    m = _model(write_mjcf(tmp_path / "p.xml"))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert m.nq == 7 + 6 * 3 and m.neq == 6  # the platform's free joint, three joints per leg, six connects
    assert m.body("platform").parentid[0] == 0  # a child of the world, as MuJoCo wants of a free body
    assert float(np.abs(d.efc_pos).max()) < 1e-12  # assembled at home: every loop closed at qpos0


def test_the_nested_flavour_is_the_one_mujoco_refuses(tmp_path):
    with pytest.raises(ValueError, match="free joint"):
        mujoco.MjModel.from_xml_path(str(write_mjcf(tmp_path / "n.xml", free_body_at_top=False)))


@pytest.mark.parametrize("payload", [0.0, 250.0, 400.0])
def test_mujoco_holds_the_platform_still_under_the_packages_static_leg_forces(tmp_path, payload):
    """Eq. 19's G~ as slide-joint forces: MuJoCo's platform stays put (it falls at g without them).

    The residual is MuJoCo's constraint softness (impedance 0.9999): below 1e-3 of the fall.
    """
    g = sp.StewartGeometry(payload_mass=payload)
    platform = sp.StewartPlatform.from_geometry(g)
    m = _model(write_mjcf(tmp_path / "p.xml", g))
    m.opt.gravity[:] = [0.0, 0.0, -platform.gravity]
    d = mujoco.MjData(m)
    slides = [m.joint(f"leg{i + 1}_prismatic").dofadr[0] for i in range(6)]
    free = m.joint("platform_joint").dofadr[0]
    G = platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6)).G
    acc = {}
    for name, f in (("none", np.zeros(6)), ("G", G), ("G x 1.01", 1.01 * G)):
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[slides] = f
        mujoco.mj_forward(m, d)
        acc[name] = np.abs(d.qacc[free : free + 6]).max()
    assert acc["none"] > 0.9 * platform.gravity  # without the legs' forces it falls
    assert acc["G"] < 1e-3 * acc["none"]
    assert acc["G x 1.01"] > 5 * acc["G"]  # 1 % too much force shows: the check can fail
