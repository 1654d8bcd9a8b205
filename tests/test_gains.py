"""Each gain's effect, against a hand-derived answer on the decoupled-leg plant (the nominal model exactly).

On ``M ldd + C ld = K_sv u - d`` with the controllers' nominal equal to the plant, the closed loops
reduce to low-order systems whose responses are derived by hand in each docstring; the measured
responses must match them. A gain changed by 20 % moves each answer by more than its band.
"""

from __future__ import annotations

import numpy as np
import pytest
from stewart_pin.analysis.runs import leg_limits
from stewart_pin.control import ConventionalSMC, FANConfig, ObserverGains, SlidingGains, SMCWithFAN

import stewart_pin as sp
from stewart_pin.rig import BUILTIN_RIGS
from stewart_pin.simulation import simulate
from stewart_pin.simulation.plants import DecoupledLegPlant
from stewart_pin.simulation.trajectory import SumOfSines

RIG = BUILTIN_RIGS["reference"]


class Nominal:
    M_TL = np.full(6, 280.0)
    C_TL = np.full(6, 4500.0)
    K_sv = np.full(6, 2000.0)


A = 4500.0 / 280.0  # nominal a = C / M [1/s]


@pytest.fixture(scope="module")
def setting():
    platform = RIG.platform()
    return platform, leg_limits(RIG, platform)


def _run(setting, controller, d_of_t, duration, dt=0.01):
    platform, _ = setting
    plant = DecoupledLegPlant(
        platform, Nominal.M_TL, Nominal.C_TL, Nominal.K_sv, perturbation=lambda t, l, ld: d_of_t(t)
    )
    hold = SumOfSines(tuple(platform.home_pose), {}, 1.0)  # the legs held at home (mid-stroke)
    nominal = sp.NominalModel(Nominal.M_TL, Nominal.C_TL, Nominal.K_sv)
    return simulate(plant, controller, hold, duration, dt=dt, nominal=nominal)


def _t63(t, y, t0):
    """Time from ``t0`` until ``y`` first covers 63.2 % of its change to the final value."""
    i0 = int(np.argmax(t >= t0)) - 1
    change = y[-1] - y[i0]
    k = int(np.argmax((t >= t0) & (np.abs(y - y[i0]) >= 0.632 * abs(change))))
    return float(t[k] - t0)


def _fan_time_constant(fan: FANConfig, controller) -> float:
    """Quasi-static adaptation time constant of the FAN on the observer, derived by hand.

    Inside the boundary layer the observer's errors obey ``x1~' = x2~ - L1 x1~`` and
    ``x2~' = -a x2~ - L2 x1~ + Psi_a~``; when they settle, ``x2~ = L1 x1~`` and
    ``x1~ = Psi_a~ / (L2 + a L1)``. The law ``theta' = -gamma (w1 x1~ + w2 x2~) phi`` then moves the
    estimate ``Psi_a^ = theta . phi`` at ``-gamma (w1 + w2 L1) |phi|^2 / (L2 + a L1)`` times its
    error: a first-order lag with ``tau = (L2 + a L1) / (gamma (w1 + w2 L1) |phi|^2)``, ``phi`` the
    normalised rule strengths at the operating point (taken from the network object itself).
    """
    g = ObserverGains.paper()
    est = controller.estimator
    phi = est.network.basis(est.network.normalise(est.observer.x1, est.observer.x2))[0]
    return (g.L2 + A * g.L1) / (fan.gamma * (fan.w1 + fan.w2 * g.L1) * float(np.sum(phi**2)))


@pytest.mark.parametrize("gamma_scale", [1.0, 3.0])
def test_fan_learns_a_perturbation_step_with_its_hand_derived_time_constant(setting, gamma_scale):
    _, limits = setting
    fan = FANConfig(gamma=0.95 * gamma_scale)
    ctrl = SMCWithFAN(Nominal, fan=fan, limits=limits)
    d = 300.0
    res = _run(setting, ctrl, lambda t: np.full(6, d if t >= 1.0 else 0.0), 6.0)
    psi_hat = res.internals["psi_hat"][:, 0]
    assert psi_hat[-1] == pytest.approx(d, rel=1e-4)  # it learns the whole step
    tau = _fan_time_constant(fan, ctrl)
    measured = _t63(res.t, psi_hat, 1.0)
    # measured 0.400 s vs 0.401 s (paper gamma), 0.140 s vs 0.134 s (3x): the band is one 10 ms sample
    # plus 5 % for the observer's own transient (poles near -31 1/s) that the quasi-static answer neglects
    assert abs(measured - tau) <= 0.01 + 0.05 * tau, (measured, tau)


