"""The self-contained HTML page: the animated stage, its synchronised plot, and the report around them.

One design serves both outputs: :func:`~stewart_pin.analysis.animation.export_html`
writes a page that is only the stage and the plot; the comparison's
``report.html`` (:mod:`stewart_pin.analysis.report`) puts a header, the table,
the figures and the scenario around the same stage. Everything is inline
(meshcat's viewer script, the scene commands as base64 msgpack, the plot data as
JSON, the figures as base64 PNG): the page opens from ``file://`` with no
network and no server.

The page's test hooks: ``page.html?t=5`` opens paused at 5 s;
``window.stewartSeek(t)``, ``window.stewartTime()``,
``window.stewartWorldPosition(path)`` (a node's position in meshcat's z-up
world frame) and ``window.stewartReady`` (set once every command is loaded).
The plot's cursor is ``#sp-cursor`` (attribute ``data-t``); the plot's time
axis runs from ``data-x0`` to ``data-x1`` of ``#sp-plot-svg``.
"""

from __future__ import annotations

import base64
import html
import json
import re
from pathlib import Path
from typing import Any

import meshcat
import msgpack
import numpy as np
import umsgpack

from stewart_pin.errors import StewartError

__all__ = ["Stage", "render_page", "escape", "ExportError"]


def escape(text: object) -> str:
    """HTML-escape any text that goes into the page (names, titles, captions)."""
    return html.escape(str(text), quote=True)


class Stage:
    """The animated part of a page: scene commands, moving nodes, duration and the overlay (labels, colours, plot).

    Args:
        cmds: Lowered meshcat commands (objects, first poses).
        tracks: ``(path, positions (n, 3), quaternions (n, 4))`` per moving node, one row per frame.
        duration: Animation length [s].
        overlay: JSON-ready data for the page script (``fps`` and ``frames`` among it; see
            :func:`stewart_pin.analysis.animation.stewart_stage`).
    """

    def __init__(self, cmds: list[dict[str, Any]], tracks: list[Any], duration: float, overlay: dict[str, Any]) -> None:
        """Hold the parts; nothing is packed until :func:`render_page`."""
        self.cmds, self.tracks, self.duration, self.overlay = cmds, tracks, duration, overlay


class ExportError(StewartError, RuntimeError):
    """The page cannot be built from what the installed meshcat ships (its viewer script, its messages)."""


def _viewer_script() -> str:
    js_path = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"
    viewer_js = js_path.read_text(encoding="utf-8")
    if "</script" in viewer_js.lower():
        raise ExportError("meshcat's viewer script contains </script>; it cannot be inlined")
    return viewer_js


def _packed(cmds: list[dict[str, Any]]) -> str:
    def ext(obj: Any) -> Any:  # meshcat packs binary buffers (mesh vertices) as umsgpack extension types
        if isinstance(obj, umsgpack.Ext):
            return msgpack.ExtType(obj.type, obj.data)
        raise ExportError(f"a meshcat message holds a {type(obj).__name__}, which cannot be packed")

    # msgpack's compiled packer (the keyframes are ~10^5 small objects); floats in single precision
    blobs = [base64.b64encode(msgpack.packb(c, use_single_float=True, default=ext)).decode("ascii") for c in cmds]
    return "[" + ",".join(f'"{b}"' for b in blobs) + "]"


def _packed_tracks(tracks: list[Any]) -> str:
    """The tracks as JSON ``[[path, base64 float32 positions, base64 float32 quaternions], ...]``.

    Single precision as the rest of the scene; about a third of meshcat's own keyframe messages,
    which spell out ``{"time": k, "value": [...]}`` per frame.
    """

    def b64(a: Any) -> str:
        return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")

    return _json([[path, b64(pos), b64(quat)] for path, pos, quat in tracks])


def _json(obj: Any) -> str:
    """JSON safe inside a ``<script>``: every ``<`` escaped (``\\u003c``), so no text in it can close or open a tag."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")


_CSS = """
body { margin: 0; font-family: system-ui, sans-serif; color: #222; background: #fafafa; }
#sp-head { padding: 8px 14px 4px; }
#sp-head h1 { font-size: 18px; margin: 0 0 2px; }
#sp-head .sub { font-size: 13px; color: #555; }
#sp-stage { position: relative; height: 56vh; min-height: 320px; background: #fff; border-top: 1px solid #ddd; }
#meshcat-pane { position: absolute; inset: 0; overflow: hidden; }
#sp-labels { position: absolute; inset: 0; pointer-events: none; overflow: hidden; }
.sp-label { position: absolute; transform: translate(-50%, -100%); background: rgba(255,255,255,0.9);
  border: 2px solid; border-radius: 4px; padding: 1px 6px; font-size: 12px; white-space: nowrap; }
#sp-bar { position: absolute; left: 8px; bottom: 8px; background: rgba(255,255,255,0.9); padding: 5px 9px;
  border-radius: 4px; font-size: 13px; }
