"""Parallel comparisons equal serial ones; figures are Figure objects and leave the user's backend alone."""

from __future__ import annotations

import os

import matplotlib
import numpy as np
import pytest
from stewart_pin.analysis.compare import FIGURE_PARTS, compare
from stewart_pin.analysis.figures import FIGURES
from stewart_pin.analysis.scenario import BUILTIN

FIGURE_KEYS = [
    "reference",
    "tracking_errors",
    "error_envelopes",
    "estimation_errors",
    "perturbation",
    "estimation_spectra",
    "commands",
]
FIELDS = ("t", "q", "qd", "l", "ld", "l_measured", "u", "u_applied", "psi")


def test_a_parallel_comparison_equals_the_serial_one_bit_for_bit(tmp_path):
    s = BUILTIN["paper"].replace(duration=2.0)
    names = ["smc", "smc-fan", "ctc", "pid"]
    serial = compare(s, names, workers=1)
    parallel = compare(s, names, workers=2, out=tmp_path)
    assert list(parallel.results) == names  # the order asked for, whatever finished first
    for name in names:
        a, b = serial.results[name], parallel.results[name]
        for f in FIELDS:
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f"{name}.{f}")
        for key, value in a.internals.items():
            np.testing.assert_array_equal(value, b.internals[key], err_msg=f"{name}.{key}")
        assert serial.metrics[name] == parallel.metrics[name]
    # the figures drawn by the workers are all there, in report order
    assert [k for k in parallel.files if k in FIGURE_KEYS] == FIGURE_KEYS


@pytest.mark.quick
def test_the_figure_parts_share_out_every_figure_once():
    """The pool path draws the figures in parts: a figure left out of them would be missing from its report."""
    drawn = [key for part in FIGURE_PARTS for key in part]
    assert sorted(drawn) == sorted(FIGURES)
    assert len(drawn) == len(set(drawn))


def test_workers_must_be_positive():
    from stewart_pin.errors import InputError

    with pytest.raises(InputError, match="workers"):
        compare(BUILTIN["paper"].replace(duration=1.5), ["pid"], workers=0)


def test_figures_are_objects_and_the_backend_is_unchanged(tmp_path):
    from matplotlib.figure import Figure
    from stewart_pin.analysis.figures import comparison_figures, write_figures

    c = compare(BUILTIN["paper"].replace(duration=1.5), ["smc-fan", "pid"], workers=1)
    matplotlib.use("svg")
    figs = comparison_figures(c.results)
    assert set(figs) == set(FIGURE_KEYS)
    assert all(isinstance(f, Figure) for f in figs.values())
    old = os.umask(0o022)
    try:
        files = write_figures(c.results, tmp_path)
    finally:
        os.umask(old)
    assert matplotlib.get_backend() == "svg"
    for name in files.values():
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o644  # the umask's mode, not mkstemp's 0600
    assert not list(tmp_path.glob(".*"))  # no temporaries left
