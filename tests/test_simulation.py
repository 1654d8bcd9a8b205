"""Closed-loop simulation: accuracy, zero-order hold, determinism, files, failures, identification."""

from __future__ import annotations

import numpy as np
import pytest

import stewart_pin as sp
from stewart_pin.errors import StrokeLimitError
from stewart_pin.simulation import Sensor, simulate
from stewart_pin.simulation.identification import compress, identify_nominal, tsp
from stewart_pin.simulation.plants import (
    DecoupledLegPlant,
    EndStops,
    HydraulicParameters,
    HydraulicPlant,
    LinearPlant,
    Plant,
)
from stewart_pin.simulation.trajectory import Sine, SumOfSines


class PD:
    """A fixed leg-space PD with feed-forward of the static load (the test's 'fixed controller')."""

    def __init__(self, kp=100.0, kd=5.0, bias=0.5):
        self.kp, self.kd, self.bias, self.calls = kp, kd, bias, 0
        self.prev = None

    def step(self, t, lengths, ref):
        self.calls += 1
        ld = np.zeros(6) if self.prev is None else (lengths - self.prev) / 0.01
        self.prev = lengths
        return self.kp * (ref.l - lengths) + self.kd * (ref.ld - ld) + self.bias


def paper_motion(platform):
    return SumOfSines(tuple(platform.home_pose), {"z": (Sine(0.05, 0.5),), "pitch": (Sine(0.087, 0.3),)}, 1.0)


@pytest.fixture(scope="module")
def actuator():
    return sp.HydraulicActuator()


@pytest.mark.slow
def test_linear_plant_default_integrator_matches_a_10_khz_rk4_reference(platform, actuator):
    plant = LinearPlant(platform, actuator)
    ref = paper_motion(platform)
    fast = simulate(plant, PD(), ref, 10.0)
    exact = simulate(plant, PD(), ref, 10.0, steps_per_sample=100)
    assert fast.completed and exact.completed
    # the accuracy target for the default step (measured 2.8e-7 m)
    assert np.abs(fast.q - exact.q).max() < 1e-6
    assert np.abs(fast.final_state[:6] - exact.final_state[:6]).max() < 1e-6
    assert np.abs(fast.leg_error[200:]).max() < 0.05  # it did track


@pytest.mark.slow
def test_hydraulic_plant_default_integrator_matches_a_10_khz_rk4_reference(platform):
    plant = HydraulicPlant(platform)
    ref = paper_motion(platform)

    def ctrl():
        return PD(kp=300.0, kd=0.0, bias=0.0)

    fast = simulate(plant, ctrl(), ref, 10.0)
    exact = simulate(plant, ctrl(), ref, 10.0, steps_per_sample=100)
    assert np.abs(fast.q - exact.q).max() < 1e-6  # measured 5.8e-7 m with 12 steps per sample


@pytest.mark.parametrize("kind", ["linear", "hydraulic"])
def test_the_sample_workspace_path_equals_the_state_object_path_bit_for_bit(platform, actuator, kind):
    """``held_derivative`` (the simulator's path, on the sample's workspace) against ``derivative`` (through
    ``platform.state``): the same operations, so the same bits, at random states, commands and with end stops."""
    rng = np.random.default_rng(7)
    for stops in (None, EndStops()):
        plant = (
            LinearPlant(platform, actuator, end_stops=stops)
            if kind == "linear"
            else HydraulicPlant(platform, end_stops=stops)
        )
        for _ in range(20):
            x = plant.initial_state(platform.home_pose + 0.02 * rng.standard_normal(6))
            x[6:12] = 0.2 * rng.standard_normal(6)
            if kind == "hydraulic":
                x[12:24] += 0.3 * rng.standard_normal(12)
                x[24:36] *= 1.0 + 0.1 * rng.standard_normal(12)
            u = 3.0 * rng.standard_normal(6)
            held = plant.hold(u)
            np.testing.assert_array_equal(plant.held_derivative(0.3, x, held), plant.derivative(0.3, x, u))
        x[0] = np.nan
        with pytest.raises(sp.InputError, match="q"):
            plant.held_derivative(0.3, x, held)


