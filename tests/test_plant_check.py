"""The sampled-data check on the plant linearised at rest (analysis/plant_check.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import stewart_pin.analysis.plant_check as pc
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.cli import main
from stewart_pin.analysis.design import design_text, designed_options, plant_loop_checks
from stewart_pin.analysis.plant_check import (
    GROWS,
    LOWER_STEP,
    LOWER_STEPS,
    PlantLoopCheck,
    plant_loop_check,
    plant_radius,
)
from stewart_pin.analysis.runs import build, registry
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.control.gains import SlidingGains
from stewart_pin.control.loop_check import closed_loop_radius
from stewart_pin.control.model import LegLimits, state_form

from stewart_pin.model.nominal import NominalModel
from stewart_pin.simulation.linearisation import LinearisedPlant

ZOO = Path(__file__).resolve().parent / "zoo"
LIMITS = LegLimits(u_max=10.0, stroke_centre=1.37, stroke_half=0.25)
NOMINAL = NominalModel(np.full(6, 280.0), np.full(6, 4480.0), np.full(6, 2000.0))


def _nominal_legs(nominal: NominalModel) -> LinearisedPlant:
    """Six uncoupled nominal legs ``l'' = -a l' + b u`` as a linearised plant (state: lengths, rates)."""
    form = state_form(nominal)
    A = np.zeros((12, 12))
    A[:6, 6:] = np.eye(6)
    A[6:, 6:] = -np.diag(form.a)
    B = np.zeros((12, 6))
    B[6:] = np.diag(form.b)
    C = np.hstack([np.eye(6), np.zeros((6, 6))])
    return LinearisedPlant(
        A, B, C, np.r_[np.full(6, LIMITS.stroke_centre), np.zeros(6)], np.full(6, LIMITS.stroke_centre)
    )


@pytest.mark.parametrize("name", ["smc", "smc-fan", "smc-eso", "pid"])
@pytest.mark.parametrize("dt", [0.01, 0.002])
def test_on_the_nominal_legs_it_is_the_nominal_check(name, dt):
    """A plant that is the six nominal legs gives the nominal check's radius: the same controller,
    the same start and reading, the leg sampled by a matrix exponential instead of the check's
    closed-form ZOH coefficients (which agree to round-off). 1e-5: the decay is read down to 1e-8
    of the first window, where the round-off of absolute lengths (1e-16 of 1.37 m, 1e-11 of the
    offset; the check steps absolute lengths, this one deviations) is a part in 1e3 of the
    response, a part in 1e5 of the rate after the root over the samples between its windows."""
    spec = registry().spec(name)
    want = closed_loop_radius(spec.factory, NOMINAL, dt, LIMITS)
    ctrl = spec.factory(NOMINAL, dt, limits=LIMITS)
    # the check's 300 samples: at 10 ms the default (3 s), at 2 ms given
    samples = None if dt == 0.01 else 300
    got = plant_radius(_nominal_legs(NOMINAL), ctrl, dt, LIMITS.stroke_half, samples=samples)
    assert got == pytest.approx(want, rel=1e-5)


def test_a_loop_that_grows_is_a_warning_naming_its_gains_and_one_that_decays_is_none():
    grows = PlantLoopCheck("smc-eso", 1.026, {"sliding": "c = 100 1/s"}, 236.4, 0.068)
    assert grows.grows and "smc-eso" in grows.warning and "c = 100 1/s" in grows.warning
    assert "1.026" in grows.warning and "236.4 rad/s" in grows.warning
    assert PlantLoopCheck("x", GROWS, {}, 1.0, 0.1).warning is None  # a mode that stays is no warning
    assert PlantLoopCheck("x", math.inf, {}, 1.0, 0.1).grows  # an overflow grows
    assert PlantLoopCheck("x", math.nan, {}, 1.0, 0.1).grows  # and so does an unreadable response
    assert grows.to_dict()["grows"] is True and grows.to_dict()["gains"] == {"sliding": "c = 100 1/s"}


