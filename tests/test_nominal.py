"""Actuator (Eq. 20-21), nominal model and the perturbation decomposition (Eq. 22)."""

from __future__ import annotations

import numpy as np
import pytest

import stewart_pin as sp
from stewart_pin.model.nominal import decompose_perturbation, perturbation_from_input


@pytest.fixture(scope="module")
def actuator():
    return sp.HydraulicActuator()


@pytest.fixture(scope="module")
def nominal(platform, actuator):
    return sp.NominalModel.analytic(
        actuator.total_dynamics(platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6))), actuator
    )


def test_analytic_nominal_is_the_home_diagonal(platform, actuator, nominal):
    c = platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6))
    np.testing.assert_allclose(nominal.M_TL, np.diag(c.M) + 5.0, rtol=1e-14)
    np.testing.assert_allclose(nominal.C_TL, 4000.0 + 500.0)  # C~ = 0 at rest
    assert nominal.source == "analytic"
    a, b = nominal.acceleration_form()
    np.testing.assert_allclose(b, 2000.0 / nominal.M_TL)


def _simulate_linear_plant(platform, actuator, duration=0.5, dt=1e-3, wrench=None):
    """RK4 of Eq. 21 in pose coordinates with a fixed open-loop command; returns samples."""
    t_samples, out = [], []

    def u_of(t):
        return 0.6 + 0.3 * np.sin(2 * np.pi * np.array([0.7, 1.1, 1.3, 0.9, 1.7, 0.5]) * t)

    def accel(t, q, qd):
        c = platform.cylinder_space_dynamics(q, qd)
        total = actuator.total_dynamics(c)
        ld = c.J @ qd
        dist = None if wrench is None else c.Jinv.T @ wrench
        ldd = total.leg_acceleration(actuator, u_of(t), ld, dist)
        # ldd = J qdd + Jdot qd
        return c.Jinv @ (ldd - platform.leg_jacobian_dot(q, qd) @ qd), (c, total, ld, ldd)

    q, qd, t = platform.home_pose.copy(), np.zeros(6), 0.0
    for _ in range(int(round(duration / dt))):
        qdd, info = accel(t, q, qd)
        out.append((u_of(t), *info))
        t_samples.append(t)

        def f(tt, x):
            return np.concatenate([x[6:], accel(tt, x[:6], x[6:])[0]])

        x = np.concatenate([q, qd])
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q, qd, t = x[:6], x[6:], t + dt
    return out


def test_eq19_and_eq22_identities_hold_along_a_simulated_trajectory(platform, actuator, nominal):
    wrench = np.array([50.0, -30.0, 100.0, 10.0, -5.0, 8.0])
    samples = _simulate_linear_plant(platform, actuator, wrench=wrench)
    worst19 = worst22 = 0.0
    for u, c, total, ld, ldd in samples:
        # Eq. 19: the rigid-body part alone gives the leg forces f = K_sv u - M_A ldd - C_A ld - friction
        f = actuator.force(u) - actuator.M_A * ldd - actuator.C_A * ld - actuator.friction(ld)
        lhs = c.M @ ldd + c.C @ ld + c.G - c.Jinv.T @ wrench
        worst19 = max(worst19, float(np.abs(lhs - f).max() / np.abs(f).max()))
        d = decompose_perturbation(total, actuator, nominal, u, ld, ldd, wrench)
        psi = perturbation_from_input(nominal, actuator.saturate(u), ld, ldd)
        worst22 = max(worst22, float(np.abs(d.total - psi).max() / np.abs(psi).max()))
    # both are exact rearrangements of the same equations: round-off only
    assert worst19 < 1e-9 and worst22 < 1e-9
    # and the trajectory moved: the check is not on a resting platform
    assert max(np.abs(s[3]).max() for s in samples) > 1e-3


