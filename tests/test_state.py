"""The closed-chain state object: immutability, order independence, thread safety, pickling."""

from __future__ import annotations

import pickle
import threading

import numpy as np
import pytest

import stewart_pin as sp
from stewart_pin.model.rotations import rpy_to_matrix
from stewart_pin.model.velocity_map import tree_state_kernel


def _everything(platform: sp.StewartPlatform, q: np.ndarray, qd: np.ndarray, f: np.ndarray) -> dict[str, np.ndarray]:
    """Every public dynamic quantity at one state, as arrays (the calls under test)."""
    cyl = platform.cylinder_space_dynamics(q, qd)
    task = platform.task_space_dynamics(q, qd)
    st = platform.state(q, qd)
    qdd = st.accelerate(f)
    return {
        "M~": cyl.M,
        "C~": cyl.C,
        "G~": cyl.G,
        "M_P": task.M,
        "C_P": task.C,
        "qdd": qdd,
        "fd": platform.forward_dynamics(q, qd, f),
        "id": platform.inverse_dynamics(q, qd, qdd),
        "ldd": st.leg_acceleration(qdd),
        "legs": np.concatenate(platform.leg_rates(q, qd)),
        "T": np.array([platform.kinetic_energy(q, qd)]),
    }


def test_state_is_an_immutable_value(platform):
    q = platform.home_pose + [0.01, 0, 0.02, 0, 0.03, 0]
    qd = np.full(6, 0.1)
    st = platform.state(q, qd)
    q[:] = 0.0  # the caller's array is not the state's
    qd[:] = 0.0
    assert st.q[2] > 1.0 and st.qd[0] == 0.1
    with pytest.raises(AttributeError):
        st.q = np.zeros(6)
    for name in ("q", "qd", "Q", "Qd", "S", "Sdot", "tree_bias", "lengths", "ld", "Jdot_qd"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(st, name)[0] = 1.0
    lengths, ld, bias = st.leg_kinematics()  # fresh copies a plant may modify
    lengths[:] = -1.0
    assert np.all(st.lengths > 1.0)


def test_state_agrees_with_the_closed_form_kinematics(platform, workspace_states):
    # two independent routes: the velocity-map kernel vs the batched numpy closed form
    for q, qd in list(zip(*workspace_states))[:20]:
        st = platform.state(q, qd)
        np.testing.assert_allclose(st.lengths, platform.leg_lengths(q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(st.J, platform.leg_jacobian(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(st.ld, platform.leg_jacobian(q) @ qd, rtol=0, atol=1e-13)
        np.testing.assert_allclose(st.Jdot_qd, platform.leg_jacobian_dot(q, qd) @ qd, rtol=0, atol=1e-12)


def test_no_result_depends_on_the_order_of_calls(platform, workspace_states):
    rng = np.random.default_rng(7)
    states = list(zip(*workspace_states))[:6]
    forces = [rng.normal(scale=2000.0, size=6) for _ in states]
    reference = [_everything(platform, q, qd, f) for (q, qd), f in zip(states, forces)]
    for _ in range(3):
        order = rng.permutation(len(states))
        for i in order:
            (q, qd), f = states[i], forces[i]
            # interleave an unrelated state's calls between the calls under test
            other = states[(i + 1) % len(states)]
            st_other = platform.state(*other)
            st_other.cylinder_space()
            got = _everything(platform, q, qd, f)
            st_other.accelerate(forces[i])
            for key, value in reference[i].items():
                np.testing.assert_array_equal(got[key], value, err_msg=key)  # bit for bit


def test_one_platform_serves_several_threads_with_the_single_threaded_results(platform, workspace_states):
    states = list(zip(*workspace_states))[:40]
    f = np.full(6, 1500.0)
    serial = [_everything(platform, q, qd, f) for q, qd in states]
    results: dict[tuple[int, int], dict[str, np.ndarray]] = {}
    barrier = threading.Barrier(4)

    def work(tid: int) -> None:
        barrier.wait()  # all threads start together, each on its own sequence of states
        for rep in range(5):
            for k in range(tid, len(states), 2) if tid % 2 else range(len(states) - 1, -1, -1):
                results[(tid, rep * 100 + k)] = (k, _everything(platform, *states[k], f))

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) > 300
    for _, (k, got) in results.items():
        for key, value in serial[k].items():
            np.testing.assert_array_equal(got[key], value, err_msg=key)


def test_platform_and_state_pickle(platform):
    q, qd = platform.home_pose + 0.01, np.full(6, 0.05)
    st = platform.state(q, qd)
    p2 = pickle.loads(pickle.dumps(platform))
    np.testing.assert_array_equal(p2.cylinder_space_dynamics(q, qd).M, st.cylinder_space().M)
    st2 = pickle.loads(pickle.dumps(st))
    np.testing.assert_array_equal(st2.S, st.S)


def test_model_api_matches_the_pinocchio_terms_it_reduces(platform):
    # M_P = S^T M S from the state's own S, against Pinocchio's crba at the state's Q
    import pinocchio as pin

    st = platform.state(platform.home_pose + [0.02, -0.01, 0.03, 0.02, -0.03, 0.05], np.full(6, 0.2))
    M = pin.crba(platform.model, platform.model.createData(), np.array(st.Q))
    np.testing.assert_allclose(st.task_space().M, st.S.T @ M @ st.S, rtol=1e-14, atol=1e-12)


def _tree_state(dyn, q, qd, axis1):  # noqa: ANN001, ANN202
    """``S`` and ``Sdot`` of the compiled tree-state kernel at ``q``, ``qd`` with the first u-joint axes ``axis1``."""
    b, a, _, frames_T, q_leg, rows_leg, ff_q, ff_v = dyn._kernel_args
    nq, nv = dyn._nq, dyn._nv
    Q, Qd, S, Sdot, bias, legs = (
        np.zeros(nq),
        np.zeros(nv),
        np.zeros((nv, 6)),
        np.zeros((nv, 6)),
        np.zeros(nv),
        np.zeros((3, 6)),
    )
    ok = tree_state_kernel(q, qd, True, b, a, axis1, frames_T, q_leg, rows_leg, ff_q, ff_v, Q, Qd, S, Sdot, bias, legs)
    assert ok
    return S, Sdot


def test_the_tree_velocity_maps_rate_is_its_derivative_with_universal_joint_axes_tilted_off_every_plane(platform):
    """``Sdot`` against a central difference of ``S`` along ``qd``, with each leg's first u-joint axis tilted.

    The reference platform's first axes are horizontal (``w1_z = 0``), so a wrong sign on a
    ``w1_z`` term of ``Sdot`` cannot show there; here each axis has all three components.
    Tolerance: the central difference's truncation error, ``h^2 |S'''| ~ 1e-10`` at ``h = 1e-5``.
    """
    dyn = platform.dynamics
    rng = np.random.default_rng(3)
    axis1 = np.array(dyn._kernel_args[2]) + rng.uniform(0.15, 0.4, size=(6, 3)) * rng.choice([-1.0, 1.0], size=(6, 3))
    axis1 /= np.linalg.norm(axis1, axis=1, keepdims=True)
    assert np.abs(axis1).min() > 0.02  # off every plane
    q = platform.home_pose + np.array([0.02, -0.03, 0.04, 0.05, -0.04, 0.06])
    qd = np.array([0.1, -0.2, 0.15, 0.3, -0.25, 0.2])
    S, Sdot = _tree_state(dyn, q, qd, axis1)
    h = 1e-5
    fd = (_tree_state(dyn, q + h * qd, qd, axis1)[0] - _tree_state(dyn, q - h * qd, qd, axis1)[0]) / (2 * h)
    np.testing.assert_allclose(Sdot, fd, atol=1e-8 * np.abs(Sdot).max(), rtol=1e-6)
    assert np.abs(Sdot).max() > 0.1  # a motion that moves the map


def test_the_tree_configuration_reads_each_legs_u_joint_angles_in_any_joint_frame(platform):
    """The u-joint angles of ``Q`` rebuild the leg's direction in its joint frame, for frames turned off every axis.

    With ``ul = F^T u`` (``u`` the leg's unit vector, ``F`` the joint's frame) the angles are
    ``t1 = atan2(-ul_y, ul_z)``, ``t2 = asin(ul_x)``, so ``(sin t2, -sin t1 cos t2, cos t1 cos t2) = ul``.
    The reference platform's frames have no z component in their first row, so a wrong term there
    cannot show on it; random frames have all nine. Tolerance: round-off of unit vectors (1e-12).
    """
    dyn = platform.dynamics
    b, a, axis1, _, q_leg, rows_leg, ff_q, ff_v = dyn._kernel_args
    rng = np.random.default_rng(11)
    frames_T = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0].T for _ in range(6)])
    assert np.abs(frames_T).min() > 0.01  # every entry away from zero
    q = platform.home_pose + np.array([0.02, -0.03, 0.04, 0.05, -0.04, 0.06])
    Q, Qd, S, Sdot = np.zeros(dyn._nq), np.zeros(dyn._nv), np.zeros((dyn._nv, 6)), np.zeros((0, 0))
    ok = tree_state_kernel(q, np.zeros(6), False, b, a, axis1, frames_T, q_leg, rows_leg, ff_q, ff_v, Q, Qd, S, Sdot,
                           np.zeros(dyn._nv), np.zeros((3, 6)))  # fmt: skip
    assert ok
    R = rpy_to_matrix(q[3:])
    for k in range(6):
        d = q[:3] + R @ a[k] - b[k]
        ul = frames_T[k] @ (d / np.linalg.norm(d))
        t1, t2 = Q[q_leg[k, 0]], Q[q_leg[k, 1]]
        rebuilt = [np.sin(t2), -np.sin(t1) * np.cos(t2), np.cos(t1) * np.cos(t2)]
        np.testing.assert_allclose(rebuilt, ul, rtol=0, atol=1e-12, err_msg=f"leg {k + 1}")
        assert Q[q_leg[k, 2]] == pytest.approx(np.linalg.norm(d), rel=1e-14)
