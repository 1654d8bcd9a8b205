"""RK4 steps derived from the plant ("auto"): the stated accuracy on rigs of three sizes, never unstable.

The hydraulic plant's steps come from its fastest mode (the coupled oil columns on the rigid
body, the spool); ``h omega <= 0.65 rad`` is the rule (``stewart_pin.simulation.plants.base``).
The accuracy is measured against eight times the steps on a smooth closed loop (``pid``), whose
difference is the integrator's: 1e-6 m is the package's stated accuracy of a run's pose.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.runs import build, registry

from stewart_pin.errors import SimulationError
from stewart_pin.simulation import simulate
from stewart_pin.simulation.plants import RK4_STEP_RADIANS, steps_for_mode

ZOO = Path(__file__).resolve().parent / "zoo"


def _setup(rig: str, duration: float = 1.5):
    s = load_scenario(ZOO / f"{rig}.toml").replace(plant="hydraulic", duration=duration, nominal="analytic")
    return s, build(s)


def _run(s, setup, steps):
    ctrl = registry().create("pid", setup.nominal, s.dt, limits=setup.limits)
    return simulate(setup.plant, ctrl, setup.reference, s.duration, dt=s.dt, steps_per_sample=steps)


def test_the_reference_rig_keeps_its_12_steps_and_smaller_stiffer_rigs_get_more():
    steps = {rig: _setup(rig)[1].plant.steps_per_sample(0.01) for rig in ("bench", "shaker", "reference", "cockpit")}
    assert steps["reference"] == 12  # the anchored tables' runs are unchanged
    assert steps["bench"] > steps["shaker"] > steps["reference"] > steps["cockpit"]  # oil columns stiffer when small
    assert steps_for_mode(0.0, 0.01) == 1 and steps_for_mode(RK4_STEP_RADIANS / 0.01, 0.01) == 1


@pytest.mark.slow
@pytest.mark.parametrize("rig", ["bench", "reference", "cockpit"])
def test_auto_steps_reach_1e_6_m_against_eight_times_the_steps(rig):
    s, setup = _setup(rig)
    auto = setup.plant.steps_per_sample(s.dt)
    a, ref = _run(s, setup, auto), _run(s, setup, 8 * auto)
    assert a.completed and ref.completed
    err = np.abs(a.q[:, :3] - ref.q[:, :3]).max()
    assert err < 1e-6, err  # measured 2e-10 to 3e-7 m over 10 s (benchmarks/study_integrator.py)


@pytest.mark.slow
def test_the_reference_rigs_fixed_count_is_unstable_on_the_bench_where_auto_is_not():
    """The bench's oil columns (about 260 Hz) get 26 steps per 10 ms; at 4 (h omega = 4.1 rad) the step is past
    RK4's stability limit (2.8 rad), and the run leaves the stroke within a few samples."""
    s, setup = _setup("bench")
    with pytest.raises(SimulationError, match="stroke"):  # diverges within a few samples
        _run(s, setup, 4)
    assert _run(s, setup, setup.plant.steps_per_sample(s.dt)).completed
