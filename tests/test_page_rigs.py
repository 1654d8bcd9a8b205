"""The page on rigs of any size and with runs that failed, in a real headless Chromium.

Framed: three platforms of a 0.2 m bench and of a 2 m cockpit each take 15-45 % of the stage's
width (the row fills most of it whatever the rig's size), no two overlap, every label lies
inside the stage. A run that stopped early ends there (its plot trace and its platform) while
the others play to their end; a page whose runs all stopped says so and has no script error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from stewart_pin.analysis import load_scenario
from stewart_pin.analysis.animation import export_html, platform_size, stage_spacing
from stewart_pin.analysis.cli import main
from stewart_pin.analysis.runs import build, run
from stewart_pin.analysis.scenario import BUILTIN, scenario_to_toml
from stewart_pin.control import SlidingGains
from test_animation import _open, browser  # noqa: F401  (the module's browser fixture)

from stewart_pin.errors import SimulationError

ZOO = Path(__file__).resolve().parent / "zoo"

#: The stage's width each of three platforms may take (its projected bounding box).
SHARE = (0.15, 0.45)


@pytest.fixture(scope="module")
def rig_pages(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rigs")
    pages = {}
    for rig in ("bench", "cockpit"):
        s = load_scenario(ZOO / f"{rig}.toml").replace(duration=1.5, transient=0.5)
        setup = build(s)
        results = {n: run(s, n, setup=setup) for n in ("smc", "smc-fan", "pid")}
        path = folder / f"{rig}.html"
        export_html(results, path, platform=setup.platform)
        pages[rig] = (path, setup.platform)
    return pages


def test_spacing_follows_the_rig():
    bench = build(load_scenario(ZOO / "bench.toml").replace(duration=1.0, transient=0.5)).platform
    cockpit = build(load_scenario(ZOO / "cockpit.toml").replace(duration=1.0, transient=0.5)).platform
    assert platform_size(cockpit) == pytest.approx(10 * platform_size(bench), rel=1e-6)  # the zoo's 10x in size
    assert stage_spacing(bench) > platform_size(bench) and stage_spacing(cockpit) > platform_size(cockpit)


#: Each platform's drawn extent on the screen: its footprint circle (radius ``R``, the plates' size
#: around the joints) at the base and at the platform's height, projected, per instance.
BOXES = """(([R, H]) => {
  const THREE = MeshCat.THREE;
  const pane = document.getElementById('meshcat-pane').getBoundingClientRect();
  const cam = window.viewer.camera;
  const root = window.viewer.scene_tree.find(['meshcat']).object;
  root.updateMatrixWorld(true);
  return ['smc', 'smc-fan', 'pid'].map(n => {
    const p = window.stewartWorldPosition('/meshcat/' + n + '/platform');
    let lo = Infinity, hi = -Infinity;
    for (let k = 0; k < 32; k++) for (const z of [0, p[2]]) {
      const a = 2 * Math.PI * k / 32;  // about the platform's centre, in the z-up world of the "/meshcat" frame
      const w = new THREE.Vector3(p[0] + R * Math.cos(a), p[1] + R * Math.sin(a), z).applyMatrix4(root.matrixWorld);
      const v = w.project(cam);
      const px = (v.x + 1) / 2 * pane.width; lo = Math.min(lo, px); hi = Math.max(hi, px);
    }
    return [lo, hi, pane.width];
  });
})"""


@pytest.mark.browser
@pytest.mark.parametrize("rig", ["bench", "cockpit"])
def test_a_small_and_a_large_rig_are_framed(browser, rig_pages, rig):  # noqa: F811
    path, platform = rig_pages[rig]
    ctx, pg, errors, requests = _open(browser, path.as_uri() + "?t=0.5")
    boxes = np.array(pg.evaluate(BOXES, [platform_size(platform) / 2, 0.0]))
    labels = pg.evaluate(
        "(() => { const p = document.getElementById('meshcat-pane').getBoundingClientRect();"
        " return Array.from(document.querySelectorAll('.sp-label')).map(d => { const r = d.getBoundingClientRect();"
        " return [r.left - p.left, r.right - p.left, r.top - p.top, r.bottom - p.top, p.width, p.height]; }); })()"
    )
    ctx.close()
    assert errors == [] and requests == []
    width = boxes[:, 2]
    share = (boxes[:, 1] - boxes[:, 0]) / width
    assert np.all((share > SHARE[0]) & (share < SHARE[1])), share
    order = np.argsort(boxes[:, 0])
    assert np.all(boxes[order[1:], 0] > boxes[order[:-1], 1]), boxes  # side by side, not overlapping
    for left, right, top, bottom, w, h in labels:
        assert 0 <= left and right <= w and 0 <= top and bottom <= h, labels


@pytest.fixture(scope="module")
def failed_runs():
    s = BUILTIN["paper"].replace(duration=6.5)
    setup = build(s)
    ok = run(s, "smc-fan", setup=setup)
    with pytest.raises(SimulationError) as info:  # the paper's boundary layer at 10 ms: leaves the stroke at ~6 s
        run(s, "smc-fan", setup=setup, options={"sliding": SlidingGains.paper()})
    return setup, ok, info.value.partial


@pytest.mark.browser
def test_a_failed_run_ends_where_it_stopped_and_the_others_play_on(browser, failed_runs, tmp_path):  # noqa: F811
    setup, ok, stopped = failed_runs
    assert not stopped.completed and stopped.t[-1] < ok.t[-1] - 0.2
    path = tmp_path / "one-failed.html"
    export_html({"completed": ok, "stopped": stopped}, path, platform=setup.platform, magnify=1.0)
    ctx, pg, errors, requests = _open(browser, path.as_uri() + "?t=0")
    assert pg.evaluate("window.stewartDuration") == pytest.approx(ok.t[-1], abs=1 / 30)
    labels = pg.evaluate("Array.from(document.querySelectorAll('.sp-label')).map(d => d.textContent)")
    assert any(lab.startswith("stopped") and f"stopped at {stopped.t[-1]:.2f} s" in lab for lab in labels), labels
    # the plot's traces: the stopped run's ends at its time, the other's at the page's end
    ends = pg.evaluate(
        "(() => { const s = document.getElementById('sp-plot-svg'); const out = {};"
        " s.querySelectorAll('path[data-run]').forEach(p => { const d = p.getAttribute('d').split('L');"
        " out[p.getAttribute('data-run')] = parseFloat(d[d.length - 1].split(',')[0].replace('M', '')); });"
        " return [out, parseFloat(s.getAttribute('data-x0')), parseFloat(s.getAttribute('data-x1'))]; })()"
    )
    x, x0, x1 = ends
    T = ok.t[-1]
    assert x["completed"] == pytest.approx(x1, abs=(x1 - x0) * 0.01)
    assert x["stopped"] == pytest.approx(x0 + (x1 - x0) * stopped.t[-1] / T, abs=(x1 - x0) * 0.01)
    # after its end the stopped platform holds still, the completed one moves on with its run
    near = pg.evaluate(f"window.stewartSeek({T - 0.3}); window.stewartWorldPosition('/meshcat/stopped/platform')")
    end = pg.evaluate(f"window.stewartSeek({T}); window.stewartWorldPosition('/meshcat/stopped/platform')")
    moving = [
        pg.evaluate(f"window.stewartSeek({t}); window.stewartWorldPosition('/meshcat/completed/platform')")
        for t in (T - 0.3, T)
    ]
    ctx.close()
    assert errors == [] and requests == []
    np.testing.assert_allclose(near, end, atol=1e-6)
    assert np.abs(np.subtract(*moving)).max() > 1e-4


@pytest.mark.browser
def test_a_page_whose_runs_all_failed_says_so_without_a_script_error(browser, failed_runs, tmp_path):  # noqa: F811
    setup, _, stopped = failed_runs
    path = tmp_path / "all-failed.html"
    export_html({"a": stopped, "b": stopped}, path, platform=setup.platform)
    ctx, pg, errors, requests = _open(browser, path.as_uri() + "?t=0")
    sub = pg.evaluate("document.querySelector('#sp-head .sub').textContent")
    paths = pg.evaluate("Array.from(document.querySelectorAll('#sp-plot-svg path')).map(p => p.getAttribute('d'))")
    ctx.close()
    assert errors == [] and requests == []
    assert sub.startswith("every run stopped before the end")
    assert paths and all("NaN" not in d for d in paths)


def test_animate_keeps_a_partial_run_as_compare_does(tmp_path, capsys):
    scenario = tmp_path / "fails.toml"
    tables = {"smc-fan": {"sliding": {"c": 20.0, "K": 40.0, "Phi": 0.002}}}  # the paper's layer: leaves the stroke
    scenario.write_text(scenario_to_toml(BUILTIN["paper"].replace(name="fails", duration=6.5, controller=tables)))
    html = tmp_path / "page.html"
    assert (
        main(
            [
                "animate",
                "--scenario",
                str(scenario),
                "--controllers",
                "smc-fan,pid",
                "--html",
                str(html),
                "--no-progress",
            ]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "smc-fan stopped at t = " in err and "its partial run is shown" in err
    assert html.stat().st_size > 10_000
