"""``crosscheck``: a scenario run on the package's linear plant and again on MuJoCo, from the package's MJCF.

A cross-engine check: MuJoCo builds its own model of the mechanism from the file, closes the
loops with its own soft constraints and integrates its own dynamics; only Eq. 20's force law is
shared. The tolerances are measured (``stewart-pin crosscheck``): with the package's RK4 at 30
steps per sample the two engines agree to about 1.2e-8 m on every rig; at the default steps the
package's own integration error in the first 20 ms dominates (5e-7 m).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from stewart_pin.analysis import crosscheck as cc  # noqa: E402
from stewart_pin.analysis.cli import main  # noqa: E402
from stewart_pin.analysis.runs import build  # noqa: E402
from stewart_pin.analysis.scenario import load_scenario  # noqa: E402

ZOO = Path(__file__).parent / "zoo"


def _scenario(name: str, **changes):  # noqa: ANN003, ANN202
    s = load_scenario(name if name == "paper" else ZOO / f"{name}.toml")
    return s.replace(duration=2.0, plant="linear", **changes)


@pytest.mark.parametrize("rig", ["paper", "bench", "cockpit"])
def test_mujoco_agrees_with_the_package_on_three_rigs_to_the_integrators_error(rig):
    """Reference (0.5 m class), bench (0.2 m, 2.5 kg) and cockpit (2 m, 1.5 t): legs within 5e-8 m at 30 steps.

    Measured: legs 1.0-1.4e-8 m, platform position 2-5e-8 m (the cockpit's 2 m lever).
    """
    check = cc.crosscheck(_scenario(rig, steps_per_sample=30), "pid")
    assert check.package.meta["status"] == "completed"
    assert check.length_difference < 5e-8, check.text()
    assert check.position_difference < 1e-7 and check.angle_difference < 1e-6
    assert float(check.violation.max()) < 1e-7  # MuJoCo's loops stay closed to its softness
    assert check.leg_motion > 1e3 * check.length_difference  # the motion is real, not a rest both agree on


def test_default_steps_agree_to_the_packages_stated_rk4_accuracy():
    check = cc.crosscheck(_scenario("paper"), "smc-fan")
    assert check.length_difference < 2e-6  # the linear plant's 3 RK4 steps: 1e-6 m class (docs/performance.md)


def test_open_loop_replays_the_packages_commands():
    check = cc.crosscheck(_scenario("bench", steps_per_sample=30), "pid", loop="open")
    assert check.loop == "open" and "commands" in check.controller
    assert check.length_difference < 5e-7  # open loop: nothing corrects a drift, yet 2 s stay this close


def test_a_wrong_payload_on_the_mujoco_side_is_seen(monkeypatch):
    """The check can fail: MuJoCo given 5 kg more payload than the package's run differs by far more."""
    s = _scenario("paper", steps_per_sample=30)
    heavier = build(s.replace(payload_mass=s.rig.geometry.payload_mass + 5.0))
    text = cc.mujoco_model_text(heavier)
    monkeypatch.setattr(cc, "mujoco_model_text", lambda setup: text)
    check = cc.crosscheck(s, "pid", loop="open")
    assert check.length_difference > 1e-4


def test_the_hydraulic_plant_and_bad_arguments_are_refused():
    with pytest.raises(cc.CrossCheckError, match="linear plant"):
        cc.crosscheck(_scenario("paper").replace(plant="hydraulic"))
    with pytest.raises(cc.InputError, match="loop"):
        cc.crosscheck(_scenario("paper"), loop="half")
    with pytest.raises(cc.InputError, match="substeps"):
        cc.crosscheck(_scenario("paper"), substeps=0)


def test_the_command_prints_writes_json_and_fails_above_its_tolerance(tmp_path, capsys):
    out = tmp_path / "cc.json"
    assert main(["crosscheck", "--duration", "1", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "agrees within --tolerance 1e-05 m" in text and "solimp" in text
    data = json.loads(out.read_text())
    assert data["agrees"] and data["length_difference_m"] < 1e-5 and data["solref"] == list(cc.SOLREF)
    assert main(["crosscheck", "--duration", "1", "--tolerance", "1e-12"]) == 1
    assert "differ by more than" in capsys.readouterr().err
    assert main(["crosscheck", "--duration", "0.2", "--controller", "nope"]) == 2


def test_the_result_has_a_short_repr():
    check = cc.crosscheck(_scenario("paper").replace(duration=0.3, transient=0.1), "pid")
    assert len(repr(check)) < 500 and "legs within" in repr(check)
    assert np.isfinite(check.to_dict()["max_constraint_violation_m"])
