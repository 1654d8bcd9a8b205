"""A robot arm on the platform (``[arm]``): its load is the appended model's, still it is a rigid payload, it moves Psi.

The arm is example-robot-data's UR10 (a real robot description). The exact references:
``crba`` and ``rnea`` of the platform's tree with the arm appended to the platform body
(``pinocchio.appendModel``), its joints prescribed (the rows of the reduced equation that
belong to the platform); and, for a still arm, the platform's tree carrying the arm's
composite inertia as one rigid body on the platform joint.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from stewart_pin.analysis.animation import export_html
from stewart_pin.analysis.arm import arm_urdf
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.runs import build, run
from stewart_pin.analysis.scenario import BUILTIN, ScenarioError, load_scenario, scenario_to_toml
from test_animation import _open, browser  # noqa: F401  (the module's browser fixture)

from stewart_pin.simulation.plants import ArmPlant, LinearPlant
from stewart_pin.simulation.trajectory import JointMotion

SPEC = BUILTIN["arm"].arm


@pytest.fixture(scope="module")
def setup():
    return build(BUILTIN["arm"])


def _state(platform, seed=0):
    rng = np.random.default_rng(seed)
    q = platform.home_pose + rng.uniform(-1, 1, 6) * [0.03, 0.03, 0.03, 0.04, 0.04, 0.04]
    return platform.state(q, rng.normal(scale=0.2, size=6))


def _appended(platform, arm):
    """The platform's tree with the arm appended to the platform body (frame names prefixed: they clash)."""
    a = pin.Model(arm.arm)
    for i in range(len(a.frames)):
        f = a.frames[i]
        f.name = "arm/" + f.name
        a.frames[i] = f
    for i in range(len(a.names)):
        a.names[i] = "arm/" + a.names[i]
    comb = pin.appendModel(
        platform.model, a, platform.model.getFrameId(platform.description.platform_link), arm.placement
    )
    comb.gravity = platform.model.gravity
    return comb


