"""The report's figures: a controller keeps its colour everywhere, every axis carries its unit."""

from __future__ import annotations

import re

import pytest
from matplotlib.colors import to_hex
from stewart_pin.analysis.compare import compare
from stewart_pin.analysis.figures import FIGURES, comparison_figures
from stewart_pin.analysis.palette import controller_colours
from stewart_pin.analysis.report import CAPTIONS
from stewart_pin.analysis.runs import registry
from stewart_pin.analysis.scenario import BUILTIN

CONTROLLER_COLOURS = registry().colours()  # as each controller declares it where it is registered
NAMES = ("smc", "smc-fan", "smc-spo", "pid")


@pytest.fixture(scope="module")
def figures():
    c = compare(BUILTIN["paper"].replace(duration=2.0), NAMES, workers=1)
    return comparison_figures(c.results)


def test_every_figure_applies_and_has_a_caption(figures):
    assert set(figures) == set(FIGURES) == set(CAPTIONS)
    # the paper's figure numbers where a figure corresponds to one of its figures
    for key, fig_numbers in {
        "reference": "5-6",
        "tracking_errors": "7-10",
        "estimation_errors": "11-12",
        "perturbation": "13-14",
    }.items():
        assert f"Fig. {fig_numbers}" in CAPTIONS[key]


def test_every_axis_has_a_unit(figures):
    unit = re.compile(r"\[[^\]]+\]")
    for key, fig in figures.items():
        axes = [ax for ax in fig.axes if ax.has_data()]
        assert axes, key
        for ax in axes:
            assert unit.search(ax.get_ylabel()), (key, ax.get_title(), ax.get_ylabel())
        # x: the bottom axis of each column carries it (the others share it)
        bottoms = {}
        for ax in axes:
            col = round(ax.get_position().x0, 3)
            if col not in bottoms or ax.get_position().y0 < bottoms[col].get_position().y0:
                bottoms[col] = ax
        for ax in bottoms.values():
            assert unit.search(ax.get_xlabel()), (key, ax.get_title())


def test_a_controller_has_one_colour_in_every_figure(figures):
    colours = controller_colours(NAMES)
    assert colours == {n: CONTROLLER_COLOURS[n] for n in NAMES}
    assert len(set(colours.values())) == len(NAMES)
    seen = 0
    for key in ("error_envelopes", "perturbation", "estimation_spectra"):
        for ax in figures[key].axes:
            for line in ax.get_lines():
                label = line.get_label()
                name = label.removesuffix(" estimate (Fig. 14)")
                if name in colours:
                    assert to_hex(line.get_color()) == colours[name], (key, label)
                    seen += 1
    # per-controller panels (legs as lines) carry the controller's colour in their titles
    for key in ("tracking_errors", "estimation_errors", "commands"):
        for ax in figures[key].axes:
            name = ax.get_title().split(":")[0]
            if name in colours:
                assert to_hex(ax.title.get_color()) == colours[name], (key, ax.get_title())
                seen += 1
    assert seen > 20


def test_unregistered_names_get_distinct_spare_colours():
    c = controller_colours(["mine", "smc", "yours"])
    assert c["smc"] == CONTROLLER_COLOURS["smc"] and len(set(c.values())) == 3
    assert c == controller_colours(["mine", "smc", "yours"])  # the same order, the same colours
