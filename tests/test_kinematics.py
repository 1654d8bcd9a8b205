"""Closed-form kinematics: loop closure, forward kinematics, Jacobians, workspace errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import stewart_pin as sp
from stewart_pin.model.kinematics import unit_arccos, unit_arcsin, unit_asin
from stewart_pin.model.validation import sample_states


def test_ik_configuration_closes_every_loop_to_machine_precision(platform):
    q, _ = sample_states(platform, np.random.default_rng(1), 1000)
    worst = max(float(platform.loop_closure_error(platform.configuration(qi)).max()) for qi in q)
    # Pinocchio's own forward kinematics of the full tree; 1e-12 m is ~1e4 ulps at 1.4 m
    assert worst < 1e-12


def test_forward_kinematics_inverts_leg_lengths(platform):
    q, _ = sample_states(platform, np.random.default_rng(2), 1000)
    worst = 0.0
    for qi in q:
        worst = max(worst, float(np.abs(platform.forward_kinematics(platform.leg_lengths(qi)) - qi).max()))
    # Newton converges quadratically to 1e-13 m in lengths; cond(J) ~ 20 keeps poses within 1e-10
    assert worst < 1e-10


def test_forward_kinematics_from_home_over_the_edge_of_the_workspace(platform, rng):
    kin = platform.kinematics
    span = np.array([0.3, 0.3, 0.28, 0.45, 0.45, 0.7])
    cand = platform.home_pose + rng.uniform(-1, 1, (20000, 6)) * span
    edge = cand[kin.workspace_mask(cand)]
    assert len(edge) > 200
    for qi in edge[:300]:
        np.testing.assert_allclose(kin.forward_kinematics(kin.leg_lengths(qi)), qi, atol=1e-10)


def test_leg_jacobian_matches_central_differences(workspace_states, platform):
    h = 1e-6
    for q in workspace_states[0][:50]:
        J = platform.leg_jacobian(q)
        Jfd = np.column_stack(
            [(platform.leg_lengths(q + h * e) - platform.leg_lengths(q - h * e)) / (2 * h) for e in np.eye(6)]
        )
        # central differences: O(h^2) truncation + O(eps/h) round-off, ~1e-10 here
        assert np.abs(J - Jfd).max() / np.abs(J).max() < 1e-6


def test_leg_jacobian_dot_matches_central_differences(workspace_states, platform):
    h = 1e-6
    for q, qd in zip(*workspace_states):
        Jd = platform.leg_jacobian_dot(q, qd)
        Jdfd = (platform.leg_jacobian(q + h * qd) - platform.leg_jacobian(q - h * qd)) / (2 * h)
        assert np.abs(Jd - Jdfd).max() / np.abs(Jd).max() < 1e-6


def test_batched_forms_equal_single_calls(platform, workspace_states):
    q, qd = workspace_states
    L, J = platform.kinematics.leg_lengths_and_jacobian(q)
    for i in range(0, 200, 37):
        np.testing.assert_allclose(L[i], platform.leg_lengths(q[i]), rtol=0, atol=1e-15)  # compiled vs numpy
        np.testing.assert_allclose(J[i], platform.leg_jacobian(q[i]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(
            platform.leg_jacobian_dot(q, qd)[i], platform.leg_jacobian_dot(q[i], qd[i]), atol=1e-14
        )


def test_ujoint_angles_reproduce_the_leg_direction(platform, workspace_states):
    kin = platform.kinematics
    for q in workspace_states[0][:20]:
        ang = kin.ujoint_angles(q)
        s = kin.leg_state(q[None])
        for k in range(6):
            tx, ty = ang[k]
            local = np.array([np.sin(ty), -np.sin(tx) * np.cos(ty), np.cos(tx) * np.cos(ty)])
            np.testing.assert_allclose(kin.ujoint_frames[k] @ local, s.u[0, k], atol=1e-15)


def test_inputs_are_never_mutated(platform):
    q = platform.home_pose + 0.01
    keep = q.copy()
    platform.leg_lengths(q)
    platform.forward_kinematics(platform.leg_lengths(q), guess=q)
    np.testing.assert_array_equal(q, keep)


# ------------------------------------------------------------------ bad input
def test_pose_outside_stroke_names_the_leg_and_limits(platform):
    q = platform.home_pose.copy()
    q[2] += 0.35
    with pytest.raises(sp.StrokeLimitError) as info:
        platform.check_pose(q)
    e = info.value
    assert e.leg == 1 and e.length > e.upper == pytest.approx(1.62) and e.lower == pytest.approx(1.12)
    assert isinstance(e, sp.WorkspaceError) and isinstance(e, ValueError)


def test_lengths_outside_stroke_are_refused_by_forward_kinematics(platform):
    lengths = np.full(6, 1.4)
    lengths[3] = 1.0
    with pytest.raises(sp.StrokeLimitError, match="leg 4"):
        platform.forward_kinematics(lengths)


def test_universal_joint_limit_names_leg_joint_and_angle():
    g = sp.StewartGeometry(ujoint_limit=np.radians(10.0))
    p = sp.StewartPlatform.from_geometry(g)
    q = p.home_pose.copy()
    q[0] = 0.3  # 300 mm surge: legs tilt by more than 10 deg, stroke is fine
    p.kinematics.check_lengths(p.leg_lengths(q))
    with pytest.raises(sp.JointLimitError) as info:
        p.check_pose(q)
    e = info.value
    assert 1 <= e.leg <= 6 and "universal joint" in e.joint
    assert abs(e.angle) > np.radians(10.0) and e.limit == pytest.approx(np.radians(10.0))


def test_spherical_joint_limit():
    g = sp.StewartGeometry(spherical_limit=np.radians(25.0))  # home legs lean 29 deg from the normal
    p = sp.StewartPlatform.from_geometry(g)
    with pytest.raises(sp.JointLimitError, match="spherical"):
        p.check_pose(p.home_pose)


def test_check_pose_raises_singularity_inside_joint_limits():
    # widen the limits so that the torsional singularity at yaw = 90 deg lies inside them
    g = sp.StewartGeometry(ujoint_limit=np.radians(80), spherical_limit=np.radians(85), stroke_min=1.0, stroke_max=2.0)
    kin = sp.StewartPlatform.from_geometry(g).kinematics
    q = np.array([0, 0, g.home_height, 0, 0, np.pi / 2])
    with pytest.raises(sp.SingularityError) as info:
        kin.check_pose(q)
    assert info.value.condition_number > kin.condition_limit
    assert isinstance(info.value, np.linalg.LinAlgError)


def test_forward_kinematics_that_cannot_converge_says_so(platform):
    # six lengths far from home: two Newton iterations cannot reach 1e-13 m
    lengths = np.array([1.13, 1.61, 1.13, 1.61, 1.13, 1.61])
    with pytest.raises(sp.ForwardKinematicsError) as info:
        platform.kinematics.forward_kinematics(lengths, max_iterations=2)
    assert info.value.iterations == 2 and info.value.residual > 1e-6
    np.testing.assert_array_equal(info.value.lengths, lengths)
    assert isinstance(info.value, RuntimeError)


def test_lengths_no_pose_can_take_stop_newton_where_it_stalls_and_say_so():
    # every leg within a 1-2 m stroke, but alternating 1 m and 2 m: no pose has them (the
    # residual's least-squares minimum is 0.38 m), so the line search finds no descent after a
    # few steps; that is the error, not a pose returned and not fifty more useless steps
    g = sp.StewartGeometry(ujoint_limit=np.radians(80), spherical_limit=np.radians(85), stroke_min=1.0, stroke_max=2.0)
    kin = sp.StewartPlatform.from_geometry(g).kinematics
    lengths = np.array([1.0, 2.0, 1.0, 2.0, 1.0, 2.0])
    with pytest.raises(sp.ForwardKinematicsError, match="no descent direction") as info:
        kin.forward_kinematics(lengths)
    assert info.value.iterations < 20 and info.value.residual > 0.3


def test_angles_of_unit_vectors_survive_a_component_rounded_past_one():
    # a component of a vector normalised in floating point can come out 1 + 2e-16; the angles
    # the joints and the tree kernel take from it must be pi/2 (or 0), not NaN
    over = np.nextafter(1.0, 2.0)
    np.testing.assert_array_equal(unit_arcsin(np.array([over, -over])), [np.pi / 2, -np.pi / 2])
    np.testing.assert_array_equal(unit_arccos(np.array([over, -over])), [0.0, np.pi])
    assert unit_asin(over) == np.pi / 2 and unit_asin(-over) == -np.pi / 2
    # and inside [-1, 1] they are the plain functions, to the last bit
    x = np.linspace(-1.0, 1.0, 9)
    np.testing.assert_array_equal(unit_arcsin(x), np.arcsin(x))
    np.testing.assert_array_equal(unit_arccos(x), np.arccos(x))
    assert [unit_asin(v) for v in x] == [math.asin(v) for v in x]


def test_forward_kinematics_through_a_singular_guess_fails_cleanly():
    g = sp.StewartGeometry(ujoint_limit=np.radians(80), spherical_limit=np.radians(85), stroke_min=1.0, stroke_max=2.0)
    kin = sp.StewartPlatform.from_geometry(g).kinematics
    guess = np.array([0, 0, g.home_height, 0, 0, np.pi / 2])
    with pytest.raises(sp.ForwardKinematicsError):
        kin.forward_kinematics(kin.leg_lengths(guess) + 0.01, guess=guess)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_are_rejected(platform, bad):
    q = platform.home_pose.copy()
    q[4] = bad
    for call in (platform.leg_lengths, platform.leg_jacobian, platform.check_pose):
        with pytest.raises(sp.InputError, match="NaN or inf"):
            call(q)
    with pytest.raises(sp.InputError):
        platform.forward_kinematics(np.where(np.arange(6) == 2, bad, 1.4))
    with pytest.raises(sp.InputError):
        platform.leg_jacobian_dot(platform.home_pose, q - platform.home_pose)


def test_wrong_shapes_are_rejected(platform):
    with pytest.raises(sp.InputError, match="shape"):
        platform.leg_lengths(np.zeros(5))
    with pytest.raises(sp.InputError, match="shape"):
        platform.forward_kinematics(np.ones(7))
    with pytest.raises(sp.InputError, match="cannot be read"):
        platform.leg_lengths("home")


finite = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False)
anything = st.floats(allow_nan=True, allow_infinity=True, width=64)


POSE_DRAWS = st.one_of(
    arrays(np.float64, 6, elements=finite), arrays(np.float64, 6, elements=st.one_of(finite, anything))
)


def _pose_call_outcome(platform, dq) -> str:  # noqa: ANN001
    """``"refused"`` (the package's error) or ``"asserted"`` (finite lengths and Jacobian checked)."""
    q = platform.home_pose + dq
    try:
        lengths = platform.leg_lengths(q)
        J = platform.leg_jacobian(q)
    except sp.StewartError:
        return "refused"
    assert np.all(np.isfinite(lengths)) and np.all(np.isfinite(J))
    try:
        platform.check_pose(q)
    except sp.StewartError:
        pass
    return "asserted"


@settings(max_examples=300, deadline=None)
@given(POSE_DRAWS)
def test_property_pose_calls_return_finite_values_or_raise_the_package_error(platform, dq):
    """Half the draws are finite offsets (every one reaches the assertion), half may hold NaN or inf."""
    _pose_call_outcome(platform, dq)


def test_most_pose_property_draws_reached_the_assertion(platform):
    # the property test's draws, counted here (on its own, whichever worker runs it): a strategy
    # whose draws all stop early at the refusal would assert nothing
    outcomes = {"asserted": 0, "refused": 0}

    @settings(max_examples=100, deadline=None, database=None)
    @given(POSE_DRAWS)
    def count(dq):  # noqa: ANN001, ANN202
        outcomes[_pose_call_outcome(platform, dq)] += 1

    count()
    assert sum(outcomes.values()) > 0
    assert outcomes["asserted"] >= outcomes["refused"], outcomes


small_pose = st.tuples(*[st.floats(-0.08, 0.08) for _ in range(3)], *[st.floats(-0.12, 0.12) for _ in range(3)]).map(
    np.array
)


@settings(max_examples=200, deadline=None)
@given(small_pose)
def test_property_forward_kinematics_inverts_the_leg_lengths(platform, dq):
    """Valid by construction: every draw is a workspace pose, so every draw reaches the assertions."""
    q = platform.home_pose + dq
    lengths = platform.leg_lengths(q)  # no try: a pose this close to home is always reachable
    q_back = platform.forward_kinematics(lengths)
    np.testing.assert_allclose(q_back, q, atol=1e-10)  # Newton converges to 1e-12; the bound leaves 100x
    np.testing.assert_allclose(platform.leg_lengths(q_back), lengths, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, 6, elements=st.one_of(st.floats(0.9, 1.9), anything)))