def test_the_compiled_stage_sums_equal_numpys_bit_for_bit():
    """``rk4_stage`` / ``rk4_update`` against the numpy expressions they replace, on wide-ranging values."""
    from stewart_pin.simulation.simulator import rk4_stage, rk4_update

    rng = np.random.default_rng(3)
    for n in (1, 12, 36):
        x, k1, k2, k3, k4 = (rng.standard_normal(n) * 10.0 ** rng.integers(-8, 8, n) for _ in range(5))
        for h in (1e-3, 1.0 / 3.0 * 1e-2, 0.7):
            np.testing.assert_array_equal(rk4_stage(x, 0.5 * h, k1), x + (0.5 * h) * k1)
            np.testing.assert_array_equal(
                rk4_update(x, h / 6.0, k1, k2, k3, k4), x + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
            )
    with pytest.raises(sp.InputError, match="length"):
        rk4_stage(np.zeros(3), 0.1, np.zeros(2))


def test_a_plant_whose_derivative_has_the_wrong_length_stops_the_run_with_its_partial_result(platform):
    inner = DecoupledLegPlant(platform, 300.0, 4500.0, 2000.0)

    class Short(Plant):  # a user's plant with only the required methods (the base's defaults for the rest)
        name = "short"
        n_states = inner.n_states

        def __init__(self):
            self.platform = platform

        def initial_state(self, q0):
            return inner.initial_state(q0)

        def applied_command(self, u):
            return inner.applied_command(u)

        def legs(self, x):
            return inner.legs(x)

        def pose(self, x):
            return inner.pose(x)

        def leg_motion(self, t, x, u):
            return inner.leg_motion(t, x, u)

        def derivative(self, t, x, u):
            out = inner.derivative(t, x, u)
            return out[:11] if t > 0.05 else list(out)  # a list is fine; a short vector is not

    plant = Short()
    with pytest.raises(sp.SimulationError, match="length") as info:
        simulate(plant, PD(), SumOfSines(tuple(platform.home_pose), {}, 0.0), 0.2)
    assert 5 <= len(info.value.partial) <= 7


def test_the_reference_is_computed_before_the_run_exactly_as_at_each_sample(platform, actuator):
    """The rows the simulator takes before the first sample are :func:`leg_reference` at each sample time."""
    from stewart_pin.simulation import leg_reference

    ref = paper_motion(platform)
    res = simulate(LinearPlant(platform, actuator), PD(), ref, 1.5)
    for k in (0, 37, 100, 149):  # inside the ramp and after it
        one = leg_reference(platform, ref, k * 0.01)
        for got, want in (
            (res.q_ref[k], one.q),
            (res.l_ref[k], one.l),
            (res.ld_ref[k], one.ld),
            (res.ldd_ref[k], one.ldd),
        ):
            np.testing.assert_array_equal(got, want)


def test_a_reference_that_fails_mid_run_stops_it_there_with_the_partial_result(platform, actuator):
    class Breaks:
        def pose(self, t):
            q = np.array(platform.home_pose)
            if t > 0.25:
                q[2] = np.nan
            return q, np.zeros(6), np.zeros(6)

    with pytest.raises(sp.SimulationError, match="reference") as info:
        simulate(LinearPlant(platform, actuator), PD(), Breaks(), 1.0)
    assert len(info.value.partial) == 26  # samples 0..25 (t <= 0.25 s) ran


def test_linear_plant_satisfies_eq21_at_every_sample(platform, actuator):
    plant = LinearPlant(platform, actuator)
    res = simulate(plant, PD(), paper_motion(platform), 2.0)
    worst = 0.0
    for k in range(0, len(res), 5):
        x = np.concatenate([res.q[k], res.qd[k]])
        lengths, ld, ldd = plant.leg_motion(res.t[k], x, res.u[k])
        total = actuator.total_dynamics(platform.cylinder_space_dynamics(res.q[k], res.qd[k]))
        lhs = total.M_T @ ldd + total.C_T @ ld + total.G_T + actuator.friction(ld)
        rhs = actuator.force(res.u[k])
        worst = max(worst, float(np.abs(lhs - rhs).max() / np.abs(rhs).max()))
    # the plant integrates in pose space with M_A reflected; Eq. 21 is leg space: round-off only
    assert worst < 1e-8


def test_scipy_integrator_agrees(platform, actuator):
    plant = LinearPlant(platform, actuator)
    ref = paper_motion(platform)
    a = simulate(plant, PD(), ref, 1.0, integrator="scipy", rtol=1e-10, atol=1e-12)
    b = simulate(plant, PD(), ref, 1.0, steps_per_sample=20)
    assert np.abs(a.q - b.q).max() < 1e-8 and a.meta["integrator"] == "scipy"


