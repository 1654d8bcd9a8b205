"""Exact closed-chain dynamics (Eq. 18-19): checked by identities, not by eye."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stewart_pin.analysis.scenario import load_scenario

import stewart_pin as sp
from stewart_pin.model.validation import constraint_dynamics
from stewart_pin.model.velocity_map import static_leg_forces_kernel, tree_configurations


def test_reduced_forward_dynamics_equals_pinocchio_constraint_dynamics(platform, workspace_states, rng):
    worst = 0.0
    for q, qd in zip(*workspace_states):
        f = rng.normal(scale=3000.0, size=6) + 1000.0
        qdd = platform.forward_dynamics(q, qd, f)
        ts = platform.tree_state(q, qd)
        ours = ts.S[0] @ qdd + ts.Sdot[0] @ qd  # tree accelerations implied by qdd
        ref = constraint_dynamics(platform, q, qd, f)
        worst = max(worst, float(np.abs(ours - ref).max() / np.abs(ref).max()))
    # two exact methods, only round-off between them (measured ~1e-14)
    assert worst < 1e-10


def test_inverse_dynamics_inverts_forward_dynamics(platform, workspace_states, rng):
    for q, qd in list(zip(*workspace_states))[:50]:
        f = rng.normal(scale=3000.0, size=6)
        np.testing.assert_allclose(
            platform.inverse_dynamics(q, qd, platform.forward_dynamics(q, qd, f)), f, rtol=0, atol=1e-8
        )


def test_task_space_terms_satisfy_eq18(platform, workspace_states, rng):
    for q, qd in list(zip(*workspace_states))[:50]:
        f = rng.normal(scale=3000.0, size=6)
        qdd = platform.forward_dynamics(q, qd, f)
        t = platform.task_space_dynamics(q, qd)
        np.testing.assert_allclose(t.M @ qdd + t.C @ qd + t.G, t.J.T @ f, rtol=0, atol=1e-9 * np.abs(f).max())
        np.testing.assert_allclose(t.J, platform.leg_jacobian(q), atol=1e-14)
        np.testing.assert_allclose(t.Jdot, platform.leg_jacobian_dot(q, qd), atol=1e-13)


def test_velocity_map_and_its_derivative_match_finite_differences(platform, workspace_states):
    import pinocchio as pin

    h = 1e-6
    for q, qd in list(zip(*workspace_states))[:30]:
        ts = platform.tree_state(q, qd)
        v_fd = pin.difference(platform.model, platform.configuration(q - h * qd), platform.configuration(q + h * qd))
        np.testing.assert_allclose(ts.Qd[0], v_fd / (2 * h), atol=1e-8)
        Sd_fd = (platform.tree_state(q + h * qd).S[0] - platform.tree_state(q - h * qd).S[0]) / (2 * h)
        assert np.abs(ts.Sdot[0] - Sd_fd).max() / np.abs(ts.Sdot[0]).max() < 1e-6


def _mdot(fn, q, qd, h=1e-6):
    return (fn(q + h * qd, qd).M - fn(q - h * qd, qd).M) / (2 * h)


def test_mass_matrix_time_derivative_and_skew_symmetry(platform, workspace_states):
    for q, qd in list(zip(*workspace_states))[:40]:
        t = platform.task_space_dynamics(q, qd)
        Md = _mdot(platform.task_space_dynamics, q, qd)
        # Mdot = C + C^T is the same statement as skew(Mdot - 2C); finite-difference limited
        np.testing.assert_allclose(Md, t.C + t.C.T, atol=1e-6 * np.abs(Md).max())
        N = Md - 2 * t.C
        assert np.abs(N + N.T).max() / np.abs(Md).max() < 1e-6
        c = platform.cylinder_space_dynamics(q, qd)
        Mcd = _mdot(platform.cylinder_space_dynamics, q, qd)
        Nc = Mcd - 2 * c.C
        assert np.abs(Nc + Nc.T).max() / np.abs(Mcd).max() < 1e-6


def test_cylinder_space_terms_satisfy_eq19(platform, workspace_states, rng):
    for q, qd in list(zip(*workspace_states))[:50]:
        f = rng.normal(scale=3000.0, size=6)
        qdd = platform.forward_dynamics(q, qd, f)
        c = platform.cylinder_space_dynamics(q, qd)
        ld = c.J @ qd
        ldd = c.J @ qdd + platform.leg_jacobian_dot(q, qd) @ qd
        np.testing.assert_allclose(c.M @ ldd + c.C @ ld + c.G, f, rtol=0, atol=1e-9 * np.abs(f).max())
        np.testing.assert_allclose(c.Jinv @ c.J, np.eye(6), atol=1e-12)
        # d(J^-1)/dt against central differences of J^-1 along the motion
        h = 1e-6
        fd = (np.linalg.inv(platform.leg_jacobian(q + h * qd)) - np.linalg.inv(platform.leg_jacobian(q - h * qd))) / (
            2 * h
        )
        assert np.abs(c.Jinv_dot - fd).max() / np.abs(fd).max() < 1e-6


def test_batched_dynamics_equal_single_calls(platform, workspace_states):
    q, qd = workspace_states[0][:5], workspace_states[1][:5]
    tb = platform.task_space_dynamics(q, qd)
    cb = platform.cylinder_space_dynamics_batch(q, qd)
    for i in range(5):
        t = platform.task_space_dynamics(q[i], qd[i])
        c = platform.cylinder_space_dynamics(q[i], qd[i])
        np.testing.assert_array_equal(tb.M[i], t.M)
        np.testing.assert_array_equal(cb.C[i], c.C)


def test_the_static_leg_forces_equal_the_full_reductions_gravity_bit_for_bit(platform, workspace_states):
    """``static_leg_forces_batch`` skips M and C; G~ does not depend on them, so it must be the same bits."""
    q = workspace_states[0][:50]
    np.testing.assert_array_equal(
        platform.dynamics.static_leg_forces_batch(q), platform.cylinder_space_dynamics_batch(q, np.zeros_like(q)).G
    )
    heavier = sp.StewartPlatform.from_geometry(sp.StewartGeometry(payload_mass=400.0))
    assert not np.allclose(
        heavier.dynamics.static_leg_forces_batch(q[:3]), platform.dynamics.static_leg_forces_batch(q[:3])
    )


def test_the_batch_kernels_of_the_static_forces_return_minus_one_or_the_first_bad_pose(platform):
    """Their contract, read directly (the platform's caller checks its poses first): -1, or the first bad index."""
    d = platform.dynamics
    q = np.tile(platform.home_pose, (3, 1))
    Q, S = np.empty((3, d._nq)), np.empty((3, d._nv, 6))
    assert tree_configurations(q, *d._kernel_args, Q, S) == -1
    q[1, 0] = np.nan
    assert tree_configurations(q, *d._kernel_args, Q, S) == 1
    q[1, 0] = platform.home_pose[0]
    tree_configurations(q, *d._kernel_args, Q, S)
    data = platform.model.createData()
    g = np.array([pin.computeGeneralizedGravity(platform.model, data, Q[i]) for i in range(3)])
    G, cond = np.empty((3, 6)), np.empty(3)
    assert static_leg_forces_kernel(S, g, d.kernel_rows, 1e6, G, cond) == -1
    np.testing.assert_array_equal(G, d.static_leg_forces_batch(q))
    assert static_leg_forces_kernel(S, g, d.kernel_rows, 1.0, G, cond) == 0  # every J's condition number is > 1
    assert cond[0] > 1.0


def _rk4(platform, q, qd, dt, steps, force=lambda q, qd: np.zeros(6)):
    def f(x):
        return np.concatenate([x[6:], platform.forward_dynamics(x[:6], x[6:], force(x[:6], x[6:]))])

    x = np.concatenate([q, qd])
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[:6], x[6:]


@pytest.mark.slow
def test_kinetic_energy_is_conserved_without_gravity_or_force(platform_no_gravity):
    p = platform_no_gravity
    q0 = p.home_pose + np.array([0.02, -0.01, 0.03, 0.02, -0.03, 0.05])
    qd0 = np.array([0.05, -0.04, 0.06, 0.1, -0.08, 0.12])
    e0 = p.kinetic_energy(q0, qd0)
    np.testing.assert_allclose(e0, 0.5 * qd0 @ p.task_space_dynamics(q0, qd0).M @ qd0, rtol=1e-12)
    q, qd = _rk4(p, q0, qd0, 1e-3, 3000)
    # RK4 at 1 kHz on a slow free motion: truncation ~1e-14 per step; 1e-9 relative leaves margin
    assert abs(p.kinetic_energy(q, qd) - e0) / e0 < 1e-9


@pytest.mark.slow
def test_energy_drift_with_gravity_and_spring_legs_converges_at_fourth_order(platform):
    k = 2.0e5  # [N/m] conservative springs on the legs, rest length = home leg length
    l0 = platform.leg_lengths(platform.home_pose)

    def spring(q, qd):
        return -k * (platform.leg_lengths(q) - l0)

    def energy(q, qd):
        dl = platform.leg_lengths(q) - l0
        return platform.kinetic_energy(q, qd) + platform.potential_energy(q) + 0.5 * k * dl @ dl

    q0 = platform.home_pose + np.array([0.01, 0.0, 0.02, 0.0, 0.02, 0.0])
    qd0 = np.zeros(6)
    e0 = energy(q0, qd0)
    drifts = []
    for dt in (4e-3, 2e-3, 1e-3):
        q, qd = _rk4(platform, q0, qd0, dt, int(round(0.5 / dt)), spring)
        drifts.append(abs(energy(q, qd) - e0))
    orders = np.log2(np.array(drifts[:-1]) / np.array(drifts[1:]))
    # RK4's energy error scales as dt^4 (order 4 +- 0.5 allows for the asymptotic regime)
    assert np.all(orders > 3.5), (drifts, orders)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=12, max_size=12))
