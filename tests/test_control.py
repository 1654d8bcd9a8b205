"""Controllers (numpy only): FAN, observers, control law derivation, baselines, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stewart_pin.analysis.runs import leg_limits
from stewart_pin.control import (
    ControlInputError,
    ControllerStateError,
    ConventionalSMC,
    FANConfig,
    FuzzyAdaptiveNetwork,
    GainError,
    LegPID,
    ObserverGains,
    PerturbationEstimator,
    SlidingGains,
    SlidingStateObserver,
    SMCWithFAN,
    SMCWithSPO,
    SPOGains,
    UnknownControllerError,
    bell,
    default_registry,
    observer_error_matrix,
    state_form,
)
from stewart_pin.control.model import LegLimits, sat
from stewart_pin.control.observer import discrete_error_matrix
from stewart_pin.control.registry import RegistryError
from stewart_pin.control.smc import PrintedSMC

from stewart_pin.rig import BUILTIN_RIGS

REFERENCE = BUILTIN_RIGS["reference"]
#: The reference rig's valve limit and stroke, as the analysis layer hands them to a controller.
LIMITS = leg_limits(REFERENCE, REFERENCE.platform())


class Nominal:
    M_TL = np.full(6, 280.0)
    C_TL = np.full(6, 4500.0)
    K_sv = np.full(6, 2000.0)


class Ref:
    def __init__(self, l, ld=None, ldd=None):
        self.l = np.asarray(l, dtype=float)
        self.ld = np.zeros(6) if ld is None else np.asarray(ld, dtype=float)
        self.ldd = np.zeros(6) if ldd is None else np.asarray(ldd, dtype=float)


# ------------------------------------------------------------------ FAN
@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=12, max_size=12))
def test_fan_basis_sums_to_one_on_the_input_square(z):
    net = FuzzyAdaptiveNetwork(limits=LIMITS)
    phibar = net.basis(np.array(z).reshape(6, 2))
    np.testing.assert_allclose(phibar.sum(axis=1), 1.0, rtol=1e-12)
    assert np.all(phibar > 0) and phibar.shape == (6, 9)


def test_fan_output_is_theta_dot_phibar(rng):
    net = FuzzyAdaptiveNetwork(limits=LIMITS)
    net.theta[:] = rng.normal(size=net.theta.shape)
    phibar = net.basis(rng.uniform(-1, 1, (6, 2)))
    np.testing.assert_allclose(net.output(phibar), [net.theta[i] @ phibar[i] for i in range(6)], rtol=1e-14)


def test_jang_bell_is_one_half_halfway_between_centres():
    assert bell(np.array(0.5), 0.0, 0.5, 3.278) == pytest.approx(0.5, abs=1e-15)
    assert bell(np.array(0.0), 0.0, 0.5, 3.278) == 1.0
    mu = FuzzyAdaptiveNetwork(limits=LIMITS).memberships(np.full((6, 2), -0.5))
    np.testing.assert_allclose(mu[0, 0], [0.5, 0.5, bell(np.array(-0.5), 1.0, 0.5, 3.278)], rtol=1e-12)


def test_fan_structure_is_configurable():
    cfg = FANConfig(centres=(-1.0, -0.5, 0.0, 0.5, 1.0), width=0.25)
    net = FuzzyAdaptiveNetwork(cfg, limits=LIMITS)
    assert cfg.rules == 25 and net.basis(np.zeros((6, 2))).shape == (6, 25)


def _toy_run(psi_of_t, duration=3.0, dt=0.01):
    """Double integrator xdd = b u + Psi_a under a PD on the true state; the estimator watches."""
    form = state_form(type("N", (), {"M_TL": 1.0, "C_TL": 1e-9, "K_sv": 1.0})())
    est = PerturbationEstimator(ObserverGains.paper(), FANConfig(position_centre=0.0, position_scale=1.0), form, dt)
    x = np.zeros(6)
    v = np.zeros(6)
    est.reset(x)
    errs, ts = [], []
    sub = 20
    for k in range(int(duration / dt)):
        t = k * dt
        psi_a_hat = est.estimate(x)
        u = -25.0 * x - 10.0 * v + 0.5 * np.sin(2 * np.pi * 0.5 * t)
        est.advance(x, u)
        for j in range(sub):  # the toy plant, integrated finely
            h = dt / sub
            a = u + psi_of_t(t + j * h) - 1e-9 * v
            x = x + h * v + 0.5 * h * h * a
            v = v + h * a
        errs.append(np.abs(psi_a_hat - psi_of_t(t)) / np.abs(psi_of_t(t)))
        ts.append(t)
    return np.array(ts), np.array(errs)


@pytest.mark.parametrize(
    "psi, bound",
    [
        (lambda t: np.full(6, 3.0), 0.05),
        (lambda t: np.full(6, 3.0 + 1.0 * np.sin(2 * np.pi * 0.05 * t)), 0.05),
        # faster variation: the adaptation's time constant (about 0.2 s with the paper's gains,
        # theta' ~ -gamma (w1 + w2 L1) Psi~ / L2) makes the estimate lag; measured 9.5 %
        (lambda t: np.full(6, 3.0 + 1.0 * np.sin(2 * np.pi * 0.2 * t)), 0.12),
    ],
    ids=["constant", "slowly-varying-0.05Hz", "varying-0.2Hz"],
)
def test_adaptive_law_learns_a_perturbation_within_one_second(psi, bound):
    t, err = _toy_run(psi)
    # paper gains, measurable velocity error: relative error bound from 1 s on
    assert err[t >= 1.0].max() < bound


# ------------------------------------------------------------------ observer
def test_observer_errors_converge_on_a_double_integrator_with_known_perturbation():
    form = state_form(Nominal)
    obs = SlidingStateObserver(ObserverGains.paper(), form, 0.01)
    x, v = np.full(6, 1.3), np.zeros(6)
    obs.reset(x + 0.003)  # start 3 mm off
    psi_a = np.full(6, 2.0)
    u = np.full(6, 0.1)
    for _ in range(200):
        obs.advance(x, u, psi_a)
        for _ in range(20):
            h = 0.0005
            a = -form.a * v + form.b * u + psi_a
            x, v = x + h * v + 0.5 * h * h * a, v + h * a
    # the discrete observer lags the continuous plant by O(dt); errors far below the 3 mm start
    assert np.abs(obs.x1 - x).max() < 1e-4 and np.abs(obs.x2 - v).max() < 5e-3


@pytest.mark.parametrize("a", [0.0, 4500.0 / 280.0, 438.0])  # none, the linear plant's, a valve-controlled leg's
def test_discrete_observer_is_stable_at_10ms_with_the_paper_gains(a):
    g = ObserverGains.paper()
    z = np.abs(np.linalg.eigvals(discrete_error_matrix(g, a, 0.01)))
    # measured 0.70 (a = 0, the Euler figure of docs/physics.md), 0.65 (16 /s), 0.26 (438 /s); Euler on the
    # nominal pole would be unstable for the last (a T = 4.4 > 2)
    assert z.max() < 0.75


def test_discrete_error_map_is_what_the_observer_does():
    g = ObserverGains.paper()
    form = state_form(type("N", (), {"M_TL": 1.0, "C_TL": 1e-12, "K_sv": 1.0})())
    obs = SlidingStateObserver(g, form, 0.01)
    x_true, v_true = 1.0, 0.2
    err0 = np.array([1e-4, -2e-3])  # inside the boundary layer
    obs.x1, obs.x2 = np.full(6, x_true + err0[0]), np.full(6, v_true + err0[1])
    obs.advance(np.full(6, x_true), np.zeros(6), np.zeros(6))
    x_next, v_next = x_true + 0.01 * v_true, v_true  # the double integrator with u = 0
    np.testing.assert_allclose(
        [obs.x1[0] - x_next, obs.x2[0] - v_next], discrete_error_matrix(g, 0.0, 0.01) @ err0, rtol=1e-6, atol=1e-15
    )


def test_continuous_observer_poles_match_physics_md():
    g = ObserverGains.paper()
    s = np.linalg.eigvals(observer_error_matrix(g))
    np.testing.assert_allclose(sorted(s.imag), [-14.6, 14.6], atol=0.1)  # docs/physics.md: -31.5 +- 14.6j
    np.testing.assert_allclose(s.real, -31.5)


def test_spo_error_poles_are_a_triple_pole_at_minus_lambda():
    """The SPO object's own error map, identified at a fine step, is ``I + T A_c`` with ``det(sI - A_c) = (s + lambda)^3``.

    Inside the boundary layer every line of the observer is affine in its state, so one step from a state
    and from the state plus a unit perturbation of one error component gives a column of the map.
    """
    from stewart_pin.control.observer import SlidingPerturbationObserver

    lam, dt = 20.0, 1e-6
    form = state_form(type("N", (), {"M_TL": 1.0, "C_TL": 1e-9, "K_sv": 1.0})())  # a = 1e-9: no damping
    obs = SlidingPerturbationObserver(SPOGains.paper(), form, dt)
    columns = []
    for j in range(3):
        obs.reset(np.zeros(6))
        (obs.x1, obs.x2, obs.x3)[j][:] = 1e-4  # inside the 2 mm boundary layer
        obs.advance(np.zeros(6), np.zeros(6))
        columns.append(np.array([obs.x1[0], obs.x2[0], obs.x3[0]]) / 1e-4)
    A_c = (np.column_stack(columns) - np.eye(3)) / dt
    np.testing.assert_allclose(np.poly(A_c), [1, 3 * lam, 3 * lam**2, lam**3], rtol=1e-4)  # O(T) from the fine step


# ------------------------------------------------------------------ control law
def _s_hat(obs_x1, obs_x2, x1_err, g, c, l_d, ld_d):
    return obs_x2 - g.L1 * x1_err - ld_d + c * (obs_x1 - l_d)


@pytest.mark.parametrize("law", ["17m", "17c"])
def test_control_law_makes_the_estimated_surface_obey_the_reaching_law(law, rng):
    """Finite-difference check of Eq. 17: with u held, s^' = -K sat(s^/Phi) inside the boundary layers."""
    ctrl = SMCWithFAN(Nominal, law=law, limits=LIMITS)
    g, sg, form = ctrl.obs_gains, ctrl.sliding, ctrl.form
    for _ in range(20):
        x1h = 1.3 + rng.uniform(-0.05, 0.05, 6)
        x2h = rng.uniform(-0.2, 0.2, 6)
        x1e = rng.uniform(-0.5, 0.5, 6) * g.eps  # inside the observer's boundary layer
        x2e = g.L1 * x1e if law == "17m" else rng.uniform(-0.05, 0.05, 6)
        psi = rng.uniform(-3, 3, 6)
        l_d, ld_d, ldd_d = 1.3 + rng.uniform(-0.05, 0.05, 6), rng.uniform(-0.1, 0.1, 6), rng.uniform(-1, 1, 6)
        ctrl.estimator.observer.x1, ctrl.estimator.observer.x2 = x1h, x2h
        u, s = ctrl.control_law(x1e, x2e, psi, (l_d, ld_d, ldd_d))
        np.testing.assert_allclose(s, _s_hat(x1h, x2h, x1e, g, sg.c, l_d, ld_d), rtol=1e-12)

        def rates(state):
            a1h, a2h, b1, b2, ld_, ldd_ = state
            e = a1h - b1  # x~1
            d_a1h = a2h - g.L1 * e
            d_a2h = -form.a * a2h + form.b * u + psi - g.L2 * e
            d_b2 = -form.a * b2 + form.b * u + psi  # true plant with the true perturbation = estimate
            return np.array([d_a1h, d_a2h, b2, d_b2, ldd_, np.zeros(6)])

        state = np.array([x1h, x2h, x1h - x1e, x2h - x2e, ld_d, ldd_d])
        lref = l_d
        h = 1e-6
        sp_, sm_ = state + h * rates(state), state - h * rates(state)

        def s_of(st_, l_ref):
            return _s_hat(st_[0], st_[1], st_[0] - st_[2], g, sg.c, l_ref, st_[4])

        ds = (s_of(sp_, lref + h * ld_d) - s_of(sm_, lref - h * ld_d)) / (2 * h)
        # exact for 17c; 17m uses x~2 = L1 x~1, which the draw above satisfies
        np.testing.assert_allclose(ds, -sg.K * sat(s / sg.Phi), atol=1e-6 * (1 + np.abs(ds).max()))


