"""The plant linearised at rest (stewart_pin.simulation.linearisation), held to the model it differentiates."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate

import stewart_pin as sp
from stewart_pin.errors import InputError
from stewart_pin.model.nominal import python_control
from stewart_pin.simulation.linearisation import LinearisedPlant, linearise
from stewart_pin.simulation.plants import HydraulicPlant, LinearPlant

FRICTIONLESS = sp.HydraulicActuator(C_A=0.0, viscous_friction=0.0, coulomb_friction=0.0)


def test_the_oil_columns_of_the_linearised_plant_are_the_plants_own_modal_computation(platform_no_gravity):
    """Without gravity (no geometric stiffness), seals or leakage, the plant at rest with its spools
    centred is the oil columns on the rigid body, whose modes ``oil_column_frequencies`` computes
    from the stiffness ``beta (A_A^2 / V_A + A_B^2 / V_B)`` and ``M~ + M_A``: the same six
    frequencies, undamped, from finite differences of the simulated plant; the seventh mode is the
    spools' (their natural frequency and damping). 1e-6: the differences' truncation error is of
    the order of the step squared (1e-14 relative); the modal computation and the plant's force
    law are independent code."""
    plant = HydraulicPlant(platform_no_gravity, sp.HydraulicParameters(leakage=0.0), FRICTIONLESS)
    w, zeta = linearise(plant).modes()
    oil = np.sort(plant.oil_column_frequencies())
    column = zeta < 0.1
    np.testing.assert_allclose(w[column], oil, rtol=1e-6)
    np.testing.assert_allclose(zeta[column], 0.0, atol=1e-6)
    spool = 2 * np.pi * plant.hydraulics.valve_frequency
    assert np.sum(~column) == 6 and np.allclose(w[~column], spool, rtol=1e-6)  # one per leg, uncoupled
    np.testing.assert_allclose(zeta[~column], plant.hydraulics.valve_damping, rtol=1e-6)


def test_the_linear_plant_at_rest_accelerates_its_legs_as_eq_21_says(platform):
    """On the linear plant (Eq. 20-21) the legs' acceleration per volt at rest is
    ``(M~ + M_A)^-1 K_sv`` (the cylinder-space mass of Eq. 19 with the actuator's own), and the
    legs' length per pose is the leg Jacobian: ``C[:, :6] = J``, ``J B[6:12] = (M~ + M_A)^-1 K_sv``.
    1e-7: central differences of a smooth model."""
    act = sp.HydraulicActuator()
    plant = LinearPlant(platform, act)
    lin = linearise(plant)
    q0 = platform.home_pose
    J = platform.leg_jacobian(q0)
    np.testing.assert_allclose(lin.C[:, :6], J, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(lin.C[:, 6:], 0.0, atol=1e-9)  # lengths do not depend on the rates
    cs = platform.cylinder_space_dynamics(q0, np.zeros(6))
    want = np.linalg.solve(cs.M + np.diag(np.broadcast_to(act.M_A, (6,))), np.diag(np.broadcast_to(act.K_sv, (6,))))
    np.testing.assert_allclose(J @ lin.B[6:12], want, rtol=1e-7, atol=1e-9 * np.abs(want).max())
    np.testing.assert_allclose(lin.B[:6], 0.0, atol=1e-12)  # a command moves no pose at once
    np.testing.assert_allclose(lin.l0, platform.leg_lengths(q0), rtol=1e-15)


def test_the_sampled_map_predicts_one_period_of_the_nonlinear_hydraulic_plant(platform, rng):
    """From the rest state plus a small offset (1e-6 m of pose, 1e-4 m/s, 1e3 Pa; spools centred),
    one 10 ms period of the nonlinear plant (tight adaptive integration) is ``Ad dx`` to 1e-4: the
    linear model's error is second order in the offset. A held command moves the spools off
    their null, where the flow law has a kink (the supply edge one way, the return edge the other):
    the linearisation takes the mean of the two slopes, so the odd part of the responses to
    ``+du`` and ``-du`` (each spool on one side) is ``Bd du`` to 1e-4 (the pressures 1e-3). Leakage off: the rest state
    is then an exact equilibrium; Coulomb friction off: its slope at zero velocity is a smoothing."""
    plant = HydraulicPlant(
        platform, sp.HydraulicParameters(leakage=0.0), sp.HydraulicActuator(C_A=0.0, coulomb_friction=0.0)
    )
    lin = linearise(plant)
    dt = 0.01
    Ad, Bd = lin.sampled(dt)

    def run(x, u):  # noqa: ANN001, ANN202
        sol = scipy.integrate.solve_ivp(
            lambda t, y: plant.derivative(t, y, u), (0.0, dt), x, method="DOP853", rtol=1e-12, atol=1e-14
        )
        return sol.y[:, -1]

    rest = run(lin.x0, np.zeros(6))
    np.testing.assert_allclose(rest, lin.x0, rtol=1e-12, atol=1e-8)  # an equilibrium: 1 Pa of 1e7, nm
    dx = np.concatenate(
        [rng.normal(size=6) * 1e-6, rng.normal(size=6) * 1e-4, np.zeros(12), rng.normal(size=12) * 1e3]
    )  # fmt: skip
    got, want = run(lin.x0 + dx, np.zeros(6)) - rest, Ad @ dx
    for block in (slice(0, 6), slice(6, 12), slice(24, 36)):  # pose, rates, pressures: each to its own scale
        np.testing.assert_array_less(np.abs(got - want)[block], 1e-4 * np.abs(want[block]).max())
    du = rng.normal(size=6) * 5e-3
    odd = (run(lin.x0, du) - run(lin.x0, -du)) / 2
    want = Bd @ du
    # the pressures to 1e-3: the flow through an open edge depends on the drop it changes (second
    # order, 2e-4 of the drop here); the pose, rates and spools to 1e-4
    for block, tol in ((slice(0, 6), 1e-4), (slice(6, 12), 1e-4), (slice(12, 24), 1e-4), (slice(24, 36), 1e-3)):
        np.testing.assert_array_less(np.abs(odd - want)[block], tol * np.abs(want[block]).max())


def test_a_time_varying_plant_is_linearised_at_t_zero(platform):
    """``linearise`` differentiates the plant's derivative at t = 0 [s]: a plant whose derivative scales with
    ``1 + t`` gives the plain plant's A and B exactly (the scale is 1 at t = 0, and twice that at t = 1)."""

    class Ageing(LinearPlant):
        def derivative(self, t, x, u):
            return (1.0 + t) * super().derivative(t, x, u)

    plain, ageing = linearise(LinearPlant(platform)), linearise(Ageing(platform))
    np.testing.assert_array_equal(ageing.A, plain.A)
    np.testing.assert_array_equal(ageing.B, plain.B)


def test_bad_steps_periods_and_poses_are_refused(platform):
    plant = LinearPlant(platform, sp.HydraulicActuator())
    for step in (0.0, -1e-7, 1.5e-3, float("nan"), "1e-7"):
        with pytest.raises(InputError, match="step"):
            linearise(plant, step=step)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="q0"):
        linearise(plant, np.zeros(5))
    with pytest.raises(InputError, match="q0"):
        linearise(plant, np.full(6, np.nan))
    lin = linearise(plant)
    for dt in (0.0, -0.01, float("inf"), None):
        with pytest.raises(InputError, match="dt"):
            lin.sampled(dt)  # type: ignore[arg-type]