def test_property_forward_kinematics_of_hostile_lengths_is_a_pose_or_the_package_error(platform, lengths):
    """Mostly invalid lengths (outside the stroke, NaN, inf): the point is what is raised, not the pose."""
    try:
        q = platform.forward_kinematics(lengths)
    except sp.StewartError:
        return
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(platform.leg_lengths(q), lengths, atol=1e-12)


# ------------------------------------------------------------------ the compiled parts against numpy, on any joints
def _generic_kinematics(seed: int = 7) -> sp.model.kinematics.StewartKinematics:
    """A platform with joints off every plane and axis (base and platform joints at z != 0)."""
    from stewart_pin.model.kinematics import StewartKinematics

    rng = np.random.default_rng(seed)
    ang = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    b = np.column_stack([np.cos(ang), np.sin(ang), rng.uniform(0.05, 0.2, 6)]) + rng.uniform(-0.05, 0.05, (6, 3))
    a = 0.6 * np.column_stack([np.cos(ang + 0.4), np.sin(ang + 0.4), rng.uniform(-0.2, -0.05, 6)])
    frames = np.repeat(np.eye(3)[None], 6, axis=0)
    stroke = np.tile([0.5, 3.0], (6, 1))
    ujl = np.tile([[-1.5, 1.5], [-1.5, 1.5]], (6, 1, 1))
    return StewartKinematics(b, a, frames, stroke, ujl, np.full(6, 1.5))


