"""The perturbation a closed-loop run records, against one computed without the simulator (``decompose``)."""

from __future__ import annotations

from stewart_pin.analysis.decomposition import closed_loop_check, identity_report
from stewart_pin.analysis.runs import build
from stewart_pin.analysis.scenario import BUILTIN

from stewart_pin import HydraulicActuator, NominalModel, StewartPlatform
from stewart_pin.model.validation import check_identities


def test_the_recorded_psi_of_a_closed_loop_run_is_the_independent_one():
    """Along a closed-loop run, the simulator's Psi = constraintDynamics with Eq. 20 written out (round-off)."""
    check, res = closed_loop_check(BUILTIN["paper"].replace(duration=2.0, transient=0.5))
    assert check.kind == "evidence" and check.passed and check.worst < 1e-12, check  # measured 5e-15
    assert len(res) == 200


def test_a_sign_error_in_the_plants_friction_fails_the_closed_loop_check():
    """A planted bug: the linear plant's seal friction added instead of subtracted (both terms)."""
    s = BUILTIN["paper"].replace(duration=1.0, transient=0.5)
    setup = build(s)
    setup.plant._force_par[1:3] *= -1.0  # rows b and F_c of the compiled force law: friction's sign flipped
    check, _ = closed_loop_check(s, setup=setup)
    assert not check.passed and check.worst > 0.05, check  # friction is 200-250 N of a 900-2300 N Psi


def test_the_check_refuses_what_it_cannot_compute_independently():
    import pytest
    from stewart_pin.analysis.scenario import Disturbance

    from stewart_pin.errors import InputError

    with pytest.raises(InputError, match="linear plant"):
        closed_loop_check(BUILTIN["paper"].replace(plant="hydraulic"))
    with pytest.raises(InputError, match="disturbance"):
        closed_loop_check(BUILTIN["paper"].replace(disturbance=Disturbance("z", 100.0)))


def test_the_report_of_decompose_is_the_identities_the_loop_check_and_the_budget_on_the_analytic_nominal():
    """``identity_report`` (what ``decompose`` prints): every identity over the drawn states, the closed-loop
    check last, the perturbation's parts, all against the analytic nominal model at the home pose."""
    platform = StewartPlatform.from_urdf()
    checks, budget, nominal = identity_report(
        platform, BUILTIN["paper"].replace(duration=1.0, transient=0.5), samples=3
    )
    act = HydraulicActuator()
    home = act.total_dynamics(platform.cylinder_space_dynamics(platform.home_pose, [0.0] * 6))
    expected = NominalModel.analytic(home, act)
    for field in ("M_TL", "C_TL", "K_sv"):
        assert (getattr(nominal, field) == getattr(expected, field)).all(), field
    names = [c.name for c in check_identities(platform, act, expected, n=3, seed=0)]
    assert [c.name for c in checks[:-1]] == names and checks[-1].name.startswith("recorded Psi of a closed loop")
    assert all(c.passed for c in checks), [c for c in checks if not c.passed]
    assert budget and all(v == v for v in budget.values())  # the parts, each a number


def test_a_scale_error_of_a_few_parts_per_billion_in_the_recorded_psi_is_flagged(monkeypatch):
    """The check's tolerance is 1e-9 relative (round-off is 5e-15): a 1.5e-9 scale error fails it, 0.5e-9 passes."""
    from stewart_pin.analysis import decomposition

    real = decomposition.independent_perturbation
    s = BUILTIN["paper"].replace(duration=0.5, transient=0.1)
    setup = build(s)
    for scale, passes in ((1.5e-9, False), (0.5e-9, True)):
        monkeypatch.setattr(decomposition, "independent_perturbation", lambda *a, k=scale: real(*a) * (1.0 + k))
        check, _ = closed_loop_check(s, setup=setup)
        assert check.tolerance == decomposition.RECORDED_TOLERANCE == 1e-9
        assert check.passed is passes and abs(check.worst - scale) < 0.2e-9, (scale, check)  # round-off 5e-15


def test_a_run_of_one_sample_is_checked():
    """The shortest run there is (one control period) records one Psi, which is checked, not refused."""
    check, res = closed_loop_check(BUILTIN["paper"].replace(duration=0.01, transient=0.0))
    assert len(res) == 1 and check.passed, check


def test_decomposes_identities_are_drawn_over_fifty_states_from_seed_zero_by_default(monkeypatch):
    """``identity_report``'s defaults (what ``stewart-pin decompose`` prints): 50 states, seed 0, smc-fan's loop."""
    from stewart_pin.analysis import decomposition

    seen = {}

    def identities(platform, act, nominal, n, seed):
        seen.update(n=n, seed=seed)
        return []

    def loop(scenario, controller):
        seen.update(controller=controller, plant=scenario.plant)
        return "loop", None

    monkeypatch.setattr(decomposition, "check_identities", identities)
    monkeypatch.setattr(decomposition, "closed_loop_check", loop)
    monkeypatch.setattr(decomposition, "perturbation_budget", lambda *a: {})
    checks, _, _ = identity_report(StewartPlatform.from_urdf(), BUILTIN["paper"].replace(plant="hydraulic"))
    assert seen == {"n": 50, "seed": 0, "controller": "smc-fan", "plant": "linear"} and checks == ["loop"]
