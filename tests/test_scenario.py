"""The scenario loader, value by value: every range at its edge, every table's keys, the round trip, the units.

Known answers written out here (quick tier): a field on the accepting side of its limit loads,
the same field just past it is refused naming the field, and a file read back equals what was
written. No simulation runs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from stewart_pin.analysis.scenario import (
    BUILTIN,
    DT_RANGE,
    MAX_STEPS,
    Disturbance,
    Event,
    Motion,
    PayloadStep,
    Scenario,
    ScenarioError,
    Washout,
    load_scenario,
    recorded_surge_acceleration,
    rig_of,
    scenario_from_dict,
    scenario_to_dict,
    scenario_to_toml,
)

from stewart_pin.rig import BUILTIN_RIGS
from stewart_pin.simulation.simulator import MAX_SAMPLES
from stewart_pin.simulation.trajectory import Sine


def refused(where: str, **data) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict({"name": "t", **data})
    assert info.value.where == where, str(info.value)
    return info.value


def test_defaults_are_the_documented_ones():
    s = scenario_from_dict({"name": "t"})
    assert (s.duration, s.dt, s.transient, s.plant, s.nominal) == (10.0, 0.01, 1.0, "linear", "auto")
    assert (s.ksv_error, s.friction_scale, s.sensor_noise, s.sensor_resolution, s.seed) == (0.0, 1.0, 0.0, 0.0, 0)
    assert s.steps_per_sample == "auto" and s.motion == Motion() and s.motion.ramp_time == 1.0
    assert s.rig is BUILTIN_RIGS["reference"]
    assert s.true_payload == s.rig.payload_mass and s.nominal_payload == s.rig.payload_mass


def test_payloads_the_plant_and_the_nominal_carry():
    s = scenario_from_dict({"name": "t", "payload_mass": 300.0})
    assert s.true_payload == 300.0 and s.nominal_payload == BUILTIN_RIGS["reference"].payload_mass
    s = scenario_from_dict({"name": "t", "nominal_payload_mass": 200.0})
    assert s.nominal_payload == 200.0 and s.true_payload == BUILTIN_RIGS["reference"].payload_mass
    assert scenario_from_dict({"name": "t", "payload_mass": 0.0}).true_payload == 0.0  # zero is a payload
    refused("payload_mass", payload_mass=-1e-9)
    refused("nominal_payload_mass", nominal_payload_mass=-1e-9)


def test_duration_and_period_at_their_edges():
    assert scenario_from_dict({"name": "t", "duration": 1.5, "transient": 0.0}).duration == 1.5
    refused("duration", duration=0.0)
    refused("dt", dt=0.0)
    lo, hi = DT_RANGE
    assert scenario_from_dict({"name": "t", "dt": lo, "duration": 0.1, "transient": 0.0}).dt == lo
    assert scenario_from_dict({"name": "t", "dt": hi, "duration": 10.0, "transient": 0.0}).dt == hi
    e = refused("dt", dt=hi * 1.01, duration=10 * hi * 1.01, transient=0.0)
    assert "[0.0001, 0.5]" in str(e)
    refused("dt", dt=lo * 0.99, duration=lo * 0.99 * 10, transient=0.0)
    refused("duration", duration=1.005)  # not a whole number of 10 ms periods
    assert scenario_from_dict({"name": "t", "duration": 1.01}).duration == 1.01  # a whole number


def test_the_longest_run_and_one_sample_more():
    dt = 1e-4
    assert scenario_from_dict({"name": "t", "dt": dt, "duration": MAX_SAMPLES * dt}).duration == MAX_SAMPLES * dt
    e = refused("duration", dt=dt, duration=(MAX_SAMPLES + 10) * dt)
    assert f"at most {MAX_SAMPLES}" in str(e) and "GB" in str(e)


def test_transient_must_be_shorter_than_the_run():
    assert scenario_from_dict({"name": "t", "duration": 2.0, "transient": 1.99}).transient == 1.99
    refused("transient", duration=2.0, transient=2.0)
    refused("transient", transient=-0.01)
    assert scenario_from_dict({"name": "t", "transient": 0.0}).transient == 0.0


def test_the_spool_gain_error_friction_and_sensor_ranges():
    for v in (-0.9, 10.0):
        assert scenario_from_dict({"name": "t", "ksv_error": v}).ksv_error == v
    for v in (-0.91, 10.01):
        refused("ksv_error", ksv_error=v)
    assert scenario_from_dict({"name": "t", "friction_scale": 0.0}).friction_scale == 0.0
    refused("friction_scale", friction_scale=-0.1)
    assert scenario_from_dict({"name": "t", "sensor_noise": 0.0, "sensor_resolution": 0.0}).sensor_noise == 0.0
    refused("sensor_noise", sensor_noise=-1e-6)
    refused("sensor_resolution", sensor_resolution=-1e-6)


def test_numbers_must_be_finite_numbers_not_booleans_or_text():
    for bad in (True, "1.0", math.nan, math.inf, None, [1.0]):
        e = refused("duration", duration=bad)
        assert "finite number" in str(e)
    assert scenario_from_dict({"name": "t", "duration": 2}).duration == 2.0  # an integer is a number


def test_steps_per_sample_auto_or_an_integer_in_range():
    assert scenario_from_dict({"name": "t", "steps_per_sample": "auto"}).steps_per_sample == "auto"
    for v in (1, MAX_STEPS):
        assert scenario_from_dict({"name": "t", "steps_per_sample": v}).steps_per_sample == v
    for v in (0, MAX_STEPS + 1, -3):
        refused("steps_per_sample", steps_per_sample=v)
    for v in (True, 2.0, "12"):
        refused("steps_per_sample", steps_per_sample=v)


def test_seed_is_an_integer_at_least_zero():
    assert scenario_from_dict({"name": "t", "seed": 0}).seed == 0
    assert scenario_from_dict({"name": "t", "seed": 7}).seed == 7
    for v in (-1, True, 1.5, "3"):
        refused("seed", seed=v)


def test_names_plant_and_nominal():
    refused("name", name="")
    for key in ("name", "plant", "nominal"):
        refused(key, **{key: 3})
    e = refused("plant", plant="hydrolic")
    assert "linear" in str(e) and "hydraulic" in str(e)
    for v in ("auto", "analytic", "identified"):
        assert scenario_from_dict({"name": "t", "nominal": v}).nominal == v
    refused("nominal", nominal="exact")


def test_unknown_keys_are_named_with_what_is_allowed():
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict({"name": "t", "durations": 3.0}, where="my.toml")
    assert info.value.where == "my.toml" and "durations" in str(info.value) and "'duration'" in str(info.value)


def test_motion_table_axes_and_sines():
    s = scenario_from_dict(
        {
            "name": "t",
            "motion": {
                "ramp_time": 0.5,
                "z": [{"amplitude": 0.05, "frequency": 0.5}],
                "roll": [{"amplitude": 0.1, "frequency": 0.3, "phase": 1.0}],
            },
        }  # fmt: skip
    )
    assert s.motion.ramp_time == 0.5
    assert s.motion.axes == {"z": (Sine(0.05, 0.5, 0.0),), "roll": (Sine(0.1, 0.3, 1.0),)}
    assert scenario_from_dict({"name": "t", "motion": {}}).motion.ramp_time == 1.0  # the default ramp
    assert scenario_from_dict({"name": "t", "motion": {"ramp_time": 0.0}}).motion.ramp_time == 0.0
    refused("motion.ramp_time", motion={"ramp_time": -0.1})
    refused("motion", motion=[1])
    refused("motion", motion={"w": []})
    refused("motion.z", motion={"z": {"amplitude": 0.1}})
    refused("motion.z[0]", motion={"z": [3.0]})
    refused("motion.z[0]", motion={"z": [{"amplitude": 0.1}]})
    refused("motion.z[0]", motion={"z": [{"frequency": 0.1}]})
    refused("motion.z[0]", motion={"z": [{"amplitude": 0.1, "frequency": 0.1, "phi": 0.0}]})
    refused("motion.z[0].frequency", motion={"z": [{"amplitude": 0.1, "frequency": 0.0}]})
    refused("motion.z[1].amplitude", motion={"z": [{"amplitude": 0.1, "frequency": 1.0},
                                                  {"amplitude": "big", "frequency": 1.0}]})  # fmt: skip


def test_a_motion_too_fast_for_the_period_names_the_limit():
    # at 10 ms the loop samples at 100 Hz (Nyquist 50 Hz); motions must stay below half of it
    ok = scenario_from_dict({"name": "t", "motion": {"z": [{"amplitude": 0.001, "frequency": 24.9}]}})
    assert ok.motion.axes["z"][0].frequency == 24.9
    e = refused("motion.z[0].frequency", motion={"z": [{"amplitude": 0.001, "frequency": 25.0}]})
    assert "100 Hz" in str(e) and "Nyquist 50 Hz" in str(e) and "below 25 Hz" in str(e)


def test_tables_of_the_disturbance_payload_step_and_washout():
    s = scenario_from_dict(
        {
            "name": "t",
            "disturbance": {"axis": "roll", "amplitude": 100.0, "frequency": 2.0, "offset": 5.0},
            "payload_step": {"time": 3.0, "mass": 400.0},
            "washout": {"frequency": 0.5, "damping": 0.7, "tilt_frequency": 0.2, "scale": 1.0},
        }
    )
    assert s.disturbance == Disturbance("roll", 100.0, 2.0, 5.0)
    assert s.payload_step == PayloadStep(3.0, 400.0)
    assert s.washout == Washout(0.5, 0.7, 0.2, 1.0)
    assert scenario_from_dict({"name": "t", "payload_step": {}}).payload_step == PayloadStep(5.0, 350.0)
    refused("disturbance.axis", disturbance={"axis": "w"})
    refused("disturbance", disturbance={"axes": "z"})
    refused("disturbance", disturbance=3.0)
    refused("washout.scale", washout={"scale": "x"})


def test_events_ranges_order_and_run_length():
    s = scenario_from_dict({"name": "t", "event": [{"time": 1.0, "ramp": 2.0, "ksv_error": -0.2},
                                                   {"time": 3.0, "payload_mass": 0.0}]})  # fmt: skip
    assert s.events == (Event(1.0, 2.0, ksv_error=-0.2), Event(3.0, payload_mass=0.0))
    assert s.events[0].changes() == {"ksv_error": -0.2} and s.events[1].changes() == {"payload_mass": 0.0}
    refused("event", event={"time": 1.0})  # not a list
    with pytest.raises(ScenarioError, match="changes nothing"):
        Event(time=1.0)
    with pytest.raises(ScenarioError, match="event.time"):
        Event(time=-0.1, ksv_error=0.1)
    with pytest.raises(ScenarioError, match="event.ramp"):
        Event(time=0.0, ramp=-0.1, ksv_error=0.1)
    with pytest.raises(ScenarioError, match="event.payload_mass"):
        Event(payload_mass=-1.0)
    with pytest.raises(ScenarioError, match="event.friction_scale"):
        Event(friction_scale=-1.0)
    assert Event(payload_offset_x=-0.2).changes() == {"payload_offset_x": -0.2}  # an offset may be negative
    for v in (-0.9, 10.0):
        assert Event(ksv_error=v).ksv_error == v
    for v in (-0.91, 10.01):
        with pytest.raises(ScenarioError, match="event.ksv_error"):
            Event(ksv_error=v)
    # an event must end within the run, and each starts after the one before has ended
    assert scenario_from_dict({"name": "t", "event": [{"time": 8.0, "ramp": 2.0, "ksv_error": 0.1}]}).events
    refused("event[0]", event=[{"time": 8.0, "ramp": 2.01, "ksv_error": 0.1}])
    refused("event", event=[{"time": 2.0, "ramp": 1.0, "ksv_error": 0.1}, {"time": 2.5, "ksv_error": 0.0}])
    ok = scenario_from_dict({"name": "t", "event": [{"time": 2.0, "ramp": 1.0, "ksv_error": 0.1},
                                                    {"time": 3.0, "ksv_error": 0.0}]})  # fmt: skip
    assert len(ok.events) == 2


def test_controller_tables():
    s = scenario_from_dict({"name": "t", "controller": {"smc": {"sliding": {"c": 10.0}}}})
    assert s.controller == {"smc": {"sliding": {"c": 10.0}}}
    refused("controller", controller={"smc": 3.0})
    refused("controller", controller=[1])
    with pytest.raises(ScenarioError, match="controller"):
        Scenario(controller={"smc": 1})  # type: ignore[dict-item]


def test_the_rig_keys_name_the_rig():
    assert rig_of({}) is None
    assert rig_of({"rig": "reference"}).name == "reference"
    assert rig_of({"rig_name": "mine"}).name == "mine"
    assert rig_of({"geometry": {"payload_mass": 100.0}}, where="/x/cockpit.toml").name == "cockpit"
    assert rig_of({"geometry": {"payload_mass": 100.0}}).payload_mass == 100.0
    # a built-in's table with some fields changed keeps the others
    r = rig_of({"rig": "reference", "actuator": {"K_sv": 2500.0}})
    ref = BUILTIN_RIGS["reference"]
    assert np.all(np.asarray(r.actuator.K_sv) == 2500.0)
    assert np.array_equal(np.asarray(r.actuator.C_A), np.asarray(ref.actuator.C_A))
    with pytest.raises(ScenarioError, match="no built-in rig"):
        rig_of({"rig": "nope"})
    with pytest.raises(ScenarioError, match="built-in rig's name or a table"):
        rig_of({"rig": 3})
    with pytest.raises(ScenarioError) as info:
        rig_of({"actuator": {"K_sv": -1.0}})
    assert "K_sv" in info.value.where


def test_a_scenario_written_reads_back_equal(tmp_path):
    for name, s in BUILTIN.items():
        if s.arm is not None:
            continue  # the arm's robot is resolved from example-robot-data: covered in test_arm.py
        p = tmp_path / f"{name}.toml"
        p.write_text(scenario_to_toml(s), encoding="utf-8")
        back = load_scenario(p)
        assert scenario_to_dict(back) == scenario_to_dict(s), name
    s = BUILTIN["paper"].replace(seed=3, steps_per_sample=7, sensor_noise=1e-5, controller={"pid": {"omega": 9.0}})
    d = scenario_to_dict(s)
    assert d["seed"] == 3 and d["steps_per_sample"] == 7 and d["controller"] == {"pid": {"omega": 9.0}}
    assert "payload_mass" not in d and "rig" not in d  # None fields and the default rig are left out


def test_load_scenario_refusals(tmp_path):
    assert load_scenario("paper") is BUILTIN["paper"]
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = ", encoding="utf-8")
    with pytest.raises(ScenarioError, match="cannot read TOML"):
        load_scenario(bad)
    empty = tmp_path / "empty.toml"
    empty.write_text("duration = 3.0\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match="needs a name"):
        load_scenario(empty)
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"name = '\xff'")
    with pytest.raises(ScenarioError, match="cannot read TOML"):
        load_scenario(binary)


def test_the_recorded_surge_profile():
    t = np.array([0.0, 1.0, 2.5, 4.0, 5.0, 7.0, 9.5, 11.0])
    a = recorded_surge_acceleration(t)
    # raised cosines: zero at each pulse's ends, the peak halfway (3 m/s^2, -4 m/s^2, 1 m/s^2)
    assert a == pytest.approx([0.0, 0.0, 3.0, 0.0, 0.0, -4.0, 1.0, 0.0], abs=1e-12)


def test_the_built_in_scenarios():
    assert set(BUILTIN) == {"paper", "heave", "roll-pitch", "payload-step", "washout", "arm", "events"}
    assert BUILTIN["payload-step"].payload_step == PayloadStep(5.0, 350.0)
    assert BUILTIN["washout"].duration == 12.0 and BUILTIN["washout"].washout == Washout()
    paper = BUILTIN["paper"].motion
    assert paper.axes["pitch"] == (Sine(math.radians(5.0), 0.3),) and paper.axes["z"] == (Sine(0.05, 0.5),)
    assert "paper" in repr(BUILTIN["paper"]) and "10 s at T = 0.01 s" in repr(BUILTIN["paper"])


def test_the_documented_limits_and_defaults_of_each_table():
    # steps per sample: at most 10,000 (beyond it a typo, not a need); a ramp in 20 equal steps
    from stewart_pin.analysis.scenario import RAMP_STEPS

    assert scenario_from_dict({"name": "t", "steps_per_sample": 10_000}).steps_per_sample == 10_000
    refused("steps_per_sample", steps_per_sample=10_001)
    assert RAMP_STEPS == 20
    assert Disturbance() == Disturbance("z", 0.0, 1.0, 0.0)
    assert (Washout().frequency, Washout().damping, Washout().tilt_frequency, Washout().scale) == (0.4, 1.0, 0.3, 0.5)
    e = Event(ksv_error=0.1)
    assert (e.time, e.ramp) == (0.0, 0.0) and e.payload_mass is None and e.friction_scale is None


def test_refusals_say_the_figures():
    e = refused("event[0]", event=[{"time": 8.0, "ramp": 2.5, "ksv_error": 0.1}])
    assert "ends at 10.5 s, after the run's 10 s" in str(e)
    e = refused("duration", dt=1e-4, duration=(MAX_SAMPLES + 10) * 1e-4)
    assert "about 0.8 GB" in str(e)


def test_a_whole_number_of_periods_to_a_relative_1e9():
    # 100 s at 10 ms: 5e-9 s off is rounding (under 1e-9 of the run), 1.5e-7 s off is not
    assert scenario_from_dict({"name": "t", "duration": 100.0 + 5e-9}).duration == 100.0 + 5e-9
    refused("duration", duration=100.0 + 1.5e-7)


def test_arm_tables():
    refused("arm", arm=3)
    e = refused("arm", arm={"robots": "ur10"})
    assert "robots" in str(e) and "allowed" in str(e)
    refused("arm.robot", arm={"robot": 3})
    refused("arm.amplitude", arm={"robot": "ur10", "amplitude": 1.0})
    refused("arm.amplitude[1]", arm={"robot": "ur10", "amplitude": [1.0, "x"]})
    refused("arm.yaw", arm={"robot": "ur10", "yaw": "north"})


def test_the_built_in_scenarios_are_the_documented_ones():
    """The built-ins as written out here: every anchored figure is computed on them, so a change is a decision, not a slip."""
    deg = math.radians
    paper = Motion(1.0, {"x": (Sine(0.03, 0.4),), "y": (Sine(0.02, 0.3, 1.0),), "z": (Sine(0.05, 0.5),),
                         "roll": (Sine(deg(3.0), 0.6, 0.5),), "pitch": (Sine(deg(5.0), 0.3),),
                         "yaw": (Sine(deg(4.0), 0.25, 2.0),)})  # fmt: skip
    assert BUILTIN["paper"].motion == paper and BUILTIN["payload-step"].motion == paper
    assert BUILTIN["events"].motion == paper and BUILTIN["arm"].motion == paper
    assert BUILTIN["heave"].motion == Motion(1.0, {"z": (Sine(0.08, 0.5),)})
    assert BUILTIN["roll-pitch"].motion == Motion(
        1.0, {"roll": (Sine(deg(8.0), 0.4),), "pitch": (Sine(deg(8.0), 0.3, 1.5),)}
    )
    assert BUILTIN["washout"].motion == Motion(0.5, {})
    assert BUILTIN["events"].events == (
        Event(time=2.0, friction_scale=3.0),
        Event(time=3.0, ramp=4.0, ksv_error=-0.25),
        Event(time=7.5, ramp=1.0, payload_offset_x=0.3, payload_offset_y=-0.15),
    )
    arm = BUILTIN["arm"]
    assert arm.payload_mass == 0.0 and arm.nominal_payload_mass == 0.0 and arm.rig.name == "reference-light"
    assert arm.rig.geometry.platform_mass == 40.0
    assert arm.arm.robot == "ur10"
    assert arm.arm.amplitude == (1.2, 0.9, 1.2, 0.8, 0.8, 0.8)
    assert arm.arm.frequency == (1.0, 1.2, 1.5, 1.1, 1.6, 1.3)


def test_the_recorded_surge_profile_between_its_points():
    import numpy as np

    # each pulse is amp (1 - cos(2 pi x)) / 2 over its width: a quarter of the way in, half its amplitude
    t = np.array([1.75, 6.5, 9.25])
    np.testing.assert_allclose(recorded_surge_acceleration(t), [1.5, -2.0, 0.5], atol=1e-12)
