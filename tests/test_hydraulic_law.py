"""Known answers for the hydraulic plant's valve, orifice and chamber equations (``hydraulic_rates``).

The law, written out here independently of the kernel (``docs/physics.md``, the hydraulic plant):
a critically lapped four-way valve, orifice flow ``Q = K x sqrt(dp)`` per edge (smoothed near
``dp = 0`` over ``p_smooth``), chambers of volume ``V_0 + A (stroke travelled)``, pressure rates
``beta / V (Q -+ A ld -+ leak)``, leakage ``C_l (p_A - p_B)`` from A to B, and a second-order spool
``x'' = w_v^2 (cmd - x) - 2 zeta w_v x'`` held at its end stops. Each assert is an identity to
rounding (1e-12 relative): a flipped flow sign, a volume from the wrong end of the stroke, a leak
the wrong way or a spool gain off by a factor fails it.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from stewart_pin.model.hydraulics import HydraulicParameters
from stewart_pin.rig import Rig
from stewart_pin.simulation.plants import RK4_STEP_RADIANS, HydraulicPlant, RigErrors
from stewart_pin.simulation.plants.kernels import hydraulic_rates

HP = HydraulicParameters()
AA, AB = HP.area_cap, HP.area_rod
STROKE = np.tile([1.12, 1.62], (6, 1))


def _par(**changes: float) -> np.ndarray:
    hp = HydraulicParameters(**changes) if changes else HP
    wv = 2 * math.pi * hp.valve_frequency
    return np.array([hp.supply_pressure, hp.return_pressure, hp.bulk_modulus, hp.area_cap, hp.area_rod,
                     hp.dead_volume, hp.flow_gain, wv, hp.valve_damping, hp.leakage, hp.smoothing_pressure])  # fmt: skip


def _rates(xv, pA, pB, lengths=1.37, ld=0.0, xvd=0.0, cmd=0.0, par=None):  # noqa: ANN001, ANN202
    out = np.empty((5, 6))
    v = lambda a: np.broadcast_to(np.asarray(a, dtype=float), (6,)).copy()  # noqa: E731
    hydraulic_rates(v(xv), v(xvd), v(pA), v(pB), v(lengths), v(ld), v(cmd), STROKE, _par() if par is None else par, out)
    return out


def _orifice(x: float, dp: float) -> float:
    """``K x dp / (dp^2 + p_smooth^2)^(1/4)``: ``K x sqrt(|dp|) sign(dp)`` away from ``dp = 0``."""
    return HP.flow_gain * x * dp / (dp * dp + HP.smoothing_pressure**2) ** 0.25


def test_an_open_spool_fills_the_cap_side_from_supply_and_drains_the_rod_side_to_return():
    pA, pB, x, length = 80e5, 60e5, 0.4, 1.30
    out = _rates(x, pA, pB, lengths=length)
    VA = HP.dead_volume + AA * (length - 1.12)  # the cap chamber grows with the leg
    VB = HP.dead_volume + AB * (1.62 - length)
    QA = _orifice(x, HP.supply_pressure - pA)
    QB = -_orifice(x, pB - HP.return_pressure)
    leak = HP.leakage * (pA - pB)
    assert QA > 0 and QB < 0  # into A from supply, out of B to return
    assert out[2, 0] == pytest.approx(HP.bulk_modulus / VA * (QA - leak), rel=1e-12)
    assert out[3, 0] == pytest.approx(HP.bulk_modulus / VB * (QB + leak), rel=1e-12)
    assert out[2, 0] > 0 and out[3, 0] < 0
    assert out[4, 0] == pytest.approx(AA * pA - AB * pB, rel=1e-12)  # the cylinder force
    # far from dp = 0 the smoothing is small: the square-root law to (p_smooth / dp)^2 / 4
    dp = HP.supply_pressure - pA
    rel = (HP.smoothing_pressure / dp) ** 2 / 4
    assert QA == pytest.approx(HP.flow_gain * x * math.sqrt(dp), rel=2 * rel)


def test_a_closing_spool_reverses_the_edges():
    pA, pB, x = 80e5, 60e5, -0.3
    out = _rates(x, pA, pB)
    QA = _orifice(x, pA - HP.return_pressure)  # A drains to return (x < 0: negative flow)
    QB = -_orifice(x, HP.supply_pressure - pB)  # B fills from supply
    assert QA < 0 and QB > 0
    V = HP.dead_volume + AA * (1.37 - 1.12), HP.dead_volume + AB * (1.62 - 1.37)
    leak = HP.leakage * (pA - pB)
    assert out[2, 0] == pytest.approx(HP.bulk_modulus / V[0] * (QA - leak), rel=1e-12)
    assert out[3, 0] == pytest.approx(HP.bulk_modulus / V[1] * (QB + leak), rel=1e-12)


def test_the_piston_motion_compresses_one_chamber_and_expands_the_other():
    ld, length = 0.1, 1.5
    closed = _rates(0.0, 70e5, 70e5, lengths=length, ld=ld, par=_par(leakage=0.0))
    VA = HP.dead_volume + AA * (length - 1.12)
    VB = HP.dead_volume + AB * (1.62 - length)
    assert closed[2, 0] == pytest.approx(-HP.bulk_modulus / VA * AA * ld, rel=1e-12)  # extending: A expands
    assert closed[3, 0] == pytest.approx(HP.bulk_modulus / VB * AB * ld, rel=1e-12)  # B is compressed


def test_leakage_flows_from_the_higher_pressure_chamber():
    pA, pB = 90e5, 30e5
    out = _rates(0.0, pA, pB, par=_par(leakage=1e-12))
    VA, VB = HP.dead_volume + AA * 0.25, HP.dead_volume + AB * 0.25
    q = 1e-12 * (pA - pB)
    assert out[2, 0] == pytest.approx(-HP.bulk_modulus / VA * q, rel=1e-12)
    assert out[3, 0] == pytest.approx(HP.bulk_modulus / VB * q, rel=1e-12)


def test_the_spool_is_a_second_order_filter_held_at_its_end_stops():
    wv, zeta = 2 * math.pi * HP.valve_frequency, HP.valve_damping
    out = _rates(0.2, 70e5, 70e5, xvd=3.0, cmd=0.7)
    assert out[0, 0] == pytest.approx(3.0, rel=1e-15)
    assert out[1, 0] == pytest.approx(wv * wv * (0.7 - 0.2) - 2 * zeta * wv * 3.0, rel=1e-12)
    stop = _rates(1.0, 70e5, 70e5, xvd=2.0, cmd=1.0 + 0.5)  # at the stop, moving out, pushed out
    assert stop[0, 0] == 0.0 and stop[1, 0] == 0.0
    back = _rates(1.0, 70e5, 70e5, xvd=2.0, cmd=0.0)  # at the stop, pulled back: it may leave it
    assert back[0, 0] == 0.0 and back[1, 0] < 0.0
    beyond = _rates(1.2, 70e5, 70e5)  # a spool past its stop opens the valve fully, no more
    assert beyond[2, 0] == pytest.approx(_rates(1.0, 70e5, 70e5)[2, 0], rel=1e-15)


def test_the_flow_gain_gives_the_rated_flow_at_the_rated_drop():
    """``K = Q_n / sqrt(dp_n / 2)``: a fully open edge passes ``Q_n`` at half the rated drop across it."""
    assert HP.flow_gain * math.sqrt(HP.rated_drop / 2) == pytest.approx(HP.rated_flow, rel=1e-15)
    assert AA == pytest.approx(math.pi * HP.bore_diameter**2 / 4, rel=1e-15)
    assert AB == pytest.approx(math.pi * (HP.bore_diameter**2 - HP.rod_diameter**2) / 4, rel=1e-15)


def test_the_spools_negative_end_stop_and_a_gentle_push_against_a_stop():
    wv, zeta = 2 * math.pi * HP.valve_frequency, HP.valve_damping
    stop = _rates(-1.0, 70e5, 70e5, xvd=-2.0, cmd=-1.5)  # at the closing stop, moving and pushed further
    assert stop[0, 0] == 0.0 and stop[1, 0] == 0.0
    back = _rates(-1.0, 70e5, 70e5, xvd=-2.0, cmd=0.0)  # pulled back: free to leave
    assert back[0, 0] == 0.0 and back[1, 0] > 0.0
    free = _rates(-1.0, 70e5, 70e5, xvd=2.0, cmd=-1.5)  # at the stop but already moving away: not held
    assert free[0, 0] == 2.0
    beyond = _rates(-1.3, 70e5, 70e5)
    assert beyond[2, 0] == pytest.approx(_rates(-1.0, 70e5, 70e5)[2, 0], rel=1e-15)
    assert _rates(-0.5, 70e5, 70e5)[2, 0] != pytest.approx(beyond[2, 0], rel=1e-3)  # the clamp is at -1, not beyond
    # a push against the stop of less than 1 m/s^2: still held (the test is on the sign, not a size)
    xvd = 1e-6
    cmd = 1.0 + (0.5 + 2 * zeta * wv * xvd) / wv**2
    gentle = _rates(1.0, 70e5, 70e5, xvd=xvd, cmd=cmd)
    assert gentle[0, 0] == 0.0 and gentle[1, 0] == 0.0


def test_a_spool_between_its_stops_moves_freely_either_way():
    wv, zeta = 2 * math.pi * HP.valve_frequency, HP.valve_damping
    for xv, xvd in ((0.2, -3.0), (-0.5, -0.5), (0.9, 0.5), (-1.0, 0.5)):  # the last leaves the closing stop
        out = _rates(xv, 70e5, 70e5, xvd=xvd, cmd=0.1)
        assert out[0, 0] == xvd
        assert out[1, 0] == pytest.approx(wv * wv * (0.1 - xv) - 2 * zeta * wv * xvd, rel=1e-12)


# ------------------------------------------------------------------ the plant's oil columns and its start
@pytest.fixture(scope="module")
def plant(platform):
    return HydraulicPlant(platform, HydraulicParameters(dead_volume=6e-4, leakage=0.0))


def test_the_oil_columns_are_the_legs_stiffness_against_the_cylinder_space_inertia(plant):
    """Written out: V_A from the bottom of the stroke, V_B from its top, k = beta (A_A^2/V_A + A_B^2/V_B)."""
    p = plant.platform
    hp = plant.hydraulics
    q = p.home_pose + np.array([0.03, -0.02, 0.05, 0.02, -0.01, 0.03])  # off home: six different leg lengths
    lengths = p.leg_lengths(q)
    lo, hi = p.stroke_limits[:, 0], p.stroke_limits[:, 1]
    k = hp.bulk_modulus * (
        AA**2 / (hp.dead_volume + AA * (lengths - lo)) + AB**2 / (hp.dead_volume + AB * (hi - lengths))
    )
    M = p.cylinder_space_dynamics(q, np.zeros(6)).M + np.diag(np.broadcast_to(plant.actuator.M_A, (6,)))
    w = plant.oil_column_frequencies(q)
    assert np.all(np.diff(w) >= 0)
    for wi in w:  # each is a root of det(K - w^2 M) = 0: K - w^2 M singular
        s = np.linalg.svd(np.diag(k) - wi**2 * M, compute_uv=False)
        assert s.min() < 1e-9 * s.max()
    # and there are six of them: the sum of w^2 is the trace of M^-1 K
    np.testing.assert_allclose(np.sum(w**2), np.trace(np.linalg.solve(M, np.diag(k))), rtol=1e-10)
    assert plant.unmodelled_mode() == pytest.approx(plant.oil_column_frequencies().min(), rel=1e-15)
    assert plant.fastest_mode() == pytest.approx(max(plant.oil_column_frequencies().max(), 2 * math.pi * 100.0))


def test_the_step_count_follows_the_fastest_mode(plant):
    for dt in (0.01, 0.002):
        n = plant.steps_per_sample(dt)
        assert plant.fastest_mode() * dt / n <= RK4_STEP_RADIANS < plant.fastest_mode() * dt / (n - 1)


def test_the_start_holds_the_static_load_about_the_null_pressures(plant):
    """At rest: A_A p_A - A_B p_B = G~ and p_A + p_B = p_s + p_r (equal drops on both edges at null)."""
    p, hp = plant.platform, plant.hydraulics
    q0 = p.home_pose + np.array([0.0, 0.0, 0.04, 0.0, 0.02, 0.0])
    x0 = plant.initial_state(q0)
    np.testing.assert_array_equal(x0[:6], q0)
    np.testing.assert_array_equal(x0[6:24], 0.0)  # at rest, spools centred
    pA, pB = x0[24:30], x0[30:36]
    G = p.cylinder_space_dynamics(q0, np.zeros(6)).G
    np.testing.assert_allclose(AA * pA - AB * pB, G, rtol=1e-12, atol=1e-9 * np.abs(G).max())
    np.testing.assert_allclose(pA + pB, hp.supply_pressure + hp.return_pressure, rtol=1e-14)
    np.testing.assert_allclose(plant.cylinder_force(x0), G, rtol=1e-12, atol=1e-9 * np.abs(G).max())


@pytest.mark.parametrize("error", [-0.2, 0.0, 1.0])
def test_a_valve_gain_error_is_a_flow_error_and_the_linear_force_terms_are_dropped(platform, error):
    rig = Rig()
    plant = HydraulicPlant.from_rig(rig, platform, RigErrors(ksv_error=error, friction_scale=2.0))
    assert plant.hydraulics.rated_flow == pytest.approx(rig.hydraulics.rated_flow * (1 + error), rel=1e-15)
    assert plant.hydraulics.supply_pressure == rig.hydraulics.supply_pressure
    # the actuator keeps the nominal K_sv (the flow carries the error), no C_A, the friction scaled
    np.testing.assert_array_equal(plant.actuator.K_sv, rig.actuator.K_sv)
    assert np.all(np.asarray(plant.actuator.C_A) == 0.0)
    np.testing.assert_allclose(plant.actuator.viscous_friction, 2.0 * np.asarray(rig.actuator.viscous_friction))


def _summary(G, push=5000.0, pull=3000.0):
    return SimpleNamespace(static_leg_force=np.asarray(G, dtype=float), stall_push=push, stall_pull=pull)


def test_a_leg_that_cannot_hold_its_load_is_refused_naming_the_pressure_either_way():
    rig = Rig()
    assert HydraulicPlant.static_load_problem(rig, _summary([4999.0, 0, 0, 0, 0, -2999.0])) is None
    field, why = HydraulicPlant.static_load_problem(rig, _summary([5200.0, 0, 0, 0, 0, 0]))
    assert field == "hydraulics.supply_pressure"
    assert why.startswith("210 bar on a 100 mm bore gives 5000 N; the static leg load at home is 5200 N")
    field, why = HydraulicPlant.static_load_problem(rig, _summary([1000.0, 0, 0, 0, 0, -3100.0]))
    assert field == "hydraulics.supply_pressure"
    assert why.startswith(
        "210 bar on a 100 mm bore and 56 mm rod pulls at most 3000 N; a leg's static load at home pulls 3100 N"
    )
