"""Known answers for the page's colours: the leg-error scale of the rods and each controller's colour.

The scale (``docs/usage.md``, the page): green at or below 0.1 mm, red at or above 10 mm,
logarithmic in between, yellow at its geometric middle (1 mm); RGB ``(min(1, 2x), 0.85 min(1,
2 (1 - x)), 0.1)`` at the position ``x`` in [0, 1]. Exact to rounding.
"""

from __future__ import annotations

import numpy as np
import pytest
from stewart_pin.analysis.palette import _SPARE, ERROR_SCALE_M, controller_colours, error_rgb, error_scale_stops, to_hex

GREEN, YELLOW, RED = (0.0, 0.85, 0.1), (1.0, 0.85, 0.1), (1.0, 0.0, 0.1)


def test_the_scale_ends_and_its_middle():
    assert ERROR_SCALE_M == (1e-4, 1e-2)
    np.testing.assert_allclose(error_rgb(np.array(1e-4)), GREEN, atol=1e-12)
    np.testing.assert_allclose(error_rgb(np.array(1e-6)), GREEN, atol=1e-12)  # below the scale: green
    np.testing.assert_allclose(error_rgb(np.array(1e-3)), YELLOW, atol=1e-12)  # log middle
    np.testing.assert_allclose(error_rgb(np.array(1e-2)), RED, atol=1e-12)
    np.testing.assert_allclose(error_rgb(np.array(1.0)), RED, atol=1e-12)  # above: red
    np.testing.assert_allclose(error_rgb(np.array(-1e-3)), YELLOW, atol=1e-12)  # the size of the error, not its sign


def test_the_ramp_between_the_stops_is_linear_in_the_log_of_the_error():
    x = 0.25  # a quarter of the way in log: 10^(-4 + 0.5) m
    np.testing.assert_allclose(error_rgb(np.array(10 ** (-3.5))), (2 * x, 0.85, 0.1), atol=1e-12)
    x = 0.75
    np.testing.assert_allclose(error_rgb(np.array(10 ** (-2.5))), (1.0, 0.85 * 2 * (1 - x), 0.1), atol=1e-12)
    grid = error_rgb(np.array([[1e-4, 1e-3], [1e-2, 1e-5]]))
    assert grid.shape == (2, 2, 3)


def test_the_colour_bar_stops_and_hex():
    stops = error_scale_stops(5)
    assert [e for e, _ in stops] == pytest.approx([1e-4, 10**-3.5, 1e-3, 10**-2.5, 1e-2], rel=1e-12)
    assert stops[0][1] == "#00d91a" and stops[2][1] == "#ffd91a" and stops[-1][1] == "#ff001a"
    assert len(error_scale_stops(3)) == 3
    assert error_scale_stops() == stops  # the page's colour bar: five stops, one per half decade
    assert to_hex((1.0, 0.5, 0.0)) == "#ff8000" and to_hex((2.0, -1.0, 0.25, 0.9)) == "#ff0040"


def test_declared_colours_are_kept_and_others_take_free_spares_in_order():
    declared = {"smc": "#1f77b4", "pid": "#ff7f0e"}
    c = controller_colours(["smc", "mine", "pid", "other"], declared)
    assert c["smc"] == "#1f77b4" and c["pid"] == "#ff7f0e"
    assert c["mine"] == "#393b79" and c["other"] == "#637939"  # the first spares not already declared
    many = controller_colours([f"c{i}" for i in range(20)], declared)
    assert len(many) == 20 and "#ff7f0e" not in list(many.values())[:7]  # a declared colour is not reused first


def test_any_number_of_names_gets_a_colour_the_spares_repeating_in_order():
    declared = {"smc": "#1f77b4", "pid": "#ff7f0e"}
    names = [f"c{i}" for i in range(500)]
    c = list(controller_colours(names, declared).values())
    spares = list(_SPARE)
    free = [x for x in spares if x not in declared.values()]
    assert c[: len(free)] == free  # the free spares first, in order
    rest = c[len(free) :]
    assert rest == [spares[i % len(spares)] for i in range(len(rest))]  # then the palette, cycling
