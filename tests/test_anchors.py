"""The figures of record (``tests/anchors.json``): the README's tables are rendered from them, and a rerun
reproduces them within the tolerance stated in ``tests/anchors.py``."""

from __future__ import annotations

import anchors
import pytest


def test_readme_tables_are_the_anchors():
    blocks = anchors.readme_blocks(anchors.README.read_text(encoding="utf-8"))
    rendered = anchors.render(anchors.load())
    assert set(blocks) == set(rendered)
    for name, table in rendered.items():
        assert blocks[name] == table, f"README table {name!r} differs: python tests/anchors.py --readme"


def test_every_case_is_anchored():
    a = anchors.load()
    assert set(a["cases"]) == {c["id"] for c in anchors.cases()}
    for case in anchors.cases():
        assert set(a["cases"][case["id"]]["controllers"]) == set(case["labels"])


def test_tolerance_rules():
    assert anchors.within("rms_error_m", 1.0e-3, 1.019e-3, False)
    assert not anchors.within("rms_error_m", 1.0e-3, 1.03e-3, False)
    assert anchors.within("rms_error_m", 1.0e-3, 1.09e-3, True)  # a chattering row
    assert anchors.within("hf_fraction", 0.003, 0.004, False)  # the floor near zero
    assert not anchors.within("psi_nrmse", None, 0.2, False) and anchors.within("psi_nrmse", None, None, False)


@pytest.fixture(scope="module")
def rerun():
    return anchors.run_all()


def test_the_figures_of_record_reproduce(rerun):
    off = anchors.moved(anchors.load(), rerun)
    assert not off, "figures moved (rewrite on purpose with python tests/anchors.py --write):\n" + "\n".join(off)