def test_property_inertia_matrices_are_symmetric_positive_definite(platform, x):
    x = np.array(x)
    q = platform.home_pose + x[:6] * np.array([0.15, 0.15, 0.15, 0.25, 0.25, 0.25])
    if not platform.kinematics.workspace_mask(q):
        return
    qd = x[6:]
    t = platform.task_space_dynamics(q, qd)
    c = platform.cylinder_space_dynamics(q, qd)
    MT = sp.HydraulicActuator().total_dynamics(c).M_T
    for M in (t.M, c.M, MT):
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-10 * np.abs(M).max())
        assert np.linalg.eigvalsh(0.5 * (M + M.T)).min() > 0


def test_cylinder_space_raises_near_a_singular_pose():
    g = sp.StewartGeometry(ujoint_limit=np.radians(80), spherical_limit=np.radians(85), stroke_min=1.0, stroke_max=2.0)
    p = sp.StewartPlatform.from_geometry(g)
    for yaw_deg in (90.0, 90.0 + 1e-6):
        q = np.array([0, 0, g.home_height, 0, 0, np.radians(yaw_deg)])
        with pytest.raises(sp.SingularityError) as info:
            p.cylinder_space_dynamics(q, np.zeros(6))
        assert info.value.condition_number > p.kinematics.condition_limit
    # task space stays defined there: it is the leg-space inverse that breaks down
    assert np.all(np.isfinite(p.task_space_dynamics(q, np.zeros(6)).M))


