"""The control layer's parts against hand-derived values: presets, network layers, filters, the ESO's law.

Each expected value here comes from the paper's text or from a derivation written in the test, not from
the package's own formula: the paper's printed gains, the bell's value at a chosen point, the exact
zero-order hold of the nominal leg by a matrix exponential, the deadbeat ratio of the sampled sliding law.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from stewart_pin.control import (
    ConventionalSMC,
    FANConfig,
    FuzzyAdaptiveNetwork,
    GainError,
    LegLimits,
    LegPID,
    ObserverGains,
    SlidingGains,
    SMCWithFAN,
    SMCWithSPO,
    SPOGains,
    bell,
    default_registry,
    state_form,
)
from stewart_pin.control.design import poles_at_bandwidth
from stewart_pin.control.eso import ExtendedStateObserver
from stewart_pin.control.gains import ESOGains
from stewart_pin.control.observer import SlidingPerturbationObserver, observer_error_matrix, zoh_coefficients
from stewart_pin.control.smc import SMCWithESO, SMCWithESOFAN

LIMITS = LegLimits(u_max=10.0, stroke_centre=1.4, stroke_half=0.2)


class Nominal:
    M_TL = np.full(6, 280.0)
    C_TL = np.full(6, 4500.0)
    K_sv = np.full(6, 2000.0)


class Ref:
    def __init__(self, l, ld=None, ldd=None):  # noqa: E741
        self.l = np.asarray(l, dtype=float)
        self.ld = np.zeros(6) if ld is None else np.asarray(ld, dtype=float)
        self.ldd = np.zeros(6) if ldd is None else np.asarray(ldd, dtype=float)


# ------------------------------------------------------------------ the paper's numbers (section IV)
def test_the_paper_presets_carry_the_papers_printed_gains():
    obs = ObserverGains.paper()
    assert (obs.k1, obs.k2, obs.a1, obs.a2, obs.eps) == (0.12, 2.4, 3.0, 5.0, 0.002)
    assert ObserverGains() == obs
    assert (obs.L1, obs.L2) == (0.12 / 0.002 + 3.0, 2.4 / 0.002 + 5.0)  # 63 and 1205 (docs/physics.md)
    fan = FANConfig.paper()
    assert (fan.gamma, fan.w1, fan.w2, fan.slope, fan.centres, fan.rules) == (
        0.95,
        20.0,
        100.0,
        3.278,
        (-1.0, 0.0, 1.0),
        9,
    )
    assert fan.adaptation_time is None and fan.time_constant is None
    # the defaults are the designed ones; the paper's are presets
    assert FANConfig() != fan and FANConfig().gamma is None and FANConfig().time_constant == 0.05
    assert FANConfig.designed().time_constant == 0.05 and FANConfig.designed(0.2).time_constant == 0.2
    sl = SlidingGains.paper()
    assert (sl.c, sl.K, sl.Phi) == (20.0, 40.0, 0.002)
    tuned = SlidingGains.tuned()
    assert (tuned.c, tuned.K) == (20.0, 40.0) and tuned.discrete_ratio(0.01) == pytest.approx(1.0)  # deadbeat
    assert SlidingGains() == tuned
    assert SPOGains.paper() == SPOGains(lam=20.0, sampled=False)
    assert SPOGains.designed() == SPOGains() and SPOGains().lam == 20.0 and SPOGains().sampled
    assert SPOGains().eps == obs.eps  # the baseline observer keeps the paper's boundary layer


def test_every_controller_defaults_to_the_papers_10_ms_period():
    for cls in (ConventionalSMC, SMCWithFAN, SMCWithSPO, SMCWithESO, SMCWithESOFAN, LegPID):
        assert cls(Nominal, limits=LIMITS).dt == 0.01, cls
    for name in ("smc-fan-paper", "smc-spo-paper"):  # the preset factories called directly
        assert default_registry.factory(name)(Nominal, limits=LIMITS).dt == 0.01, name
    assert default_registry.create("smc", Nominal, limits=LIMITS).dt == 0.01


# ------------------------------------------------------------------ the network's layers (Eq. 7-11)
def test_the_bell_at_two_half_widths_has_its_closed_form_value():
    # mu(z) = 1 / (1 + |(z - c)/a|^(2b)): at z = c + 2a it is 1 / (1 + 2^(2b)), at c + a/2 it is 1 / (1 + 2^(-2b))
    b = 3.278
    assert float(bell(np.array(1.0 + 2 * 0.5), 1.0, 0.5, b)) == pytest.approx(1 / (1 + 2 ** (2 * b)), rel=1e-12)
    assert float(bell(np.array(-0.25), 0.0, 0.5, b)) == pytest.approx(1 / (1 + 2 ** (-2 * b)), rel=1e-12)


def test_normalise_maps_the_stroke_and_the_velocity_scale_to_the_unit_square_and_clips():
    net = FuzzyAdaptiveNetwork(FANConfig(), limits=LIMITS)
    pos = np.array([1.4, 1.5, 1.3, 1.9, 0.0, 1.45])  # centre, +half/2, -half/2, beyond, beyond, +half/4
    vel = np.array([0.0, 0.15, -0.15, 1.0, -1.0, 0.075])  # velocity_scale 0.3 m/s
    z = net.normalise(pos, vel)
    np.testing.assert_allclose(z[:, 0], [0, 0.5, -0.5, 1, -1, 0.25], atol=1e-12)
    np.testing.assert_allclose(z[:, 1], [0, 0.5, -0.5, 1, -1, 0.25], atol=1e-12)
    explicit = FuzzyAdaptiveNetwork(FANConfig(position_centre=1.0, position_scale=0.5), limits=LIMITS)
    np.testing.assert_allclose(explicit.normalise(np.full(6, 1.25), np.zeros(6))[:, 0], 0.5)
    # what `stewart-pin design` prints of the network: the scales it normalises by, the rig's or given
    assert net.input_scales == (1.4, 0.2, 0.3) and explicit.input_scales == (1.0, 0.5, 0.3)
    assert FuzzyAdaptiveNetwork(FANConfig(velocity_scale=0.06), limits=LIMITS).input_scales[2] == 0.06


def test_the_basis_is_the_normalised_product_of_the_two_inputs_memberships():
    """Eq. 7-8 written out with loops: ``phi_ij = mu_i(z1) mu_j(z2) / sum``, rule (i, j) at ``3 i + j``."""
    net = FuzzyAdaptiveNetwork(FANConfig(), limits=LIMITS)
    z = np.column_stack([np.linspace(-1, 1, 6), np.array([0.3, -0.7, 0.0, 1.0, -0.2, 0.55])])
    got = net.basis(z)
    for leg in range(6):
        mu = [[1 / (1 + abs((z[leg, k] - c) / 0.5) ** (2 * 3.278)) for c in (-1.0, 0.0, 1.0)] for k in range(2)]
        phi = np.array([mu[0][i] * mu[1][j] for i in range(3) for j in range(3)])
        np.testing.assert_allclose(got[leg], phi / phi.sum(), rtol=1e-12)


def test_reset_zeroes_the_weights_and_leakage_decays_them_geometrically():
    sigma, dt, n = 2.0, 0.01, 50
    net = FuzzyAdaptiveNetwork(FANConfig(gamma=0.95, leakage=sigma), limits=LIMITS)
    net.theta[:] = 3.0
    phibar = net.basis(np.zeros((6, 2)))
    for _ in range(n):  # no errors: only the leakage acts, theta <- (1 - dt sigma) theta
        net.adapt(phibar, np.zeros(6), np.zeros(6), dt)
    np.testing.assert_allclose(net.theta, 3.0 * (1 - dt * sigma) ** n, rtol=1e-12)
    net.reset()
    assert not net.theta.any() and not net.output(phibar).any()


def test_a_designed_learning_rate_solves_the_time_constant_for_each_legs_own_damping():
    """``gamma = (L2 + a L1) / (tau (w1 + w2 L1) |phibar|^2)`` at the centre of the input square."""
    from stewart_pin.control.estimator import PerturbationEstimator

    nominal = type("N", (), {"M_TL": 280.0, "C_TL": np.array([1, 2, 3, 4, 5, 6]) * 1000.0, "K_sv": 2000.0})()
    form = state_form(nominal)
    est = PerturbationEstimator(ObserverGains(), FANConfig.designed(0.05), form, 0.01, limits=LIMITS)
    mu = [1 / (1 + abs(c / 0.5) ** (2 * 3.278)) for c in (-1.0, 0.0, 1.0)]
    phi = np.array([mi * mj for mi in mu for mj in mu])
    phi_sq = float(np.sum((phi / phi.sum()) ** 2))
    a = np.array([1, 2, 3, 4, 5, 6]) * 1000.0 / 280.0
    np.testing.assert_allclose(est.network.gamma, (1205 + a * 63) / (0.05 * (20 + 100 * 63) * phi_sq), rtol=1e-12)
    paper = PerturbationEstimator(ObserverGains(), FANConfig.paper(), form, 0.01, limits=LIMITS)
    np.testing.assert_array_equal(paper.network.gamma, 0.95)
    default = PerturbationEstimator(ObserverGains(), FANConfig(), form, 0.01, limits=LIMITS)
    np.testing.assert_array_equal(default.network.gamma, est.network.gamma)  # the default is the design
    from stewart_pin.control.fuzzy import centre_basis_square

    assert centre_basis_square(FANConfig()) == pytest.approx(phi_sq, rel=1e-14)


def test_advance_before_any_estimate_learns_nothing_and_moves_the_observer_as_a_zero_estimate_would():
    """A fresh estimator advanced before it has estimated: no error to learn from (the weights stay
    zero) and the observer driven with ``Psi_a^ = 0``, as the observer alone (``learning=False``)
    driven after its estimate."""
    from stewart_pin.control.estimator import PerturbationEstimator

    form = state_form(Nominal)
    y, u = np.linspace(1.38, 1.43, 6), np.linspace(-0.5, 0.5, 6)
    first = PerturbationEstimator(ObserverGains(), FANConfig(), form, 0.01, limits=LIMITS)
    alone = PerturbationEstimator(ObserverGains(), FANConfig(), form, 0.01, limits=LIMITS, learning=False)
    first.advance(y, u)
    alone.estimate(y)
    alone.advance(y, u)
    np.testing.assert_array_equal(first.network.theta, np.zeros((6, FANConfig().rules)))
    np.testing.assert_array_equal(first.observer.x1, alone.observer.x1)
    np.testing.assert_array_equal(first.observer.x2, alone.observer.x2)
    assert first.observer.x1.shape == (6,) and first.psi_a.shape == (6,)
    # with the true velocity (the "oracle" error) there is an error to learn from at once: one step
    # of Eq. 11 on the uniform basis of no estimate yet, the position error zero
    from stewart_pin.control.fuzzy import FuzzyAdaptiveNetwork

    cfg = FANConfig(velocity_error="oracle")
    oracle = PerturbationEstimator(ObserverGains(), cfg, form, 0.01, limits=LIMITS)
    x2_true, x2_hat = np.linspace(0.01, 0.06, 6), oracle.observer.x2.copy()
    oracle.advance(y, u, x2_true=x2_true)
    by_hand = FuzzyAdaptiveNetwork(cfg, limits=LIMITS, gamma=oracle.network.gamma)
    by_hand.adapt(np.full((6, cfg.rules), 1.0 / cfg.rules), np.zeros(6), x2_hat - x2_true, 0.01)
    assert np.all(by_hand.theta != 0.0)
    np.testing.assert_array_equal(oracle.network.theta, by_hand.theta)


def test_a_rate_and_a_time_constant_together_are_refused_and_a_bare_network_needs_a_rate():
    with pytest.raises(GainError, match="adaptation_time"):
        FANConfig(gamma=1.0, adaptation_time=0.1)
    net = FuzzyAdaptiveNetwork(FANConfig(), limits=LIMITS)  # designed, and no nominal model to design on
    with pytest.raises(GainError, match="gamma"):
        net.adapt(np.full((6, 9), 1 / 9), np.zeros(6), np.zeros(6), 0.01)
    np.testing.assert_array_equal(FuzzyAdaptiveNetwork(FANConfig(), limits=LIMITS, gamma=2.0).gamma, 2.0)


def test_the_paper_gain_names_fix_the_papers_presets_and_refuse_another():
    fan = default_registry.create("smc-fan-paper", Nominal, 0.01, limits=LIMITS)
    np.testing.assert_array_equal(fan.estimator.network.gamma, 0.95)
    spo = default_registry.create("smc-spo-paper", Nominal, 0.01, limits=LIMITS)
    assert spo.observer.L == (60.0, 1200.0, 8000.0)  # 3 lam, 3 lam^2, lam^3 at lam = 20
    assert np.ndim(default_registry.create("smc-spo", Nominal, 0.01, limits=LIMITS).observer.L[0]) == 1  # per leg
    with pytest.raises(GainError, match="smc-fan-paper.fan"):
        default_registry.create("smc-fan-paper", Nominal, 0.01, limits=LIMITS, fan=FANConfig())


def test_shifting_the_network_moves_its_output_by_exactly_the_step_unless_projected():
    net = FuzzyAdaptiveNetwork(FANConfig(), limits=LIMITS, gamma=0.0)
    z = np.column_stack([np.linspace(-0.9, 0.9, 6), np.linspace(0.5, -0.5, 6)])
    phibar = net.basis(z)
    delta = np.array([0.5, -1.0, 2.0, 0.0, 3.0, -0.25])
    moved = net.shift(phibar, delta)
    np.testing.assert_allclose(moved, delta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(net.output(phibar), delta, rtol=1e-12, atol=1e-15)
    cut = net.shift(phibar, np.full(6, 1e6))  # far beyond theta_max: the projection cuts the step
    assert np.all(cut < 1e6) and np.all(np.abs(net.theta) <= FANConfig().theta_max)


# ------------------------------------------------------------------ the observers
def test_zoh_coefficients_equal_the_matrix_exponential_of_the_nominal_leg_down_to_tiny_damping():
    """``expm`` of ``[[0, 1, 0], [0, -a, 1], [0, 0, 0]] T`` holds ``e``, ``p`` and ``g12`` (the series branch too)."""
    T = 0.01
    for a in (0.0, 1e-9, 3e-5, 9e-5, 0.5, 16.0, 438.0):
        E = scipy.linalg.expm(np.array([[0.0, 1.0, 0.0], [0.0, -a, 1.0], [0.0, 0.0, 0.0]]) * T)
        e, p, dt, g12 = (float(np.asarray(c).ravel()[0]) for c in zoh_coefficients(np.array([a]), T))
        assert e == pytest.approx(E[1, 1], rel=1e-14)
        assert p == pytest.approx(E[0, 1], rel=1e-13) and p == pytest.approx(E[1, 2], rel=1e-13)
        assert g12 == pytest.approx(E[0, 2], rel=1e-12)  # the a -> 0 series is 1e-12 from the exact form
        assert dt == T


def test_the_continuous_error_matrix_has_the_damped_characteristic_polynomial():
    # x~1' = x~2 - L1 x~1, x~2' = -a x~2 - L2 x~1: s^2 + (L1 + a) s + (L2 + a L1)
    g, a = ObserverGains.paper(), 16.0
    A = observer_error_matrix(g, a)
    np.testing.assert_allclose(np.poly(A), [1, g.L1 + a, g.L2 + a * g.L1], rtol=1e-12)
    np.testing.assert_allclose(np.poly(observer_error_matrix(g)), [1, g.L1, g.L2], rtol=1e-12)


def test_the_spo_position_rate_is_linear_inside_its_boundary_layer_and_saturates_outside():
    form = state_form(Nominal)
    obs = SlidingPerturbationObserver(SPOGains(lam=20.0, eps=0.002, sampled=False), form, 0.01)
    obs.x2 = np.full(6, 0.1)
    err = np.array([0.001, -0.001, 0.01, -0.01, 0.0, 0.002])
    # x1^' = x2^ - k1 sat(x~1 / eps), k1 = l1 eps = 3 lambda eps
    expected = 0.1 - 60.0 * 0.002 * np.clip(err / 0.002, -1, 1)
    np.testing.assert_allclose(obs.position_rate(err), expected, rtol=1e-12)


def test_bandwidth_poles_are_the_sampled_image_and_out_of_range_bandwidths_are_refused():
    np.testing.assert_allclose(poles_at_bandwidth("eso", 80.0, 0.01), np.full(3, math.exp(-0.8)), rtol=1e-15)
    np.testing.assert_allclose(poles_at_bandwidth("sso", 30.0, 0.002), np.full(2, math.exp(-0.06)), rtol=1e-15)
    from stewart_pin.control import GainError

    poles_at_bandwidth("eso", 2999.0, 0.01)  # bandwidth T = 29.99 is allowed
    poles_at_bandwidth("eso", 0.5, 0.01)  # and a slow one
    for bad in (0.0, -1.0, 3000.0, math.inf, math.nan):
        with pytest.raises(GainError):
            poles_at_bandwidth("eso", bad, 0.01)


def test_the_eso_estimate_filter_is_a_first_order_low_pass_at_its_cut_off():
    """With no innovation ``x3`` holds; the filtered estimate covers ``1 - exp(-2 pi f T n)`` of a step in n samples."""
    f, T = 5.0, 0.01
    obs = ExtendedStateObserver(ESOGains(filter_hz=f), state_form(Nominal), T)
    obs.reset(np.zeros(6))
    obs.x3 = np.ones(6)
    for n in range(1, 41):
        obs.advance(obs.x1.copy(), np.zeros(6))  # y = x1^: no innovation
        np.testing.assert_allclose(obs.psi_a, 1 - math.exp(-2 * math.pi * f * T * n), rtol=1e-12)
    slow = ExtendedStateObserver(ESOGains(filter_hz=0.5), state_form(Nominal), T)
    slow.x3 = np.ones(6)
    slow.advance(slow.x1.copy(), np.zeros(6))
    np.testing.assert_allclose(slow.psi_a, 1 - math.exp(-2 * math.pi * 0.5 * T), rtol=1e-12)  # filters below 1 Hz too
    unfiltered = ExtendedStateObserver(ESOGains(), state_form(Nominal), T)
    unfiltered.x3 = np.full(6, 2.0)
    unfiltered.advance(unfiltered.x1.copy(), np.zeros(6))
    np.testing.assert_allclose(unfiltered.psi_a, 2.0)


# ------------------------------------------------------------------ the ESO's sampled sliding law
def test_smc_eso_on_the_exact_nominal_leg_is_deadbeat_on_its_surface_then_decays_at_the_hand_derived_ratio():
    """On the exact ZOH model of the nominal leg, with the observer started at the plant's state.

    The law puts ``s_k+1 = s_k - T K sat(s_k / Phi)``; with the tuned gains (``K T / Phi = 1``) and
    ``|s_0| < Phi`` that is ``s_1 = 0`` and ``s_k = 0`` after. Then ``v_k = -c e_k`` at each sample, and the
    command that keeps ``s_k+1 = 0`` from ``(e_k, v_k)`` (``e_k+1 = e_k + p v_k + g12 w``,
    ``v_k+1 = E v_k + p w``, ``w = b u``) gives ``e_k+1 = rho e_k`` with
    ``rho = 1 - c p - c g12 (1 - E - c p) / (p + c g12)``.
    """
    T, c = 0.01, 20.0
    form = state_form(Nominal)
    a, b = float(form.a[0]), float(form.b[0])
    Phi = scipy.linalg.expm(np.array([[0.0, 1.0, 0.0], [0.0, -a, 1.0], [0.0, 0.0, 0.0]]) * T)
    E, p, g12 = Phi[1, 1], Phi[0, 1], Phi[0, 2]
    rho = 1 - c * p - c * g12 * (1 - E - c * p) / (p + c * g12)
    ctrl = SMCWithESO(Nominal, T, sliding=SlidingGains.tuned(), limits=LIMITS)  # the law's test: Phi 0.4 > |s_0|
    l0, target = np.full(6, 1.40), np.full(6, 1.41) + np.arange(6) * 1e-3  # 10-15 mm steps
    x, v = l0.copy(), np.zeros(6)
    ctrl.reset(0.0, x)
    es, ss = [], []
    for k in range(30):
        u = ctrl.step(k * T, x, Ref(target))
        assert np.all(np.abs(u) < LIMITS.u_max)
        w = b * u
        x, v = x + p * v + g12 * w, E * v + p * w
        e = x - target
        es.append(e)
        ss.append(v + c * e)
    es, ss = np.array(es), np.array(ss)
    assert np.abs(ss).max() < 1e-12  # on the surface from the first sample on
    np.testing.assert_allclose(es[1:] / es[:-1], rho, rtol=1e-8)
    assert 0 < rho < 1 and rho == pytest.approx(math.exp(-c * T), abs=0.02)  # close to the continuous e^{-cT}


def test_every_observer_controller_reports_the_observer_error_with_the_papers_sign():
    """``x~1 = x1^ - x1`` (Eq. 4): an observer started at 1.40 m that then measures 1.401 m reports -1 mm."""
    for cls in (SMCWithFAN, SMCWithSPO, SMCWithESO):
        ctrl = cls(Nominal, 0.01, limits=LIMITS)
        ctrl.reset(0.0, np.full(6, 1.40))
        ctrl.step(0.0, np.full(6, 1.401), Ref(np.full(6, 1.40)))
        np.testing.assert_allclose(ctrl.report()["x1_err"], -0.001, rtol=1e-9, err_msg=cls.__name__)


def _exact_leg(a: float, T: float) -> np.ndarray:
    """The nominal leg ``x'' = -a x' + w`` over one sample with ``w`` held: ``expm`` of the augmented system."""
    return scipy.linalg.expm(np.array([[0.0, 1.0, 0.0], [0.0, -a, 1.0], [0.0, 0.0, 0.0]]) * T)