def test_sampled_sliding_variable_reaches_the_boundary_layer_and_stays(platform):
    """On the nominal model with exact perturbation knowledge (the estimate forced to the truth)."""
    from stewart_pin.simulation import simulate
    from stewart_pin.simulation.plants import DecoupledLegPlant
    from stewart_pin.simulation.trajectory import Sine, SumOfSines

    d = np.full(6, 600.0)  # [N] constant perturbation
    plant = DecoupledLegPlant(platform, Nominal.M_TL, Nominal.C_TL, Nominal.K_sv, perturbation=lambda t, l, ld: d)

    class Exact(SMCWithFAN):
        def step(self, t, lengths, reference):
            self.estimator.network.theta[:] = -d[0] / Nominal.M_TL[0]  # Psi_a = -Psi / M_TL, exactly
            return super().step(t, lengths, reference)

    ctrl = Exact(Nominal, limits=LIMITS)
    ref = SumOfSines(tuple(platform.home_pose), {"z": (Sine(0.05, 0.5),)}, 1.0)
    res = simulate(plant, ctrl, ref, 4.0)
    s = res.internals["s_hat"]
    inside = np.abs(s) <= ctrl.sliding.Phi
    first = np.argmax(inside.all(axis=1))
    assert first < 50 and inside[first:].all()
    assert np.abs(res.leg_error[100:]).max() < 1e-3


