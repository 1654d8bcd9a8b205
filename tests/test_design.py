"""Gains designed from the rig (control/synthesis.py) and the sampled-data check (control/loop_check.py).

The check reads a spectral radius off a closed-loop response; it is held against the radius
computed by hand for conventional SMC, whose sampled loop on the nominal leg is a 3x3 map
(position, velocity and the previous measurement the velocity is differenced from).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.cli import main
from stewart_pin.analysis.design import design_text, loop_checks
from stewart_pin.analysis.runs import build, registry
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.control import ConventionalSMC, ESOGains, SlidingGains, SMCWithESO
from stewart_pin.control.errors import GainError
from stewart_pin.control.loop_check import LoopCheck, LoopMargins, check_loop, closed_loop_radii, closed_loop_radius
from stewart_pin.control.model import LegLimits, state_form
from stewart_pin.control.sampling import zoh_coefficients
from stewart_pin.control.synthesis import (
    DesignSpec,
    design_in_modes,
    designed,
    observer_bandwidth,
    observer_in_modes,
    reaching_gains,
    surface_slope,
)

from stewart_pin.model.nominal import NominalModel


@dataclasses.dataclass(frozen=True)
class Nominal:
    M_TL: float = 280.0
    C_TL: float = 4480.0
    K_sv: float = 2000.0


LIMITS = LegLimits(u_max=10.0, stroke_centre=1.37, stroke_half=0.25)


def smc_radius_by_hand(
    a: float, b: float, T: float, c: float, K: float, Phi: float, mass: float = 1.0, ksv: float = 1.0
) -> float:
    """Eigenvalues of conventional SMC's sampled loop inside its boundary layer (Eq. 25, ZOH-exact leg).

    The controller acts on the nominal ``a``, ``b``; the leg is ``mass`` times as heavy and its valve
    ``ksv`` times as strong (``a / mass``, ``b ksv / mass``).
    """
    ap, bp = a / mass, b * ksv / mass
    e, p, _, g12 = (float(np.asarray(x).ravel()[0]) for x in zoh_coefficients(np.array([ap]), T))
    lam = K / Phi
    kv = (a - c - lam) / b  # u = kv v - lam c e / b with v = (y_k - y_k-1) / T
    A = np.array([[1.0, p, 0.0], [0.0, e, 0.0], [1.0, 0.0, 0.0]])
    B = np.array([g12 * bp, p * bp, 0.0])
    A = A + np.outer(B, [kv / T - lam * c / b, 0.0, -kv / T])
    return float(np.abs(np.linalg.eigvals(A)).max())


@pytest.mark.parametrize("mass", [1.0, 0.4, 2.5])
@pytest.mark.parametrize("r", [0.5, 1.0])
def test_the_checked_radius_is_the_hand_derived_one(mass, r):
    form = state_form(Nominal())
    a, b = float(form.a[0]), float(form.b[0])
    gains = SlidingGains(c=20.0, K=40.0, Phi=40.0 * 0.01 / r)
    want = smc_radius_by_hand(a, b, 0.01, 20.0, 40.0, gains.Phi, mass)
    got = closed_loop_radius(ConventionalSMC, Nominal(), 0.01, LIMITS, mass_factor=mass, sliding=gains)
    # the decay read over windows of 20 samples: 0.3 % is its resolution on these responses; a
    # growing one is read over its first hundredfold only (2 %)
    assert got == pytest.approx(want, rel=3e-3 if want < 1 else 2e-2)


def test_a_gain_set_known_to_be_unstable_is_flagged_naming_its_gains():
    gains = SlidingGains(c=20.0, K=40.0, Phi=0.4)
    assert smc_radius_by_hand(16.0, 7.14, 0.01, 20.0, 40.0, 0.4, mass=0.3) > 1.0  # a leg 0.3x as heavy rings
    light = dataclasses.replace(LIMITS, modal_mass_factors=(0.3, 1.0, 2.0))
    check = check_loop(
        "smc", ConventionalSMC, Nominal(), 0.01, light, LoopMargins(mass_factor=1 / 0.3), options={"sliding": gains}
    )
    assert not check.stable and check.worst_case[0] == pytest.approx(0.3)  # the light corner
    assert check.modal_radius > 1.0 and check.modal_case == 0.3  # and the light mode
    assert check.warning is not None and "unstable" in check.warning and "sliding" in check.warning
    # the same gains on a leg as heavy as the nominal are stable, and not flagged
    calm = check_loop(
        "smc", ConventionalSMC, Nominal(), 0.01, LIMITS, LoopMargins(1.1, 1.1), options={"sliding": gains}
    )
    assert calm.stable and calm.warning is None


def test_the_design_lowers_the_reaching_ratio_until_every_mode_is_stable():
    light = dataclasses.replace(LIMITS, modal_mass_factors=(0.3, 1.0, 2.0))
    form = state_form(Nominal())
    g = reaching_gains(ConventionalSMC, Nominal(), form, 0.01, light)
    assert g.K * 0.01 / g.Phi < 1.0  # not deadbeat any more
    worst = max(
        closed_loop_radius(ConventionalSMC, Nominal(), 0.01, light, mass_factor=m, sliding=g) for m in (0.3, 1, 2)
    )
    assert worst <= DesignSpec().radius_target + 3e-3


def test_the_design_follows_the_period_the_valve_and_the_unmodelled_mode():
    form = state_form(Nominal())
    assert surface_slope(0.01) == pytest.approx(20.0) and surface_slope(0.002) == pytest.approx(100.0)
    full = reaching_gains(None, Nominal(), form, 0.01, LIMITS)
    half = reaching_gains(None, Nominal(), form, 0.01, dataclasses.replace(LIMITS, u_max=5.0))
    assert half.K == pytest.approx(full.K / 2) and half.Phi == pytest.approx(full.Phi / 2)
    assert full.K == pytest.approx(0.35 * float(form.b[0]) * 10.0)
    assert observer_bandwidth(0.01, LIMITS) == pytest.approx(80.0)
    slow = dataclasses.replace(LIMITS, unmodelled_mode=100.0)
    assert observer_bandwidth(0.01, slow) == pytest.approx(35.0)  # a third of a slow oil column, not 80


@pytest.mark.parametrize("plant", ["linear", "hydraulic"])
def test_the_designed_defaults_pass_their_own_check_on_the_reference_rig(plant):
    setup = build(BUILTIN["paper"].replace(plant=plant, duration=1.0, transient=0.5))
    checks = {c.controller: c for c in loop_checks(setup, ["smc", "smc-fan", "smc-eso"], registry())}
    for name in ("smc", "smc-eso"):
        assert checks[name].stable and checks[name].warning is None, checks[name]
    # smc-fan runs the paper's observer (not designed): the check puts its heaviest mode near 1 on
    # the linear plant, which the coupled plant does not show (LoopCheck.modal_radius); reported only
    assert checks["smc-fan"].stable and checks["smc-fan"].warning is None
    assert all(c.modal_radius > 0 for c in checks.values())
    # the presets keep their published gains
    ctrl = registry().create("smc-fan-paper", setup.nominal, 0.01, limits=setup.limits)
    assert ctrl.sliding == SlidingGains.tuned()


def test_the_design_printout_names_each_rule_and_gain(capsys):
    setup = build(BUILTIN["paper"].replace(duration=1.0, transient=0.5))
    text, data = design_text(setup, ["smc", "ctc", "pid"], registry())
    assert "c   = 0.2 / T = 20 1/s" in text and "K   = 0.35 b u_max" in text
    assert [d["controller"] for d in data] == ["smc", "ctc", "pid"]
    assert data[1]["loop"] is None and data[0]["loop"]["stable"]
    assert main(["design", "--controllers", "smc-eso"]) == 0
    out = capsys.readouterr().out
    assert "smc-eso:" in out and "bandwidth = 80 rad/s" in out and "sampled loop: spectral radius" in out


def test_the_readmes_design_excerpt_is_what_design_prints_on_the_paper_scenario():
    """README, "Your own platform": every line of its printout excerpt is a line of ``design_text`` on the
    paper scenario (the default controllers), in the same order; a changed rule or gain fails here."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    block = readme.split("```\ngains designed for rig", 1)[1].split("```", 1)[0]
    excerpt = ("gains designed for rig" + block).rstrip("\n").splitlines()
    text, _ = design_text(build(BUILTIN["paper"]), list(registry().defaults()), registry())
    lines, at = text.splitlines(), 0
    for line in excerpt:
        assert line in lines[at:], f"README's design excerpt: {line!r} is not printed (after line {at})"
        at = lines.index(line, at) + 1
    assert len(excerpt) >= 8