def _lengths_and_jacobian_by_numpy(kin, q):
    from scipy.spatial.transform import Rotation

    from stewart_pin.model.rotations import rpy_rate_map

    R = Rotation.from_euler("xyz", q[3:]).as_matrix()  # extrinsic x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll)
    E = rpy_rate_map(q[3:])
    ra = kin.platform_joints @ R.T
    d = q[:3] + ra - kin.base_joints
    lengths = np.linalg.norm(d, axis=1)
    u = d / lengths[:, None]
    J = np.hstack([u, np.cross(ra, u) @ E])
    return lengths, J


def test_the_compiled_pose_kernel_equals_numpy_on_joints_off_every_plane():
    from stewart_pin.model.kinematics import pose_kernel

    kin = _generic_kinematics()
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = np.concatenate([rng.uniform(-0.1, 0.1, 3) + [0, 0, 1.2], rng.uniform(-0.3, 0.3, 3)])
        lengths, J = np.empty(6), np.empty((6, 6))
        assert pose_kernel(q, np.array(kin.base_joints), np.array(kin.platform_joints), True, lengths, J)
        l_np, J_np = _lengths_and_jacobian_by_numpy(kin, q)
        np.testing.assert_allclose(lengths, l_np, rtol=0, atol=1e-14)  # a few ulps of 1.2 m
        np.testing.assert_allclose(J, J_np, rtol=0, atol=1e-14)
        np.testing.assert_allclose(kin.leg_lengths(q), l_np, rtol=0, atol=1e-14)