def test_hydraulic_pressures_settle_to_hold_the_static_load(platform):
    plant = HydraulicPlant(platform)
    home = platform.home_pose
    hold = SumOfSines(tuple(home), {}, 0.0)
    res = simulate(plant, PD(kp=300.0, kd=0.0, bias=0.0), hold, 3.0, q0=home + [0, 0, 0.01, 0, 0, 0])
    x = res.final_state
    static = platform.cylinder_space_dynamics(x[:6], np.zeros(6)).G
    # at rest friction vanishes (smooth Coulomb), so the cylinder force is the static leg force
    np.testing.assert_allclose(plant.cylinder_force(x), static, rtol=1e-3)
    assert np.abs(x[6:12]).max() < 1e-4


def test_valve_closed_platform_stays_put(platform):
    home = platform.home_pose
    hold = SumOfSines(tuple(home), {}, 0.0)

    class Closed:
        def step(self, t, lengths, ref):
            return np.zeros(6)

    tight = HydraulicPlant(platform, HydraulicParameters(leakage=0.0))
    res = simulate(tight, Closed(), hold, 1.0)
    # no leakage: the initial state is an exact equilibrium
    assert np.abs(res.q - home).max() < 1e-9
    leaky = simulate(HydraulicPlant(platform), Closed(), hold, 1.0)
    drift = np.abs(leaky.q - home).max()
    # leakage across the pistons lets it creep, slowly
    assert 1e-9 < drift < 1e-3


def test_a_step_on_one_valve_moves_its_leg_the_right_way(platform):
    home = platform.home_pose
    hold = SumOfSines(tuple(home), {}, 0.0)

    class Step:
        def step(self, t, lengths, ref):
            u = np.zeros(6)
            u[2] = 2.0 if t > 0.02 else 0.0
            return u

    res = simulate(HydraulicPlant(platform), Step(), hold, 0.2)
    dl = res.l[-1] - res.l[0]
    assert dl[2] > 1e-3 and dl[2] == dl.max()  # opening valve 3 extends leg 3 most
    assert res.ld[-1, 2] > 0


def test_zero_order_hold_and_call_count(platform):
    plant = DecoupledLegPlant(platform, M=100.0, C=0.0, K_sv=1000.0)
    hold = SumOfSines(tuple(platform.home_pose), {}, 0.0)

    class Ramp:
        calls = 0

        def step(self, t, lengths, ref):
            Ramp.calls += 1
            return np.full(6, 0.1 * (Ramp.calls % 3) - 0.1)

    res = simulate(plant, Ramp(), hold, 0.5, dt=0.01)
    assert Ramp.calls == 50 == len(res)
    # constant command over each interval: the velocity changes by K u dt / M exactly
    dv = np.diff(res.ld, axis=0)
    np.testing.assert_allclose(dv, 1000.0 * res.u_applied[:-1] * 0.01 / 100.0, atol=1e-14)


def test_same_seed_same_result_bit_for_bit_and_npz_round_trip(platform, actuator, tmp_path):
    plant = LinearPlant(platform, actuator)
    ref = paper_motion(platform)
    sensor = Sensor(noise=1e-5, resolution=1e-6)
    a = simulate(plant, PD(), ref, 1.0, sensor=sensor, seed=7)
    b = simulate(plant, PD(), ref, 1.0, sensor=sensor, seed=7)
    c = simulate(plant, PD(), ref, 1.0, sensor=sensor, seed=8)
    for name in ("q", "l_measured", "u"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.l_measured, c.l_measured)
    assert np.all(np.abs(np.round(a.l_measured / 1e-6) * 1e-6 - a.l_measured) < 1e-12)  # quantised
    path = a.save(tmp_path / "run.npz")
    back = sp.SimulationResult.load(path)
    for name in ("t", "q", "qd", "l", "u", "u_applied", "ldd_ref"):
        np.testing.assert_array_equal(getattr(back, name), getattr(a, name))
    assert back.meta == a.meta
    csv = a.to_csv(tmp_path / "run.csv")
    lines = [line for line in csv.read_text().splitlines() if not line.startswith("#")]  # metadata comments
    assert len(lines) == len(a) + 1 and lines[0].startswith("t,q_1,")


