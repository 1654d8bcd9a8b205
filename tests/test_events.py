"""Perturbation events during a run (``[[event]]``) and the gravity share of the perturbation."""

from __future__ import annotations

import numpy as np
import pytest
from stewart_pin.analysis.runs import _switches, build, gravity_share, run
from stewart_pin.analysis.scenario import (
    BUILTIN,
    RAMP_STEPS,
    Event,
    Motion,
    ScenarioError,
    load_scenario,
    scenario_to_toml,
)

from stewart_pin.model.platform import reference_urdf_path
from stewart_pin.rig import BUILTIN_RIGS, Rig
from stewart_pin.simulation.plants import SwitchedPlant


def test_events_round_trip_through_toml(tmp_path):
    s = BUILTIN["events"]
    path = tmp_path / "ev.toml"
    path.write_text(scenario_to_toml(s), encoding="utf-8")
    assert "event = [" in path.read_text() and load_scenario(path).events == s.events


def test_a_ramp_is_its_steps_each_where_the_ramp_crosses_it_halfway():
    s = BUILTIN["paper"].replace(events=(Event(time=2.0, ramp=4.0, ksv_error=-0.2),))
    sw = _switches(s)
    assert len(sw) == RAMP_STEPS
    t = np.array([x for x, _ in sw])
    k = np.array([st["ksv_error"] for _, st in sw])
    np.testing.assert_allclose(np.diff(t), 4.0 / RAMP_STEPS)
    # where the linear ramp -0.2 (t - 2) / 4 crosses halfway between the step's two values
    np.testing.assert_allclose(-0.2 * (t - 2.0) / 4.0, k + 0.1 / RAMP_STEPS, atol=1e-15)
    assert sw[-1][1]["ksv_error"] == pytest.approx(-0.2) and sw[-1][1]["friction_scale"] == 1.0


def test_later_events_start_from_what_the_earlier_ones_set():
    s = BUILTIN["paper"].replace(
        events=(Event(time=1.0, friction_scale=2.0), Event(time=2.0, payload_offset_x=0.2, payload_mass=300.0))
    )
    (t1, a), (t2, b) = _switches(s)
    assert (t1, a["friction_scale"], a["payload_mass"]) == (1.0, 2.0, 250.0)
    assert (t2, b["friction_scale"], b["payload_offset_x"], b["payload_mass"]) == (2.0, 2.0, 0.2, 300.0)


def test_bad_events_are_refused_by_name(tmp_path):
    with pytest.raises(ScenarioError, match="changes nothing"):
        Event(time=1.0)
    with pytest.raises(ScenarioError, match="after the run"):
        BUILTIN["paper"].replace(events=(Event(time=9.0, ramp=2.0, ksv_error=0.1),))
    with pytest.raises(ScenarioError, match="time order"):
        BUILTIN["paper"].replace(events=(Event(time=3.0, ksv_error=0.1), Event(time=1.0, ksv_error=0.2)))
    with pytest.raises(ScenarioError, match=r"event\[0\]"):
        f = tmp_path / "bad.toml"
        f.write_text('name = "x"\n[[event]]\ntime = 1.0\nfriction = 2.0\n', encoding="utf-8")
        load_scenario(f)
    urdf_rig = Rig(name="file", urdf=reference_urdf_path())
    with pytest.raises(ScenarioError, match="carries its payload"):
        BUILTIN["paper"].replace(rig=urdf_rig, events=(Event(time=1.0, payload_offset_x=0.1),))


def test_an_offset_payload_moves_the_static_load_between_legs():
    rig = BUILTIN_RIGS["reference"]
    centred, shifted = rig.platform(), rig.platform(payload_offset_x=0.3)
    home = centred.home_pose
    G0 = centred.cylinder_space_dynamics(home, np.zeros(6)).G
    G1 = shifted.cylinder_space_dynamics(home, np.zeros(6)).G
    assert G1.sum() == pytest.approx(G0.sum(), rel=1e-9) or abs(G1.sum() - G0.sum()) < 0.05 * abs(G0.sum())
    assert np.ptp(G1) > np.ptp(G0) + 100.0  # 250 kg moved 0.3 m: some legs carry hundreds of N more
    assert shifted.total_moving_mass == pytest.approx(centred.total_moving_mass)


def test_the_events_scenario_switches_its_plant_and_keeps_running():
    s = BUILTIN["events"].replace(duration=10.0)
    setup = build(s)
    assert isinstance(setup.plant, SwitchedPlant) and len(setup.plant.plants) == 1 + 1 + 2 * RAMP_STEPS
    res = run(s, "smc-fan", setup=setup)
    assert res.meta["status"] == "completed"
    share = res.meta["psi_gravity_share"]
    calm = run(BUILTIN["paper"], "smc-fan").meta["psi_gravity_share"]
    assert share < calm - 0.2  # tripled friction and a drifting valve: less of Psi is gravity


def test_at_rest_the_perturbation_is_the_static_load():
    """Held at home on the linear plant without friction's work (no motion): Psi = G~, the share is 1."""
    s = BUILTIN["paper"].replace(name="rest", motion=Motion(1.0, {}), duration=3.0, transient=2.0)
    setup = build(s)
    res = run(s, "smc-fan", setup=setup)
    assert gravity_share(setup.plant, res, s.transient) == pytest.approx(1.0, abs=2e-3)  # 1e-4 m/s residual motion