#sp-bar input[type=range] { width: 34vw; vertical-align: middle; }
#sp-scale { position: absolute; right: 8px; bottom: 8px; background: rgba(255,255,255,0.9); padding: 5px 9px;
  border-radius: 4px; font-size: 12px; }
#sp-scale .bar { height: 10px; width: 180px; margin: 3px 0 1px; }
#sp-scale .ticks { display: flex; justify-content: space-between; width: 180px; font-size: 11px; }
#sp-plot { background: #fff; border-top: 1px solid #ddd; padding: 2px 8px 6px; }
#sp-plot-svg { width: 100%; height: 27vh; min-height: 200px; display: block; cursor: crosshair; }
#sp-plot .ctl { font-size: 12px; }
main.sp-report { padding: 4px 14px 30px; max-width: 1200px; }
main.sp-report table { border-collapse: collapse; font-size: 13px; }
main.sp-report th, main.sp-report td { border: 1px solid #ccc; padding: 3px 7px; text-align: right; }
main.sp-report th:first-child, main.sp-report td:first-child { text-align: left; }
main.sp-report figure { margin: 14px 0; }
main.sp-report figure img { max-width: 100%; border: 1px solid #ddd; background: #fff; }
main.sp-report figcaption { font-size: 13px; color: #444; }
main.sp-report pre { background: #f0f0f0; padding: 8px; font-size: 12px; overflow-x: auto; }
.swatch { display: inline-block; width: 10px; height: 10px; border-radius: 2px; margin-right: 4px; }
"""

_STAGE_HTML = """
<section id="sp-stage">
<div id="meshcat-pane"></div>
<div id="sp-labels"></div>
<div id="sp-bar"><button id="sp-play">pause</button>
<input id="sp-slider" type="range" min="0" max="{duration}" step="0.001" value="0">
<span id="sp-time">t = 0.00 s</span></div>
<div id="sp-scale"{hidden}>rod colour: instantaneous leg error |l - l_d|
<div class="bar" style="background: linear-gradient(to right, {gradient})"></div>
<div class="ticks">{ticks}</div></div>
</section>
<section id="sp-plot"{hidden}>
<span class="ctl">leg: <select id="sp-leg"><option value="-1">worst of six</option>{leg_options}</select>
&nbsp; click the plot to seek</span>
<svg id="sp-plot-svg" xmlns="http://www.w3.org/2000/svg"></svg>
</section>
"""

# The page script. It only reads OV (the overlay) and the scene; every number it shows comes from OV.
_STAGE_JS = r"""
(function () {
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  var THREE = MeshCat.THREE;
  var DATA = __DATA__;
  var OV = __OVERLAY__;
  function decode(s) {
    var bin = atob(s); var a = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) a[i] = bin.charCodeAt(i);
    return a;
  }
  for (var i = 0; i < DATA.length; i++) viewer.handle_command_bytearray(decode(DATA[i]));
  // the animation: meshcat's set_animation command, built here from packed float32 tracks
  function floats(s) { var b = decode(s); return new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4); }
  var animations = __TRACKS__.map(function (tr) {
    var p = floats(tr[1]), q = floats(tr[2]), n = p.length / 3, pk = new Array(n), qk = new Array(n);
    for (var k = 0; k < n; k++) {
      pk[k] = { time: k, value: [p[3 * k], p[3 * k + 1], p[3 * k + 2]] };
      qk[k] = { time: k, value: [q[4 * k], q[4 * k + 1], q[4 * k + 2], q[4 * k + 3]] };
    }
    return { path: tr[0], clip: { fps: OV.fps, name: "default", tracks: [
      { name: ".position", type: "vector3", keys: pk }, { name: ".quaternion", type: "quaternion", keys: qk }] } };
  });
  viewer.handle_command({ type: "set_animation", animations: animations, options: { play: false, repetitions: 1 }, path: "" });
  var anim = viewer.animator; anim.play(); anim.pause();
  var duration = OV.duration, fps = OV.fps, nFrames = OV.frames;
  function node(path) {
    return viewer.scene_tree.find(path.split("/").filter(function (x) { return x.length > 0; })).object;
  }
  var root = node("meshcat");
  function worldPosition(path) {  // a node's position in meshcat's z-up world (the "/meshcat" frame)
    root.updateMatrixWorld(true); var o = node(path); o.updateMatrixWorld(true);
    var m = new THREE.Matrix4().copy(root.matrixWorld).invert().multiply(o.matrixWorld);
    var e = m.elements; return [e[12], e[13], e[14]];
  }
  window.stewartWorldPosition = worldPosition;

  // ---- the 3D pane is the stage's size, not the window's (meshcat's default)
  var pane = document.getElementById("meshcat-pane");
  var setPaneSize = viewer.set_3d_pane_size.bind(viewer);
  viewer.set_3d_pane_size = function () { setPaneSize(pane.clientWidth, pane.clientHeight); };
  viewer.set_3d_pane_size();

  // ---- camera: frame every platform at load, orbit about their centre
  function frameCamera() {
    root.updateMatrixWorld(true);
    var box = new THREE.Box3().setFromObject(root);
    var c = box.getCenter(new THREE.Vector3()), size = box.getSize(new THREE.Vector3());
    var cam = viewer.camera, aspect = cam.aspect;
    cam.fov = 40; cam.updateProjectionMatrix();  // a longer lens: platforms side by side keep their sizes
    var vfov = cam.fov * Math.PI / 180, hfov = 2 * Math.atan(Math.tan(vfov / 2) * aspect);
    var dir = new THREE.Vector3(1.0, 0.36, 0.0).normalize();  // in front of the row, a little above
    var across = Math.hypot(size.z * dir.x, size.x * dir.z);     // width of the row seen from dir
    var d = 1.05 * Math.max(size.y / 2 / Math.tan(vfov / 2), across / 2 / Math.tan(hfov / 2)) + size.x / 2;
    var eye = c.clone().add(dir.multiplyScalar(d));
    cam.position.copy(cam.parent.worldToLocal(eye));
    viewer.controls.target.copy(cam.parent.worldToLocal(c.clone()));
    viewer.controls.update(); viewer.set_dirty();
  }
  frameCamera();

  // ---- labels above each platform
  var layer = document.getElementById("sp-labels");
  var labels = OV.runs.map(function (r) {
    var d = document.createElement("div"); d.className = "sp-label"; d.style.borderColor = r.colour;
    var b = document.createElement("b"); b.textContent = r.name; d.appendChild(b);
    d.appendChild(document.createElement("br"));
    d.appendChild(document.createTextNode(r.label));
    d.setAttribute("data-run", r.name);
    layer.appendChild(d); return d;
  });
  function placeLabels() {
    var w = layer.clientWidth, h = layer.clientHeight;
    root.updateMatrixWorld(true);
    OV.runs.forEach(function (r, i) {
      var p = worldPosition(r.node);
      var v = new THREE.Vector3(p[0], p[1], p[2] + OV.label_height).applyMatrix4(root.matrixWorld);
      v.project(viewer.camera);
      labels[i].style.left = ((v.x + 1) / 2 * w).toFixed(1) + "px";
      labels[i].style.top = ((1 - v.y) / 2 * h).toFixed(1) + "px";
    });
  }

  // ---- rod colours, frame by frame
  var rods = OV.runs.map(function (r) { return r.rods.map(node); });
  function colourRods(k) {
    OV.runs.forEach(function (r, i) {
      rods[i].forEach(function (o, j) {
        var c = r.rod_colours[j][k];
        o.traverse(function (m) { if (m.material) m.material.color.setHex(c); });
      });
    });
  }

  // ---- the plot: leg error (log) and valve command against time, a cursor, click to seek
  var svg = document.getElementById("sp-plot-svg"), NS = "http://www.w3.org/2000/svg";
  var legSel = document.getElementById("sp-leg");
  var cursor = null, X0 = 58, X1 = 0;
  function el(name, attrs, parent) {
    var e = document.createElementNS(NS, name);
    for (var k in attrs) e.setAttribute(k, attrs[k]);
    (parent || svg).appendChild(e); return e;
  }
  function series(r, key, leg) {
    var n = r[key][0].length, out = new Array(n);
    for (var k = 0; k < n; k++) {
      if (leg >= 0) { out[k] = r[key][leg][k]; continue; }
      var best = 0, arg = 0;
      for (var j = 0; j < 6; j++) { var a = Math.abs(r.e_mm[j][k]); if (a > best) { best = a; arg = j; } }
      out[k] = key === "e_mm" ? best : r[key][arg][k];  // worst leg: its error and its own command
    }
    return out;
  }
  function drawPlot() {
    while (svg.firstChild) svg.removeChild(svg.firstChild);
    if (!OV.runs.length) return;  // a generic robot: nothing to plot
    var W = svg.clientWidth, H = svg.clientHeight, leg = parseInt(legSel.value, 10);
    X1 = W - 12; svg.setAttribute("data-x0", X0); svg.setAttribute("data-x1", X1);
    var xs = function (t) { return X0 + (X1 - X0) * t / duration; };
    var gap = 22, h1 = (H - 3 * gap) * 0.55, h2 = (H - 3 * gap) * 0.45;
    var panels = [
      { key: "e_mm", top: gap / 2, h: h1, log: true,
        title: (leg >= 0 ? "|e" + (leg + 1) + "|" : "worst |e_i|") + " = |l - l_d| [mm] (log)" },
      { key: "u", top: gap * 1.5 + h1, h: h2, log: false,
        title: (leg >= 0 ? "u" + (leg + 1) : "u of the worst leg") + " [V]" }
    ];
    panels.forEach(function (P) {
      var all = OV.runs.map(function (r) { return series(r, P.key, leg); });
      var lo = Infinity, hi = -Infinity;
      all.forEach(function (s) { s.forEach(function (v) {
        if (P.log) { if (v > 0) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
        else { lo = Math.min(lo, v); hi = Math.max(hi, v); } }); });
      if (!isFinite(lo)) { lo = P.log ? 1e-3 : -1; hi = P.log ? 1 : 1; }
      if (P.log) { lo = Math.pow(10, Math.floor(Math.log10(Math.max(lo, hi * 1e-3)))); hi = Math.pow(10, Math.ceil(Math.log10(hi))); }
      else { var m = Math.max(Math.abs(lo), Math.abs(hi), 1e-9); lo = -m; hi = m; }
      var f = P.log ? function (v) { return Math.log10(Math.max(v, lo)); } : function (v) { return v; };
      var flo = f(lo), fhi = f(hi);
      var ys = function (v) { return P.top + P.h - P.h * (f(v) - flo) / (fhi - flo || 1); };
      el("rect", { x: X0, y: P.top, width: X1 - X0, height: P.h, fill: "none", stroke: "#bbb" });
      var ticks = P.log ? [] : [lo, 0, hi];
      if (P.log) for (var e = Math.round(flo); e <= Math.round(fhi); e++) ticks.push(Math.pow(10, e));
      ticks.forEach(function (v) {
        var y = ys(v);
        el("line", { x1: X0, x2: X1, y1: y, y2: y, stroke: "#eee" });
        var tx = el("text", { x: X0 - 4, y: y + 4, "text-anchor": "end", "font-size": 10, fill: "#555" });
        tx.textContent = P.log ? String(+v.toPrecision(3)) : v.toFixed(1);
      });
      var tt = el("text", { x: X0 + 4, y: P.top + 12, "font-size": 11, fill: "#333" }); tt.textContent = P.title;
      all.forEach(function (s, i) {
        var d = "";
        for (var k = 0; k < s.length; k++) d += (k ? "L" : "M") + xs(k / fps).toFixed(1) + "," + ys(s[k]).toFixed(1);
        el("path", { d: d, fill: "none", stroke: OV.runs[i].colour, "stroke-width": 1.3, "data-run": OV.runs[i].name });
      });
    });
    for (var s = 0; s <= Math.floor(duration); s += Math.max(1, Math.round(duration / 10))) {
      var lab = el("text", { x: xs(s), y: H - 4, "text-anchor": "middle", "font-size": 10, fill: "#555" });
      lab.textContent = s + (s === 0 ? " s" : "");
    }
    var legendX = X1;
    OV.runs.slice().reverse().forEach(function (r) {
      var tx = el("text", { x: legendX, y: gap / 2 - 2, "text-anchor": "end", "font-size": 11, fill: r.colour });
      tx.textContent = r.name; legendX -= 9 + 7 * r.name.length;
    });
    cursor = el("line", { id: "sp-cursor", y1: 0, y2: H, stroke: "#000", "stroke-width": 1, "stroke-dasharray": "3,2" });
    moveCursor();
  }
  function moveCursor() {
    if (!cursor) return;
    var x = X0 + (X1 - X0) * t / duration;
    cursor.setAttribute("x1", x); cursor.setAttribute("x2", x); cursor.setAttribute("data-t", t);
  }

  // ---- time
  var readout = document.getElementById("sp-time"), slider = document.getElementById("sp-slider");
  var button = document.getElementById("sp-play");
  var t = 0, playing = false, last = null;
  function seek(x) {
    t = Math.max(0, Math.min(duration, x));
    anim.seek(t); anim.display_progress(t);
    colourRods(Math.min(nFrames - 1, Math.round(t * fps)));
    readout.textContent = "t = " + t.toFixed(2) + " s"; slider.value = t;
    moveCursor(); viewer.set_dirty();
  }
  window.stewartSeek = seek;
  window.stewartTime = function () { return t; };
  window.stewartDuration = duration;
  svg.addEventListener("click", function (ev) {
    var rect = svg.getBoundingClientRect();
    var x = (ev.clientX - rect.left - X0) / (X1 - X0);
    if (x < 0 || x > 1) return;
    playing = false; button.textContent = "play"; seek(x * duration);
  });
  legSel.onchange = drawPlot;
  window.addEventListener("resize", function () { drawPlot(); });
  function tick(now) {
    if (playing) { if (last !== null) seek((t + (now - last) / 1000) % duration); last = now; } else { last = null; }
    placeLabels();
    requestAnimationFrame(tick);
  }
  button.onclick = function () { playing = !playing; button.textContent = playing ? "pause" : "play"; };
  slider.oninput = function () { playing = false; button.textContent = "play"; seek(parseFloat(slider.value)); };
  drawPlot();
  var t0 = parseFloat(new URLSearchParams(window.location.search).get("t"));
  if (isNaN(t0)) { playing = true; seek(0); } else { seek(t0); button.textContent = "play"; }
  placeLabels();
  requestAnimationFrame(tick);
  window.stewartReady = true;
})();
"""

# Nothing may be fetched: inline scripts and styles, images from data: (figures) and blob: (meshcat's textures).
_CSP = "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data: blob:"

_NO_STAGE_JS = "window.stewartReady = true;"


def _stage_parts(stage: Stage) -> tuple[str, str]:
    """The stage's HTML and its script."""
    ov = stage.overlay
    stops = ov["scale"]["stops"]
    gradient = ", ".join(c for _, c in stops)
    shown = [f"{e * 1e3:g}" for e, _ in stops[:: max(1, (len(stops) - 1) // 2)]]
    ticks = "".join(f"<span>{v}{' mm' if i == len(shown) - 1 else ''}</span>" for i, v in enumerate(shown))
    legs = "".join(f'<option value="{i}">leg {i + 1}</option>' for i in range(6))
    hidden = "" if ov["runs"] else " hidden"  # a generic robot's page: no leg errors to colour or plot
    body = _STAGE_HTML.format(
        duration=f"{stage.duration:.6f}", gradient=gradient, ticks=ticks, leg_options=legs, hidden=hidden
    )
    js = substitute(
        _STAGE_JS,
        {"__DATA__": _packed(stage.cmds), "__OVERLAY__": _json(ov), "__TRACKS__": _packed_tracks(stage.tracks)},
    )
    return body, f"<script>\n{_viewer_script()}\n</script>\n<script>\n{js}\n</script>"


def substitute(template: str, values: dict[str, str]) -> str:
    """``template`` with each placeholder replaced once, in one pass.

    A value that holds a placeholder's text (a run or link named ``__TRACKS__``) is never itself substituted.
    """
    pattern = re.compile("|".join(re.escape(k) for k in values))
    return pattern.sub(lambda m: values[m.group(0)], template)


def render_page(title: str, subtitle: str = "", stage: Stage | None = None, after: str = "") -> bytes:
    """The whole page: a header, the stage and plot (if any), then ``after`` (trusted HTML built by the caller).

    ``title`` and ``subtitle`` are plain text (escaped here).
    """
    if stage is not None:
        body, scripts = _stage_parts(stage)
        if stage.overlay.get("all_stopped"):
            subtitle = "every run stopped before the end (each label says when); " + subtitle
    else:
        body, scripts = "", f"<script>{_NO_STAGE_JS}</script>"
    head = f'<header id="sp-head"><h1>{escape(title)}</h1><div class="sub">{escape(subtitle)}</div></header>'
    page = (
        '<!DOCTYPE html>\n<html lang="en">\n<head><meta charset="utf-8">'
        f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">'
        f"<title>{escape(title)}</title>\n<style>{_CSS}</style></head>\n<body>\n"
        f"{head}\n{body}\n{after}\n{scripts}\n</body></html>\n"
    )
    return page.encode("utf-8")
