"""A controller's batched form equals its single-run form row by row, bit for bit, failures included.

Bit for bit: the batched form runs the same elementwise operations on the same numbers, so a
difference in the last bit is a bug (a chattering loop would grow it to millimetres).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from stewart_pin.analysis.design import designed_options
from stewart_pin.analysis.runs import build, make_controller, registry
from stewart_pin.analysis.scenario import BUILTIN
from stewart_pin.control import ControlInputError, ControllerStateError
from stewart_pin.control.batching import Batchable, row_failures
from stewart_pin.control.loop_check import closed_loop_radii, closed_loop_radius

from stewart_pin.simulation.trajectory import LegReference

ROWS = 4
SAMPLES = 60


@pytest.fixture(scope="module")
def setup():  # noqa: ANN201
    return build(BUILTIN["paper"].replace(duration=1.0, transient=0.5))


def _inputs(setup, rows: int, samples: int):  # noqa: ANN001, ANN202
    """Each row its own leg motion and reference: lengths (samples, rows, 6) and the reference's three arrays."""
    l0 = setup.platform.leg_lengths(setup.reference.pose(0.0)[0])
    t = np.arange(samples)[:, None, None] * 0.01
    phase = np.arange(rows)[None, :, None] * 0.7 + np.arange(6)[None, None, :] * 0.3
    amp = 0.004 * (1 + np.arange(rows))[None, :, None]
    ref_l = l0 + amp * np.sin(3.0 * t + phase)
    ref_ld = amp * 3.0 * np.cos(3.0 * t + phase)
    ref_ldd = -amp * 9.0 * np.sin(3.0 * t + phase)
    lengths = ref_l + 0.0005 * np.cos(7.0 * t + 2 * phase)  # a tracking error of its own per row
    return lengths, ref_l, ref_ld, ref_ldd


def _step_twin(twin, singles, k, lengths, ref_l, ref_ld, ref_ldd):  # noqa: ANN001, ANN202
    """Sample ``k`` of the batched form (it and the single controllers reset first at 0): ``(t, u)``."""
    t = 0.01 * k
    if k == 0:
        twin.reset(t, lengths[0].copy())
        for r, c in enumerate(singles):
            c.reset(t, lengths[0, r].copy())
    return t, twin.step(t, lengths[k], LegReference(ref_l[k], ref_ld[k], ref_ldd[k], np.zeros(ref_l[k].shape)))


def _row_reference(k, r, ref_l, ref_ld, ref_ldd):  # noqa: ANN001, ANN202
    """Row ``r``'s reference at sample ``k``, as its single controller gets it."""
    return LegReference(ref_l[k, r], ref_ld[k, r], ref_ldd[k, r], np.zeros(6))


BATCHED = [n for n in registry().names() if n != "ctc"]


def test_every_registered_controller_but_ctc_has_a_batched_form(setup):
    for name in registry().names():
        c = make_controller(setup.scenario, name, setup)
        assert isinstance(c, Batchable) == (name != "ctc"), name  # ctc inverts the exact model per pose
        if name != "ctc":
            assert c.batch_key() == make_controller(setup.scenario, name, setup).batch_key(), name


@pytest.mark.parametrize("name", BATCHED)
def test_the_batched_form_equals_the_single_runs_row_by_row_bit_for_bit(setup, name):
    singles = [make_controller(setup.scenario, name, setup) for _ in range(ROWS)]
    twin = singles[0].batched(ROWS)
    lengths, ref_l, ref_ld, ref_ldd = _inputs(setup, ROWS, SAMPLES)
    for k in range(SAMPLES):
        t, u = _step_twin(twin, singles, k, lengths, ref_l, ref_ld, ref_ldd)
        assert u.shape == (ROWS, 6)
        assert twin.row_errors == {}
        rep = twin.report() if hasattr(twin, "report") else {}
        for r, c in enumerate(singles):
            ur = c.step(t, lengths[k, r], _row_reference(k, r, ref_l, ref_ld, ref_ldd))
            np.testing.assert_array_equal(u[r], ur, err_msg=f"{name} row {r} sample {k}")
            one = c.report() if hasattr(c, "report") else {}
            assert set(one) == set(rep)
            for key in one:
                np.testing.assert_array_equal(rep[key][r], one[key], err_msg=f"{name} {key} row {r} sample {k}")
    assert np.ptp(u, axis=0).max() > 0  # the rows really differ