def test_a_scenarios_table_sets_one_networks_velocity_scale_and_design_prints_each_networks_scales(tmp_path):
    """docs/your-rig.md, "The network's inputs": the bench with ``[controller.smc-fan.fan]`` holding
    ``velocity_scale = 0.08`` gives smc-fan that scale and leaves smc-fan-paper at the default 0.3 m/s;
    the position is scaled by the bench's own stroke (mid-stroke 0.274 m, half stroke 0.05 m)."""
    zoo = Path(__file__).resolve().parent / "zoo" / "bench.toml"
    text = zoo.read_text(encoding="utf-8").replace('name = "bench"', 'name = "bench-vs"')
    (tmp_path / "bench-vs.toml").write_text(text + "\n[controller.smc-fan.fan]\nvelocity_scale = 0.08\n")
    s = load_scenario(tmp_path / "bench-vs.toml")
    out, _ = design_text(build(s), ["smc-fan", "smc-fan-paper"], registry())
    fans = [line.split("inputs ", 1)[1] for line in out.splitlines() if line.strip().startswith("fan ")]
    assert fans == ["0.274 +- 0.05 m, +- 0.08 m/s", "0.274 +- 0.05 m, +- 0.3 m/s"], fans
    assert "inputs 0.274 +- 0.05 m, +- 0.08 m/s" in " ".join(
        (Path(__file__).resolve().parents[1] / "docs" / "your-rig.md").read_text(encoding="utf-8").split()
    )