def test_the_static_leg_forces_refuse_the_first_singular_pose_of_a_batch_with_its_condition_number():
    """A batch whose third pose is singular: the error of that pose's full reduction, not a NaN row."""
    g = sp.StewartGeometry(ujoint_limit=np.radians(80), spherical_limit=np.radians(85), stroke_min=1.0, stroke_max=2.0)
    p = sp.StewartPlatform.from_geometry(g)
    q = np.tile(p.home_pose, (4, 1))
    q[2, 5] = q[3, 5] = np.radians(90.0)
    with pytest.raises(sp.SingularityError) as info:
        p.dynamics.static_leg_forces_batch(q)
    with pytest.raises(sp.SingularityError) as full:
        p.cylinder_space_dynamics(q[2], np.zeros(6))
    assert info.value.condition_number == full.value.condition_number > p.kinematics.condition_limit
    assert info.value.limit == p.kinematics.condition_limit
    with pytest.raises(sp.SingularityError) as first:  # the first pose itself (index 0) singular
        p.dynamics.static_leg_forces_batch(q[2:])
    assert first.value.condition_number == full.value.condition_number
    assert np.all(np.isfinite(p.dynamics.static_leg_forces_batch(q[:2])))


@pytest.mark.parametrize("payload", [0.0, 250.0, 350.0])
def test_payload_changes_heave_inertia_by_the_rigid_body_formula(payload):
    g = sp.StewartGeometry(payload_mass=payload)
    p = sp.StewartPlatform.from_geometry(g)
    q = p.home_pose
    M = p.task_space_dynamics(q, np.zeros(6)).M
    # pure heave: the platform and payload move with z; each leg's bodies move as its
    # joints do, so M_zz = m_platform + m_payload + sum over legs of e_z^T S_leg^T M_leg S_leg e_z
    ts = p.tree_state(q)
    S = ts.S[0]
    import pinocchio as pin

    Mt = pin.crba(p.model, p.model.createData(), ts.Q[0])
    leg_rows = p.dynamics.leg_velocity_rows.ravel()
    legs = S[leg_rows][:, 2] @ Mt[np.ix_(leg_rows, leg_rows)] @ S[leg_rows][:, 2]
    assert M[2, 2] == pytest.approx(g.platform_mass + payload + legs, rel=1e-12)
    base = sp.StewartPlatform.from_geometry(g.replace(payload_mass=0.0)).task_space_dynamics(q, np.zeros(6)).M
    assert M[2, 2] - base[2, 2] == pytest.approx(payload, rel=1e-12, abs=1e-9)
    # the legs add between their rod mass and their full mass, seen through the legs' direction
    assert 6 * 8.0 * 0.5 < legs < 6 * 23.5