def test_decomposition_parts_are_what_they_say(platform, actuator, nominal):
    q = platform.home_pose
    c = platform.cylinder_space_dynamics(q, np.zeros(6))
    total = actuator.total_dynamics(c)
    d = decompose_perturbation(total, actuator, nominal, np.zeros(6), np.zeros(6), np.zeros(6))
    # at rest at home only gravity is left, and it carries the static load
    np.testing.assert_allclose(d.total, c.G)
    assert np.all(c.G > 0)
    # virtual work: J^T G~ = G_P = dV/dq; its heave component is dV/dz (central differences)
    h = 1e-5
    e = np.eye(6)[2]
    dVdz = (platform.potential_energy(q + h * e) - platform.potential_energy(q - h * e)) / (2 * h)
    heave = np.sum(c.G * platform.leg_jacobian(q)[:, 2])
    assert heave == pytest.approx(dVdz, rel=1e-8)
    # platform and payload hang fully on the legs, the legs' own weight partly on the base joints
    assert 400.0 * 9.81 < heave < 541.0 * 9.81
    for part in ("inertia", "coupling", "coriolis", "friction", "disturbance", "gain"):
        np.testing.assert_array_equal(getattr(d, part), 0.0)
    np.testing.assert_allclose(d.acceleration(nominal), -c.G / nominal.M_TL)


