"""The linear plant (Eq. 20-21 on the exact rigid body) checked part by part, without a run.

Each test builds one state and compares the plant's answer with what the equations give through
another path: the pose acceleration mapped to the legs must satisfy Eq. 21 written with the
cylinder-space terms of Eq. 19 (Pinocchio's projected ``M~``, ``C~``, ``G~``), the end stops and
an external wrench on their own sides of it, the integrator's step count from the damping
pole computed here, the rig's errors as ``with_errors`` states them. Every leg has its own
cylinder constants, so a swapped index or a leg's value used for another shows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from stewart_pin import HydraulicActuator, StewartPlatform
from stewart_pin.errors import StrokeLimitError
from stewart_pin.rig import Rig
from stewart_pin.simulation.plants import LinearPlant
from stewart_pin.simulation.plants.base import RK4_STEP_RADIANS, EndStops, RigErrors
from stewart_pin.simulation.plants.kernels import linear_forward_batch

pytestmark = pytest.mark.quick

#: Eq. 21's residual against its largest term: the plant integrates in pose space with ``M_A``
#: reflected through the Jacobian, the check is in leg space, so they agree to round-off.
EQ21_RTOL = 1e-9


@pytest.fixture(scope="module")
def platform():
    return StewartPlatform.from_urdf()


@pytest.fixture(scope="module")
def actuator():
    legs = np.arange(6.0)
    return HydraulicActuator(
        M_A=4.0 + legs,
        C_A=3000.0 + 150.0 * legs,
        K_sv=1800.0 + 90.0 * legs,
        viscous_friction=400.0 + 30.0 * legs,
        coulomb_friction=150.0 + 20.0 * legs,
        coulomb_velocity=0.02,
        u_max=8.0,
    )


def _state(platform, rng):
    q = platform.home_pose + rng.uniform(-1, 1, 6) * np.array([0.02, 0.02, 0.03, 0.03, 0.03, 0.04])
    qd = rng.uniform(-1, 1, 6) * np.array([0.1, 0.1, 0.1, 0.2, 0.2, 0.2])
    return np.r_[q, qd]


def _eq21_residual(platform, actuator, x, qdd, u, extra=0.0, wrench=None):
    """``M_T ldd + C_T ld + G_T + F_fr(ld) - K_sv sat(u) - extra - J^-T w`` over the largest term."""
    q, qd = x[:6], x[6:]
    J = platform.leg_jacobian(q)
    ld = J @ qd
    ldd = J @ qdd + platform.leg_jacobian_dot(q, qd) @ qd
    total = actuator.total_dynamics(platform.cylinder_space_dynamics(q, qd))
    lhs = total.M_T @ ldd + total.C_T @ ld + total.G_T + actuator.friction(ld)
    rhs = actuator.K_sv * np.clip(u, -actuator.u_max, actuator.u_max) + extra
    if wrench is not None:
        rhs = rhs + np.linalg.solve(J.T, wrench)
    return float(np.abs(lhs - rhs).max() / max(np.abs(lhs).max(), np.abs(rhs).max()))


def test_the_pose_acceleration_satisfies_eq21_with_each_legs_own_constants(platform, actuator):
    plant = LinearPlant(platform, actuator)
    rng = np.random.default_rng(21)
    for _ in range(4):
        x = _state(platform, rng)
        u = rng.uniform(-12, 12, 6)  # some legs past the valve's limit
        d = plant.derivative(0.0, x, u)
        np.testing.assert_array_equal(d[:6], x[6:])
        assert _eq21_residual(platform, actuator, x, d[6:], u) < EQ21_RTOL
        # the simulator's path (a held command on a workspace) is the same acceleration
        h = plant.held_derivative(0.0, x, plant.hold(u))
        np.testing.assert_allclose(h, d, rtol=0, atol=1e-9 * np.abs(d).max())


def test_a_disturbance_wrench_enters_eq21_through_the_inverse_transposed_jacobian(platform, actuator):
    w = np.array([150.0, -80.0, 400.0, 30.0, -20.0, 12.0])
    plant = LinearPlant(platform, actuator, disturbance=lambda t: w * (1.0 + t))
    x = _state(platform, np.random.default_rng(3))
    u = np.linspace(-3, 3, 6)
    for path in ("derivative", "held_derivative"):
        args = (u,) if path == "derivative" else (plant.hold(u),)
        qdd = getattr(plant, path)(0.5, x, *args)[6:]
        assert _eq21_residual(platform, actuator, x, qdd, u, wrench=1.5 * w) < EQ21_RTOL, path
        # the wrench matters: without it the same acceleration misses Eq. 21
        assert _eq21_residual(platform, actuator, x, qdd, u) > 1e-4, path


def test_past_an_end_stop_its_spring_damper_force_pushes_the_leg_back(platform, actuator):
    stops = EndStops(stiffness=3.0e6, damping=2.5e4)
    plant = LinearPlant(platform, actuator, end_stops=stops)
    x = np.r_[platform.home_pose, np.zeros(6)]
    lo, hi = platform.stroke_limits[:, 0], platform.stroke_limits[:, 1]
    x[2] += 0.5 * (hi - platform.leg_lengths(x[:6])).min()  # half-way up the stroke
    while (platform.leg_lengths(x[:6]) - hi).max() < 0.003:  # then rolled until some legs are 3 mm past the top
        x[3] += 0.002
    x[6:] = [0.0, 0.0, 0.05, 0.1, 0.0, 0.0]  # moving on, into the stops
    lengths = platform.leg_lengths(x[:6])
    ld = platform.leg_jacobian(x[:6]) @ x[6:]
    pen = np.maximum(lengths - hi, 0.0) + np.minimum(lengths - lo, 0.0)
    assert (pen > 0).any() and (pen == 0).any()  # some legs past their stop, some inside
    stop_force = np.where(pen != 0, -3.0e6 * pen - 2.5e4 * ld, 0.0)
    u = np.full(6, 2.0)
    for path in ("derivative", "held_derivative"):
        args = (u,) if path == "derivative" else (plant.hold(u),)
        qdd = getattr(plant, path)(0.0, x, *args)[6:]
        assert _eq21_residual(platform, actuator, x, qdd, u, extra=stop_force) < EQ21_RTOL, path
    # without end stops the same state is refused, naming a leg
    with pytest.raises(StrokeLimitError):
        LinearPlant(platform, actuator).derivative(0.0, x, u)


def test_leg_motion_is_the_legs_length_rate_and_acceleration_of_the_derivative(platform, actuator):
    plant = LinearPlant(platform, actuator)
    x = _state(platform, np.random.default_rng(5))
    u = np.array([1.0, -2.0, 3.0, -4.0, 5.0, -9.0])
    lengths, ld, ldd = plant.leg_motion(0.0, x, u)
    qdd = plant.derivative(0.0, x, u)[6:]
    J = platform.leg_jacobian(x[:6])
    np.testing.assert_allclose(lengths, platform.leg_lengths(x[:6]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ld, J @ x[6:], rtol=0, atol=1e-12)
    expected = J @ qdd + platform.leg_jacobian_dot(x[:6], x[6:]) @ x[6:]
    np.testing.assert_allclose(ldd, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_the_valve_force_is_k_sv_times_the_saturated_command(platform, actuator):
    plant = LinearPlant(platform, actuator)
    u = np.array([-20.0, -8.0, -1.5, 0.0, 7.9, 30.0])
    sat = np.array([-8.0, -8.0, -1.5, 0.0, 7.9, 8.0])
    np.testing.assert_array_equal(plant.applied_command(u), sat)
    np.testing.assert_array_equal(plant.hold(u).value, (1800.0 + 90.0 * np.arange(6)) * sat)
    x0 = plant.initial_state(platform.home_pose)
    np.testing.assert_array_equal(x0, np.r_[platform.home_pose, np.zeros(6)])
    assert plant.n_states == x0.shape[0] == 12


def test_the_step_count_follows_the_fastest_damping_pole(platform, actuator):
    plant = LinearPlant(platform, actuator)
    home = platform.home_pose
    M = platform.cylinder_space_dynamics(home, np.zeros(6)).M + np.diag(actuator.M_A)
    pole = float(np.linalg.eigvals(np.linalg.solve(M, np.diag(actuator.C_A))).real.max())
    assert plant.fastest_mode() == pytest.approx(pole, rel=1e-9)
    assert plant.steps_per_sample(0.01) == max(3, math.ceil(pole * 0.01 / RK4_STEP_RADIANS))
    # a much slower period needs more steps than the stated minimum, one of exactly the bound
    dt = 10 * RK4_STEP_RADIANS / pole
    assert plant.steps_per_sample(dt) == 10
    assert plant.steps_per_sample(1.5 * dt) == 15


def test_a_plant_from_the_rig_carries_its_errors(platform, actuator):
    rig = Rig(actuator=actuator)
    plant = LinearPlant.from_rig(rig, platform, RigErrors(ksv_error=-0.2, friction_scale=1.5))
    np.testing.assert_allclose(plant.actuator.K_sv, 0.8 * actuator.K_sv, rtol=1e-15)
    np.testing.assert_allclose(plant.actuator.viscous_friction, 1.5 * actuator.viscous_friction, rtol=1e-15)
    np.testing.assert_allclose(plant.actuator.coulomb_friction, 1.5 * actuator.coulomb_friction, rtol=1e-15)
    np.testing.assert_array_equal(plant.actuator.M_A, actuator.M_A)
    np.testing.assert_array_equal(plant.actuator.C_A, actuator.C_A)
    assert plant.actuator.u_max == actuator.u_max


def test_a_valve_too_weak_for_the_static_load_names_k_sv(platform):
    strong = Rig()
    assert LinearPlant.static_load_problem(strong, strong.summary()) is None
    weak = Rig(actuator=HydraulicActuator(K_sv=60.0))
    field, text = LinearPlant.static_load_problem(weak, weak.summary())
    assert field == "actuator.K_sv" and "cannot hold the static leg load" in text
    assert f"{60.0 * 10.0:.0f} N" in text  # the force limit K_sv u_max, as stated


def test_only_a_plain_linear_plant_has_the_batch_form(platform, actuator):
    kernel, (force_par, M_A) = LinearPlant(platform, actuator).batch_form()
    assert kernel is linear_forward_batch
    np.testing.assert_array_equal(M_A, actuator.M_A)
    np.testing.assert_array_equal(force_par[0], actuator.C_A)
    np.testing.assert_array_equal(force_par[1], actuator.viscous_friction)
    np.testing.assert_array_equal(force_par[2], actuator.coulomb_friction)
    np.testing.assert_array_equal(force_par[3], actuator.M_A)
    np.testing.assert_array_equal(force_par[4], np.full(6, actuator.coulomb_velocity))
    assert LinearPlant(platform, actuator, end_stops=EndStops()).batch_form() is None
    assert LinearPlant(platform, actuator, disturbance=lambda t: np.zeros(6)).batch_form() is None

    class Own(LinearPlant):
        pass

    assert Own(platform, actuator).batch_form() is None