@pytest.mark.parametrize("Phi", [0.4, 0.8])
def test_smc_eso_under_an_unknown_perturbation_and_an_accelerating_reference_keeps_the_predicted_surface(Phi):
    """The law puts the observer's own predicted surface on zero, so the true surface is what the observer misses.

    Plant: the exact ZOH of ``x'' = -a x' + b u + Psi_a`` with a constant ``Psi_a`` the observer does not know
    at the start. Reference with constant acceleration (its Taylor step over a sample is exact). With the
    observer error ``x~ = x^ - x`` evolving as ``x~_k+1 = F x~_k``, ``F = A - L e1^T`` (``A`` the exact
    augmented ZOH, ``L`` the object's gains), and the predicted surface contracting inside the boundary
    layer, ``s^_k = (1 - K T / Phi)^k s^_0`` (deadbeat for ``Phi = 0.4``), the true surface is
    ``s_k = s^_k - (c x~1_k + x~2_k)`` with ``x~_k = F^k x~_0``.
    """
    T, c = 0.01, 20.0
    form = state_form(Nominal)
    a, b = float(form.a[0]), float(form.b[0])
    Z = _exact_leg(a, T)
    E, p, g12 = Z[1, 1], Z[0, 1], Z[0, 2]
    K = 40.0
    ctrl = SMCWithESO(Nominal, T, sliding=SlidingGains(c=c, K=K, Phi=Phi), limits=LIMITS)
    L = ctrl.observer.L[:, 0]
    A = np.array([[1, p, g12], [0, E, p], [0, 0, 1]])
    F = A - np.outer(L, [1.0, 0.0, 0.0])
    psi_a = -1.5  # [m/s^2], unknown to the observer at the start
    l0, v0, acc = 1.40, 0.02, 0.3
    x, v = np.full(6, l0), np.zeros(6)
    ctrl.reset(0.0, x)
    x_err0 = np.array([0.0, 0.0, -psi_a])  # observer at the true position and velocity, x3^ = 0
    s_hat0 = 0.0 - v0 + c * (l0 - (l0 + 0.005))  # x2^ = 0, x1^ = l0: -0.12 m/s, inside the boundary layer
    for k in range(40):
        t = k * T
        ref = Ref(np.full(6, l0 + 0.005 + v0 * t + 0.5 * acc * t * t), np.full(6, v0 + acc * t), np.full(6, acc))
        u = ctrl.step(t, x, ref)
        assert np.all(np.abs(u) < LIMITS.u_max)
        w = b * u + psi_a
        x, v = x + p * v + g12 * w, E * v + p * w
        t1 = (k + 1) * T
        s_true = (v - (v0 + acc * t1)) + c * (x - (l0 + 0.005 + v0 * t1 + 0.5 * acc * t1 * t1))
        xe = np.linalg.matrix_power(F, k + 1) @ x_err0
        s_hat = (1 - K * T / Phi) ** (k + 1) * s_hat0
        np.testing.assert_allclose(s_true, s_hat - (c * xe[0] + xe[1]), rtol=0, atol=1e-9, err_msg=f"sample {k + 1}")