@pytest.mark.parametrize("name", ["smc-fan", "smc", "smc-spo", "smc-eso", "smc-eso-fan", "pid"])
def test_a_row_that_fails_carries_the_single_runs_error_and_the_others_go_on(setup, name):
    singles = [make_controller(setup.scenario, name, setup) for _ in range(3)]
    twin = singles[0].batched(3)
    lengths, ref_l, ref_ld, ref_ldd = _inputs(setup, 3, 12)
    lengths[8, 1, 2] = np.nan  # row 1's sensor gives NaN at sample 8
    for k in range(12):
        t, u = _step_twin(twin, singles, k, lengths, ref_l, ref_ld, ref_ldd)
        for r, c in enumerate(singles):
            if r == 1 and k >= 8:
                continue
            ref = _row_reference(k, r, ref_l, ref_ld, ref_ldd)
            if r == 1 and k == 8:
                with pytest.raises(Exception) as single:
                    c.step(t, lengths[k, r], ref)
                assert set(twin.row_errors) == {1}
                got = twin.row_errors[1]
                assert type(got) is type(single.value) and str(got) == str(single.value)
                continue
            np.testing.assert_array_equal(u[r], c.step(t, lengths[k, r], ref))
        if k < 8:
            assert twin.row_errors == {}


def test_row_failures_name_the_input_first_then_the_state_in_order():
    lengths = np.zeros((3, 6))
    ref = (np.zeros((3, 6)), np.zeros((3, 6)), np.zeros((3, 6)))
    state = np.zeros((3, 6))
    u = np.zeros((3, 6))
    assert row_failures(0.1, lengths, ref, [("x", state), ("u", u)]) == {}
    lengths[0, 1] = np.inf
    ref[1][2, 0] = np.nan
    state[2, 3] = np.nan
    u[1, 0] = np.nan
    out = row_failures(0.1, lengths, ref, [("x", state), ("u", u)])
    assert sorted(out) == [0, 1, 2]
    assert isinstance(out[0], ControlInputError) and "lengths" in str(out[0])
    assert isinstance(out[1], ControllerStateError) and out[1].what == "u"
    assert isinstance(out[2], ControlInputError) and "reference.ld" in str(out[2])  # before the state x
    # with a trigger, only its non-finite rows fail, named by the first non-finite check
    out = row_failures(0.2, np.zeros((3, 6)), (np.zeros((3, 6)),) * 3, [("x", state), ("u", u)], trigger="u")
    assert sorted(out) == [1] and out[1].what == "u"
    # a state of more than two axes (the FAN's weights, rows x legs x rules) fails by its row
    theta = np.zeros((3, 6, 9))
    theta[2, 5, 8] = np.inf
    out = row_failures(0.3, np.zeros((3, 6)), (np.zeros((3, 6)),) * 3, [("theta", theta), ("u", np.zeros((3, 6)))])
    assert sorted(out) == [2] and out[2].what == "theta"
    # rows are screened by their sums: finite values whose sum overflows fail nothing, an
    # infinity beside its negative (a NaN sum) and a lone infinity fail their rows
    big = np.zeros((3, 6))
    big[0] = 1e308
    big[1, :2] = (np.inf, -np.inf)
    big[2, 5] = -np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the screen's own overflow is no warning of the user's
        out = row_failures(0.4, np.zeros((3, 6)), (np.zeros((3, 6)),) * 3, [("x", big), ("u", np.zeros((3, 6)))])
    assert sorted(out) == [1, 2] and out[1].what == out[2].what == "x"


def test_a_batched_form_refuses_a_bad_row_count_and_has_no_key_of_its_own(setup):
    c = make_controller(setup.scenario, "smc-fan", setup)
    for bad in (0, -1, 2.0, "3", True):
        with pytest.raises(ControlInputError, match="rows"):
            c.batched(bad)  # type: ignore[arg-type]
    twin = c.batched(2)
    assert twin.batch_key() is None and c.rows is None and twin.rows == 2
    assert c.batched(1).rows == 1  # a batch of one run is a batch
    with pytest.raises(ControlInputError, match=r"\(2, 6\)"):
        twin.reset(0.0, np.zeros(6))