def test_the_pose_kernel_refuses_a_pose_beyond_1e6_and_non_finite():
    from stewart_pin.model.kinematics import pose_kernel

    kin = _generic_kinematics()
    args = (np.array(kin.base_joints), np.array(kin.platform_joints), False, np.empty(6), np.empty((6, 6)))
    q = np.array([0.0, 0.0, 1.2, 0.0, 0.0, 0.0])
    assert pose_kernel(q, *args)
    for bad in (1.5e6, -1.5e6, np.nan, np.inf):
        qq = q.copy()
        qq[0] = bad
        assert not pose_kernel(qq, *args), bad
    qq = q.copy()
    qq[0] = 1e6  # the edge itself is a number the kernel takes
    assert pose_kernel(qq, *args)
    with pytest.raises(sp.InputError, match="beyond 1e6"):
        kin.leg_lengths(np.array([1.5e6, 0.0, 1.2, 0.0, 0.0, 0.0]))


def test_inverse_and_condition_against_numpy_with_pivoting_and_singular():
    from stewart_pin.model.kinematics import StewartKinematics, inverse_and_condition

    rng = np.random.default_rng(11)
    for k in range(30):
        J = rng.normal(size=(6, 6))
        if k % 3 == 0:
            J[np.arange(6), np.arange(6)] = 0.0  # every pivot must come from another row
        if k % 3 == 1:
            J = J[rng.permutation(6)] * rng.uniform(0.1, 10.0, 6)[:, None]
        Jinv = np.full((6, 6), np.nan)
        cond = inverse_and_condition(J, Jinv)
        np.testing.assert_allclose(Jinv, np.linalg.inv(J), rtol=1e-9, atol=1e-9 * np.abs(np.linalg.inv(J)).max())
        assert cond == pytest.approx(np.linalg.cond(J, 1), rel=1e-9)
    # a 1-norm that is one column's sum, not the first or the largest entry
    J = np.eye(6)
    J[:, 3] = [0.5, 0.5, 0.5, 2.0, 0.5, 0.5]
    Jinv = np.empty((6, 6))
    assert inverse_and_condition(J, Jinv) == pytest.approx(np.linalg.cond(J, 1), rel=1e-12)
    singular = rng.normal(size=(6, 6))
    singular[4] = singular[1]
    singular[5] = 0.0
    assert inverse_and_condition(singular, np.empty((6, 6))) == np.inf
    batch = rng.normal(size=(4, 6, 6))
    np.testing.assert_allclose(StewartKinematics.condition_number(batch), np.linalg.cond(batch, 1), rtol=1e-9)
    assert StewartKinematics.condition_number(batch[0]).shape == ()