def test_gain_mismatch_part(platform, actuator, nominal):
    wrong = sp.NominalModel(nominal.M_TL, nominal.C_TL, 1.2 * np.asarray(actuator.K_sv))
    c = platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6))
    u = np.full(6, 20.0)  # beyond saturation
    d = decompose_perturbation(actuator.total_dynamics(c), actuator, wrong, u, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(d.gain, 0.2 * 2000.0 * 10.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [({"K_sv": 0.0}, "K_sv"), ({"M_A": -1.0}, "M_A"), ({"u_max": float("nan")}, "u_max"), ({"C_A": [1.0] * 5}, "C_A")],
)
def test_actuator_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        sp.HydraulicActuator(**kwargs)


def test_nominal_validation():
    with pytest.raises(ValueError, match="M_TL"):
        sp.NominalModel(M_TL=-1.0, C_TL=1.0, K_sv=1.0)
    with pytest.raises(ValueError, match="K_sv"):
        sp.NominalModel(M_TL=1.0, C_TL=1.0, K_sv=[1.0, 2.0, 3.0, 4.0, 5.0, np.nan])


def test_the_acceleration_form_and_the_per_leg_parts_of_a_nominal_model():
    n = sp.NominalModel([100.0, 200, 300, 400, 500, 600], [10.0, 20, 30, 40, 50, 60], [1.0, 2, 3, 4, 5, 6])
    a, b = n.acceleration_form()
    np.testing.assert_allclose(a, 0.1, rtol=1e-15)  # C_TL / M_TL
    np.testing.assert_allclose(b, 0.01, rtol=1e-15)  # K_sv / M_TL
    assert n._leg(0) == (100.0, 10.0, 1.0) and n._leg(5) == (600.0, 60.0, 6.0)
    for bad in (-1, 6, True, 1.0):
        with pytest.raises(sp.InputError, match="leg"):
            n._leg(bad)


@pytest.mark.parametrize("dt", [0.001, 0.01, 0.05])
def test_the_zoh_model_steps_exactly_as_the_continuous_leg_at_the_samples(dt):
    """``K / (M s^2 + C s)`` under a held unit step: ``l(t) = K/C (t - (1 - e^{-a t}) / a)``, ``a = C / M``."""
    from scipy import signal

    M, C, K = 280.0, 4500.0, 2000.0
    n = sp.NominalModel(M, C, K)
    tf = n.to_lti(leg=2, dt=dt)
    assert tf.dt == dt and len(tf.num) == 2  # the ZOH's leading zero coefficient removed
    k = np.arange(40)
    _, (y,) = signal.dstep(tf, n=len(k))
    a, t = C / M, k * dt
    exact = K / C * (t - (1 - np.exp(-a * t)) / a)
    np.testing.assert_allclose(y[:, 0], exact, rtol=1e-9, atol=1e-15)
    cont = n.to_lti(leg=1)
    np.testing.assert_allclose(cont.num, [K / M], rtol=1e-15)  # scipy normalises by the leading M
    np.testing.assert_allclose(cont.den, [1.0, C / M, 0.0], rtol=1e-15)
    assert len(n.to_lti()) == 6 and len(n.to_lti(dt=dt)) == 6
    for bad in (0.0, -0.01, float("nan"), True):
        with pytest.raises(sp.InputError, match="dt"):
            n.to_lti(leg=0, dt=bad)


@pytest.mark.parametrize(
    ("M", "C", "K", "dt"),
    [(280.0, 4500.0, 2000.0, 0.01), (1e4, 1.0, 1.0, 1e-3)],
    ids=["reference", "heavy-weak-fast"],  # the second's coefficients are all below 1e-10
)
def test_the_zoh_model_is_built_without_a_coefficient_warning_and_python_control_gets_six_legs(M, C, K, dt):
    import warnings

    n = sp.NominalModel(M, C, K)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # scipy warns of a leading zero numerator coefficient
        tf = n.to_lti(leg=0, dt=dt)
    assert len(tf.num) == 2 and np.all(tf.num != 0.0)
    assert len(n.to_control()) == 6 and len(n.to_control(dt=0.01)) == 6


def test_python_control_is_found_from_inside_a_checkout(monkeypatch):
    """With the checkout's root first on ``sys.path``, ``import control`` meets this package's ``control/``."""
    import sys
    from pathlib import Path

    from stewart_pin.model.nominal import python_control

    root = str(Path(__file__).resolve().parents[1])
    monkeypatch.setattr(sys, "path", [root, *sys.path])
    monkeypatch.delitem(sys.modules, "control", raising=False)
    module = python_control()
    assert hasattr(module, "tf") and not module.__name__.startswith("stewart_pin")
    assert sys.path[0] == root  # the search's own path is put back


def test_a_pole_above_the_cap_moves_to_it_with_the_velocity_gain_kept():
    m = sp.NominalModel([10.0, 20.0, 30.0, 40.0, 50.0, 60.0], [4000.0] * 6, [2000.0] * 6, source="identified")
    capped = m.with_pole_at_most(150.0)
    a_before, _ = m.acceleration_form()
    a, b = capped.acceleration_form()
    # legs faster than 150 1/s (a = 400, 200) are slowed to exactly it, the others (133, 100, 80, 67) kept
    np.testing.assert_allclose(a, np.minimum(a_before, 150.0), rtol=1e-15)
    np.testing.assert_array_equal(np.asarray(capped.M_TL)[2:], np.asarray(m.M_TL)[2:])
    np.testing.assert_allclose(b / a, np.asarray(m.K_sv) / np.asarray(m.C_TL), rtol=1e-15)  # m/s per V as found
    np.testing.assert_array_equal(capped.C_TL, m.C_TL)
    np.testing.assert_array_equal(capped.K_sv, m.K_sv)
    assert capped.source == "identified, pole capped at 150 rad/s"
    assert m.with_pole_at_most(None) is m and m.with_pole_at_most(400.0) is m  # nothing to cap: the same model
    slow = m.with_pole_at_most(0.5)  # any positive cap, however low (a leg taken as a near-integrator)
    np.testing.assert_allclose(slow.acceleration_form()[0], 0.5, rtol=1e-15)


@pytest.mark.parametrize("w", [0.0, -1.0, float("nan"), float("inf"), True, "150"])
def test_a_bad_pole_cap_is_refused_by_name(w):
    m = sp.NominalModel(10.0, 4000.0, 2000.0)
    with pytest.raises(sp.InputError, match="w"):
        m.with_pole_at_most(w)