@pytest.mark.parametrize("name", ["smc-fan", "smc-fan-paper", "smc-spo", "smc-eso", "smc-eso-fan"])
def test_each_estimate_converges_to_a_known_perturbation_force_with_eq_22s_sign(name):
    """``Psi = K_sv u - M_TL l'' - C_TL l'`` (Eq. 22): a plant ``M l'' + C l' = K u - d`` has ``Psi = d``, here +600 N."""
    T, d = 0.01, 600.0
    form = state_form(Nominal)
    a, b = float(form.a[0]), float(form.b[0])
    Phi = _exact_leg(a, T)
    E, p, g12 = Phi[1, 1], Phi[0, 1], Phi[0, 2]
    ctrl = default_registry.create(name, Nominal, T, limits=LIMITS)
    x, v = np.full(6, 1.40), np.zeros(6)
    ctrl.reset(0.0, x)
    for k in range(400):
        u = ctrl.step(k * T, x, Ref(np.full(6, 1.40)))
        w = b * u - d / 280.0
        x, v = x + p * v + g12 * w, E * v + p * w
    rep = ctrl.report()
    # 4 s: many time constants of each estimator, except the paper's FAN rate (0.40 s here: 10 of them, 2 %)
    np.testing.assert_allclose(rep["psi_hat"], d, rtol=0.02)
    # and the law uses it: the leg holds the reference (d uncompensated would leave d Phi / (M K c) = 1.1 mm)
    np.testing.assert_allclose(x, 1.40, atol=0.02 * d / 280.0 * 0.4 / (40.0 * 20.0))
    if name.startswith(("smc-fan", "smc-spo")):  # the measurable velocity error of the sliding observers
        L1 = ctrl.observer.L[0] if name == "smc-spo" else ObserverGains().L1
        np.testing.assert_allclose(rep["x2_err"], L1 * rep["x1_err"], rtol=1e-12)
    if name == "smc-eso-fan":  # the constant has moved into the network; the observer's x3 keeps almost none
        carried = -280.0 * ctrl.network.output(ctrl._phibar)
        np.testing.assert_allclose(carried, d, rtol=0.02)
        assert np.all(np.abs(ctrl.observer.x3) * 280.0 < 0.02 * d)