def test_the_arms_load_is_what_crba_and_rnea_of_the_appended_model_say(setup):
    arm, motion = setup.arm
    plant = setup.plant
    comb = _appended(setup.platform, arm)
    data = comb.createData()
    for seed, t in ((0, 1.3), (1, 2.7), (2, 4.1)):
        st = _state(setup.platform, seed)
        M_plant, h_plant = plant.task_terms(t, st)
        qa, qda, qdda = motion.at(t)
        S = np.vstack([st.S, np.zeros((arm.nq, 6))])  # the arm's joints are prescribed: no pose-rate column
        Q = np.concatenate([st.Q, qa])
        M = pin.crba(comb, data, Q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.rnea(comb, data, Q, np.concatenate([st.Qd, qda]), np.concatenate([st.Sdot @ st.qd, qdda]))
        # round-off of two orderings of the same sums (measured 1e-16 relative)
        np.testing.assert_allclose(M_plant, S.T @ M @ S, rtol=0, atol=1e-12 * np.abs(M_plant).max())
        np.testing.assert_allclose(h_plant, S.T @ h, rtol=0, atol=1e-12 * np.abs(h_plant).max())
    # translation: the arm adds exactly its mass (its spatial inertia's linear block is m I in any frame)
    st = _state(setup.platform)
    M0 = setup.platform.task_space_dynamics(st.q, st.qd).M
    np.testing.assert_allclose(plant.task_terms(1.3, st)[0][:3, :3] - M0[:3, :3], arm.mass * np.eye(3), atol=1e-9)


def test_with_the_arm_still_the_platform_carries_a_rigid_payload_of_its_inertia(setup):
    arm, _ = setup.arm
    still = JointMotion(SPEC.home, (0.0,) * 6, (1.0,) * 6)
    plant = ArmPlant(setup.platform, None, arm, still)
    payload = pin.Model(setup.platform.model)
    payload.appendBodyToJoint(
        setup.platform.dynamics.platform_joint_id, arm.composite_inertia(np.asarray(SPEC.home)), pin.SE3.Identity()
    )
    data = payload.createData()
    for seed in range(3):
        st = _state(setup.platform, seed)
        M_arm, h_arm = plant.task_terms(2.0, st)
        M = pin.crba(payload, data, st.Q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.rnea(payload, data, st.Q, st.Qd, st.Sdot @ st.qd)
        np.testing.assert_allclose(M_arm, st.S.T @ M @ st.S, rtol=0, atol=1e-12 * np.abs(M_arm).max())
        np.testing.assert_allclose(h_arm, st.S.T @ h, rtol=0, atol=1e-12 * np.abs(h_arm).max())
    # without the arm's terms the plant is the linear one, to round-off; with them the motion differs
    x = np.concatenate([st.q, st.qd])
    lin = LinearPlant(setup.platform, None)
    bare = ArmPlant(setup.platform, None, arm, still)
    bare.task_terms = lambda t, st: (st.S.T @ _tree_M(setup.platform, st) @ st.S, _tree_h(setup.platform, st))
    u = np.full(6, 1.0)
    np.testing.assert_allclose(bare.derivative(2.0, x, u), lin.derivative(2.0, x, u), atol=1e-9)
    assert np.abs(plant.derivative(2.0, x, u) - lin.derivative(2.0, x, u)).max() > 1e-3  # 33 kg do move it


def test_a_disturbance_wrench_acts_on_the_arm_plant_as_on_the_linear_one(setup):
    """With the arm's terms taken out, a plant with a disturbance wrench is the linear plant with the same wrench."""
    arm, _ = setup.arm
    still = JointMotion(SPEC.home, (0.0,) * 6, (1.0,) * 6)
    wrench = lambda t: np.array([30.0, -20.0, 150.0, 5.0, -8.0, 3.0]) * (1.0 + t)  # noqa: E731  [N, N m]
    st = _state(setup.platform, 3)
    x, u = np.concatenate([st.q, st.qd]), np.full(6, 0.5)
    bare = ArmPlant(setup.platform, None, arm, still, disturbance=wrench)
    bare.task_terms = lambda t, st: (st.S.T @ _tree_M(setup.platform, st) @ st.S, _tree_h(setup.platform, st))
    lin = LinearPlant(setup.platform, None, disturbance=wrench)
    np.testing.assert_allclose(bare.derivative(1.5, x, u), lin.derivative(1.5, x, u), atol=1e-9)  # round-off
    calm = LinearPlant(setup.platform, None)
    assert np.abs(lin.derivative(1.5, x, u) - calm.derivative(1.5, x, u)).max() > 1e-2  # the wrench moves it


def _tree_M(platform, st):
    M = pin.crba(platform.model, platform.model.createData(), st.Q)
    return np.triu(M) + np.triu(M, 1).T


def _tree_h(platform, st):
    return st.S.T @ pin.rnea(platform.model, platform.model.createData(), st.Q, st.Qd, st.Sdot @ st.qd)


def test_a_moving_arm_makes_psi_mostly_dynamics_and_every_default_controller_completes():
    comp = compare(BUILTIN["arm"], workers=2)
    for name, m in comp.metrics.items():
        assert m["status"] == "completed", (name, m["failure"])
    assert comp.metrics["smc"]["psi_gravity_share"] < 0.5  # the arm's reaction, not gravity (measured 0.42)
    for name in ("smc-fan-paper", "smc-fan", "smc-eso"):
        assert comp.metrics[name]["psi_nrmse"] is not None  # each estimator is scored on it


def test_the_arm_scenario_round_trips_and_refuses_what_it_cannot_do(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(scenario_to_toml(BUILTIN["arm"]), encoding="utf-8")
    assert load_scenario(path).arm == SPEC
    with pytest.raises(ScenarioError, match="linear plant"):
        BUILTIN["arm"].replace(plant="hydraulic")
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[arm]\nrobot = "ur99"\n', encoding="utf-8")
    with pytest.raises(ScenarioError, match="ur99"):
        load_scenario(bad)
    bad.write_text('name = "x"\n[arm]\nhome = [0.0, 1.0]\n', encoding="utf-8")
    with pytest.raises(ScenarioError, match="one value per joint|joints"):
        build(load_scenario(bad))
    assert arm_urdf("ur5").is_file()


@pytest.mark.browser
def test_the_arm_is_drawn_and_moves(browser, tmp_path):  # noqa: F811
    s = BUILTIN["arm"].replace(duration=3.0, transient=0.5)
    setup = build(s)
    res = run(s, "smc-eso", setup=setup)
    path = tmp_path / "arm.html"
    export_html({"run": res}, path, platform=setup.platform, magnify=1.0, arm=setup.arm)
    ctx, pg, errors, requests = _open(browser, path.as_uri())
    arm, motion = setup.arm
    got = []
    for t in (1.0, 2.5):
        pos = pg.evaluate(f"window.stewartSeek({t}); window.stewartWorldPosition('/meshcat/run-arm/wrist_3_link')")
        k = int(np.argmin(np.abs(res.t - t)))
        body = setup.platform.model.frames[setup.platform.model.getFrameId(setup.platform.description.platform_link)]
        data = setup.platform.model.createData()
        pin.framesForwardKinematics(setup.platform.model, data, setup.platform.configuration(res.q[k]))
        T = data.oMf[setup.platform.model.getFrameId(setup.platform.description.platform_link)].homogeneous
        want = (T @ arm.link_poses(motion.at(t)[0], ["wrist_3_link"])["wrist_3_link"])[:3, 3]
        assert body is not None
        np.testing.assert_allclose(pos, want, atol=2e-3)  # the frame at t (30 fps) against the sample at t
        got.append(np.asarray(pos))
    assert np.linalg.norm(got[1] - got[0]) > 0.05  # the arm moves between the two times
    meshes = pg.evaluate(
        "(() => { let n = 0; window.viewer.scene_tree.find(['meshcat', 'run-arm']).object"
        ".traverse(o => { if (o.isMesh) n++; }); return n; })()"
    )
    assert meshes >= 6  # the UR10's link meshes are in the scene
    assert not errors and not requests
    ctx.close()


def test_the_static_load_with_the_arm_is_the_payload_models_gravity(setup):
    """gravity_load = J^-T S^T g of the tree carrying the still arm as one rigid body (round-off)."""
    arm, _ = setup.arm
    still = JointMotion(SPEC.home, (0.0,) * 6, (1.0,) * 6)
    plant = ArmPlant(setup.platform, None, arm, still)
    payload = pin.Model(setup.platform.model)
    payload.appendBodyToJoint(
        setup.platform.dynamics.platform_joint_id, arm.composite_inertia(np.asarray(SPEC.home)), pin.SE3.Identity()
    )
    data = payload.createData()
    qs = np.array([_state(setup.platform, seed).q for seed in range(3)])
    G = plant.gravity_load(np.zeros(3), qs)
    for k, q in enumerate(qs):
        st = setup.platform.state(q, np.zeros(6))
        g = pin.rnea(payload, data, st.Q, np.zeros(payload.nv), np.zeros(payload.nv))
        want = np.linalg.solve(st.S[setup.platform.dynamics.prismatic_rows].T, st.S.T @ g)
        np.testing.assert_allclose(G[k], want, rtol=0, atol=1e-9 * np.abs(want).max())
    bare = setup.platform.cylinder_space_dynamics_batch(qs, np.zeros_like(qs)).G
    assert np.abs(G - bare).max() > 10.0  # the arm's weight is in it (33 kg on six legs)


def test_the_arm_is_drawn_where_the_appended_model_puts_it(setup):
    arm, motion = setup.arm
    comb = _appended(setup.platform, arm)
    data = comb.createData()
    st = _state(setup.platform, 4)
    qa = motion.at(2.2)[0]
    pin.framesForwardKinematics(comb, data, np.concatenate([st.Q, qa]))
    model = setup.platform.model
    pdata = model.createData()
    pin.framesForwardKinematics(model, pdata, st.Q)
    body = pdata.oMf[model.getFrameId(setup.platform.description.platform_link)].homogeneous
    for link in ("shoulder_link", "forearm_link", "wrist_3_link"):
        want = data.oMf[comb.getFrameId("arm/" + link)].homogeneous
        np.testing.assert_allclose(body @ arm.link_poses(qa, [link])[link], want, atol=1e-12)


def test_the_arms_yaw_turns_it_about_the_platforms_z_axis_at_its_mount(setup):
    """A yaw of 40 deg puts every link where the unturned arm's is, turned by Rz(40 deg) (counter-clockwise seen
    from above) about the mount point."""
    from stewart_pin.model.arm import MountedArm

    arm, motion = setup.arm
    mount, yaw = arm.placement.translation.copy(), np.radians(40.0)
    flat = MountedArm(arm.urdf, mount, 0.0, 9.81)
    turned = MountedArm(arm.urdf, mount, yaw, 9.81)
    c, s = np.cos(yaw), np.sin(yaw)
    turn = np.eye(4)
    turn[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    at, back = np.eye(4), np.eye(4)
    at[:3, 3], back[:3, 3] = mount, -mount
    qa = motion.at(1.7)[0]
    links = ["shoulder_link", "forearm_link", "wrist_3_link"]
    for link, pose in turned.link_poses(qa, links).items():
        want = at @ turn @ back @ flat.link_poses(qa, links)[link]
        np.testing.assert_allclose(pose, want, atol=1e-12)  # round-off of a 1 m arm's kinematics
    assert abs(turned.mass - flat.mass) < 1e-12


def test_the_arm_plants_held_forms_equal_its_plain_derivative_and_leg_motion(setup):
    """What the simulator calls each RK4 stage (``held_derivative``, ``held_leg_motion``) equals the plain
    ``derivative`` and ``leg_motion``, and the leg motion is the kinematics': ``l``, ``J qd``, ``J qdd + Jdot qd``."""
    plant = setup.plant
    st = _state(setup.platform, 5)
    x, u = np.concatenate([st.q, st.qd]), np.array([0.5, -0.3, 1.2, 0.0, -2.0, 0.8])
    held = plant.hold(u)
    xdot = plant.held_derivative(2.3, x, held)
    assert xdot.shape == (12,)
    np.testing.assert_array_equal(xdot, plant.derivative(2.3, x, u))
    np.testing.assert_array_equal(xdot[:6], st.qd)
    lengths, ld, ldd = plant.held_leg_motion(2.3, x, u, held, xdot)
    want = plant.leg_motion(2.3, x, u)
    for got, exp in zip((lengths, ld, ldd), want):
        np.testing.assert_allclose(got, exp, rtol=0, atol=1e-12)  # the same sums, in another order at most
    J = setup.platform.leg_jacobian(st.q)
    np.testing.assert_allclose(lengths, setup.platform.leg_lengths(st.q), atol=1e-12)
    np.testing.assert_allclose(ld, J @ st.qd, atol=1e-12)
    np.testing.assert_allclose(ldd, st.leg_acceleration(xdot[6:]), atol=1e-12)


def test_a_fast_arm_gets_the_integrator_steps_it_needs(setup):
    arm, _ = setup.arm
    fast = JointMotion(SPEC.home, (0.1,) * 6, (40.0,) * 6)
    plant = ArmPlant(setup.platform, None, arm, fast)
    lin = LinearPlant(setup.platform, None)
    assert plant.steps_per_sample(0.01) == max(lin.steps_per_sample(0.01), 8)  # 20 per period of 40 Hz at 10 ms
    assert ArmPlant(setup.platform, None, arm, setup.arm[1]).steps_per_sample(0.01) == lin.steps_per_sample(0.01)
