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


def _listening(pid: int) -> set[tuple[str, int]]:
    """(address, port) of every TCP socket process ``pid`` listens on, read from /proc (IPv4 and IPv6)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = set()
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        for line in Path(table).read_text().splitlines()[1:]:
            parts = line.split()
            if parts[3] == "0A" and parts[9] in inodes:  # 0A: LISTEN
                addr, port = parts[1].split(":")
                out.add((addr, int(port, 16)))
    return out


def test_live_viewer_listens_on_loopback_only_while_asked(result):
    from stewart_pin.analysis.animation import LiveViewer

    with LiveViewer(result) as viewer:
        proc = viewer.server_proc
        assert viewer.url.startswith("http://127.0.0.1:") and proc.poll() is None
        sockets = _listening(proc.pid)
        web_port = int(viewer.url.split(":")[2].split("/")[0])
        assert web_port in {p for _, p in sockets}
        # every listening socket is on 127.0.0.1 (0100007F in /proc's byte order); none on 0.0.0.0 or [::]
        assert sockets and all(addr == "0100007F" for addr, _ in sockets), sockets
    assert proc.poll() is not None  # the server is gone when the call ends


def test_the_viewer_server_starts_beside_files_that_shadow_modules(tmp_path, monkeypatch):
    """The server runs in the temporary folder; a ``grp.py`` or ``stewart_pin/`` left there (a user's scratch
    script, a checkout) must not shadow the standard library or the installed package."""
    import tempfile

    from stewart_pin.analysis.animation import _start_loopback_server

    (tmp_path / "grp.py").write_text("raise SystemExit('the scratch grp.py was imported')\n")
    (tmp_path / "stewart_pin").mkdir()
    (tmp_path / "stewart_pin" / "__init__.py").write_text("raise SystemExit('the scratch package was imported')\n")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    proc, zmq_url, web_url = _start_loopback_server()
    try:
        assert proc.poll() is None and web_url.startswith("http://127.0.0.1:")
    finally:
        proc.kill()
        proc.wait(timeout=10)


def test_the_viewer_server_dies_with_a_killed_command(tmp_path):
    """SIGKILL of the command (no cleanup can run) still ends its server: the kernel is asked to."""
    import signal
    import sys
    import time

    script = tmp_path / "view.py"
    script.write_text(
        "import sys\n"
        "from stewart_pin.analysis.animation import _start_loopback_server\n"
        "proc, zmq, web = _start_loopback_server()\n"
        "print(proc.pid, flush=True)\n"
        "import time; time.sleep(600)\n"
    )
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    server = int(parent.stdout.readline())
    assert Path(f"/proc/{server}").exists()
    parent.send_signal(signal.SIGKILL)
    parent.wait(timeout=10)
    for _ in range(100):
        if not Path(f"/proc/{server}").exists() or "Z" in Path(f"/proc/{server}/stat").read_text().split()[2]:
            break
        time.sleep(0.1)
    else:
        os.kill(server, signal.SIGKILL)
        raise AssertionError("the viewer server outlived its killed parent")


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
    assert "magnified x" in out.read_text(encoding="utf-8")  # auto: the page states its factor
    args = ["animate", "--scenario", "heave", "--controller", "smc-fan", "--html", str(out), "--magnify"]
    assert main([*args, "3"]) == 0 and "magnified x3 " in out.read_text(encoding="utf-8")
    for bad in ("-1", "lots", "1e9"):
        assert main([*args, bad]) == 2


# ------------------------------------------------------------------ what the page shows (magnify, labels, colours, plot)
def test_magnified_poses_scale_the_pose_difference():
    from scipy.spatial.transform import Rotation
    from stewart_pin.analysis.animation import magnified_poses

    from stewart_pin.model.rotations import rpy_to_matrix

    rng = np.random.default_rng(3)
    q_ref = np.column_stack([rng.normal(0, 0.05, (20, 3)), rng.normal(0, 0.1, (20, 3))])
    q = q_ref + np.column_stack([rng.normal(0, 1e-3, (20, 3)), rng.normal(0, 2e-3, (20, 3))])
    np.testing.assert_allclose(magnified_poses(q, q_ref, 0.0), q_ref, atol=1e-14)
    np.testing.assert_allclose(magnified_poses(q, q_ref, 1.0), q, atol=1e-14)
    K = 25.0
    shown = magnified_poses(q, q_ref, K)
    np.testing.assert_allclose(shown[:, :3] - q_ref[:, :3], K * (q[:, :3] - q_ref[:, :3]), atol=1e-14)
    # the rotation: the drawn deviation R_d^T R_K is the true one's rotation vector times K (same axis,
    # K times the angle), checked on the matrices, not on the Euler angles the formula works with
    Rd, R, RK = rpy_to_matrix(q_ref[:, 3:]), rpy_to_matrix(q[:, 3:]), rpy_to_matrix(shown[:, 3:])
    true = Rotation.from_matrix(np.einsum("nji,njk->nik", Rd, R)).as_rotvec()
    drawn = Rotation.from_matrix(np.einsum("nji,njk->nik", Rd, RK)).as_rotvec()
    np.testing.assert_allclose(drawn, K * true, atol=1e-12)


def test_auto_magnification_shows_the_worst_error_at_about_5_cm(result):
    from stewart_pin.analysis.animation import VISIBLE_ERROR_M, auto_magnification

    K = auto_magnification({"a": result})
    worst = np.percentile(np.abs(result.l - result.l_ref).max(axis=1), 99)
    assert K * worst <= VISIBLE_ERROR_M < 2.5 * K * worst  # the largest 1-2-5 step that fits
    assert auto_magnification({"a": result}, visible=1e-9) == 1.0  # never below the true pose


def test_bad_magnifications_are_refused(result, tmp_path):
    for bad in (-1.0, float("nan"), 1e9, "5", True):
        with pytest.raises(sp.InputError, match="magnify"):
            export_html(result, tmp_path / "x.html", magnify=bad)
    assert not (tmp_path / "x.html").exists()


@pytest.fixture(scope="module")
def trio(tmp_path_factory):
    from stewart_pin.analysis.runs import build

    scenario = BUILTIN["paper"].replace(duration=4.0)
    setup = build(scenario)
    results = {n: run(scenario, n, setup=setup) for n in ("smc", "smc-fan", "smc-spo")}
    folder = tmp_path_factory.mktemp("trio")
    pages = {K: folder / f"k{K:g}.html" for K in (0.0, 1.0, 100.0)}
    for K, path in pages.items():
        export_html(results, path, magnify=K, platform=setup.platform)
    auto = folder / "auto.html"
    export_html(results, auto, platform=setup.platform)
    return results, pages, auto


@pytest.mark.browser
def test_magnify_draws_k_times_the_deviation(browser, trio):
    _, pages, _ = trio
    times = (0.7, 2.05, 3.5)  # between frames too: the keyframes interpolate linearly, still linear in K
    pos = {}
    for K, path in pages.items():
        ctx, pg, errors, requests = _open(browser, path.as_uri() + "?t=0")
        assert errors == [] and requests == []
        pos[K] = [
            pg.evaluate(f"window.stewartSeek({t}); window.stewartWorldPosition('/meshcat/{n}/platform')")
            for t in times
            for n in ("smc", "smc-fan")
        ]
        ctx.close()
    p0, p1, p100 = (np.array(pos[k]) for k in (0.0, 1.0, 100.0))
    assert np.abs(p1 - p0).max() > 1e-4  # there is a deviation to magnify
    # float32 keyframes: ~1e-7 m per stored coordinate of about 1.5 m, times K = 100 -> ~1e-5 m
    np.testing.assert_allclose(p100 - p0, 100.0 * (p1 - p0), atol=3e-5)


@pytest.mark.browser
def test_labels_colours_and_the_synchronised_plot(browser, trio):
    from stewart_pin.analysis.metrics import tracking_rms
    from stewart_pin.analysis.palette import error_rgb, to_hex

    results, _, auto = trio
    ctx, pg, errors, requests = _open(browser, auto.as_uri() + "?t=1")
    # a label per run, with its name and RMS error
    labels = pg.evaluate("Array.from(document.querySelectorAll('.sp-label')).map(d => d.textContent)")
    for name, r in results.items():
        assert any(lab.startswith(name) and f"{tracking_rms(r, 1.0) * 1e3:.3f} mm" in lab for lab in labels), labels
    # framed: every label inside the 3D pane, the row spanning most of its width
    box = pg.evaluate(
        "(() => { const p = document.getElementById('meshcat-pane').getBoundingClientRect();"
        " return [p.width, p.height].concat(Array.from(document.querySelectorAll('.sp-label'))"
        ".map(d => [parseFloat(d.style.left), parseFloat(d.style.top)])); })()"
    )
    (w, h), xy = box[:2], np.array(box[2:])
    assert np.all((xy[:, 0] > 0) & (xy[:, 0] < w) & (xy[:, 1] > 0) & (xy[:, 1] < h)), xy
    assert np.ptp(xy[:, 0]) > 0.5 * w
    # the cursor follows a seek
    for t in (0.5, 2.75):
        pg.evaluate(f"window.stewartSeek({t})")
        cur = pg.evaluate(
            "(() => { const c = document.getElementById('sp-cursor'), s = document.getElementById('sp-plot-svg');"
            " return [c.getAttribute('data-t'), c.getAttribute('x1'), s.getAttribute('data-x0'),"
            " s.getAttribute('data-x1'), window.stewartDuration]; })()"
        )
        t_c, x, x0, x1, dur = map(float, cur)
        assert t_c == pytest.approx(t) and x == pytest.approx(x0 + (x1 - x0) * t / dur, abs=1e-6)
    # a click on the plot seeks the animation to the time under the pointer (1 px of the axis)
    x0, x1, dur = (
        float(v)
        for v in pg.evaluate(
            "(() => { const s = document.getElementById('sp-plot-svg');"
            " return [s.getAttribute('data-x0'), s.getAttribute('data-x1'), window.stewartDuration]; })()"
        )
    )
    rect = pg.evaluate(
        "(() => { const r = document.getElementById('sp-plot-svg').getBoundingClientRect(); return [r.left, r.top, r.height]; })()"
    )
    pg.mouse.click(rect[0] + x0 + (x1 - x0) * 3.0 / dur, rect[1] + rect[2] / 2)
    assert pg.evaluate("window.stewartTime()") == pytest.approx(3.0, abs=dur / (x1 - x0))
    # rod colours follow the instantaneous error of that leg, frame by frame
    r = results["smc"]
    fps = 30.0
    e = np.abs(np.interp(np.arange(int(r.t[-1] * fps) + 1) / fps, r.t, r.l[:, 0] - r.l_ref[:, 0]))
    k_lo, k_hi = int(np.argmin(e[10:])) + 10, int(np.argmax(e[10:])) + 10
    seen = []
    for k in (k_lo, k_hi):
        hexes = pg.evaluate(
            f"window.stewartSeek({k / fps});"
            " (() => { const out = []; window.viewer.scene_tree.find(['meshcat', 'smc', 'leg1_rod']).object"
            ".traverse(o => { if (o.material) out.push(o.material.color.getHexString()); }); return out; })()"
        )
        assert hexes and set(hexes) == {to_hex(error_rgb(e[k]))[1:]}
        seen.append(hexes[0])
    ctx.close()
    assert errors == [] and requests == []
    assert e[k_hi] > 1.5 * e[k_lo] and seen[0] != seen[1]  # smc's leg 1: 2.0 to 3.8 mm


# ------------------------------------------------------------------ the comparison's report.html and the README's picture
README_SHOT = Path(__file__).resolve().parents[1] / "docs" / "figures" / "comparison.png"


@pytest.fixture(scope="module")
def main_job_report(tmp_path_factory):
    """The main job's comparison (paper scenario, default controllers), written as ``stewart-pin compare`` does."""
    from stewart_pin.analysis.compare import compare

    out = tmp_path_factory.mktemp("main-job")
    compare(BUILTIN["paper"], out=out, animation=True)
    return out