def test_first_leg_outside_with_a_margin_on_both_sides():
    from stewart_pin.model.kinematics import check_stroke, first_leg_outside

    stroke = np.tile([1.0, 2.0], (6, 1))
    inside = np.full(6, 1.5)
    assert first_leg_outside(inside, stroke, 0.0) == -1
    low, high = inside.copy(), inside.copy()
    low[2], high[4] = 0.995, 2.005
    assert first_leg_outside(low, stroke, 0.0) == 2 and first_leg_outside(high, stroke, 0.0) == 4
    assert first_leg_outside(low, stroke, 0.01) == -1 and first_leg_outside(high, stroke, 0.01) == -1
    assert first_leg_outside(low, stroke, 0.004) == 2 and first_leg_outside(high, stroke, 0.004) == 4
    nan = inside.copy()
    nan[1] = np.nan
    assert first_leg_outside(nan, stroke, 1.0) == 1  # NaN is outside whatever the margin
    check_stroke(low, stroke, 0.01)
    with pytest.raises(sp.StrokeLimitError) as info:
        check_stroke(high, stroke, 0.004)
    assert (info.value.leg, info.value.length, info.value.lower, info.value.upper) == (5, 2.005, 1.0, 2.0)


def test_workspace_mask_of_one_pose_is_a_boolean():
    kin = _generic_kinematics()
    q = np.array([0.0, 0.0, 1.2, 0.0, 0.0, 0.0])
    m = kin.workspace_mask(q)
    assert m.shape == () and bool(m) is True
    assert bool(kin.workspace_mask(q + [0, 0, 5.0, 0, 0, 0])) is False  # legs past their 3 m stroke
    np.testing.assert_array_equal(kin.workspace_mask(np.stack([q, q + [0, 0, 5.0, 0, 0, 0]])), [True, False])