def test_the_stacked_network_takes_over_from_the_eso_without_changing_the_total_estimate():
    """After each step ``x3 + f(x^_k)`` equals the estimate reported at ``t_k`` (the transfer preserves it)."""
    ctrl = default_registry.create("smc-eso-fan", Nominal, 0.01, limits=LIMITS)
    ctrl.reset(0.0, np.full(6, 1.40))
    rng = np.random.default_rng(3)
    for k in range(50):
        y = 1.40 + 1e-3 * np.sin(0.3 * k + np.arange(6)) + 1e-5 * rng.standard_normal(6)
        ctrl.step(k * 0.01, y, Ref(np.full(6, 1.40)))
        total = ctrl.observer.x3 + ctrl.network.output(ctrl._phibar)
        np.testing.assert_allclose(total, ctrl.report()["psi_a_hat"], rtol=1e-12, atol=1e-12)
    with pytest.raises(GainError, match="time constant"):
        default_registry.create("smc-eso-fan", Nominal, 0.01, limits=LIMITS, fan=FANConfig.paper())


def test_the_transfer_also_keeps_the_filtered_estimate_the_law_uses():
    """With an estimate filter the law reads ``psi_a`` (low-passed ``x3``) + ``f``: the transfer keeps that sum too."""
    ctrl = SMCWithESOFAN(Nominal, 0.01, observer=ESOGains(filter_hz=5.0), limits=LIMITS)
    ctrl.reset(0.0, np.full(6, 1.40))
    for k in range(30):
        ctrl.step(k * 0.01, 1.40 + 1e-3 * np.sin(0.2 * k + np.arange(6)), Ref(np.full(6, 1.40)))
    obs = ctrl.observer
    learned = ctrl._learned()
    before_law, before_total = obs.psi_a + learned, obs.x3 + learned
    ctrl._learn(learned)
    after = ctrl.network.output(ctrl._phibar)
    assert np.any(after != learned)  # something moved
    np.testing.assert_allclose(obs.psi_a + after, before_law, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(obs.x3 + after, before_total, rtol=1e-12, atol=1e-12)


def test_law_17c_with_the_measurable_velocity_error_is_law_17m():
    """17c: ``kappa = L1 x~2 + (L2 + c L1 - L1^2) x~1``; with ``x~2 = L1 x~1`` that is 17m's ``(L2 + c L1) x~1``."""
    ua, ub = [], []
    for law, out in (("17m", ua), ("17c", ub)):
        ctrl = SMCWithFAN(Nominal, 0.01, law=law, limits=LIMITS)
        ctrl.reset(0.0, np.full(6, 1.40))
        for k, y in enumerate(np.linspace(1.40, 1.401, 5)):
            out.append(ctrl.step(k * 0.01, np.full(6, y), Ref(np.full(6, 1.40))))
    np.testing.assert_allclose(ua, ub, rtol=1e-12, atol=1e-15)


def test_the_oracle_velocity_error_is_the_observer_minus_the_true_velocity():
    ctrl = SMCWithFAN(Nominal, 0.01, fan=FANConfig(velocity_error="oracle"), limits=LIMITS)
    ctrl.reset(0.0, np.full(6, 1.40))  # x2^ = 0
    ctrl.x2_true = np.full(6, 0.1)
    ctrl.step(0.0, np.full(6, 1.40), Ref(np.full(6, 1.40)))
    np.testing.assert_allclose(ctrl.report()["x2_err"], -0.1)


def test_the_pid_derivative_is_a_first_order_lag_of_its_filter_time_constant_and_the_integral_does_not_wind_up():
    """The PID of a triple pole ``w``: ``b u = 3 w^2 e + w^3 int e + 3 w e'_f`` (+ feed-forward, zero here).

    For an error ramp of slope ``r`` the filtered derivative ``e'_f`` covers 63 % of ``r`` after about the
    filter's time constant ``tf`` (backward Euler at ``T``: between ``tf`` and ``tf + T``). While the command
    is saturated the integral holds, so when the error vanishes the command is back at zero at once.
    """
    T, w, tf, r = 0.01, 12.0, 0.02, -0.01
    form = state_form(Nominal)
    b = float(form.b[0])
    ctrl = LegPID(Nominal, T, limits=LIMITS)
    assert (ctrl.gains.omega, ctrl.gains.derivative_filter) == (w, tf)
    ctrl.reset(0.0, np.full(6, 1.40))
    integral, frac = 0.0, []
    for k in range(20):
        e = r * k * T  # e = l_d - y
        u = ctrl.step(k * T, np.full(6, 1.40 - e), Ref(np.full(6, 1.40)))
        ed = (b * u[0] - 3 * w * w * e - w**3 * integral) / (3 * w)
        integral += e * T
        frac.append(ed / r)
    t63 = T * next(k for k, f in enumerate(frac) if f >= 0.632)
    assert tf <= t63 <= tf + T + 1e-12, (t63, frac)
    assert frac[-1] == pytest.approx(1.0, abs=0.01)
    sat = LegPID(Nominal, T, limits=LIMITS)
    sat.reset(0.0, np.full(6, 1.40))
    for k in range(50):  # 300 mm of error: far beyond the valve (3 w^2 e / b = 18 V)
        assert np.all(sat.step(k * T, np.full(6, 1.10), Ref(np.full(6, 1.40))) == LIMITS.u_max)
    for k in range(50, 80):  # the error gone: the derivative's kick decays, the integral held while saturated
        back = sat.step(k * T, np.full(6, 1.40), Ref(np.full(6, 1.40)))
    assert np.all(np.abs(back) < 0.05 * LIMITS.u_max), back  # a wound-up integral would hold the valve open


@pytest.mark.parametrize("a", [0.5, 16.0, 438.0])
def test_the_sliding_state_observers_error_map_is_the_designed_sso_map(a):
    """One step of the object from a state and from that state perturbed (inside the 2 mm boundary layer)."""
    from stewart_pin.control.design import error_map
    from stewart_pin.control.observer import SlidingStateObserver, discrete_error_matrix

    T = 0.01
    nominal = type("N", (), {"M_TL": 100.0, "C_TL": 100.0 * a, "K_sv": 1000.0})()
    obs = SlidingStateObserver(ObserverGains(), state_form(nominal), T)

    def step(x):  # noqa: ANN001, ANN202
        obs.reset(np.full(6, x[0]))
        obs.x2 = np.full(6, x[1])
        obs.advance(np.full(6, 1.4), np.full(6, 0.2), np.full(6, -1.0))  # the perturbation known: psi_a given
        return np.array([obs.x1[0], obs.x2[0]])

    base = np.array([1.4, 0.05])
    F = np.column_stack([(step(base + 1e-6 * np.eye(2)[j]) - step(base)) / 1e-6 for j in range(2)])
    np.testing.assert_allclose(F, error_map("sso", (63.0, 1205.0), a, T), rtol=0, atol=1e-7)
    np.testing.assert_allclose(discrete_error_matrix(ObserverGains(), a, T), F, rtol=0, atol=1e-7)


@pytest.mark.parametrize("bad", [0.0, -40.0, math.nan, math.inf, "40"])
def test_a_bad_perturbation_bandwidth_is_refused_naming_it(bad):
    from stewart_pin.control import GainError

    with pytest.raises(GainError, match="perturbation_bandwidth"):
        ESOGains(perturbation_bandwidth=bad)


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, "5"])
def test_a_bad_estimate_filter_is_refused_naming_it(bad):
    from stewart_pin.control import GainError

    with pytest.raises(GainError, match="filter_hz"):
        ESOGains(filter_hz=bad)
    assert ESOGains(filter_hz=0.0).filter_hz == 0.0  # 0: no filter