def test_modes_are_the_oscillatory_pairs_slowest_first_with_their_damping():
    """Two uncoupled oscillators (1.5 rad/s at 0.3 damping, 40 rad/s at 0.05) and a real pole:
    one entry per conjugate pair, ascending, the real pole left out; none below ``min_frequency``
    (the imaginary part, 1.43 rad/s for the slow one, against the default 1 rad/s)."""
    blocks = []
    for w, z in ((40.0, 0.05), (1.5, 0.3)):
        blocks.append(np.array([[0.0, 1.0], [-(w**2), -2 * z * w]]))
    A = np.zeros((5, 5))
    A[:2, :2], A[2:4, 2:4], A[4, 4] = blocks[0], blocks[1], -3.0
    lin = LinearisedPlant(A, np.zeros((5, 6)), np.zeros((6, 5)), np.zeros(5), np.zeros(6))
    w, zeta = lin.modes()
    np.testing.assert_allclose(w, [1.5, 40.0], rtol=1e-12)
    np.testing.assert_allclose(zeta, [0.3, 0.05], rtol=1e-12)
    assert lin.modes(min_frequency=2.0)[0].tolist() == pytest.approx([40.0], rel=1e-12)


def test_the_state_space_forms_are_the_linearisation_and_its_sampled_map(platform):
    """``to_lti`` and ``to_control`` hold the same matrices: continuous ``(A, B, C, 0)``, and at a period
    the ZOH map of :meth:`sampled` (python-control's own discretisation agrees to 1e-9: both are
    the exponential of the augmented matrix)."""
    control = python_control()  # python-control (a test extra), whatever folder the suite runs from
    lin = linearise(LinearPlant(platform, sp.HydraulicActuator()))
    cont, disc = lin.to_lti(), lin.to_lti(0.01)
    np.testing.assert_array_equal(cont.A, lin.A)
    np.testing.assert_array_equal(cont.B, lin.B)
    np.testing.assert_array_equal(cont.C, lin.C)
    assert not np.any(cont.D) and disc.dt == 0.01
    Ad, Bd = lin.sampled(0.01)
    np.testing.assert_array_equal(disc.A, Ad)
    np.testing.assert_array_equal(disc.B, Bd)
    ct = lin.to_control(0.01)
    assert ct.nstates == 12 and ct.ninputs == 6 and ct.noutputs == 6 and ct.dt == 0.01
    theirs = control.sample_system(lin.to_control(), 0.01, method="zoh")
    np.testing.assert_allclose(theirs.A, Ad, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(theirs.B, Bd, rtol=1e-9, atol=1e-12 * np.abs(Bd).max())
    assert sp.linearise is linearise and sp.LinearisedPlant is LinearisedPlant