def test_joint_limit_errors_name_the_leg_and_its_limit(platform):
    from stewart_pin.model.kinematics import StewartKinematics

    kin = platform.kinematics
    q = platform.home_pose
    ang = kin.ujoint_angles(q)
    # limits set just inside leg 4's home angles: the error names leg 4 and the larger magnitude bound
    ujl = np.array(kin.ujoint_limits)
    ujl[3, 0] = [ang[3, 0] + 0.01, ang[3, 0] + 0.3]
    tight = StewartKinematics(kin.base_joints, kin.platform_joints, kin.ujoint_frames, kin.stroke, ujl,
                              kin.spherical_limits)  # fmt: skip
    with pytest.raises(sp.JointLimitError) as info:
        tight.check_pose(q)
    e = info.value
    assert e.leg == 4 and e.joint == "universal joint x"
    assert e.angle == pytest.approx(ang[3, 0]) and e.limit == pytest.approx(max(-ujl[3, 0, 0], ujl[3, 0, 1]))
    sph = kin.spherical_angles(q)
    lim = np.array(kin.spherical_limits)
    lim[2] = sph[2] * 0.9
    tight = StewartKinematics(kin.base_joints, kin.platform_joints, kin.ujoint_frames, kin.stroke,
                              kin.ujoint_limits, lim)  # fmt: skip
    with pytest.raises(sp.JointLimitError) as info:
        tight.check_pose(q)
    assert info.value.leg == 3 and info.value.joint == "spherical joint" and info.value.limit == lim[2]


def test_home_guess_has_the_asked_leg_length_on_a_symmetric_platform(platform):
    kin = platform.kinematics
    for length in (kin.stroke[0, 0] + 0.01, float(kin.stroke[0].mean()), kin.stroke[0, 1] - 0.01):
        g = kin.home_guess(length)
        assert g[[0, 1, 3, 4, 5]].tolist() == [0.0] * 5
        np.testing.assert_allclose(kin.leg_lengths(g), length, rtol=0, atol=1e-12)
    # on joints off every plane the guess's mean height solves each leg's own height, averaged
    gen = _generic_kinematics()
    d = gen.platform_joints - gen.base_joints
    h_each = np.sqrt(1.3**2 - np.sum(d[:, :2] ** 2, axis=1)) - d[:, 2]
    assert gen.home_guess(1.3)[2] == pytest.approx(h_each.mean(), rel=1e-14)


def test_forward_kinematics_reports_its_iterations_and_a_non_finite_guess(platform):
    kin = platform.kinematics
    q = platform.home_pose + np.array([0.05, -0.04, 0.03, 0.05, -0.04, 0.06])
    lengths = kin.leg_lengths(q)
    with pytest.raises(sp.ForwardKinematicsError) as info:
        kin.forward_kinematics(lengths, guess=np.array([0.0, 0.0, 1.2, 0.0, 0.0, 2e6]))
    assert info.value.iterations == 0 and info.value.residual == np.inf
    for n in (1, 2):
        with pytest.raises(sp.ForwardKinematicsError) as info:
            kin.forward_kinematics(lengths, max_iterations=n)
        assert info.value.iterations == n and 0 < info.value.residual < 0.1
    # Newton's quadratic convergence: from home, four iterations reach the 1e-13 m tolerance
    np.testing.assert_allclose(kin.forward_kinematics(lengths, max_iterations=4), q, atol=1e-11)
    np.testing.assert_allclose(kin.leg_lengths(kin.forward_kinematics(lengths)), lengths, rtol=0, atol=1e-13)


def test_inverse_and_condition_on_exact_entries_a_permutation_and_a_small_norm():
    from stewart_pin.model.kinematics import inverse_and_condition

    for J in (
        np.eye(6)[[1, 0, 2, 3, 4, 5]],  # the first pivot is in the next row only
        np.tril(np.ones((6, 6))),  # elimination factors exactly 1.0
        0.1 * np.eye(6),  # column sums below 1: the 1-norms start from zero
        np.diag([0.2, 0.3, 0.25, 0.1, 0.4, 0.5]) + np.triu(np.full((6, 6), 0.01), 1),
    ):
        Jinv = np.empty((6, 6))
        cond = inverse_and_condition(J, Jinv)
        np.testing.assert_allclose(Jinv, np.linalg.inv(J), rtol=1e-12, atol=1e-12)
        assert cond == pytest.approx(np.linalg.cond(J, 1), rel=1e-12)
    assert inverse_and_condition(0.1 * np.eye(6), np.empty((6, 6))) == pytest.approx(1.0, rel=1e-14)


