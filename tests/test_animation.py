"""Offline HTML animation: content, safety, atomic writes, and a real headless Chromium."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from importlib.metadata import distribution
from pathlib import Path

import numpy as np
import pytest
from stewart_pin.analysis.animation import RobotTrajectory, export_html
from stewart_pin.analysis.runs import run
from stewart_pin.analysis.scenario import BUILTIN

import stewart_pin as sp

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def result():
    return run(BUILTIN["paper"].replace(duration=6.0), "smc-fan")


@pytest.fixture(scope="module")
def page(result, tmp_path_factory):
    path = tmp_path_factory.mktemp("anim") / "paper.html"
    export_html(result, path, fps=30, magnify=1.0)  # the true pose: positions compare with the run's
    return path


def _chromium() -> str:
    exe = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
    if exe is None:
        pytest.skip("Chromium not installed (apt-get install chromium); browser tests skipped locally")
    return exe


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    exe = _chromium()
    playwright = pytest.importorskip("playwright.sync_api")
    # run the browser in a network namespace of its own when we may (root): nothing can reach out
    wrapper = exe
    if shutil.which("unshare") and subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode == 0:
        wrapper = str(tmp_path_factory.mktemp("bin") / "chromium-offline")
        Path(wrapper).write_text(f'#!/bin/sh\nexec unshare -n "{exe}" "$@"\n')
        os.chmod(wrapper, 0o755)
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=wrapper, args=CHROMIUM_FLAGS)
        yield b
        b.close()


def _open(browser, url):
    ctx = browser.new_context(viewport={"width": 800, "height": 600})
    pg = ctx.new_page()
    errors, requests = [], []
    pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: errors.append(str(e)))

    def route(r):
        if r.request.url.startswith("file://") or r.request.url.startswith("data:"):
            r.continue_()
        else:
            requests.append(r.request.url)
            r.abort()

    pg.route("**/*", route)
    pg.goto(url)
    pg.wait_for_function("window.stewartReady === true", timeout=60000)
    pg.wait_for_timeout(300)
    return ctx, pg, errors, requests


def _pixels(png: bytes) -> np.ndarray:
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


# ------------------------------------------------------------------ content
def test_the_page_is_self_contained(page):
    text = page.read_text(encoding="utf-8")
    urls = set(re.findall(r"(?:https?|wss?)://[^\s\"'`)<>]*", text))
    # the viewer script names the XHTML namespace and the plot the SVG one (identifiers, never fetched);
    # the viewer has a websocket connect() the offline page never calls; nothing else
    assert urls <= {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg", "ws://${location.host}"}, urls
    # and the page forbids the browser any fetch at all
    assert "default-src 'none'" in text
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)=", text)
    assert "window.stewartSeek" in text and "stewartReady" in text


def test_export_size_and_frames(result, tmp_path):
    info = export_html(result, tmp_path / "a.html", fps=30)
    assert info.frames == int(np.floor(result.t[-1] * 30 + 1e-9)) + 1 and info.size_bytes < 2e6


# ------------------------------------------------------------------ safety
def test_existing_file_replaced_atomically_and_kept_on_failure(result, tmp_path):
    out = tmp_path / "out.html"
    out.write_text("old")
    export_html(result, out)
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    before = out.read_bytes()
    bad = sp.SimulationResult.load(result.save(tmp_path / "r.npz"))
    bad.q[10, 2] = np.nan
    with pytest.raises(sp.InputError, match="NaN"):
        export_html(bad, out)
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.html", "r.npz"]  # no temporary left behind


def test_bad_trajectories_are_refused(result, tmp_path):
    far = sp.SimulationResult.load(result.save(tmp_path / "r.npz"))
    far.q[:, 2] += 0.5
    with pytest.raises(sp.WorkspaceError, match="outside the workspace"):
        export_html(far, tmp_path / "x.html")
    with pytest.raises(sp.InputError, match="fps"):
        export_html(result, tmp_path / "x.html", fps=0)
    urdf = _erd("ur_description/urdf/ur5_robot.urdf")
    with pytest.raises(sp.InputError, match="shape"):
        export_html(RobotTrajectory(urdf, np.linspace(0, 1, 5), np.zeros((5, 3))), tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()


def _mesh_urdf(tmp_path, filename):
    pkg = tmp_path / "pkg"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>pkg</name></package>")
    (pkg / "urdf" / "r.urdf").write_text(
        '<robot name="r"><link name="a"><visual><geometry>'
        f'<mesh filename="{filename}"/></geometry></visual></link></robot>'
    )
    return pkg / "urdf" / "r.urdf"


@pytest.mark.parametrize("filename", ["/etc/passwd", "../../secret.stl", "package://other/m.stl", "http://x/m.stl"])
def test_mesh_paths_outside_the_package_are_refused(tmp_path, filename):
    (tmp_path / "secret.stl").write_text("TOP-SECRET")
    urdf = _mesh_urdf(tmp_path, filename)
    out = tmp_path / "x.html"
    with pytest.raises(sp.UnsafeURDFError):
        export_html(RobotTrajectory(urdf, np.array([0.0, 1.0]), np.zeros((2, 0))), out)
    assert not out.exists()


# ------------------------------------------------------------------ browser
def _erd(rel: str) -> Path:
    root = Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return root / rel


@pytest.mark.browser
def test_page_renders_offline_and_seeks_deterministically(browser, page, result):
    ctx, pg, errors, requests = _open(browser, page.as_uri() + "?t=5")
    a = pg.screenshot()
    pg.evaluate("window.stewartSeek(5.0)")
    pg.wait_for_timeout(200)
    b = pg.screenshot()
    pg.evaluate("window.stewartSeek(1.5)")
    pg.wait_for_timeout(200)
    c = pg.screenshot()
    pos = pg.evaluate("window.stewartSeek(5.0); window.stewartWorldPosition('/meshcat/run/platform')")
    ctx.close()
    assert errors == [] and requests == []
    A, B, C = _pixels(a), _pixels(b), _pixels(c)
    assert np.array_equal(A, B)  # the same time, the same frame
    assert np.count_nonzero(np.any(A != C, axis=2)) > 500  # another time, another frame
    colours = {tuple(p) for p in A.reshape(-1, 3)[::7]}
    assert len(colours) > 200  # a WebGL failure gives a blank page of one colour
    orange = (A[..., 0] > 150) & (A[..., 1] > 50) & (A[..., 1] < 160) & (A[..., 2] < 90)
    assert orange.sum() > 300  # the platform's own colour (0.9, 0.45, 0.1) under the lights
    k = int(np.argmin(np.abs(result.t - 5.0)))
    np.testing.assert_allclose(pos, result.q[k, :3], atol=1e-6)  # float32 keyframes: ~1e-7 m


@pytest.mark.browser
def test_side_by_side_export(browser, tmp_path, result):
    other = run(BUILTIN["paper"].replace(duration=6.0), "smc")
    path = tmp_path / "two.html"
    export_html({"smc": other, "smc-fan": result}, path)
    ctx, pg, errors, _ = _open(browser, path.as_uri() + "?t=3")
    p0 = pg.evaluate("window.stewartWorldPosition('/meshcat/smc/platform')")
    p1 = pg.evaluate("window.stewartWorldPosition('/meshcat/smc-fan/platform')")
    ctx.close()
    assert errors == [] and p1[1] - p0[1] == pytest.approx(3.0, abs=0.05)


@pytest.mark.browser
def test_generic_export_of_an_example_robot_data_robot_with_real_meshes(browser, tmp_path):
    import pinocchio as pin

    urdf = _erd("ur_description/urdf/ur5_robot.urdf")
    model = pin.buildModelFromUrdf(str(urdf))
    t = np.linspace(0.0, 2.0, 21)
    Q = np.outer(np.sin(np.pi * t), np.linspace(0.3, 1.0, model.nq))
    path = tmp_path / "ur5.html"
    info = export_html(RobotTrajectory(urdf, t, Q, name="ur5"), path, fps=20)
    assert info.frames == 41
    ctx, pg, errors, requests = _open(browser, path.as_uri() + "?t=1")
    shot = _pixels(pg.screenshot())
    ctx.close()
    assert errors == [] and requests == []
    assert len({tuple(p) for p in shot.reshape(-1, 3)[::7]}) > 100


def test_live_viewer_runs_on_loopback_only_while_asked(result):
    from stewart_pin.analysis.animation import LiveViewer

    with LiveViewer(result) as viewer:
        proc = viewer.visualizer.window.server_proc
        assert viewer.url.startswith("http://127.0.0.1:")
        assert proc.poll() is None
    assert proc.poll() is not None  # the server is gone when the call ends


def test_comparison_writes_one_html_report_with_its_animation(tmp_path):
    from stewart_pin.analysis.compare import compare

    c = compare(BUILTIN["heave"].replace(duration=2.0), ["smc", "smc-fan"], out=tmp_path, animation=True)
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert c.files["report_html"] == "report.html" and len(page) > 800_000  # the viewer script is inline
    assert "(report.html)" in (tmp_path / "report.md").read_text()
    for key, name in c.files.items():  # every figure is inside the page, none is linked
        if name.endswith(".png"):
            assert f'id="fig-{key}"' in page and f'src="{name}"' not in page


def test_animate_cli(tmp_path):
    from stewart_pin.analysis.cli import main

    out = tmp_path / "a.html"
    assert main(["animate", "--scenario", "heave", "--controller", "smc-fan", "--html", str(out)]) == 0
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