# ------------------------------------------------------------------ baselines
@pytest.mark.parametrize("name", ["smc", "smc-fan", "smc-spo", "pid"])
def test_each_baseline_tracks_50mm_at_half_a_hertz_on_the_linear_plant(platform, name):
    import stewart_pin as sp
    from stewart_pin.simulation import simulate
    from stewart_pin.simulation.plants import LinearPlant
    from stewart_pin.simulation.trajectory import Sine, SumOfSines

    act = sp.HydraulicActuator()
    nominal = sp.NominalModel.analytic(
        act.total_dynamics(platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6))), act
    )
    ref = SumOfSines(tuple(platform.home_pose), {"z": (Sine(0.05, 0.5),)}, 1.0)
    res = simulate(LinearPlant(platform, act), default_registry.create(name, nominal, 0.01, limits=LIMITS), ref, 4.0)
    assert res.completed
    # all stay in the stroke (the run would stop otherwise) and track within 10 mm RMS after the ramp
    assert np.sqrt(np.mean(res.leg_error[150:] ** 2)) < 0.01


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: ObserverGains(k1=0.0), "k1"),
        (lambda: ObserverGains(eps=-1.0), "eps"),
        (lambda: SlidingGains(Phi=0.0), "Phi"),
        (lambda: SlidingGains(K=float("nan")), "K"),
        (lambda: FANConfig(gamma=-1.0), "gamma"),
        (lambda: FANConfig(velocity_error="guess"), "velocity_error"),
        (lambda: SPOGains(lam=0.0), "lam"),
    ],
)
def test_bad_gains_name_the_field(make, field):
    with pytest.raises(GainError, match=field) as info:
        make()
    assert isinstance(info.value, ValueError)