def test_the_printout_says_smc_fans_observer_is_the_papers_on_every_rig():
    """The rules' header names smc-fan's observer as the paper's (not designed), with the gains the
    controller runs with, on two rigs of different size: the same line, and the same gains in its block."""
    for s in (BUILTIN["paper"], load_scenario(Path(__file__).resolve().parent / "zoo" / "bench.toml")):
        text, _ = design_text(build(s.replace(duration=1.0, transient=0.5)), ["smc-fan"], registry())
        (line,) = [x for x in text.splitlines() if "smc-fan's sliding state observer" in x]
        assert "the paper's on every rig (L1 = 63 1/s, L2 = 1205 1/s^2, eps = 0.002 m), not designed" in line
        assert "for a 0.05 s adaptation" in line
        assert "  observer  L1 = 63 1/s, L2 = 1205 1/s^2, eps = 0.002 m" in text.splitlines()


def test_the_printout_says_where_a_sliding_controllers_modes_miss_the_layers_target():
    """The header says the boundary layer keeps every mode at 0.99; smc-fan's heaviest mode on the
    reference rig is set by its network, not the layer (1.004), and its line says so, smc's does not."""
    setup = build(BUILTIN["paper"].replace(duration=1.0, transient=0.5))
    text, data = design_text(setup, ["smc", "smc-fan"], registry())
    modal = {d["controller"]: d["loop"]["modal_radius"] for d in data}
    assert modal["smc"] < 0.99 < modal["smc-fan"]
    lines = [line for line in text.splitlines() if "rigid-body modes: at most" in line]
    assert "above the 0.99" not in lines[0] and "above the 0.99" in lines[1]


@pytest.mark.parametrize(
    "make",
    [
        lambda: DesignSpec(reaching_ratio=2.0),
        lambda: DesignSpec(radius_target=1.0),
        lambda: DesignSpec(surface_per_sample=float("nan")),
        lambda: LoopMargins(mass_factor=1.0),
        lambda: LoopMargins(samples=10),
        lambda: LegLimits(10.0, 1.0, 0.2, modal_mass_factors=()),
        lambda: LegLimits(10.0, 1.0, 0.2, unmodelled_mode=-1.0),
    ],
)
def test_bad_specifications_are_refused_by_name(make):
    with pytest.raises(GainError):
        make()


def test_a_motion_too_fast_for_the_period_is_a_warning_naming_dt():
    shaker = build(load_scenario(Path(__file__).parent / "zoo" / "shaker.toml").replace(duration=0.5, transient=0.2))
    (line,) = [w for w in shaker.warnings if w.startswith("dt = ")]
    assert "at most 0.0053 needed" in line and "3 Hz" in line
    paper = build(BUILTIN["paper"].replace(duration=0.5, transient=0.2))
    assert not [w for w in paper.warnings if w.startswith("dt = ")]