@pytest.mark.parametrize("name", BATCHED)  # ctc's factory needs the exact model: its check is not this one
def test_the_loop_checks_cases_at_once_equal_each_case_alone(setup, name):
    """The sampled-data check runs its cases (nominal leg, margin corners, modes) as one batched loop: the same radii bit for bit."""
    reg = registry()
    spec = reg.spec(name)
    opts = designed_options(setup, [name], reg, None)[name]
    cases = [(1.0, 1.0), (1 / 1.5, 1 / 1.3), (1 / 1.5, 1.3), (1.5, 1 / 1.3), (1.5, 1.3), (3.0, 1.0)]
    args = (spec.factory, setup.nominal, setup.scenario.dt, setup.limits)
    together = closed_loop_radii(*args, cases, samples=120, **opts)
    alone = [closed_loop_radius(*args, mass_factor=m, ksv_factor=k, samples=120, **opts) for m, k in cases]
    assert together == alone
    assert all(np.isfinite(r) and r > 0 for r in alone[:5]), alone


class _Hold(Batchable):
    """A proportional leg controller; with ``broken`` its batched form raises (a form that fails as a whole)."""

    def __init__(self, nominal, dt, *, limits, broken=False):  # noqa: ANN001
        self.centre, self.broken = limits.stroke_centre, broken

    def step(self, t, lengths, reference):  # noqa: ANN001, ANN201
        if self.broken and self.rows is not None:
            raise RuntimeError("this batched form is broken")
        return 50.0 * (self.centre - np.asarray(lengths))


class _Plain:
    """The same law without a batched form (a user's controller)."""

    def __init__(self, nominal, dt, *, limits):  # noqa: ANN001
        self.centre = limits.stroke_centre

    def step(self, t, lengths, reference):  # noqa: ANN001, ANN201
        return 50.0 * (self.centre - np.asarray(lengths))


@pytest.mark.parametrize("factory, options", [(_Hold, {}), (_Hold, {"broken": True}), (_Plain, {})])
def test_the_loop_checks_cases_fall_back_to_one_at_a_time_and_agree(setup, factory, options):
    cases = [(1.0, 1.0), (0.5, 2.0), (2.0, 0.5)]
    args = (factory, setup.nominal, setup.scenario.dt, setup.limits)
    together = closed_loop_radii(*args, cases, samples=100, **options)
    assert together == [
        closed_loop_radius(*args, mass_factor=m, ksv_factor=k, samples=100, **options) for m, k in cases
    ]
    assert len(set(together)) == 3 and all(0 < r < 1 for r in together), together  # three different, stable loops
    assert closed_loop_radii(*args, [], **options) == []


class _Refuses(Batchable):
    """``_Hold``'s law, refusing (a non-finite state) once an error passes 1 cm: a case whose loop runs away fails alone."""

    def __init__(self, nominal, dt, *, limits):  # noqa: ANN001
        self.centre = limits.stroke_centre

    def step(self, t, lengths, reference):  # noqa: ANN001, ANN201
        y = self._vector(lengths, "lengths")
        e = y - self.centre
        gone = np.where(np.abs(e) > 1e-2, np.nan, 0.0)
        u = -50.0 * e
        ref = (self._vector(reference.l, "reference.l"), self._vector(reference.ld, "reference.ld"),
               self._vector(reference.ldd, "reference.ldd"))  # fmt: skip
        self._check(t, y, ref, gone=gone, u=u)
        return u


def test_a_case_whose_controller_refuses_is_unbounded_in_the_batched_loop_check_as_alone(setup):
    cases = [(1.0, 1.0), (1.0, 100.0), (0.5, 2.0)]  # a hundred times the valve gain: the proportional loop runs away
    args = (_Refuses, setup.nominal, setup.scenario.dt, setup.limits)
    together = closed_loop_radii(*args, cases, samples=100)
    assert together == [closed_loop_radius(*args, mass_factor=m, ksv_factor=k, samples=100) for m, k in cases]
    assert together[1] == np.inf and all(0 < r < 1 for r in (together[0], together[2])), together