@pytest.mark.browser
def test_report_html_opens_offline_with_every_figure(browser, main_job_report):
    import json

    ctx, pg, errors, requests = _open(browser, (main_job_report / "report.html").as_uri() + "?t=4")
    images = pg.evaluate(
        "Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth, i.getBoundingClientRect().width])"
    )
    rows = pg.evaluate("Array.from(document.querySelectorAll('#sp-table tbody tr')).map(r => r.cells[0].textContent)")
    labels = pg.evaluate("document.querySelectorAll('.sp-label').length")
    ctx.close()
    assert errors == [] and requests == []
    written = sorted(p.stem for p in main_job_report.glob("*.png"))
    assert sorted(alt for alt, *_ in images) == written and len(written) >= 6
    assert all(done and nat > 100 and shown > 100 for _, done, nat, shown in images), images  # decoded and visible
    names = list(json.loads((main_job_report / "comparison.json").read_text())["controllers"])
    assert [r.removesuffix(" *") for r in rows] == names and labels == len(names)


@pytest.mark.browser
def test_readme_picture_is_this_page(browser, main_job_report):
    """The README shows ``docs/figures/comparison.png``: the main job's report.html at t = 4 s, taken here.

    Rendering is deterministic (seeded runs, a seek instead of playing, SwiftShader), so a fresh
    screenshot must match the committed one; fonts may differ slightly between machines, hence the
    tolerance (mean absolute difference under 3 of 255 per channel, under 2 % of pixels off by more
    than 60). ``STEWART_PIN_UPDATE_SCREENSHOT=1 pytest -k readme_picture`` rewrites the picture.
    """
    from PIL import Image

    ctx = browser.new_context(viewport={"width": 1200, "height": 800})
    pg = ctx.new_page()
    pg.goto((main_job_report / "report.html").as_uri() + "?t=4")
    pg.wait_for_function("window.stewartReady === true", timeout=60000)
    pg.wait_for_timeout(500)
    shot = pg.screenshot()
    ctx.close()
    if os.environ.get("STEWART_PIN_UPDATE_SCREENSHOT") == "1":
        README_SHOT.write_bytes(shot)
    assert README_SHOT.exists(), "run STEWART_PIN_UPDATE_SCREENSHOT=1 pytest -k readme_picture"
    new, old = _pixels(shot), np.asarray(Image.open(README_SHOT).convert("RGB")).astype(int)
    assert new.shape == old.shape
    diff = np.abs(new - old)
    assert diff.mean() < 3 and np.mean(diff.max(axis=2) > 60) < 0.02, (
        f"the README picture no longer shows this page (mean diff {diff.mean():.2f}); "
        "rerun with STEWART_PIN_UPDATE_SCREENSHOT=1 and commit docs/figures/comparison.png"
    )
    readme = (README_SHOT.parents[2] / "README.md").read_text(encoding="utf-8")
    assert "](docs/figures/comparison.png)" in readme