@pytest.mark.slow
def test_on_the_hydraulic_plant_the_nominal_legs_pole_is_at_most_the_slowest_oil_column():
    """The cockpit's fit puts the pole at 429 1/s, its heave mode's oil column at 166 rad/s (docs/physics.md)."""
    s = load_scenario(Path(__file__).parent / "zoo" / "cockpit.toml").replace(
        plant="hydraulic", duration=0.5, transient=0.2
    )
    fits: dict = {}
    setup = build(s, nominals=fits)
    (fit,) = [v for v in fits.values() if isinstance(v, NominalModel)]  # the identified model, as the cache keeps it
    w_u = setup.plant.unmodelled_mode()
    a_fit, _ = fit.acceleration_form()
    a, b = setup.nominal.acceleration_form()
    assert a_fit.min() > 2 * w_u  # the case the cap is for
    np.testing.assert_allclose(a, w_u, rtol=1e-12)
    np.testing.assert_allclose(b / a, np.asarray(fit.K_sv) / np.asarray(fit.C_TL), rtol=1e-12)
    assert "pole capped" in setup.nominal.source
    # the modal masses the design reads are over the raised M_TL
    M = setup.platform.cylinder_space_dynamics(setup.platform.home_pose, np.zeros(6)).M + np.diag(
        np.broadcast_to(setup.rig.actuator.M_A, (6,))
    )
    heaviest = np.linalg.eigvalsh(M).max() / np.mean(setup.nominal.M_TL)
    assert max(setup.limits.modal_mass_factors) == pytest.approx(heaviest, rel=1e-5)
    linear = build(s.replace(plant="linear"))
    assert linear.nominal.source == "analytic"  # no oil column: no cap


# ------------------------------------------------------------------ the check's parts, one by one
def test_a_valve_gain_error_scales_the_legs_b_only():
    form = state_form(Nominal())
    a, b = float(form.a[0]), float(form.b[0])
    gains = SlidingGains(c=20.0, K=40.0, Phi=0.4)
    for k in (0.5, 1.6):
        # the leg's b is k times the nominal, its a unchanged: the hand map with the plant's b scaled
        want = smc_radius_by_hand(a, b, 0.01, 20.0, 40.0, 0.4, ksv=k)
        got = closed_loop_radius(ConventionalSMC, Nominal(), 0.01, LIMITS, ksv_factor=k, sliding=gains)
        assert got == pytest.approx(want, rel=3e-3 if want < 1 else 2e-2), k


def test_the_margin_corners_and_the_warning_text():
    m = LoopMargins(mass_factor=2.0, ksv_factor=1.25)
    assert m.corners() == ((0.5, 0.8), (0.5, 1.25), (2.0, 0.8), (2.0, 1.25))
    LoopMargins(samples=80)  # four windows: the least that reads a decay
    with pytest.raises(GainError):
        LoopMargins(samples=79)
    gains = {"sliding": "c = 20"}
    calm = LoopCheck("x", 0.5, 0.98, (2.0, 0.8), gains, LoopMargins())
    near = dataclasses.replace(calm, worst_radius=0.995)
    gone = dataclasses.replace(calm, radius=1.02, worst_radius=1.02, worst_case=(1.0, 1.0))
    assert calm.warning is None and calm.stable
    assert "near its margin with M_TL x2, K_sv x0.8 (spectral radius 0.995, nominal leg 0.500)" in near.warning
    assert near.stable and not gone.stable
    assert "unstable on the nominal leg" in gone.warning and "sliding = c = 20" in gone.warning
    d = gone.to_dict()
    assert d["worst_case"] == {"mass_factor": 1.0, "ksv_factor": 1.0} and d["stable"] is False
    assert d["gains"] == gains and d["radius"] == 1.02


class FreeLeg:
    """A controller that commands nothing: the leg's position error never decays (radius 1), whatever Phi."""

    built = 0

    def __init__(self, nominal, dt, *, limits, sliding=None):
        FreeLeg.built += 1

    def step(self, t, lengths, reference):
        return np.zeros(6)


