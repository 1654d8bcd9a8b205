"""Meshcat animations: offline, self-contained HTML export and a live viewer.

The exported page holds meshcat's viewer script and every scene command inline
(msgpack, base64), makes no network request and needs no server. It is
generic: any URDF with a Pinocchio-loadable tree and a configuration trajectory
exports (:class:`RobotTrajectory`); simulation results of the Stewart platform
export with the full closed chain drawn from the project's own kinematics.

The page accepts a time in its address (``page.html?t=5``), exposes
``window.stewartSeek(t)``, ``window.stewartWorldPosition(path)`` and sets
``window.stewartReady`` once every command is loaded, so browser tests can
compare frames deterministically.
"""

from __future__ import annotations

import base64
import io
import math
import os
import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stewart_pin.atomic import atomic_write
from stewart_pin.errors import InputError, StewartError, URDFError, WorkspaceError, as_finite_array
from stewart_pin.model.urdf_loader import read_urdf_text, resolve_mesh_path
from stewart_pin.simulation.results import SimulationResult

__all__ = ["RobotTrajectory", "VisualItem", "scene_items", "export_html", "ExportInfo", "LiveViewer", "ExportError"]


class ExportError(StewartError, RuntimeError):
    """The page cannot be built from what the installed meshcat ships (its viewer script, its messages)."""


_NS = uuid.UUID("6f1c7a52-0d1b-4b59-9a55-1c2d3e4f5a6b")
_DEFAULT_RGBA = (0.7, 0.7, 0.72, 1.0)


@dataclass(frozen=True, eq=False)
class RobotTrajectory:
    """A configuration trajectory of any URDF robot (the generic input of :func:`export_html`).

    Attributes:
        urdf_path: The URDF file (meshes resolve inside its own package folder).
        t: Times [s], shape (n,), increasing.
        Q: Pinocchio configurations, shape (n, nq).
        name: Label in the page.
    """

    urdf_path: Path
    t: np.ndarray
    Q: np.ndarray
    name: str = "robot"


@dataclass(frozen=True, eq=False)
class VisualItem:
    """One visual of one link: geometry, material and its origin in the link frame."""

    link: str
    index: int
    geometry: Any
    rgba: tuple[float, float, float, float]
    origin: np.ndarray


@dataclass(frozen=True)
class ExportInfo:
    """What :func:`export_html` wrote."""

    path: Path
    size_bytes: int
    frames: int
    duration: float
    instances: tuple[str, ...]


def _rx90() -> np.ndarray:
    T = np.eye(4)
    T[1:3, 1:3] = [[0.0, -1.0], [1.0, 0.0]]
    return T


def scene_items(urdf_text: str, urdf_dir: Path | None, file: str = "<urdf>") -> list[VisualItem]:
    """Every visual of a URDF as meshcat geometry (meshes loaded by trimesh, resolved safely).

    Raises:
        UnsafeURDFError: A mesh outside the URDF's package folder, or a DOCTYPE.
        URDFError: A mesh that cannot be read.
    """
    import meshcat.geometry as mg
    import trimesh
    import yourdfpy

    read_urdf_text(urdf_text, file)  # refuses DOCTYPE / entities before any other parser sees it
    urdf = yourdfpy.URDF.load(io.BytesIO(urdf_text.encode("utf-8")), load_meshes=False, build_scene_graph=False)
    colours = {m.name: m.color.rgba for m in urdf.robot.materials if m.color is not None}
    items: list[VisualItem] = []
    for link in urdf.robot.links:
        for i, vis in enumerate(link.visuals):
            g = vis.geometry
            origin = np.array(vis.origin) if vis.origin is not None else np.eye(4)
            if g.box is not None:
                geom = mg.Box(list(map(float, g.box.size)))
            elif g.cylinder is not None:
                geom = mg.Cylinder(float(g.cylinder.length), float(g.cylinder.radius))
                origin = origin @ _rx90()  # meshcat cylinders run along y, URDF's along z
            elif g.sphere is not None:
                geom = mg.Sphere(float(g.sphere.radius))
            elif g.mesh is not None:
                if urdf_dir is None:
                    raise URDFError(file, f"link {link.name!r}", "a mesh needs the URDF's folder to resolve")
                path = resolve_mesh_path(g.mesh.filename, urdf_dir, file)
                try:
                    mesh: Any = trimesh.load(str(path), force="mesh")
                except Exception as exc:
                    raise URDFError(file, f"mesh {g.mesh.filename!r}", f"cannot be read: {exc}") from exc
                v = np.asarray(mesh.vertices, dtype=np.float64)
                if g.mesh.scale is not None:
                    v = v * np.broadcast_to(np.asarray(g.mesh.scale, dtype=float), (3,))
                geom = mg.TriangularMeshGeometry(v.astype(np.float32), np.asarray(mesh.faces, dtype=np.uint32))
            else:
                continue
            rgba = _DEFAULT_RGBA
            mat = vis.material
            if mat is not None:
                if mat.color is not None:
                    rgba = tuple(float(c) for c in mat.color.rgba)  # type: ignore[assignment]
                elif mat.name in colours:
                    rgba = tuple(float(c) for c in colours[mat.name])  # type: ignore[assignment]
            items.append(VisualItem(link.name, i, geom, rgba, origin))  # type: ignore[arg-type]
    return items