def test_a_condition_limit_must_exceed_one():
    from stewart_pin.model.kinematics import StewartKinematics

    kin = _generic_kinematics()
    parts = (kin.base_joints, kin.platform_joints, kin.ujoint_frames, kin.stroke, kin.ujoint_limits,
             kin.spherical_limits)  # fmt: skip
    assert StewartKinematics(*parts, condition_limit=1.5).condition_limit == 1.5
    assert StewartKinematics(*parts).condition_limit == 1e6  # the documented default
    with pytest.raises(sp.ParameterError, match="condition_limit"):
        StewartKinematics(*parts, condition_limit=1.0)


def test_the_workspace_mask_applies_the_spherical_limit():
    from stewart_pin.model.kinematics import StewartKinematics

    kin = _generic_kinematics()
    q = np.array([0.0, 0.0, 1.2, 0.0, 0.0, 0.0])
    sph = kin.spherical_angles(q)
    lim = np.full(6, 1.5)
    lim[1] = 0.95 * sph[1]
    tight = StewartKinematics(kin.base_joints, kin.platform_joints, kin.ujoint_frames, kin.stroke,
                              kin.ujoint_limits, lim)  # fmt: skip
    assert bool(kin.workspace_mask(q)) and not bool(tight.workspace_mask(q))


def test_a_universal_joint_error_reports_the_larger_magnitude_bound(platform):
    from stewart_pin.model.kinematics import StewartKinematics

    kin = platform.kinematics
    q = platform.home_pose
    ang = kin.ujoint_angles(q)
    ujl = np.array(kin.ujoint_limits)
    ujl[0, 1] = [-1.0, ang[0, 1] - 0.01]  # the angle is past the upper bound; the lower one is larger in size
    tight = StewartKinematics(kin.base_joints, kin.platform_joints, kin.ujoint_frames, kin.stroke, ujl,
                              kin.spherical_limits)  # fmt: skip
    with pytest.raises(sp.JointLimitError) as info:
        tight.check_pose(q)
    assert info.value.leg == 1 and info.value.joint == "universal joint y" and info.value.limit == 1.0


def _newton_iterations(kin, lengths, guess, tol=1e-13):
    """Plain Newton with full steps (numpy), counting the iterations to ``tol``."""
    q = guess.copy()
    for it in range(100):
        res = kin.leg_lengths(q) - lengths
        if np.max(np.abs(res)) <= tol:
            return it
        q = q - np.linalg.solve(kin.leg_jacobian(q), res)
    raise AssertionError("plain Newton did not converge")


def test_forward_kinematics_takes_exactly_the_iterations_newton_needs(platform):
    kin = platform.kinematics
    rng = np.random.default_rng(8)
    for _ in range(5):
        q = platform.home_pose + rng.uniform(-1, 1, 6) * [0.05, 0.05, 0.04, 0.06, 0.06, 0.08]
        lengths = kin.leg_lengths(q)
        guess = kin.home_guess(float(np.mean(lengths)))
        n = _newton_iterations(kin, lengths, guess)
        assert n >= 2
        kin.forward_kinematics(lengths, max_iterations=n)
        with pytest.raises(sp.ForwardKinematicsError) as info:
            kin.forward_kinematics(lengths, max_iterations=n - 1)
        assert info.value.iterations == n - 1


def test_forward_kinematics_never_accepts_a_step_that_raises_the_residual(platform):
    """From a far guess the full Newton step overshoots; the halved step taken must lower the residual."""
    kin = platform.kinematics
    target = platform.home_pose + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.5])
    lengths = kin.leg_lengths(target)
    guess = platform.home_pose + np.array([0.0, 0.0, 0.0, 0.2, 0.0, -0.9])
    res0 = float(np.max(np.abs(kin.leg_lengths(guess) - lengths)))
    full = guess - np.linalg.solve(kin.leg_jacobian(guess), kin.leg_lengths(guess) - lengths)
    assert float(np.max(np.abs(kin.leg_lengths(full) - lengths))) > res0  # the full step overshoots here
    with pytest.raises(sp.ForwardKinematicsError) as info:
        kin.forward_kinematics(lengths, guess=guess, max_iterations=1)
    assert info.value.residual < res0
    np.testing.assert_allclose(kin.forward_kinematics(lengths, guess=guess), target, atol=1e-10)