def test_fan_follows_a_slow_sinusoid_with_the_first_order_lag_it_predicts(setting):
    _, limits = setting
    fan = FANConfig.paper()
    ctrl = SMCWithFAN(Nominal, fan=fan, limits=limits)
    f = 0.2
    w = 2 * np.pi * f
    res = _run(setting, ctrl, lambda t: np.full(6, 200.0 + 100.0 * np.sin(w * t)), 16.0)
    tau = _fan_time_constant(fan, ctrl)
    keep = res.t >= 6.0
    basis = np.column_stack([np.sin(w * res.t[keep]), np.cos(w * res.t[keep]), np.ones(keep.sum())])
    ch = np.linalg.lstsq(basis, res.internals["psi_hat"][keep, 0], rcond=None)[0]
    cp = np.linalg.lstsq(basis, res.psi[keep, 0], rcond=None)[0]
    gain = np.hypot(*ch[:2]) / np.hypot(*cp[:2])
    lag = np.degrees(np.arctan2(cp[1], cp[0]) - np.arctan2(ch[1], ch[0]))
    # 1 / (1 + j w tau): measured 0.913 and 27.0 deg against 0.893 and 26.8 deg
    assert gain == pytest.approx(1 / np.hypot(1, w * tau), abs=0.03)
    assert lag == pytest.approx(np.degrees(np.arctan(w * tau)), abs=2.0)


def test_conventional_smc_settles_at_its_hand_derived_error_with_its_time_constants(setting):
    """Eq. 25 with the nominal: inside the boundary layer ``s' = -(K/Phi) s + Psi_a`` and ``e' = -c e + s``.

    A perturbation step ``Psi_a = -d / M`` settles at ``e = Psi_a Phi / (K c)`` (exact: at rest the
    sampled law gives the same equilibrium), reached as
    ``e(t)/e_ss = 1 - (k e^{-c t} - c e^{-k t}) / (k - c)``, ``k = K / Phi``.
    """
    _, limits = setting
    sg = SlidingGains.tuned()
    ctrl = ConventionalSMC(Nominal, limits=limits)
    d = 300.0
    res = _run(setting, ctrl, lambda t: np.full(6, d if t >= 0.5 else 0.0), 2.0)
    e = res.leg_error[:, 0]
    e_ss = -d / Nominal.M_TL[0] * sg.Phi / (sg.K * sg.c)
    assert e[-1] == pytest.approx(e_ss, rel=1e-9)  # measured 2e-12: the equilibrium is exact
    k, c = sg.K / sg.Phi, sg.c
    tt = np.linspace(0.0, 1.0, 200001)
    t63 = float(tt[np.argmax(1 - (k * np.exp(-c * tt) - c * np.exp(-k * tt)) / (k - c) >= 0.632)])
    # measured 0.060 s against 0.061 s; one 10 ms sample of band
    assert abs(_t63(res.t, e, 0.5) - t63) <= 0.011


def test_smc_fan_cancels_a_learned_perturbation_completely(setting):
    """With ``Psi_a^ = Psi_a`` the reaching dynamics ``s' = -k s + (Psi_a - Psi_a^)`` leave ``e = 0``:
    once the FAN has learned a constant step, the error it leaves is a tiny fraction of what the same
    step leaves the conventional SMC (``Psi_a Phi / (K c)`` = 0.54 mm here)."""
    _, limits = setting
    sg = SlidingGains.tuned()
    ctrl = SMCWithFAN(Nominal, limits=limits)
    d = 300.0
    res = _run(setting, ctrl, lambda t: np.full(6, d if t >= 1.0 else 0.0), 6.0)
    e_smc = d / Nominal.M_TL[0] * sg.Phi / (sg.K * sg.c)
    assert np.abs(res.leg_error[res.t >= 5.0]).max() < 0.01 * e_smc  # measured below 1e-6 of it


def test_conventional_smc_cancels_the_nominal_damping(setting):
    """Eq. 25 cancels the nominal damping with ``a x2``. Were it not cancelled, the damping ``a ld``
    would act as a perturbation and leave ``|e| ~ a max|ld| / (k c)`` (quasi-static, as for a step):
    1.3 mm for 50 mm at 0.5 Hz. With it, only the sampling is left (the held command, the backward-
    difference velocity): measured 0.09 mm, so the bound is a quarter of the uncancelled figure."""
    platform, limits = setting
    from stewart_pin.simulation.trajectory import Sine

    sg = SlidingGains.tuned()
    ctrl = ConventionalSMC(Nominal, limits=limits)
    plant = DecoupledLegPlant(platform, Nominal.M_TL, Nominal.C_TL, Nominal.K_sv)
    ref = SumOfSines(tuple(platform.home_pose), {"z": (Sine(0.05, 0.5),)}, 1.0)
    res = simulate(plant, ctrl, ref, 6.0)
    keep = res.t >= 2.0
    uncancelled = A * np.abs(res.ld_ref[keep]).max() / (sg.K / sg.Phi * sg.c)
    assert np.abs(res.leg_error[keep]).max() < 0.25 * uncancelled
