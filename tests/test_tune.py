"""Fair baselines by one tuning procedure (``stewart-pin tune``): better than the default, reproducible, round-trips."""

from __future__ import annotations

import pytest
from stewart_pin.analysis.cli import main
from stewart_pin.analysis.runs import registry
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.analysis.tune import HF_LIMIT, candidates, gains_toml, load_gains, tune

from stewart_pin.errors import InputError

TRAIN = BUILTIN["paper"].replace(name="paper-3s", duration=3.0, transient=1.0)
TEST = BUILTIN["roll-pitch"].replace(name="roll-pitch-3s", duration=3.0, transient=1.0)


@pytest.fixture(scope="module")
def tuned():
    return tune(["smc", "pid"], [TRAIN], [TEST], trials=16, seed=0, workers=2)


def test_on_a_small_budget_the_tuned_smc_beats_its_default_on_the_training_scenario(tuned):
    default, best = tuned.trials["smc"][0], tuned.best["smc"]
    assert default.values == {} and default.feasible
    assert best.feasible and best.score < 0.9 * default.score  # measured 2.39 against 3.00 mm
    assert best.values and tuned.options["smc"]["sliding"].c == pytest.approx(
        best.values["surface_per_sample"] / 0.01
    )  # the tuned gains are the best candidate's knobs through the design rules


def test_infeasible_candidates_are_the_ones_that_broke_a_constraint(tuned):
    for t in tuned.trials["smc"]:
        if "chatters" in t.why:
            assert not t.feasible
    assert any("chatters" in t.why for t in tuned.trials["smc"])  # the search does reach chattering gains
    assert all(t.feasible or t.why for t in tuned.trials["smc"])
    assert HF_LIMIT == 0.05


def test_the_search_is_reproducible_from_its_seed(tuned):
    again = tune(["smc"], [TRAIN], trials=16, seed=0, workers=1)
    assert [t.values for t in again.trials["smc"]] == [t.values for t in tuned.trials["smc"]]
    assert [t.score for t in again.trials["smc"]] == [t.score for t in tuned.trials["smc"]]  # bit for bit
    assert candidates("smc", 16, 1) != candidates("smc", 16, 0)


def test_a_tuned_set_round_trips_through_toml(tuned, tmp_path):
    path = tmp_path / "tuned.toml"
    path.write_text(gains_toml(tuned), encoding="utf-8")
    tables = load_gains(path)
    reg = registry()
    for name, opts in tuned.options.items():
        assert reg.spec(name).options_from_data(tables[name]) == opts


def test_held_out_scenarios_have_default_and_tuned_side_by_side(tuned):
    for name in ("smc", "pid"):
        by = tuned.held_out[name]
        assert set(by["default"]) == set(by["tuned"]) == {"roll-pitch-3s"}
    assert "default -> tuned" in tuned.text()


def test_what_cannot_be_tuned_is_refused():
    with pytest.raises(InputError, match="no knobs"):
        tune(["ctc"], [TRAIN])
    with pytest.raises(InputError, match="from 2"):
        tune(["smc"], [TRAIN], trials=1)


def test_tune_writes_gains_that_compare_runs_with(tmp_path, capsys):
    scen = tmp_path / "short.toml"
    scen.write_text('name = "short"\nduration = 3.0\n', encoding="utf-8")
    out = tmp_path / "tuned.toml"
    argv = ["tune", "--controllers", "smc", "--train", str(scen), "--test", "", "--trials", "8", "--out", str(out)]
    assert main([*argv, "--no-progress"]) == 0
    assert "[controller.smc.sliding]" in out.read_text() or "the default design" in out.read_text()
    js = tmp_path / "c.json"
    assert main(["compare", "--scenario", str(scen), "--controllers", "smc", "--gains", str(out), "--no-animation",
                 "--no-progress", "--out", str(tmp_path / "c"), "--json", str(js)]) == 0  # fmt: skip
    bad = tmp_path / "bad.toml"
    bad.write_text("[controller.smc]\nsliding = {c = -1.0}\n", encoding="utf-8")
    assert main(["compare", "--scenario", str(scen), "--gains", str(bad), "--no-progress"]) == 2