def test_bad_inputs_to_dynamics(platform):
    with pytest.raises(sp.InputError, match="qd"):
        platform.cylinder_space_dynamics(platform.home_pose, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(sp.InputError, match="shape"):
        platform.forward_dynamics(platform.home_pose, np.zeros(5), np.zeros(6))
    with pytest.raises(sp.InputError, match="f"):
        platform.forward_dynamics(platform.home_pose, np.zeros(6), [np.inf] * 6)


def test_the_compiled_cholesky_solve_matches_numpy_at_every_scale_and_flags_a_singular_matrix():
    """The 6 x 6 SPD solve of the forward dynamics, on its own: scales from 1e-4 to 1e4 (a small or a heavy
    platform's reduced inertia), the output array pre-filled with garbage, and a non-positive pivot -> NaN."""
    from stewart_pin.model.velocity_map import _cholesky_solve6

    rng = np.random.default_rng(7)
    for scale in (1e-4, 1e-2, 1.0, 1e2, 1e4):
        B = rng.normal(size=(6, 6))
        A = scale * (B @ B.T + 0.5 * np.eye(6))
        b = rng.normal(size=6)
        x = np.full(6, 7.0)
        _cholesky_solve6(A, b, x)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-9)  # condition numbers up to about 1e3
    x = np.zeros(6)
    _cholesky_solve6(np.diag([1.0, 2.0, -1.0, 1.0, 1.0, 1.0]), np.ones(6), x)
    assert np.isnan(x).all()