# ------------------------------------------------------------------ ablation variants and the printed Eq. 25
def _drive(ctrl, steps=30, seed=3):
    """Commands of ``ctrl`` over a measured sequence near mid-stroke, with a moving reference."""
    rng = np.random.default_rng(seed)
    y = np.full(6, 1.4)
    ctrl.reset(0.0, y)
    out = []
    for k in range(steps):
        y = y + 1e-4 * rng.standard_normal(6)
        t = 0.01 * k
        ref = Ref(
            1.4 + 0.01 * np.sin(t + np.arange(6)), 0.01 * np.cos(t + np.arange(6)), -0.01 * np.sin(t + np.arange(6))
        )
        out.append((y.copy(), ref, ctrl.step(t, y, ref), dict(ctrl.report())))
    return out


def test_printed_eq25_is_the_printed_law_in_volts():
    """u = -K sat(s/Phi) - c e' + l_d'' with e' the backward difference: no 1/b, no a x2 (the print)."""
    g = SlidingGains(c=20.0, K=3.0, Phi=0.4)
    ctrl = default_registry.create("smc-paper-printed", Nominal(), 0.01, limits=LIMITS, sliding=g)
    prev = np.full(6, 1.4)
    for y, ref, u, _ in _drive(ctrl):
        ed = (y - prev) / 0.01 - ref.ld
        s = ed + 20.0 * (y - ref.l)
        want = np.clip(-3.0 * np.clip(s / 0.4, -1, 1) - 20.0 * ed + ref.ldd, -10, 10)
        np.testing.assert_allclose(u, want, rtol=0, atol=1e-12)  # the same arithmetic, reordered
        prev = y
    assert default_registry.create("smc-paper-printed", Nominal(), 0.01, limits=LIMITS).sliding == SlidingGains.tuned()