def test_the_search_leaves_a_mode_the_reaching_ratio_does_not_set():
    form = state_form(Nominal())
    FreeLeg.built = 0
    g = reaching_gains(FreeLeg, Nominal(), form, 0.01, LIMITS)
    assert g.Phi == pytest.approx(g.K * 0.01)  # r stays at 1: lowering it would only widen the layer
    assert FreeLeg.built == 2  # the ratio of 1 and the floor, nothing between
    assert closed_loop_radius(FreeLeg, Nominal(), 0.01, LIMITS) == pytest.approx(1.0, abs=1e-9)


def test_pid_ctc_and_spo_bandwidths_follow_the_period_and_the_unmodelled_mode():
    slow = dataclasses.replace(LIMITS, unmodelled_mode=100.0)
    assert designed("pid", 0.01, LIMITS)["omega"] == pytest.approx(12.0)
    assert designed("pid", 0.01, slow)["omega"] == pytest.approx(10.0)  # a tenth of the oil column
    assert designed("ctc", 0.01, LIMITS)["omega"] == pytest.approx(20.0)
    assert designed("ctc", 0.005, slow)["omega"] == pytest.approx(10.0)
    assert designed("spo", 0.01, LIMITS)["observer"].lam == pytest.approx(20.0)
    assert designed("spo", 0.01, dataclasses.replace(LIMITS, unmodelled_mode=40.0))["observer"].lam == pytest.approx(
        14.0
    )
    assert designed("eso", 0.005, LIMITS)["observer"].bandwidth == pytest.approx(160.0)
    with pytest.raises(GainError):
        designed("lqr", 0.01, LIMITS)


def test_the_esos_bandwidth_is_lowered_until_its_loop_is_stable_in_every_mode():
    """The shaker's light mode (0.236 of the nominal mass) at 5 ms: 160 rad/s rings, 128 does not."""
    light = dataclasses.replace(LIMITS, modal_mass_factors=(0.236, 0.363, 0.609, 2.28))
    cases = [(m, 1.0) for m in light.modal_mass_factors]

    def worst(w, dt):
        return max(closed_loop_radii(SMCWithESO, Nominal(), dt, light, cases, observer=ESOGains(bandwidth=w)))

    assert worst(160.0, 0.005) > 1.0  # 0.8 / T: unstable in the light mode
    assert worst(128.0, 0.005) <= 0.99  # one step down (x 0.8) meets the target
    got = observer_in_modes(SMCWithESO, Nominal(), 0.005, light, lambda w: ESOGains(bandwidth=w))
    assert got.bandwidth == pytest.approx(128.0, rel=1e-12)
    assert SMCWithESO(Nominal(), 0.005, limits=light).observer.gains.bandwidth == pytest.approx(128.0, rel=1e-12)
    # where the first bandwidth already meets it, it is kept (the reference rig at 10 ms: 80 rad/s)
    assert worst(80.0, 0.01) <= 0.99
    assert observer_in_modes(SMCWithESO, Nominal(), 0.01, light, lambda w: ESOGains(bandwidth=w)).bandwidth == 80.0


def test_where_no_bandwidth_meets_the_target_the_most_stable_is_taken():
    light = dataclasses.replace(LIMITS, modal_mass_factors=(0.236, 1.0))
    cases = [(m, 1.0) for m in light.modal_mass_factors]
    spec = DesignSpec(radius_target=0.5)  # no bandwidth reaches it
    got = observer_in_modes(SMCWithESO, Nominal(), 0.005, light, lambda w: ESOGains(bandwidth=w), spec)
    w0, ws = 160.0, []
    w = w0
    while w >= 0.05 * w0:
        ws.append(w)
        w *= 0.8
    radii = {
        w: max(closed_loop_radii(SMCWithESO, Nominal(), 0.005, light, cases, observer=ESOGains(bandwidth=w)))
        for w in ws
    }
    best = min(radii.values())
    assert radii[got.bandwidth] == best and got.bandwidth == max(w for w, r in radii.items() if r == best)