@pytest.mark.parametrize("masses", [[1.0] * 6, [12.0, 0.0, 30.0, 1.0, 5.5, 80.0]])
def test_reflected_actuator_masses_match_the_cylinder_space_form_of_eq_21(platform, workspace_states, rng, masses):
    """Task space with ``J^T diag(m) J`` added (the compiled solve) against cylinder space solved with numpy.

    A rod of mass ``m`` between the leg force ``f`` and the platform: ``(M~ + diag(m)) ldd + C~ ld + G~ = f``
    (Eq. 19 with Eq. 21's ``M_A``), then ``qdd = J^-1 (ldd - Jdot qd)``. Exactly 1 kg is included: a leg
    mass is never special.
    """
    m = np.array(masses)
    Q, QD = workspace_states
    for q, qd in zip(Q[:8], QD[:8]):
        f = rng.normal(scale=3000.0, size=6)
        state = platform.state(q, qd)
        qdd = state.accelerate(f - m * state.Jdot_qd, leg_mass=m)
        cyl = platform.cylinder_space_dynamics(q, qd)
        ld = cyl.J @ qd
        ldd = np.linalg.solve(cyl.M + np.diag(m), f - cyl.C @ ld - cyl.G)
        np.testing.assert_allclose(qdd, cyl.Jinv @ (ldd - state.Jdot_qd), rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("cylinder", [False, True])
def test_the_compiled_reduction_equals_numpy_on_synthetic_trees(cylinder):
    """``reduce_dynamics`` on its own against numpy products: ``M_P = S^T M S``, ``C_P = S^T C S + S^T M Sdot``,
    ``G_P = S^T g`` and, in cylinder space, ``M~ = J^-T M_P J^-1`` and so on (Eq. 18-19). The tree's ``M`` and
    ``C`` are sparse with some entries exactly 1.0 where the other is zero: the kernel skips only zero pairs."""
    from stewart_pin.model.velocity_map import reduce_dynamics

    rng = np.random.default_rng(3)
    nv = 24
    B = rng.normal(size=(nv, nv)) * (rng.random((nv, nv)) < 0.3)
    M = B @ B.T + np.eye(nv)
    C = rng.normal(size=(nv, nv)) * (rng.random((nv, nv)) < 0.3)
    M[0, 5] = M[5, 0] = 1.0
    C[0, 5] = C[5, 0] = 0.0
    M[2, 7] = M[7, 2] = 0.0
    C[2, 7] = 1.0
    g = rng.normal(size=nv)
    S, Sdot = rng.normal(size=(nv, 6)), rng.normal(size=(nv, 6))
    rows = np.array([3, 7, 11, 15, 19, 23])
    mats, vecs = np.full((8, 6, 6), 9.0), np.full((2, 6), 9.0)
    reduce_dynamics(M, C, g, S, Sdot, rows, cylinder, mats, vecs)
    MP, CP, GP = S.T @ M @ S, S.T @ C @ S + S.T @ M @ Sdot, S.T @ g
    np.testing.assert_allclose(mats[0], MP, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(mats[1], CP, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(vecs[0], GP, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(mats[2], S[rows])
    np.testing.assert_array_equal(mats[3], Sdot[rows])
    if cylinder:
        Jinv = np.linalg.inv(S[rows])
        Jinv_dot = -Jinv @ Sdot[rows] @ Jinv
        np.testing.assert_allclose(mats[6], Jinv, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(mats[7], Jinv_dot, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(mats[4], Jinv.T @ MP @ Jinv, rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(mats[5], Jinv.T @ (MP @ Jinv_dot + CP @ Jinv), rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(vecs[1], Jinv.T @ GP, rtol=1e-8, atol=1e-9)


def test_the_inertia_pattern_holds_every_nonzero_of_crba_and_the_solve_equals_a_dense_one(
    platform, workspace_states, rng
):
    """The forward solve sums ``M S`` over the tree's inertia pattern only (one branch per leg, the platform's
    block): at workspace states, every non-zero of Pinocchio's ``M`` is inside it, and the pose acceleration
    equals a dense numpy solve of ``(S^T M S + J^T diag(m) J) qdd = J^T f - S^T h + w`` (round-off: 1e-10)."""
    import pinocchio as pin

    from stewart_pin.model.velocity_map import solve_forward_dynamics

    dyn = platform.dynamics
    nv = dyn.model.nv
    ptr, cols = dyn.support[: nv + 1], dyn.support[nv + 1 :]
    pattern = np.zeros((nv, nv), dtype=bool)
    for r in range(nv):
        pattern[r, cols[ptr[r] : ptr[r + 1]]] = True
    assert pattern.sum() == 6 * 9 + 36  # six 3-joint legs and the platform's free flyer
    np.testing.assert_array_equal(pattern, pattern.T)
    work = dyn.workspace()
    for q, qd in list(zip(*workspace_states))[:30]:
        assert work.kinematics(np.r_[q, qd])
        M = pin.crba(dyn.model, dyn._data(), work.Q)
        h = pin.rnea(dyn.model, dyn._data(), work.Q, work.Qd, work.bias)
        assert not np.any(M[~pattern])
        f, m, w = rng.normal(scale=3000.0, size=6), rng.uniform(0.0, 30.0, 6), rng.normal(scale=50.0, size=6)
        out = np.empty(6)
        solve_forward_dynamics(M, h, work.S, dyn.kernel_rows, dyn.support, f, m, w, out)
        S, J = work.S, work.S[dyn.kernel_rows]
        dense = np.linalg.solve(S.T @ M @ S + J.T @ np.diag(m) @ J, J.T @ f - S.T @ h + w)
        np.testing.assert_allclose(out, dense, rtol=1e-10, atol=1e-10 * np.abs(dense).max())


def test_the_definitions_are_marked_as_such():
    from stewart_pin.model.validation import check_identities

    p = sp.StewartPlatform.from_urdf()
    act = sp.HydraulicActuator()
    nominal = sp.NominalModel.analytic(act.total_dynamics(p.cylinder_space_dynamics(p.home_pose, np.zeros(6))), act)
    kinds = {c.name.split(":")[0]: c.kind for c in check_identities(p, act, nominal, n=2)}
    assert kinds["Eq. 19"] == kinds["Eq. 22"] == "definition"
    assert sum(k == "evidence" for k in kinds.values()) == 5


@pytest.mark.parametrize("rig", ["reference", "bench"])
def test_the_home_pose_points_every_leg_along_its_joint_frames_z_axis(platform, rig):
    # the definition of home (docs/physics.md): level, centred, and each leg along its universal joint's
    # z axis; not the mid-stroke guess, which is another pose on these rigs (so a home that fell back to
    # it would fail here). 1e-12: the least-squares height of six identical legs, to rounding. The
    # bench hexapod's home is below 1 m, the reference's above.
    if rig == "bench":
        platform = load_scenario(Path(__file__).parent / "zoo" / "bench.toml").rig.platform()
    d = platform.dynamics
    kin = d.kinematics
    home = platform.home_pose
    np.testing.assert_array_equal(home[[0, 1, 3, 4, 5]], np.zeros(5))
    for k in range(6):
        leg = kin.platform_joints[k] + [0.0, 0.0, home[2]] - kin.base_joints[k]
        z = kin.ujoint_frames[k][:, 2]
        assert np.linalg.norm(np.cross(leg, z)) < 1e-12 * np.linalg.norm(leg)
        assert leg @ z > 0  # along the axis, not against it
    guess = kin.home_guess(float(np.mean(kin.stroke)))
    assert abs(guess[2] - home[2]) > 1e-6


def test_a_states_arrays_have_their_documented_shapes_and_the_tree_state_its_batch_axis(platform):
    d = platform.dynamics
    nq, nv = d.model.nq, d.model.nv
    q, qd = platform.home_pose + 0.01, np.full(6, 0.02)
    a = d.state(q, qd).arrays
    assert (a.Q.shape, a.Qd.shape, a.S.shape, a.Sdot.shape, a.tree_bias.shape, a.legs.shape) == (
        (nq,), (nv,), (nv, 6), (nv, 6), (nv,), (3, 6)
    )  # fmt: skip
    ts = d.tree_state(np.stack([q, q]), np.stack([qd, qd]))
    assert (ts.Q.shape, ts.S.shape, ts.Sdot.shape, ts.Qd.shape) == ((2, nq), (2, nv, 6), (2, nv, 6), (2, nv))
    bare = d.tree_state(q)
    assert bare.S.shape == (1, nv, 6) and bare.Sdot is None and bare.Qd is None
    np.testing.assert_array_equal(bare.S[0], a.S)  # the velocity map depends on the pose alone


def test_the_batched_cylinder_space_terms_equal_each_poses_own(platform):
    # cylinder_space_dynamics_batch is the per-pose call in a loop: every term of every pose, exactly
    rng = np.random.default_rng(11)
    q = platform.home_pose + rng.normal(0.0, 0.01, (3, 6))
    qd = rng.normal(0.0, 0.05, (3, 6))
    batch = platform.dynamics.cylinder_space_dynamics_batch(q, qd)
    for i in range(3):
        one = platform.dynamics.cylinder_space_dynamics(q[i], qd[i])
        for name in ("M", "C", "G", "J", "Jinv", "Jinv_dot"):
            np.testing.assert_array_equal(getattr(batch, name)[i], getattr(one, name), err_msg=name)
        assert np.asarray(batch.condition_number)[i] == one.condition_number


def test_the_evaluation_workspace_reads_the_states_own_kinematics_and_terms(platform):
    # the simulator's path (a workspace filled by the packed kernel) against the state object's:
    # the leg rows l, J qd, Jdot qd, the velocity map and the leg accelerations, exactly
    d = platform.dynamics
    q, qd, qdd = platform.home_pose + 0.01, np.full(6, 0.03), np.linspace(-1.0, 1.0, 6)
    x = np.r_[q, qd, 7.0, 8.0]  # a plant's state may carry more than the pose and its rate
    st = d.state(q, qd)
    a = st.arrays
    rows = d.workspace().leg_rows(d, x)
    np.testing.assert_array_equal(rows, a.legs)
    assert rows.shape == (3, 6)
    assert d.workspace().leg_rows(d, np.r_[np.nan, x[1:]]) is None
    work = d.workspace()
    assert work.kinematics(x)
    np.testing.assert_array_equal(work.legs, a.legs)
    np.testing.assert_array_equal(work.S, a.S)
    np.testing.assert_array_equal(work.Q, a.Q)
    np.testing.assert_array_equal(work.leg_acceleration(qdd), st.leg_acceleration(qdd))
    np.testing.assert_allclose(st.leg_acceleration(qdd), st.J @ qdd + st.Jdot @ qd, rtol=0, atol=1e-12)
    lengths, ld, _ = st.leg_kinematics()
    np.testing.assert_allclose(lengths, platform.leg_lengths(q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(ld, st.J @ qd, rtol=0, atol=1e-14)