@pytest.mark.slow
def test_the_hydraulic_reference_grows_at_2_ms_where_its_runs_chatter_and_the_design_lowers_what_it_can():
    """The zoo's reference on the hydraulic plant. With the nominal leg's design, smc-fan's and
    smc-eso's loops on the plant linearised at rest grow at 2 ms (their runs chatter there:
    ``benchmarks/study_hydraulic_zoo.py``) and decay at 10 ms, though on the nominal leg both
    decay at both periods. The design on the plant lowers smc-fan's ``c`` and ``K / Phi`` by
    0.8^6 (the first step at which it decays) and leaves smc-eso's, which no step makes decay,
    and the paper preset's published gains; at 10 ms it changes nothing. The linear plant has
    nothing to check (its nominal leg is its own)."""
    s = load_scenario(ZOO / "reference.toml").replace(plant="hydraulic")
    reg = registry()
    names = ["smc-fan", "smc-eso", "smc-fan-paper"]
    for dt, grows in ((0.01, False), (0.002, True)):
        setup = build(s.replace(dt=dt))
        nominal = designed_options(setup, names, reg, on_plant=False)
        checks = {c.controller: c for c in plant_loop_checks(setup, names[:2], reg, nominal)}
        assert {n: c.grows for n, c in checks.items()} == {"smc-fan": grows, "smc-eso": grows}, checks
        assert all(c.slowest_mode == pytest.approx(236.4, rel=1e-3) for c in checks.values())
        on_plant = designed_options(setup, names, reg)
        assert on_plant["smc-eso"]["sliding"] == nominal["smc-eso"]["sliding"]
        assert on_plant["smc-fan-paper"]["sliding"] == SlidingGains.tuned()
        lowered, was = on_plant["smc-fan"]["sliding"], nominal["smc-fan"]["sliding"]
        f = LOWER_STEP**6 if grows else 1.0
        assert (lowered.c, lowered.K, lowered.Phi) == pytest.approx((was.c * f, was.K, was.Phi / f), rel=1e-12)
        after = {c.controller: c.grows for c in plant_loop_checks(setup, names[:2], reg, on_plant)}
        assert after == {"smc-fan": False, "smc-eso": grows}
    assert plant_loop_checks(build(BUILTIN["paper"]), ["smc-fan"], reg) == []


@pytest.mark.slow
def test_design_prints_the_plant_check_and_compare_warns_before_its_runs(tmp_path):
    s = load_scenario(ZOO / "reference.toml").replace(plant="hydraulic", dt=0.002)
    text, data = design_text(build(s), ["smc-eso", "smc-fan"], registry())
    assert "on the plant linearised at rest: spectral radius" in text and "<- WARNING: grows" in text
    assert "worst 0.945 (M_TL x1.5, K_sv x1.3)" in text  # smc-eso's worst corner, named in order
    # smc-fan's gains as lowered (0.8^6) and the nominal leg's design they came from
    assert "c and K / Phi lowered x0.262 from the nominal leg's design (c = 100 1/s, K / Phi = 500 1/s)" in text
    assert data[1]["plant_loop"]["grows"] is False
    assert data[0]["plant_loop"]["grows"] is True
    toml = tmp_path / "fast.toml"
    toml.write_text(
        (ZOO / "reference.toml")
        .read_text()
        .replace("dt = 0.01", 'dt = 0.002\nplant = "hydraulic"')
        .replace("duration = 10.0", "duration = 0.2")
        .replace("transient = 1.0", "transient = 0.1")
    )
    rc = main(["compare", "--scenario", str(toml), "--controllers", "smc-eso", "--out", str(tmp_path / "o")])
    assert rc == 0
    report = (tmp_path / "o" / "report.md").read_text(encoding="utf-8")
    assert "smc-eso: on the plant linearised at rest the sampled loop grows" in report, report