def test_network_off_estimates_nothing_and_learns_nothing():
    ctrl = default_registry.create("smc-fan-no-network", Nominal(), 0.01, limits=LIMITS, sliding=SlidingGains.tuned())
    for *_, rep in _drive(ctrl):
        assert np.all(rep["psi_a_hat"] == 0.0)
    assert np.all(ctrl.estimator.network.theta == 0.0)
    # the same controller with the network on does estimate
    on = SMCWithFAN(Nominal(), 0.01, sliding=SlidingGains.tuned(), limits=LIMITS)
    _drive(on)
    assert np.abs(on.estimator.network.theta).max() > 0.0


def test_the_differenced_variant_is_conventional_smc_less_the_networks_estimate():
    """smc-fan-differenced = Eq. 25 (ConventionalSMC, the same gains) - Psi_a^ / b, the network read before the step."""
    g = SlidingGains(c=20.0, K=2.0, Phi=2.0)  # a wide layer: no clipping at 10 V on this motion
    diff = default_registry.create("smc-fan-differenced", Nominal(), 0.01, limits=LIMITS, sliding=g)
    conv = ConventionalSMC(Nominal(), 0.01, sliding=g, limits=LIMITS)
    b = 2000.0 / 280.0
    rng = np.random.default_rng(3)
    y = np.full(6, 1.4)
    diff.reset(0.0, y)
    conv.reset(0.0, y)
    net, obs = diff.estimator.network, diff.estimator.observer
    largest = 0.0
    for k in range(40):
        y = y + 1e-4 * rng.standard_normal(6)
        t = 0.01 * k
        ref = Ref(1.4 + 0.01 * np.sin(t + np.arange(6)), 0.01 * np.cos(t + np.arange(6)))
        psi = net.output(net.basis(net.normalise(obs.x1, obs.x2)))  # Eq. 10 at the observer's state
        u_d, u_c = diff.step(t, y, ref), conv.step(t, y, ref)
        assert np.all(np.abs(u_c) < 10.0)
        np.testing.assert_allclose(u_d, u_c - psi / b, rtol=0, atol=1e-12)  # sums reordered: 1e-12 V
        largest = max(largest, float(np.abs(psi).max()))
    assert largest > 1e-3  # the network did estimate something, so the identity tested its term


def test_a_variant_refuses_the_option_it_fixes():
    with pytest.raises(GainError, match="smc-fan-no-network.network"):
        default_registry.create("smc-fan-no-network", Nominal(), 0.01, limits=LIMITS, network=True)
    with pytest.raises(GainError, match="SMCWithFAN.velocity"):
        SMCWithFAN(Nominal(), 0.01, limits=LIMITS, velocity="measured")
    with pytest.raises(GainError, match="SMCWithFAN.network"):
        SMCWithFAN(Nominal(), 0.01, limits=LIMITS, network=0)