def test_the_margins_refuse_what_they_cannot_check_and_say_the_bound():
    """``warn_radius`` in (0, 1] (1 itself allowed: warn only when unstable), factors > 1, and at
    least four windows of samples, the error saying how many."""
    assert LoopMargins(warn_radius=1.0).warn_radius == 1.0
    for bad in (0.0, 1.01, 1.5, -0.5, "0.9"):
        with pytest.raises(GainError, match="warn_radius"):
            LoopMargins(warn_radius=bad)
    for field in ("mass_factor", "ksv_factor"):
        for bad in (1.0, 0.5, float("inf"), float("nan")):
            with pytest.raises(GainError, match=field):
                LoopMargins(**{field: bad})
    assert LoopMargins(samples=80).samples == 80  # four windows of 20
    with pytest.raises(GainError, match=r"an integer >= 80"):
        LoopMargins(samples=79)


def test_a_checks_plain_data_names_its_worst_corner_in_order():
    """``to_dict`` gives the worst case as (mass factor, K_sv factor), not the other way round."""
    chk = LoopCheck("smc", 0.95, 1.02, (1.5, 1 / 1.3), {"sliding": "c = 20"}, LoopMargins(), 0.97, 2.0)
    d = chk.to_dict()
    assert d["worst_case"] == {"mass_factor": 1.5, "ksv_factor": 1 / 1.3}
    assert d["modal_radius"] == 0.97 and d["modal_mass_factor"] == 2.0 and d["stable"] is False
    assert "with M_TL x1.5, K_sv x0.769" in chk.warning and "unstable" in chk.warning


# ---------------------------------------------------------------- the design searches on known landscapes
# ``closed_loop_radii`` replaced by a function of the searched quantity alone, so that each search's
# scan, floor and tie rule can be followed by hand (the real loops never put them on a tie).


def _reaching_search(monkeypatch, radius):
    """``reaching_gains``'s ratio on a landscape ``radius(ratio)``, and the ratios it evaluated."""
    from stewart_pin.control import synthesis

    asked = []

    def fake(factory, nominal, dt, limits, cases, *, samples, sliding, **options):
        ratio = sliding.K * dt / sliding.Phi
        asked.append(ratio)
        return [radius(ratio)]

    monkeypatch.setattr(synthesis, "closed_loop_radii", fake)
    g = reaching_gains(FreeLeg, Nominal(), state_form(Nominal()), 0.01, LIMITS)
    return g.K * 0.01 / g.Phi, asked


def test_the_reaching_search_scans_down_by_0_8_to_its_floor_and_keeps_the_largest_ratio_near_the_best(monkeypatch):
    """Never at 0.99: every ratio 0.8^k down to the floor 0.05 is tried (k = 0..13), and the largest ratio within
    0.005 of the best radius is kept: radius 1.02 + 0.1 r is best at 0.8^13 (0.055), within 0.005 from 0.8^11."""
    r, asked = _reaching_search(monkeypatch, lambda ratio: 1.02 + 0.1 * ratio)
    # 1, then the floor (is it more than 0.005 better?), then 0.8 ... 0.8^13 (0.8^14 = 0.044 is below the floor)
    np.testing.assert_allclose(asked, [1.0, 0.05, *(0.8**k for k in range(1, 14))], rtol=1e-12)
    assert r == pytest.approx(0.8**11, rel=1e-12)


def test_the_reaching_search_scans_when_the_floor_is_more_than_0_005_better_and_keeps_a_ratio_near_the_best(
    monkeypatch,
):
    """Radius 1 + 0.0074 r: the floor's (1.0004) is 0.007 below the first (1.0074), more than 0.005, so the search
    scans; none meets 0.99, the best is at 0.8^13, and the largest ratio within 0.005 of it is 0.64."""
    r, _ = _reaching_search(monkeypatch, lambda ratio: 1.0 + 0.0074 * ratio)
    assert r == pytest.approx(0.64, rel=1e-12)


def test_the_reaching_search_stops_at_the_first_ratio_that_meets_the_target(monkeypatch):
    """Radius 0.9 + 0.12 r meets 0.99 from r <= 0.75: the scan stops at 0.64, the first below, and asks no more."""
    r, asked = _reaching_search(monkeypatch, lambda ratio: 0.9 + 0.12 * ratio)
    assert r == pytest.approx(0.64, rel=1e-12)
    np.testing.assert_allclose(asked, [1.0, 0.05, 0.8, 0.64], rtol=1e-12)


class _Observed:
    """A controller whose only part the observer search reads is its ``sliding`` gains."""

    built: list = []

    def __init__(self, nominal, dt, *, limits, observer, **options):
        _Observed.built.append(observer.bandwidth)
        self.sliding = SlidingGains(c=1.0 / dt, K=20.0, Phi=20.0 * dt)