def test_the_check_names_the_plants_slowest_mode_and_its_damping():
    """The nominal legs with two undriven, unseen oscillators beside them (80 rad/s at 0.2 and
    50 rad/s at 0.1 damping): the loop is the nominal legs' and the slowest mode 50 rad/s at 0.1."""
    legs = _nominal_legs(NOMINAL)
    A = np.zeros((16, 16))
    A[:12, :12] = legs.A
    for i, (w, z) in zip((12, 14), ((80.0, 0.2), (50.0, 0.1))):
        A[i : i + 2, i : i + 2] = [[0.0, 1.0], [-(w**2), -2 * z * w]]
    lin = LinearisedPlant(A, np.vstack([legs.B, np.zeros((4, 6))]), np.hstack([legs.C, np.zeros((6, 4))]),
                          np.r_[legs.x0, np.zeros(4)], legs.l0)  # fmt: skip
    spec = registry().spec("smc-eso")
    check = plant_loop_check("smc-eso", spec.factory(NOMINAL, 0.01, limits=LIMITS), lin, 0.01, LIMITS.stroke_half, {})
    assert check.slowest_mode == pytest.approx(50.0, rel=1e-12) and check.damping == pytest.approx(0.1, rel=1e-12)
    assert check.radius == pytest.approx(closed_loop_radius(spec.factory, NOMINAL, 0.01, LIMITS), rel=1e-5)


@pytest.mark.parametrize(
    ("threshold", "steps"),
    [(200.0, 0), (85.0, 1), (30.0, 6), (7.0, 12), (6.0, None)],  # c = 100 x 0.8^k decays below the threshold
)
def test_the_design_lowers_c_and_the_reaching_bandwidth_one_step_at_a_time_until_the_loop_decays(
    monkeypatch, threshold, steps
):
    """``lowered_until_it_decays`` with a loop that decays once ``c`` is at most ``threshold``: the
    first step ``k`` that does, ``c x 0.8^k``, ``K`` kept, ``Phi / 0.8^k``; the designed gains when
    they decay already (no step) or when none of the twelve steps does (the 13th would)."""
    calls = []

    def radius(lin, ctrl, dt, stroke_half):  # noqa: ANN001, ANN202 - the controller is its gains here
        calls.append(ctrl.c)
        return 0.95 if ctrl.c <= threshold else 1.05

    monkeypatch.setattr(pc, "plant_radius", radius)
    designed = SlidingGains(c=100.0, K=20.0, Phi=0.04)
    gains, k = pc.lowered_until_it_decays(lambda g: g, designed, None, 0.002, 0.25)
    if steps is None:
        assert (gains, k) == (designed, 0) and len(calls) == 1 + LOWER_STEPS
        return
    f = LOWER_STEP**steps
    assert k == steps and len(calls) == 1 + steps
    assert (gains.c, gains.K, gains.Phi) == pytest.approx((100.0 * f, 20.0, 0.04 / f), rel=1e-12)


@pytest.mark.slow
def test_the_design_and_the_check_on_the_plant_know_the_nominal_machine_not_the_runs_errors():
    """A run whose valve is 20 % strong and whose seals rub three times as hard (and that carries
    its nominal payload) gets the same lowered gains and the same check as the error-free run:
    both are made on the designer's plant, bit for bit, whatever a Monte-Carlo study draws."""
    s = load_scenario(ZOO / "reference.toml").replace(plant="hydraulic", dt=0.002)
    reg = registry()
    names = ["smc-fan", "smc-eso"]
    clean, off = build(s), build(s.replace(ksv_error=0.2, friction_scale=3.0))
    assert designed_options(clean, names, reg) == designed_options(off, names, reg)
    a, b = (plant_loop_checks(x, names, reg) for x in (clean, off))
    assert [c.radius for c in a] == [c.radius for c in b]