def _hex(rgba: tuple[float, ...]) -> int:
    r, g, b = (int(round(255 * min(max(c, 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _error_colour(err_m: float, full_scale: float = 0.005) -> tuple[float, float, float, float]:
    """Green (0) through yellow to red (>= ``full_scale``)."""
    x = min(max(err_m / full_scale, 0.0), 1.0)
    return (min(1.0, 2 * x), min(1.0, 2 * (1 - x)), 0.1, 1.0)


class _Instance:
    """One robot drawn in the page: its visuals, link poses per frame, an offset."""

    def __init__(
        self,
        name: str,
        items: list[VisualItem],
        poses: dict[str, np.ndarray],
        offset: np.ndarray,
        opacity: float = 1.0,
        recolour: Mapping[str, tuple[float, ...]] | None = None,
    ) -> None:
        self.name, self.items, self.poses, self.offset = name, items, poses, offset
        self.opacity = opacity
        self.recolour = dict(recolour or {})


def _commands(instances: list[_Instance], fps: float, n_frames: int, camera: np.ndarray) -> list[dict[str, Any]]:
    import meshcat.geometry as mg
    from meshcat.animation import Animation, AnimationClip, AnimationTrack
    from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform
    from meshcat.path import Path as MPath

    cmds: list[dict[str, Any]] = []
    anim = Animation(default_framerate=fps)
    for inst in instances:
        for it in inst.items:
            path = MPath(("meshcat", inst.name, it.link, f"visual{it.index}"))
            rgba = inst.recolour.get(it.link, it.rgba)
            opacity = float(rgba[3]) * inst.opacity
            material = mg.MeshPhongMaterial(color=_hex(rgba), opacity=opacity, transparent=opacity < 1.0)
            it.geometry.uuid = str(uuid.uuid5(_NS, f"{path.lower()}/geometry"))
            material.uuid = str(uuid.uuid5(_NS, f"{path.lower()}/material"))
            obj = SetObject(it.geometry, material, path)
            low = obj.lower()
            low["object"]["object"]["uuid"] = str(uuid.uuid5(_NS, f"{path.lower()}/object"))
            cmds.append(low)
            cmds.append(SetTransform(it.origin, path).lower())
        for link, T in inst.poses.items():
            path = MPath(("meshcat", inst.name, link))
            first = T[0].copy()
            first[:3, 3] += inst.offset
            cmds.append(SetTransform(first, path).lower())
            pos = T[:, :3, 3] + inst.offset
            quat = _quaternions(T[:, :3, :3])  # x, y, z, w (three.js order)
            # tracks given whole (meshcat's set_property inserts frame by frame, with a bisection each)
            tracks = {
                "position": AnimationTrack("position", "vector3", list(range(n_frames)), pos.tolist()),
                "quaternion": AnimationTrack("quaternion", "quaternion", list(range(n_frames)), quat.tolist()),
            }
            anim.clips[path] = AnimationClip(tracks=tracks, fps=fps)
    cmds.append(SetProperty("position", camera.tolist(), MPath(("Cameras", "default", "rotated", "<object>"))).lower())
    cmds.append(SetAnimation(anim, play=False, repetitions=1).lower())
    return cmds


def _quaternions(R: np.ndarray) -> np.ndarray:
    """Unit quaternions ``[x, y, z, w]`` of rotation matrices, shape (n, 4) (sign-continuous)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(R).as_quat()
    for k in range(1, len(q)):
        if np.dot(q[k], q[k - 1]) < 0:
            q[k] = -q[k]
    return q


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; font-family: sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#sp-bar {{ position: absolute; left: 8px; bottom: 8px; background: rgba(255,255,255,0.85); padding: 6px 10px;
  border-radius: 4px; font-size: 13px; }}
#sp-bar input[type=range] {{ width: 40vw; vertical-align: middle; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="sp-bar"><b>{title}</b> &nbsp; {legend}<br>
<button id="sp-play">pause</button> <input id="sp-slider" type="range" min="0" max="{duration}" step="0.001" value="0">
<span id="sp-time">t = 0.00 s</span></div>
<script>
{viewer_js}
</script>
<script>
(function () {{
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  var DATA = {data};
  function decode(s) {{
    var bin = atob(s); var a = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) a[i] = bin.charCodeAt(i);
    return a;
  }}
  for (var i = 0; i < DATA.length; i++) viewer.handle_command_bytearray(decode(DATA[i]));
  var anim = viewer.animator; anim.play(); anim.pause();
  var duration = {duration};
  var readout = document.getElementById("sp-time"), slider = document.getElementById("sp-slider");
  var button = document.getElementById("sp-play");
  var t = 0, playing = false, last = null;
  function seek(x) {{
    t = Math.max(0, Math.min(duration, x));
    anim.seek(t); anim.display_progress(t);
    readout.textContent = "t = " + t.toFixed(2) + " s"; slider.value = t;
  }}
  window.stewartSeek = seek;
  window.stewartDuration = duration;
  window.stewartWorldPosition = function (path) {{
    // position of a scene node in meshcat's z-up world (the "/meshcat" frame), read from three.js
    var node = viewer.scene_tree.find(path.split("/").filter(function (x) {{ return x.length > 0; }}));
    var root = viewer.scene_tree.find(["meshcat"]).object;
    root.updateMatrixWorld(true); node.object.updateMatrixWorld(true);
    var m = new MeshCat.THREE.Matrix4().copy(root.matrixWorld).invert().multiply(node.object.matrixWorld);
    var e = m.elements; return [e[12], e[13], e[14]];
  }};
  function tick(now) {{
    if (playing) {{ if (last !== null) seek((t + (now - last) / 1000) % duration); last = now; }} else {{ last = null; }}
    requestAnimationFrame(tick);
  }}
  button.onclick = function () {{ playing = !playing; button.textContent = playing ? "pause" : "play"; }};
  slider.oninput = function () {{ playing = false; button.textContent = "play"; seek(parseFloat(slider.value)); }};
  var t0 = parseFloat(new URLSearchParams(window.location.search).get("t"));
  if (isNaN(t0)) {{ playing = true; }} else {{ seek(t0); button.textContent = "play"; }}
  requestAnimationFrame(tick);
  window.stewartReady = true;
}})();
</script>
</body></html>
"""


def _page(cmds: list[dict[str, Any]], duration: float, title: str, legend: str) -> bytes:
    import html

    import meshcat
    import msgpack
    import umsgpack

    js_path = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"
    viewer_js = js_path.read_text(encoding="utf-8")
    if "</script" in viewer_js.lower():
        raise ExportError("meshcat's viewer script contains </script>; it cannot be inlined")

    def ext(obj: Any) -> Any:  # meshcat packs binary buffers (mesh vertices) as umsgpack extension types
        if isinstance(obj, umsgpack.Ext):
            return msgpack.ExtType(obj.type, obj.data)
        raise ExportError(f"a meshcat message holds a {type(obj).__name__}, which cannot be packed")

    # msgpack's compiled packer (the keyframes are ~10^5 small objects); floats in single precision
    blobs = [base64.b64encode(msgpack.packb(c, use_single_float=True, default=ext)).decode("ascii") for c in cmds]
    data = "[" + ",".join(f'"{b}"' for b in blobs) + "]"
    return _PAGE.format(
        title=html.escape(title), legend=legend, viewer_js=viewer_js, data=data, duration=f"{duration:.6f}"
    ).encode("utf-8")


def _frame_times(t_end: float, fps: float) -> np.ndarray:
    n = int(math.floor(t_end * fps + 1e-9)) + 1
    return np.arange(n) / fps


def _interp(t: np.ndarray, x: np.ndarray, tf: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(tf, t, x[:, j]) for j in range(x.shape[1])])


def _link_poses(model: Any, links: list[str], Qs: np.ndarray) -> dict[str, np.ndarray]:
    import pinocchio as pin

    data = model.createData()
    fids = {}
    for link in links:
        fid = model.getFrameId(link)
        if fid >= model.nframes:
            raise URDFError("<model>", f"link {link!r}", "has no frame in the Pinocchio model")
        fids[link] = fid
    out = {link: np.empty((len(Qs), 4, 4)) for link in links}
    for k, Q in enumerate(Qs):
        pin.framesForwardKinematics(model, data, Q)
        for link, fid in fids.items():
            out[link][k] = data.oMf[fid].homogeneous
    return out


def _stewart_instances(
    results: dict[str, SimulationResult], platform: Any, fps: float, ghost: bool, leg_colour: bool
) -> tuple[list[_Instance], np.ndarray]:
    desc = platform.description
    urdf_dir = platform.urdf_path.parent if platform.urdf_path is not None else None
    items = scene_items(desc.text, urdf_dir, desc.file)
    t_end = min(float(r.t[-1]) for r in results.values())
    tf = _frame_times(t_end, fps)
    links = sorted({it.link for it in items})
    platform_links = {desc.platform_link} | {it.link for it in items if it.link == "payload"}
    kin = platform.kinematics
    instances: list[_Instance] = []
    for i, (name, r) in enumerate(results.items()):
        for label, arr in (("q", r.q), ("q_ref", r.q_ref)):
            arr = as_finite_array(arr, f"{name}.{label}", (len(r.t), 6))
        q = _interp(r.t, r.q, tf)
        ok = kin.workspace_mask(q)
        if not np.all(ok):
            k = int(np.argmin(ok))
            raise WorkspaceError(f"{name}: pose at t = {tf[k]:.3f} s lies outside the workspace")
        Qs = np.array([platform.configuration(qk) for qk in q])
        offset = np.array([0.0, 3.0 * (i - (len(results) - 1) / 2), 0.0])  # centred on the origin
        recolour = {}
        if leg_colour:
            err = np.sqrt(np.mean((r.l - r.l_ref)[r.t >= min(1.0, t_end / 2)] ** 2, axis=0))
            for leg in desc.legs:
                k = desc.legs.index(leg)
                recolour[leg.prismatic.child] = _error_colour(float(err[k]))
        instances.append(_Instance(name, items, _link_poses(platform.model, links, Qs), offset, recolour=recolour))
        if ghost:
            qr = _interp(r.t, r.q_ref, tf)
            Qr = np.array([platform.configuration(qk) for qk in qr])
            ghost_items = [it for it in items if it.link in platform_links]
            poses = _link_poses(platform.model, sorted(platform_links), Qr)
            instances.append(_Instance(f"{name}-reference", ghost_items, poses, offset, opacity=0.25))
    return instances, tf


def _stewart_camera(n: int) -> np.ndarray:
    """Camera position in meshcat's "rotated" camera frame, framing ``n`` platforms side by side."""
    return np.array([4.5 + 1.3 * (n - 1), 2.2 + 0.4 * (n - 1), 0.0])


def export_html(
    source: SimulationResult | Mapping[str, SimulationResult] | RobotTrajectory,
    path: str | os.PathLike[str],
    fps: float = 30.0,
    *,
    platform: Any = None,
    ghost: bool = True,
    leg_colour: bool = True,
    title: str | None = None,
) -> ExportInfo:
    """Write a self-contained HTML animation.

    Args:
        source: One simulation result, several (drawn side by side, 3 m apart
            along y and centred on the origin, in the given order), or a generic
            :class:`RobotTrajectory`.
        path: Output file; an existing file is replaced atomically.
        fps: Frames per second of the animation.
        platform: The :class:`~stewart_pin.StewartPlatform` the results were
            simulated on (default: the packaged reference platform).
        ghost: Draw the reference pose as a transparent platform.
        leg_colour: Colour each rod by its RMS tracking error (green 0 to red 5 mm).
        title: Page title.

    Raises:
        InputError: Bad shapes, NaN or inf in the trajectory, bad fps.
        WorkspaceError: A pose outside the workspace.
        UnsafeURDFError: A mesh outside the URDF's package folder.
    """
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 1 <= fps <= 240):
        raise InputError("fps", f"must lie in [1, 240], got {fps!r}")
    dest = Path(path)
    if isinstance(source, RobotTrajectory):
        import pinocchio as pin

        t = as_finite_array(source.t, "t", (-1,))
        urdf_path = Path(source.urdf_path)
        text = urdf_path.read_text(encoding="utf-8")
        items = scene_items(text, urdf_path.parent, str(urdf_path))
        model = pin.buildModelFromUrdf(str(urdf_path))
        Q = as_finite_array(source.Q, "Q", (t.shape[0], model.nq))
        if t.shape[0] < 2 or np.any(np.diff(t) <= 0):
            raise InputError("t", "needs at least two increasing times")
        tf = _frame_times(float(t[-1] - t[0]), fps)
        Qf = _interp(t - t[0], Q, tf)
        links = sorted({it.link for it in items})
        instances = [_Instance(source.name, items, _link_poses(model, links, Qf), np.zeros(3))]
        camera = np.array([2.0, 1.5, 2.0])
        names: tuple[str, ...] = (source.name,)
    else:
        results = {"run": source} if isinstance(source, SimulationResult) else dict(source)
        if not results:
            raise InputError("source", "no results to export")
        if platform is None:
            from stewart_pin import StewartPlatform

            platform = StewartPlatform.from_urdf()
        instances, tf = _stewart_instances(results, platform, fps, ghost, leg_colour)
        camera = _stewart_camera(len(results))
        names = tuple(results)
    legend = " | ".join(f"{i + 1}: {n}" for i, n in enumerate(names)) if len(names) > 1 else ""
    cmds = _commands(instances, fps, len(tf), camera)
    page = _page(cmds, float(tf[-1]), title or f"stewart-pin: {', '.join(names)}", legend)
    atomic_write(dest, page)
    return ExportInfo(dest, len(page), len(tf), float(tf[-1]), names)


class LiveViewer:
    """Meshcat's own server on loopback for interactive viewing, started on request, stopped on exit.

    Use as a context manager::

        with LiveViewer(results) as v:
            print(v.url)
            v.wait(30.0)

    Args:
        source: As for :func:`export_html`.
        fps: Animation frame rate.
        platform: As for :func:`export_html`.
    """

    def __init__(self, source: Any, fps: float = 30.0, *, platform: Any = None) -> None:
        """Nothing starts until ``__enter__``."""
        self.source, self.fps, self.platform = source, fps, platform
        self.visualizer: Any = None
        self.url: str | None = None

    def __enter__(self) -> LiveViewer:
        """Start ``meshcat-server`` (a subprocess bound to 127.0.0.1) and send the scene."""
        import contextlib

        import meshcat

        results = {"run": self.source} if isinstance(self.source, SimulationResult) else dict(self.source)
        platform = self.platform
        if platform is None:
            from stewart_pin import StewartPlatform

            platform = StewartPlatform.from_urdf()
        instances, tf = _stewart_instances(results, platform, self.fps, True, True)
        with contextlib.redirect_stdout(io.StringIO()):
            self.visualizer = meshcat.Visualizer()
        self.url = self.visualizer.url()
        for cmd in _commands(instances, self.fps, len(tf), _stewart_camera(len(results))):
            self.visualizer.window.send(_Lowered(cmd))
        return self

    def wait(self, seconds: float) -> None:
        """Keep the server up for ``seconds`` (Ctrl-C ends it early)."""
        import time

        try:
            time.sleep(seconds)
        except KeyboardInterrupt:
            pass

    def __exit__(self, *exc: object) -> None:
        """Stop the server subprocess."""
        proc = getattr(self.visualizer.window, "server_proc", None) if self.visualizer is not None else None
        if proc is not None:
            proc.kill()
            proc.wait(timeout=10)
        self.visualizer = None


class _Lowered:
    """A pre-lowered command for meshcat's ``window.send``."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data

    def lower(self) -> dict[str, Any]:
        return self.data