def _observer_search(monkeypatch, radius):
    from stewart_pin.control import synthesis

    monkeypatch.setattr(synthesis, "closed_loop_radii", lambda *a, observer, **k: [radius(observer.bandwidth)])
    _Observed.built = []
    gains, sliding = design_in_modes(_Observed, Nominal(), 0.01, LIMITS, lambda w: ESOGains(bandwidth=w))
    return gains.bandwidth, sliding


def test_the_observer_search_scans_down_to_its_floor_and_on_a_tie_keeps_the_fastest_observer(monkeypatch):
    """w0 = 0.8 / T = 80 rad/s; a flat landscape above 0.99: fourteen bandwidths 80 x 0.8^k down to 5 % of w0
    are tried, and of equal radii the fastest (80) is kept, with the sliding gains designed for it."""
    w, sliding = _observer_search(monkeypatch, lambda bw: 1.01)
    np.testing.assert_allclose(_Observed.built, [80.0 * 0.8**k for k in range(14)], rtol=1e-12)
    assert w == pytest.approx(80.0, rel=1e-12) and sliding.c == pytest.approx(100.0)


def test_the_observer_search_keeps_the_best_when_none_meets_the_target_and_the_first_that_does(monkeypatch):
    w, _ = _observer_search(monkeypatch, lambda bw: 0.995 + bw / 8000.0)  # best at the slowest tried
    assert w == pytest.approx(80.0 * 0.8**13, rel=1e-12)
    w, _ = _observer_search(monkeypatch, lambda bw: 0.95 + bw / 1000.0)  # 0.99 met from 40 rad/s down
    assert w == pytest.approx(80.0 * 0.8**4, rel=1e-12) and len(_Observed.built) == 5  # 32.8 rad/s, then stops


def test_the_early_stop_keeps_the_specified_reaching_ratio(monkeypatch):
    """A flat landscape stops the search at its first ratio, which is the spec's (0.5 here, not 1): Phi = K T / 0.5."""
    from stewart_pin.control import synthesis

    monkeypatch.setattr(synthesis, "closed_loop_radii", lambda *a, **k: [1.01])
    spec = DesignSpec(reaching_ratio=0.5)
    g = reaching_gains(FreeLeg, Nominal(), state_form(Nominal()), 0.01, LIMITS, spec)
    assert g.Phi == pytest.approx(g.K * 0.01 / 0.5, rel=1e-12)


class _Unbatched(ConventionalSMC):
    """Conventional SMC without its batched form: the loop check takes it case by case."""

    batched = None


def test_a_controller_without_a_batched_form_is_checked_case_by_case_with_the_same_radii():
    cases = [(1.0, 1.0), (0.5, 1.0), (2.0, 1.3)]
    got = closed_loop_radii(_Unbatched, Nominal(), 0.01, LIMITS, cases)
    want = [closed_loop_radius(ConventionalSMC, Nominal(), 0.01, LIMITS, mass_factor=m, ksv_factor=k) for m, k in cases]
    assert len(got) == 3 and got == want  # the same loop, bit for bit
    assert len(set(got)) == 3  # three different legs: a list of one case repeated would not pass


def test_without_modes_the_modal_radius_is_the_nominal_legs_and_with_them_the_nominal_mode_reads_the_nominal():
    light = dataclasses.replace(LIMITS, modal_mass_factors=(0.5, 1.0, 2.0))
    plain = check_loop("smc", ConventionalSMC, Nominal(), 0.01, light, modes=False)
    assert plain.modal_case == 1.0 and plain.modal_radius == plain.radius
    full = check_loop("smc", ConventionalSMC, Nominal(), 0.01, light)
    radii = {m: closed_loop_radius(ConventionalSMC, Nominal(), 0.01, light, mass_factor=m) for m in (0.5, 1.0, 2.0)}
    assert full.modal_radius == max(radii.values()) and full.modal_case == max(radii, key=radii.get)
    only = check_loop("smc", ConventionalSMC, Nominal(), 0.01, dataclasses.replace(LIMITS, modal_mass_factors=(1.0,)))
    assert only.modal_case == 1.0 and only.modal_radius == only.radius  # the nominal case itself, not a corner