def test_psi_recorded_equals_eq22(platform, actuator):
    nominal = sp.NominalModel.analytic(
        actuator.total_dynamics(platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6))), actuator
    )
    plant = LinearPlant(platform, actuator)
    res = simulate(plant, PD(), paper_motion(platform), 1.0, nominal=nominal)
    k = 57
    x = np.concatenate([res.q[k], res.qd[k]])
    _, ld, ldd = plant.leg_motion(res.t[k], x, res.u[k])
    np.testing.assert_allclose(res.psi[k], nominal.K_sv * res.u_applied[k] - nominal.M_TL * ldd - nominal.C_TL * ld)
    # at rest at t = 0 the perturbation is the static load
    assert np.all(res.psi[0] > 500)


@pytest.mark.parametrize("kind", ["linear", "hydraulic"])
def test_psi_read_off_the_first_rk4_stage_equals_a_separate_evaluation_bit_for_bit(platform, actuator, kind):
    """The simulator reads the leg motion for ``Psi`` off the first RK4 stage (``held_leg_motion``); the
    base's default, a separate ``leg_motion`` evaluation, gives the same run, the same bits."""
    nominal = sp.NominalModel(np.full(6, 281.0), np.full(6, 4500.0), np.full(6, 2000.0))
    cls = LinearPlant if kind == "linear" else HydraulicPlant

    class WithoutReuse(cls):  # the same plant, with the base's held_leg_motion
        held_leg_motion = Plant.held_leg_motion

    a = simulate(
        cls(platform, actuator) if kind == "linear" else cls(platform),
        PD(),
        paper_motion(platform),
        0.3,
        nominal=nominal,
    )
    b_plant = WithoutReuse(platform, actuator) if kind == "linear" else WithoutReuse(platform)
    b = simulate(b_plant, PD(), paper_motion(platform), 0.3, nominal=nominal)
    np.testing.assert_array_equal(a.psi, b.psi)
    np.testing.assert_array_equal(a.q, b.q)


# ------------------------------------------------------------------ failures
def test_leg_leaving_its_stroke_stops_the_run_with_the_partial_result(platform, actuator):
    class Push:
        def step(self, t, lengths, ref):
            return np.array([8.0, 0, 0, 0, 0, 0])

    hold = SumOfSines(tuple(platform.home_pose), {}, 0.0)
    with pytest.raises(sp.SimulationError) as info:
        simulate(LinearPlant(platform, actuator), Push(), hold, 5.0)
    err = info.value
    assert isinstance(err.__cause__, sp.StrokeLimitError)
    assert "leg" in str(err) and 0 < err.time < 5.0
    part = err.partial
    assert part.meta["status"] == "failed" and 0 < len(part) < 500
    assert np.all(np.isfinite(part.q))


def test_end_stops_clamp_instead(platform, actuator):
    class Push:
        def step(self, t, lengths, ref):
            return np.array([8.0, 0, 0, 0, 0, 0])

    hold = SumOfSines(tuple(platform.home_pose), {}, 0.0)
    res = simulate(LinearPlant(platform, actuator, end_stops=EndStops()), Push(), hold, 2.0)
    assert res.completed
    assert res.l[:, 0].max() < platform.stroke_limits[0, 1] + 0.02  # a stiff stop, a few mm of penetration


def test_an_end_stop_is_a_spring_damper_past_either_limit_and_nothing_inside():
    """Written out: past the bottom by d, +k d - c ld; past the top by d, -k d - c ld; inside, nothing."""
    stops = EndStops(stiffness=3.0e6, damping=5.0e4)
    stroke = np.tile([1.12, 1.62], (6, 1))
    lengths = np.array([1.11, 1.12, 1.37, 1.62, 1.63, 1.10])
    ld = np.array([-0.2, -0.3, 0.4, 0.1, 0.3, 0.5])
    f = stops.force(lengths, ld, stroke)
    want = np.array(
        [3.0e6 * 0.01 + 5.0e4 * 0.2, 0.0, 0.0, 0.0, -3.0e6 * 0.01 - 5.0e4 * 0.3, 3.0e6 * 0.02 - 5.0e4 * 0.5]
    )
    np.testing.assert_allclose(f, want, rtol=1e-9)  # 1e-9: the penetrations are differences of lengths near 1 m