def test_nominal_model_with_non_positive_mass_is_refused():
    bad = type("N", (), {"M_TL": np.array([280.0] * 5 + [0.0]), "C_TL": 1.0, "K_sv": 1.0})()
    for cls in (SMCWithFAN, ConventionalSMC, SMCWithSPO, LegPID):
        with pytest.raises(GainError, match="M_TL"):
            cls(bad, limits=LIMITS)
        with pytest.raises(GainError, match="limits"):  # no controller assumes a machine's valve or stroke
            cls(Nominal, limits=(10.0, 1.37))
    with pytest.raises(GainError, match="dt"):
        SMCWithFAN(Nominal, dt=0.0, limits=LIMITS)


@pytest.mark.parametrize("cls", [SMCWithFAN, ConventionalSMC, SMCWithSPO, LegPID])
def test_bad_measurements_and_references(cls):
    c = cls(Nominal, limits=LIMITS)
    c.reset(0.0, np.full(6, 1.37))
    with pytest.raises(ControlInputError, match="shape"):
        c.step(0.0, np.ones(5), Ref(np.full(6, 1.37)))
    with pytest.raises(ControlInputError, match="lengths"):
        c.step(0.0, np.array([1.37] * 5 + [np.nan]), Ref(np.full(6, 1.37)))
    with pytest.raises(ControlInputError, match="reference.ld"):
        c.step(0.0, np.full(6, 1.37), Ref(np.full(6, 1.37), ld=[0, 0, np.inf, 0, 0, 0]))


def test_non_finite_internal_state_raises_instead_of_commanding_nan():
    c = SMCWithFAN(Nominal, limits=LIMITS)
    c.reset(0.0, np.full(6, 1.37))
    c.estimator.network.theta[2, 4] = np.nan
    with pytest.raises(ControllerStateError, match="theta"):
        c.step(0.0, np.full(6, 1.37), Ref(np.full(6, 1.37)))


def test_registry():
    assert {"smc", "smc-fan", "smc-spo", "pid"} <= set(default_registry.names())
    with pytest.raises(UnknownControllerError, match="known"):
        default_registry.create("lqr", Nominal, limits=LIMITS)
    reg = default_registry.copy()
    reg.register("mine", lambda nominal, dt, **kw: LegPID(nominal, dt, limits=kw["limits"]))
    assert isinstance(reg.create("mine", Nominal, limits=LIMITS), LegPID) and "mine" not in default_registry
    with pytest.raises(ValueError, match="already"):
        reg.register("mine", LegPID)


