"""What a notebook or a terminal shows: short reprs, the usage for a bare command, no progress spam in a log."""

from __future__ import annotations

import subprocess
import sys

import pytest
from stewart_pin.analysis import compare, load_scenario
from stewart_pin.analysis.cli import main
from test_animation import _chromium, browser  # noqa: F401  (the module's browser fixture)

import stewart_pin as sp


def test_reprs_are_one_line_and_say_what_the_object_is():
    p = sp.StewartPlatform.from_urdf()
    assert repr(p) == "StewartPlatform(stewart_platform.urdf: moving mass 541.0 kg, stroke [1.120, 1.620] m)"
    summary = sp.Rig(name="mine").summary()
    assert (
        repr(summary) == summary.text() and "<caption" in summary._repr_html_() and "rig mine" in summary._repr_html_()
    )
    c = compare(load_scenario("paper").replace(duration=1.5, transient=0.5), ["smc", "pid"], workers=1)
    assert repr(c).startswith("Comparison(scenario 'paper' on rig 'reference': smc ") and len(repr(c)) < 200
    html = c._repr_html_()
    assert html.count("<tr>") == 3 and "<th>controller</th>" in html  # a header row and one per controller
    assert '<iframe srcdoc="' in html and "stewartReady" in html  # the animation, inline
    r = c.results["pid"]
    assert repr(r) == "SimulationResult(pid on the linear plant: 150 samples, 0-1.49 s, completed)"


def test_a_bare_command_prints_the_usage(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: stewart-pin") and "compare" in err and "design" in err


def test_progress_bars_stay_off_a_log_and_the_wrote_line_names_the_runs(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "stewart_pin", "compare", "--scenario", "heave", "--controllers", "smc,pid",
         "--out", str(tmp_path / "o"), "--no-animation"],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,  # not the checkout: the installed package
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "\r" not in out.stderr and len(out.stderr) < 2000, out.stderr[:500]  # stderr is a pipe, not a terminal
    wrote = [line for line in out.stdout.splitlines() if line.startswith("wrote ")]
    assert wrote and "run-smc.npz" in wrote[0] and "run-pid.npz" in wrote[0]


def test_the_urdf_command_lists_its_fields_with_units_and_takes_no_platform(capsys, tmp_path):

    with pytest.raises(SystemExit):
        main(["urdf", "--help"])
    out = " ".join(capsys.readouterr().out.split())  # the help's line wrapping undone
    assert "--urdf" not in out and "--mjcf" not in out
    assert "base_radius [m] = 1" in out and "base_pair_angle [rad] = 0.3491" in out and "payload_mass [kg] = 250" in out
    assert main(["--urdf", "x.urdf", "urdf", "--out", str(tmp_path / "y.urdf")]) == 2
    assert "reads none" in capsys.readouterr().err and not (tmp_path / "y.urdf").exists()


def test_notebook_views_are_tables_and_the_comparisons_animation_plays_inline(browser, tmp_path):  # noqa: F811
    """A page laid out as a notebook shows outputs (one div per cell): the tables read, the iframe animates."""
    _chromium()
    c = compare(load_scenario("paper").replace(duration=2.0, transient=0.5), ["smc", "pid"], workers=1)
    p = sp.StewartPlatform.from_urdf()
    cells = [
        p._repr_html_(),
        c.results["pid"]._repr_html_(),
        c._repr_html_(),
        sp.Rig(name="mine").summary()._repr_html_(),
    ]
    page = tmp_path / "notebook.html"
    page.write_text(
        "<!doctype html><html><body>" + "".join(f'<div class="output">{x}</div>' for x in cells) + "</body></html>"
    )
    ctx = browser.new_context(viewport={"width": 900, "height": 1400})
    pg = ctx.new_page()
    errors: list[str] = []
    pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(page.as_uri())
    frame = pg.frame_locator("iframe").locator("canvas").first
    frame.wait_for(timeout=60000)
    inner = pg.frames[1]
    inner.wait_for_function("window.stewartReady === true", timeout=60000)
    where = "window.stewartSeek({}); window.stewartWorldPosition('/meshcat/pid/platform')"
    early, late = inner.evaluate(where.format(0.2)), inner.evaluate(where.format(1.8))
    tables = pg.locator("table")
    assert tables.count() == 4  # the platform, the run, the comparison, the rig's sizing
    assert "length at home [m]" in tables.nth(0).inner_text()
    assert "RMS e [mm]" in tables.nth(1).inner_text() and tables.nth(1).locator("tbody tr").count() == 6
    assert tables.nth(2).locator("tbody tr").count() == 2
    assert "rig mine" in tables.nth(3).inner_text() and tables.nth(3).locator("tbody tr").count() == 6
    box = pg.locator("iframe").bounding_box()
    assert box is not None and box["height"] > 500 and box["width"] > 800
    ctx.close()
    assert errors == [], errors
    assert max(abs(a - b) for a, b in zip(early, late)) > 1e-3  # the inline animation moves the platform


def test_every_public_object_has_a_repr_under_500_characters_without_an_address():
    from stewart_pin.analysis.runs import build, make_controller

    from stewart_pin.simulation.plants import HydraulicParameters

    s = load_scenario("paper")
    setup = build(s)
    objects = [s, s.rig, setup, setup.nominal, setup.actuator, setup.plant, setup.reference, setup.limits,
               sp.StewartGeometry(), HydraulicParameters(), setup.platform, s.rig.summary()]  # fmt: skip
    objects += [make_controller(s, name, setup) for name in ("smc", "smc-fan", "smc-eso", "smc-spo", "pid", "ctc")]
    for obj in objects:
        text = repr(obj)
        assert len(text) < 500 and " object at 0x" not in text, text[:200]