def test_a_plant_with_end_stops_adds_them_and_one_without_checks_the_stroke(platform, actuator):
    stops = EndStops()
    with_stops = LinearPlant(platform, actuator, end_stops=stops)
    plain = LinearPlant(platform, actuator)
    lengths = np.full(6, 1.37)
    lengths[2] = 1.63  # leg 3 past the top
    ld = np.full(6, 0.1)
    f = np.arange(6.0)
    np.testing.assert_array_equal(with_stops.with_end_stops(f, lengths, ld), f + stops.force(lengths, ld, plain.stroke))
    assert plain.with_end_stops(f, lengths, ld) is f
    extra, wrench = with_stops.external_forces(0.0, lengths, ld)
    np.testing.assert_array_equal(extra, stops.force(lengths, ld, plain.stroke))
    assert wrench is None
    with pytest.raises(StrokeLimitError, match="leg 3: length 1.63 m is outside the stroke"):
        plain.external_forces(0.0, lengths, ld)
    inside = np.full(6, 1.37)
    assert plain.external_forces(0.0, inside, ld) == (0.0, None)


@pytest.mark.parametrize("bad", [np.zeros(5), np.array([0, 0, np.nan, 0, 0, 0])])
def test_bad_controller_output_stops_the_run(platform, actuator, bad):
    class Bad:
        def step(self, t, lengths, ref):
            return bad if t > 0.1 else np.zeros(6)

    with pytest.raises(sp.SimulationError, match="controller returned") as info:
        simulate(LinearPlant(platform, actuator), Bad(), paper_motion(platform), 1.0)
    assert len(info.value.partial) == 11


def test_non_finite_state_stops_the_run(platform):
    plant = DecoupledLegPlant(
        platform, 300.0, 4500.0, 2000.0, perturbation=lambda t, l, ld: np.full(6, np.nan if t > 0.3 else 0.0)
    )
    hold = SumOfSines(tuple(platform.home_pose), {}, 0.0)
    with pytest.raises(sp.SimulationError, match="non-finite") as info:
        simulate(plant, PD(), hold, 1.0)
    assert 25 <= len(info.value.partial) <= 32


def test_forward_kinematics_failure_stops_the_run(platform):
    plant = DecoupledLegPlant(platform, 50.0, 100.0, 2000.0)

    class Tear:
        def step(self, t, lengths, ref):
            return np.array([10.0, -10.0, 10.0, -10.0, 10.0, -10.0])

    hold = SumOfSines(tuple(platform.home_pose), {}, 0.0)
    with pytest.raises(sp.SimulationError) as info:
        simulate(plant, Tear(), hold, 2.0)
    assert isinstance(info.value.__cause__, (sp.ForwardKinematicsError, sp.StrokeLimitError))
    assert len(info.value.partial) > 0


def test_bad_arguments(platform, actuator):
    plant = LinearPlant(platform, actuator)
    with pytest.raises(sp.InputError, match="duration"):
        simulate(plant, PD(), paper_motion(platform), 0.015)
    with pytest.raises(sp.InputError, match="integrator"):
        simulate(plant, PD(), paper_motion(platform), 1.0, integrator="euler")
    with pytest.raises(ValueError, match="noise"):
        Sensor(noise=-1.0)


# ------------------------------------------------------------ identification
def test_tsp_compresses_to_an_impulse():
    v, H = tsp(256)
    np.testing.assert_allclose(np.abs(np.fft.fft(v)), np.abs(H), rtol=1e-10)
    g = compress(v, H)
    assert abs(g[0] - 1.0) < 1e-10 and np.abs(g[1:]).max() < 1e-10


def test_identification_recovers_a_known_linear_plant(platform):
    plant = DecoupledLegPlant(platform, M=300.0, C=4500.0, K_sv=2000.0)
    r = identify_nominal(plant, 2000.0, N=512, legs=(0, 3))
    # the fitted model is the exact ZOH equivalent; only round-off separates them
    np.testing.assert_allclose(r.nominal.M_TL, 300.0, rtol=0.02)
    np.testing.assert_allclose(r.nominal.C_TL, 4500.0, rtol=0.02)
    assert r.validation_nrmse.max() < 1e-3 and r.nominal.source == "identified"