def test_the_registrys_default_comparison_colours_and_options_are_checked():
    """The default comparison in its ranks (``ctc`` joins it in the analysis layer, which has the
    model); a colour that is not '#rrggbb' is refused; an unknown field of an option's table
    and an unknown option are named."""
    assert default_registry.defaults() == ("smc", "smc-fan-paper", "smc-fan", "smc-eso", "pid")
    reg = default_registry.copy()
    for bad in ("#12345", "#1234567", "x123456", "#12345g", "#g12345", 1234567):
        with pytest.raises(RegistryError, match="colour"):
            reg.register(f"c{bad}", LegPID, colour=bad)
    assert reg.register("ok", LegPID, colour="#a0B1c2").colour == "#a0B1c2"
    with pytest.raises(GainError, match="bogus"):
        default_registry.spec("smc").options_from_data({"sliding": {"c": 20.0, "bogus": 1.0}})
    with pytest.raises(GainError) as info:
        default_registry.create("smc", Nominal, limits=LIMITS, bogus=1.0)
    assert info.value.field == "smc.bogus"


def test_presets_and_the_printed_law_default_to_ten_milliseconds():
    """Called without a period, a preset's factory and the printed law run at 10 ms, as the others."""
    assert default_registry.factory("smc-fan-paper")(Nominal, limits=LIMITS).dt == 0.01
    assert default_registry.factory("smc-fan-no-network")(Nominal, limits=LIMITS).dt == 0.01
    assert PrintedSMC(Nominal, limits=LIMITS).dt == 0.01


def test_the_estimators_force_estimate_is_minus_the_mass_times_the_acceleration_form():
    """``Psi^ = -M_TL Psi_a^`` [N] (Eq. 22's sign), per leg, with masses that differ by leg."""

    class Uneven:
        M_TL = np.array([200.0, 250.0, 280.0, 300.0, 320.0, 400.0])
        C_TL = np.full(6, 4500.0)
        K_sv = np.full(6, 2000.0)

    est = PerturbationEstimator(ObserverGains.paper(), FANConfig(), state_form(Uneven), 0.01, LIMITS)
    est.psi_a = np.array([1.0, -2.0, 0.5, 0.0, 3.0, -1.5])
    np.testing.assert_array_equal(est.psi, -Uneven.M_TL * est.psi_a)


def test_the_pids_first_command_on_the_reference_is_its_feed_forward():
    """On the reference, with nothing integrated yet, the PID commands ``(ldd_d + a ld_d) / b``:
    the nominal leg's own input for the reference motion (Eq. 21's linear part)."""
    pid = LegPID(Nominal, limits=LIMITS)
    l = np.full(6, 1.37)
    pid.reset(0.0, l)
    ld, ldd = np.linspace(-0.05, 0.05, 6), np.linspace(0.3, -0.2, 6)
    form = state_form(Nominal)
    np.testing.assert_allclose(pid.step(0.0, l, Ref(l, ld, ldd)), (ldd + form.a * ld) / form.b, rtol=1e-12)


def test_the_limits_accept_any_positive_unmodelled_mode_and_refuse_the_rest():
    base = dict(u_max=10.0, stroke_centre=1.37, stroke_half=0.25)
    for w in (None, 0.5, 1.0, 300.0):
        assert LegLimits(**base, unmodelled_mode=w).unmodelled_mode == w
    for w in (0.0, -1.0, float("nan"), float("inf"), True, "fast"):
        with pytest.raises(GainError, match="unmodelled_mode"):
            LegLimits(**base, unmodelled_mode=w)


def test_oracle_velocity_error_option():
    form = state_form(Nominal)
    est = PerturbationEstimator(ObserverGains.paper(), FANConfig(velocity_error="oracle"), form, 0.01, LIMITS)
    est.reset(np.full(6, 1.37))
    est.estimate(np.full(6, 1.37))
    with pytest.raises(ControlInputError, match="oracle"):
        est.advance(np.full(6, 1.37), np.zeros(6))
    est.advance(np.full(6, 1.37), np.zeros(6), x2_true=np.full(6, 0.01))
    np.testing.assert_allclose(est.x2_err, -0.01)  # x2^ = 0 at reset: x~2 = 0 - 0.01