@pytest.mark.slow
def test_identification_on_the_full_plant_reports_its_prediction_error(platform, actuator):
    r = identify_nominal(LinearPlant(platform, actuator), 2000.0, N=512, legs=(0,))
    # about 22 % on this plant (docs/results.md, "Identification"): the bounds catch a wrong norm or
    # exponent in the validation error, not a change of the plant
    assert np.all(np.isfinite(r.validation_nrmse)) and 0.1 < r.validation_nrmse[0] < 0.5
    # the legs are coupled through the platform and the seals have Coulomb friction, so a
    # second-order model does not fit exactly: the error is what it is, and it is reported
    assert 50.0 < r.nominal.M_TL[0] < 1000.0


def test_a_references_samples_are_its_poses_bit_for_bit(platform):
    """``samples(t)`` (whole columns at once) against ``pose(t)`` one time at a time, for both kinds of reference,
    inside and after the ramp and outside a sampled reference's span."""
    from stewart_pin.simulation.trajectory import SampledReference, pose_samples

    sines = SumOfSines(
        tuple(platform.home_pose),
        {"z": (Sine(0.05, 0.5), Sine(0.01, 2.3, 0.4)), "pitch": (Sine(0.087, 0.3),), "x": (Sine(0.02, 1.1, 1.0),)},
        1.0,
    )
    tt = np.linspace(0.0, 4.0, 41)
    sampled = SampledReference(tt, sines.poses(tt))
    t = np.r_[np.arange(300) * 0.01, -0.5, 4.0, 7.0]
    for ref in (sines, sampled):
        got = pose_samples(ref, t)
        for k, tk in enumerate(t):
            for i, want in enumerate(ref.pose(float(tk))):
                np.testing.assert_array_equal(got[i][k], want)


def test_a_report_that_changes_shape_stops_the_run_and_a_late_name_gets_nan_rows_before(platform, actuator):
    class Reports(PD):
        def report(self):
            out = {"e": np.full(6, float(self.calls))}
            if self.calls >= 3:
                out["late"] = np.ones(2)
            if self.calls == 8:
                out["e"] = np.zeros(5)
            return out

    with pytest.raises(sp.SimulationError, match="shape") as info:
        simulate(LinearPlant(platform, actuator), Reports(), paper_motion(platform), 0.5)
    part = info.value.partial
    assert len(part) == 7 and part.internals["e"].shape == (7, 6) and part.internals["e"][6, 0] == 7.0
    assert np.isnan(part.internals["late"][:2]).all() and (part.internals["late"][2:] == 1.0).all()


@pytest.mark.parametrize("bad", ["short", "text", "two"])
def test_a_reference_that_returns_the_wrong_thing_stops_the_run_there_with_a_clear_error(platform, actuator, bad):
    class Odd:
        def pose(self, t):
            q = np.array(platform.home_pose)
            if t > 0.1:
                return {"short": (q[:5], np.zeros(6), np.zeros(6)), "text": "home", "two": (q, q)}[bad]
            return q, np.zeros(6), np.zeros(6)

    with pytest.raises(sp.SimulationError, match="reference.pose") as info:
        simulate(LinearPlant(platform, actuator), PD(), Odd(), 0.5)
    assert isinstance(info.value.__cause__, sp.InputError) and len(info.value.partial) == 11


def test_the_end_stops_defaults_are_the_contact_docs_physics_describes(platform, actuator):
    """docs/physics.md, "End stops": on the reference leg the default stop is a 13.4 Hz contact at 0.42 of
    critical damping, sinking 0.42 mm under the static load; the figures are computed here from the defaults."""
    from pathlib import Path

    stops = EndStops()
    home = actuator.total_dynamics(platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6)))
    m, load = float(np.diag(home.M_T)[0]), float(home.G_T[0])
    hz = np.sqrt(stops.stiffness / m) / (2 * np.pi)
    zeta = stops.damping / (2 * np.sqrt(stops.stiffness * m))
    text = " ".join((Path(__file__).parents[1] / "docs" / "physics.md").read_text().split())
    for figure in (f"{m:.0f} kg moving", f"{hz:.1f} Hz", f"{zeta:.2f} of critical", f"static load ({load:.0f} N)",
                   f"sinks {load / stops.stiffness * 1e3:.2f} mm", f"`k = {stops.stiffness:.0e} N/m`".replace("+0", ""),
                   f"`c = {stops.damping:.0e} N s/m`".replace("+0", "")):  # fmt: skip
        assert figure in text, figure
