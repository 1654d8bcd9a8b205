"""Meshcat animations: offline, self-contained HTML export and a live viewer.

The exported page (built by :mod:`stewart_pin.analysis.page`) holds meshcat's
viewer script and every scene command inline, makes no network request and
needs no server. It is generic: any URDF with a Pinocchio-loadable tree and a
configuration trajectory exports (:class:`RobotTrajectory`); simulation results
of the Stewart platform export with the full closed chain drawn from the
project's own kinematics, a label per run, rods coloured by the instantaneous
leg error, the reference pose as a ghost, deviations magnified on request
(:func:`magnified_poses`) and a plot of error and command synchronised with
the animation.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import subprocess
import sys
import tempfile
import time
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationClip, AnimationTrack
from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform
from meshcat.path import Path as MPath

from stewart_pin import StewartPlatform
from stewart_pin.atomic import atomic_write
from stewart_pin.errors import InputError, StewartError, URDFError, WorkspaceError, as_finite_array
from stewart_pin.lazy import lazy_module
from stewart_pin.model.arm import MountedArm
from stewart_pin.model.rotations import matrix_to_rpy, rpy_to_matrix
from stewart_pin.model.urdf_loader import read_floats, read_urdf_text, resolve_mesh_path
from stewart_pin.simulation.results import SimulationResult
from stewart_pin.simulation.trajectory import JointMotion

from .metrics import tracking_rms
from .names import safe_name
from .page import ExportError, Stage, render_page
from .palette import ERROR_SCALE_M, controller_colours, error_rgb, error_scale_stops

trimesh = lazy_module("trimesh")  # imported at its first use: a mesh to load (stewart_pin.lazy)

__all__ = [
    "RobotTrajectory",
    "VisualItem",
    "scene_items",
    "export_html",
    "stewart_stage",
    "check_frames",
    "MAX_FRAMES",
    "magnified_poses",
    "auto_magnification",
    "ExportInfo",
    "LiveViewer",
    "ExportError",
]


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


def _numbers(el: ET.Element | None, key: str, n: int, default: tuple[float, ...], file: str) -> tuple[float, ...]:
    """``n`` floats from attribute ``key`` of ``el`` (``default`` when absent), by the URDF loader's reader."""
    text = None if el is None else el.get(key)
    return read_floats(text, n, file, f"<{getattr(el, 'tag', '?')} {key}>", default)


def _origin(el: ET.Element | None, file: str) -> np.ndarray:
    """The 4x4 transform of a URDF ``<origin xyz rpy>`` (identity when absent)."""
    T = np.eye(4)
    T[:3, 3] = _numbers(el, "xyz", 3, (0.0, 0.0, 0.0), file)
    T[:3, :3] = rpy_to_matrix(np.array([_numbers(el, "rpy", 3, (0.0, 0.0, 0.0), file)]))[0]
    return T


def scene_items(urdf_text: str, urdf_dir: Path | None, file: str = "<urdf>") -> list[VisualItem]:
    """Every visual of a URDF as meshcat geometry (meshes loaded by trimesh, resolved safely).

    The visuals are read from the URDF's XML by the package's own safe parser (the tree
    itself is validated by yourdfpy when a platform is loaded from a file); trimesh is
    imported only for a mesh.

    Raises:
        UnsafeURDFError: A mesh outside the URDF's package folder, or a DOCTYPE.
        URDFError: A mesh that cannot be read, or a malformed visual.
    """
    root = read_urdf_text(urdf_text, file)  # refuses DOCTYPE / entities before any other parser sees it
    colours = {}
    for m in root.findall("material"):
        c = m.find("color")
        if c is not None:
            colours[m.get("name", "")] = _numbers(c, "rgba", 4, _DEFAULT_RGBA, file)
    items: list[VisualItem] = []
    for link in root.findall("link"):
        for i, vis in enumerate(link.findall("visual")):
            g = vis.find("geometry")
            if g is None:
                continue
            origin = _origin(vis.find("origin"), file)
            box, cyl, sph, mesh_el = (g.find(tag) for tag in ("box", "cylinder", "sphere", "mesh"))
            if box is not None:
                geom = mg.Box(list(_numbers(box, "size", 3, (0.0, 0.0, 0.0), file)))
            elif cyl is not None:
                geom = mg.Cylinder(
                    _numbers(cyl, "length", 1, (0.0,), file)[0], _numbers(cyl, "radius", 1, (0.0,), file)[0]
                )
                origin = origin @ _rx90()  # meshcat cylinders run along y, URDF's along z
            elif sph is not None:
                geom = mg.Sphere(_numbers(sph, "radius", 1, (0.0,), file)[0])
            elif mesh_el is not None:
                filename = mesh_el.get("filename", "")
                if urdf_dir is None:
                    raise URDFError(file, f"link {link.get('name')!r}", "a mesh needs the URDF's folder to resolve")
                path = resolve_mesh_path(filename, urdf_dir, file)

                try:
                    mesh: Any = trimesh.load(str(path), force="mesh")
                except Exception as exc:
                    raise URDFError(file, f"mesh {filename!r}", f"cannot be read: {exc}") from exc
                v = np.asarray(mesh.vertices, dtype=np.float64)
                if mesh_el.get("scale") is not None:
                    v = v * np.asarray(_numbers(mesh_el, "scale", 3, (1.0, 1.0, 1.0), file))
                geom = mg.TriangularMeshGeometry(v.astype(np.float32), np.asarray(mesh.faces, dtype=np.uint32))
            else:
                continue
            rgba = _DEFAULT_RGBA
            mat = vis.find("material")
            if mat is not None:
                inline = mat.find("color")
                if inline is not None:
                    rgba = _numbers(inline, "rgba", 4, _DEFAULT_RGBA, file)
                elif mat.get("name", "") in colours:
                    rgba = colours[mat.get("name", "")]
            items.append(VisualItem(link.get("name", ""), i, geom, tuple(rgba), origin))  # type: ignore[arg-type]
    return items


def _hex(rgba: tuple[float, ...]) -> int:
    r, g, b = (int(round(255 * min(max(c, 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _hex_rows(rgb: np.ndarray) -> list[list[int]]:
    """:func:`_hex` of every colour of ``rgb`` (n, m, 3), one list per column ``j`` (each leg's colours over the frames).

    ``np.rint`` rounds half to even, as ``round`` does: the same integers as :func:`_hex`.
    """
    c = np.rint(255.0 * np.clip(rgb[..., :3], 0.0, 1.0)).astype(np.int64)
    return ((c[..., 0] << 16) | (c[..., 1] << 8) | c[..., 2]).T.tolist()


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


#: One animated node: its meshcat path, positions (n, 3) [m] and quaternions ``[x, y, z, w]`` (n, 4) per frame.
Track = tuple[str, np.ndarray, np.ndarray]


def _commands(instances: list[_Instance], camera: np.ndarray | None = None) -> tuple[list[dict[str, Any]], list[Track]]:
    """The scene as lowered meshcat commands (objects, first poses, the camera if given) and its moving nodes.

    A node whose pose never changes (the base) gets its first pose only, no track.
    """
    cmds: list[dict[str, Any]] = []
    tracks: list[Track] = []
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
            if np.ptp(T, axis=0).max() == 0.0:
                continue
            tracks.append((path.lower(), T[:, :3, 3] + inst.offset, _quaternions(T[:, :3, :3])))
    if camera is not None:  # the page frames its camera itself; the live viewer is told where to stand
        cmds.append(
            SetProperty("position", camera.tolist(), MPath(("Cameras", "default", "rotated", "<object>"))).lower()
        )
    return cmds, tracks


def _set_animation(tracks: list[Track], fps: float) -> dict[str, Any]:
    """Meshcat's ``set_animation`` command of the tracks (for the live viewer; the page builds it itself)."""
    anim = Animation(default_framerate=fps)
    for path, pos, quat in tracks:
        frames = list(range(len(pos)))
        clip = {
            "position": AnimationTrack("position", "vector3", frames, pos.tolist()),
            "quaternion": AnimationTrack("quaternion", "quaternion", frames, quat.tolist()),
        }
        anim.clips[_PathText(path)] = AnimationClip(tracks=clip, fps=fps)
    return SetAnimation(anim, play=False, repetitions=1).lower()


class _PathText(str):
    """A path already lowered, as meshcat's ``Animation`` wants an object with ``lower()``."""

    def lower(self) -> str:
        return str(self)


def _quaternions(R: np.ndarray) -> np.ndarray:
    """Unit quaternions ``[x, y, z, w]`` of rotation matrices, shape (n, 4) (sign-continuous)."""
    q = np.array([pin.Quaternion(Rk).coeffs() for Rk in R]).reshape(-1, 4)
    # q[k] is flipped when it points away from q[k-1] as already flipped: the signs multiply up
    turn = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0, -1.0, 1.0)
    q[1:] *= np.cumprod(turn)[:, None]
    return q


#: Most frames a page may have (20 minutes at 30 fps; each frame holds every moving node's pose).
MAX_FRAMES = 36_000


def check_frames(t_end: float, fps: float) -> None:
    """Refuse, before any drawing (or, from the CLI, any run), a page of more than :data:`MAX_FRAMES` frames."""
    n = t_end * fps + 1
    if not math.isfinite(n) or n > MAX_FRAMES:
        raise InputError("fps", f"{t_end:g} s at {fps:g} fps is {n:.3g} frames; a page may have at most {MAX_FRAMES}")


def _frame_times(t_end: float, fps: float) -> np.ndarray:
    check_frames(t_end, fps)
    n = int(math.floor(t_end * fps + 1e-9)) + 1
    return np.arange(n) / fps


def _interp(t: np.ndarray, x: np.ndarray, tf: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(tf, t, x[:, j]) for j in range(x.shape[1])])


def _link_poses(model: Any, links: list[str], Qs: np.ndarray) -> dict[str, np.ndarray]:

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


def magnified_poses(q: np.ndarray, q_ref: np.ndarray, magnify: float) -> np.ndarray:
    """Poses drawn with their deviation from the reference exaggerated ``magnify`` times.

    The deviation is a pose difference: translation ``p - p_d`` and the rotation
    ``R_d^T R`` as a rotation vector. Drawn: ``p_d + K (p - p_d)`` and
    ``R_d exp(K log(R_d^T R))``. ``K = 0`` gives the reference, ``K = 1`` the
    true pose.

    Args:
        q: True poses ``[x, y, z, roll, pitch, yaw]`` [m, rad], shape (n, 6).
        q_ref: Reference poses, shape (n, 6).
        magnify: ``K`` >= 0.

    Returns:
        Drawn poses, shape (n, 6).
    """
    q, q_ref = np.asarray(q, dtype=float), np.asarray(q_ref, dtype=float)
    if magnify == 1.0:
        return q.copy()
    out = np.empty_like(q)
    out[:, :3] = q_ref[:, :3] + magnify * (q[:, :3] - q_ref[:, :3])
    Rd = rpy_to_matrix(q_ref[:, 3:])
    dev = [
        pin.log3(Rk) for Rk in np.einsum("nji,njk->nik", Rd, rpy_to_matrix(q[:, 3:]))
    ]  # Rd^T R, as a rotation vector
    out[:, 3:] = matrix_to_rpy(Rd @ np.array([pin.exp3(magnify * w) for w in dev]).reshape(-1, 3, 3))
    return out


#: Largest deviation a comparison's page shows, by default [m]: the magnification makes the worst run's
#: leg error about this big on screen.
VISIBLE_ERROR_M = 0.05


def auto_magnification(results: Mapping[str, SimulationResult], visible: float = VISIBLE_ERROR_M) -> float:
    """The magnification of a page: the largest of 1, 2, 5 x 10^n with ``K e <= visible`` (at least 1).

    ``e`` is the largest, over the runs, 99th percentile of the worst leg's
    ``|l - l_d|`` (a single spike does not set the scale).
    """
    worst = 0.0
    for r in results.values():
        if len(r):
            worst = max(worst, float(np.percentile(np.abs(r.l - r.l_ref).max(axis=1), 99)))
    if worst <= 0.0 or not math.isfinite(worst) or worst >= visible:
        return 1.0
    target = visible / worst
    exp = math.floor(math.log10(target))
    best = 1.0
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0**exp <= target:
            best = m * 10.0**exp
    return max(1.0, min(best, 1e4))


def check_magnify(magnify: float | None) -> None:
    """Refuse a magnification that is not ``None`` or a number in [0, 1e4] (``InputError``)."""
    if magnify is None:
        return
    if isinstance(magnify, bool) or not isinstance(magnify, (int, float)) or not (0.0 <= magnify <= 1e4):
        raise InputError("magnify", f"must be a number in [0, 1e4] (or None: automatic), got {magnify!r}")


def _stewart_scene(
    results: dict[str, SimulationResult],
    platform: Any,
    fps: float,
    ghost: bool,
    magnify: float,
    labels: Mapping[str, str],
    colours: Mapping[str, str],
    arm: tuple[MountedArm, JointMotion] | None = None,
) -> tuple[list[_Instance], np.ndarray, list[dict[str, Any]]]:
    """Instances to draw, frame times, and per run the page's overlay (label, rod colours, plot series).

    With ``arm`` (the arm and its joint motion), each run's platform carries the arm, drawn from
    its URDF's visuals at its joint positions of each frame (``meshcat/<run>-arm/<link>``).
    """
    desc = platform.description
    urdf_dir = platform.urdf_path.parent if platform.urdf_path is not None else None
    items = scene_items(desc.text, urdf_dir, desc.file)
    t_end = max(float(r.t[-1]) for r in results.values())  # each run plays to its own end, the page to the last
    tf = _frame_times(t_end, fps)
    links = sorted({it.link for it in items})
    platform_links = {desc.platform_link} | {it.link for it in items if it.link == "payload"}
    rod_links = [leg.prismatic.child for leg in desc.legs]
    kin = platform.kinematics
    instances: list[_Instance] = []
    runs: list[dict[str, Any]] = []
    spacing = stage_spacing(platform)
    arm_parts = None if arm is None else _arm_parts(arm, tf)
    for i, (name, r) in enumerate(results.items()):
        for label, arr in (("q", r.q), ("q_ref", r.q_ref)):
            as_finite_array(arr, f"{name}.{label}", (len(r.t), 6))
        own = int(np.searchsorted(tf, float(r.t[-1]), side="right"))  # the frames this run covers
        q = _interp(r.t, r.q, tf)
        ok = kin.workspace_mask(q)
        if not np.all(ok):
            k = int(np.argmin(ok))
            if r.meta.get("status") != "failed":
                raise WorkspaceError(f"{name}: pose at t = {tf[k]:.3f} s lies outside the workspace")
            own = min(own, k)  # a run that left its stroke is drawn up to its last pose inside
        own = max(own, 1)
        q[own:] = q[own - 1]  # after its end a run holds its last pose
        qr = _interp(r.t, r.q_ref, tf)
        qr[own:] = qr[own - 1]
        shown = magnified_poses(q, qr, magnify)
        try:
            Qs = platform.dynamics.tree_state(shown).Q
        except StewartError as exc:
            raise InputError("magnify", f"{magnify:g} draws {name} where its legs cannot reach ({exc})") from exc
        offset = np.array([0.0, spacing * (i - (len(results) - 1) / 2), 0.0])  # centred on the origin
        e = _interp(r.t, r.l - r.l_ref, tf)  # the true leg error, never magnified
        e[own:] = e[own - 1]
        rgb = error_rgb(e)
        rod_hex = _hex_rows(rgb)
        recolour = {rod_links[j]: (*rgb[0, j], 1.0) for j in range(6)}
        poses = _link_poses(platform.model, links, Qs)
        instances.append(_Instance(name, items, poses, offset, recolour=recolour))
        if arm_parts is not None:
            arm_items, local = arm_parts
            body = (
                poses[desc.platform_link]
                if desc.platform_link in poses
                else _link_poses(platform.model, [desc.platform_link], Qs)[desc.platform_link]
            )
            arm_poses = {link: body @ T for link, T in local.items()}  # platform frame, then the arm's own
            instances.append(_Instance(f"{name}-arm", arm_items, arm_poses, offset))
        if ghost:
            Qr = platform.dynamics.tree_state(qr).Q
            ghost_items = [it for it in items if it.link in platform_links]
            poses = _link_poses(platform.model, sorted(platform_links), Qr)
            instances.append(_Instance(f"{name}-reference", ghost_items, poses, offset, opacity=0.25))
        u = _interp(r.t, r.u, tf)
        runs.append(
            {
                "name": name,
                "colour": colours[name],
                "label": labels[name],
                "node": f"meshcat/{name}/{desc.platform_link}",
                "rods": [f"meshcat/{name}/{link}" for link in rod_links],
                "rod_colours": rod_hex,
                "e_mm": _rounded(np.abs(e[:own]).T * 1e3),  # the plot's trace ends where the run did
                "u": _rounded(u[:own].T),
                "stopped": None if r.meta.get("status") != "failed" else float(tf[own - 1]),
            }
        )
    return instances, tf, runs


def _arm_parts(arm: tuple[MountedArm, JointMotion], tf: np.ndarray) -> tuple[list[VisualItem], dict[str, np.ndarray]]:
    """The arm's visuals and each link's pose in the platform body's frame at every frame time, (n, 4, 4)."""
    mounted, motion = arm
    items = scene_items(mounted.urdf.read_text(encoding="utf-8"), mounted.urdf.parent, str(mounted.urdf))
    links = sorted({it.link for it in items})
    local = {link: np.empty((len(tf), 4, 4)) for link in links}
    for k, t in enumerate(tf):
        for link, T in mounted.link_poses(motion.at(float(t))[0], links).items():
            local[link][k] = T
    return items, local


def _rounded(x: np.ndarray, digits: int = 4) -> list[list[float]]:
    """Rows of ``x`` with ``digits`` significant digits (the page's plot data; keeps the page small)."""
    return [[float(f"{v:.{digits}g}") for v in row] for row in x]


def platform_size(platform: Any) -> float:
    """The platform's drawn size [m]: the diameter of its widest joint circle (base or platform), times 1.15.

    From the model's joints (the plates overhang them by about that), so the page frames a
    0.2 m bench and a 2 m cockpit alike.
    """
    kin = platform.kinematics
    pts = np.vstack([kin.base_joints, kin.platform_joints])
    return 2.3 * float(np.max(np.hypot(pts[:, 0], pts[:, 1])))


def stage_spacing(platform: Any) -> float:
    """Distance between neighbouring platforms on the stage [m]: 1.3 times the platform's size."""
    return 1.3 * platform_size(platform)


def _stewart_camera(n: int, spacing: float = 3.0) -> np.ndarray:
    """Camera position in meshcat's "rotated" camera frame, framing ``n`` platforms side by side (live viewer)."""
    return np.array([4.5 + 1.3 * (n - 1), 2.2 + 0.4 * (n - 1), 0.0]) * (spacing / 3.0)


def stewart_stage(
    results: Mapping[str, SimulationResult],
    platform: Any = None,
    fps: float = 30.0,
    *,
    magnify: float | None = None,
    ghost: bool = True,
    labels: Mapping[str, str] | None = None,
    transient: float = 1.0,
    arm: tuple[MountedArm, JointMotion] | None = None,
) -> tuple[Any, float]:
    """The animated stage of a page for simulation results (see :func:`export_html`); returns it and ``K``."""
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 1 <= fps <= 240):
        raise InputError("fps", f"must lie in [1, 240], got {fps!r}")
    check_magnify(magnify)
    results = dict(results)
    if not results:
        raise InputError("source", "no results to export")
    for name, r in results.items():
        safe_name(name, "run")
        if not isinstance(r, SimulationResult) or len(r) < 2:
            raise InputError("source", f"{name}: a run needs at least two samples to be animated")
    if platform is None:
        platform = StewartPlatform.from_urdf()
    K = auto_magnification(results) if magnify is None else float(magnify)
    if labels is None:
        labels = {
            n: f"RMS e {tracking_rms(r, min(transient, float(r.t[-1]) / 2)) * 1e3:.3f} mm"
            + ("" if r.meta.get("status") != "failed" else f", stopped at {float(r.t[-1]):.2f} s")
            for n, r in results.items()
        }
    instances, tf, runs = _stewart_scene(
        results, platform, fps, ghost, K, dict(labels), controller_colours(results), arm
    )
    overlay = {
        "duration": float(tf[-1]),
        "fps": float(fps),
        "frames": len(tf),
        "magnify": K,
        "label_height": 0.25 * platform_size(platform),
        "all_stopped": all(r.meta.get("status") == "failed" for r in results.values()),
        "scale": {"low_m": ERROR_SCALE_M[0], "high_m": ERROR_SCALE_M[1], "stops": error_scale_stops()},
        "runs": runs,
    }
    cmds, tracks = _commands(instances)
    return Stage(cmds, tracks, float(tf[-1]), overlay), K


def magnification_note(K: float) -> str:
    """How the page states its magnification."""
    if K == 1.0:
        return "true poses (deviations not magnified); faint: the reference pose"
    if K == 0.0:
        return "reference poses (K = 0)"
    return f"deviations from the reference magnified x{K:g} (faint: the reference pose)"


def export_html(
    source: SimulationResult | Mapping[str, SimulationResult] | RobotTrajectory,
    path: str | os.PathLike[str],
    fps: float = 30.0,
    *,
    platform: Any = None,
    ghost: bool = True,
    magnify: float | None = None,
    labels: Mapping[str, str] | None = None,
    transient: float = 1.0,
    title: str | None = None,
    arm: tuple[MountedArm, JointMotion] | None = None,
) -> ExportInfo:
    """Write a self-contained HTML animation with its synchronised plot.

    Simulation results are drawn side by side (3 m apart along y, centred on
    the origin, in the given order), each with a label (its name and RMS leg
    error), its reference pose as a faint ghost, rods coloured by their
    instantaneous leg error (fixed log scale, :data:`~stewart_pin.analysis.palette.ERROR_SCALE_M`),
    and a plot of leg error and valve command against time whose cursor follows
    the animation (a click seeks it).

    Args:
        source: One simulation result, several (a mapping name -> result), or a
            generic :class:`RobotTrajectory` (drawn as is, no overlay).
        path: Output file; an existing file is replaced atomically.
        fps: Frames per second of the animation.
        platform: The :class:`~stewart_pin.StewartPlatform` the results were
            simulated on (default: the packaged reference platform).
        ghost: Draw the reference pose as a transparent platform.
        magnify: ``K``: 0 draws the reference pose, 1 the true pose, ``K > 1`` the
            deviation from the reference exaggerated K times
            (:func:`magnified_poses`); ``None``: :func:`auto_magnification`.
        labels: Run name -> text under its name (default: its RMS leg error after ``transient``).
        transient: Seconds left out of the default labels' RMS [s].
        title: Page title.
        arm: The arm the platforms carry and its joint motion (a scenario's ``[arm]``), or ``None``.

    Raises:
        InputError: Bad shapes, NaN or inf in the trajectory, bad fps or magnify.
        WorkspaceError: A pose outside the workspace.
        UnsafeURDFError: A mesh outside the URDF's package folder.
    """
    dest = Path(path)
    if isinstance(source, RobotTrajectory):
        if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 1 <= fps <= 240):
            raise InputError("fps", f"must lie in [1, 240], got {fps!r}")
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
        overlay: dict[str, Any] = {"duration": float(tf[-1]), "fps": float(fps), "frames": len(tf)}
        overlay |= {"magnify": 1.0, "label_height": 0.3, "scale": {"stops": []}, "runs": []}
        cmds, tracks = _commands(instances)
        stage = Stage(cmds, tracks, float(tf[-1]), overlay)
        names: tuple[str, ...] = (source.name,)
        subtitle = ""
    else:
        results = {"run": source} if isinstance(source, SimulationResult) else dict(source)
        stage, K = stewart_stage(
            results, platform, fps, magnify=magnify, ghost=ghost, labels=labels, transient=transient, arm=arm
        )
        names = tuple(results)
        subtitle = magnification_note(K)
    page = render_page(title or f"stewart-pin: {', '.join(names)}", subtitle, stage)
    atomic_write(dest, page)
    return ExportInfo(dest, len(page), stage.overlay["frames"], stage.duration, names)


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

    def __init__(
        self, source: Any, fps: float = 30.0, *, platform: Any = None, arm: tuple[MountedArm, JointMotion] | None = None
    ) -> None:
        """Nothing starts until ``__enter__``."""
        self.source, self.fps, self.platform, self.arm = source, fps, platform, arm
        self.visualizer: Any = None
        self.url: str | None = None

    def __enter__(self) -> LiveViewer:
        """Start meshcat's server (a subprocess on 127.0.0.1 only, ending with this process) and send the scene."""
        results = {"run": self.source} if isinstance(self.source, SimulationResult) else dict(self.source)
        platform = self.platform
        if platform is None:
            platform = StewartPlatform.from_urdf()

        labels = {n: n for n in results}
        instances, tf, _ = _stewart_scene(
            results, platform, self.fps, True, 1.0, labels, controller_colours(results), self.arm
        )
        self.server_proc, zmq_url, self.url = _start_loopback_server()
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; the CLI says it once
                self.visualizer = meshcat.Visualizer(zmq_url=zmq_url)
        except Exception:
            self.__exit__()
            raise
        cmds, tracks = _commands(instances, _stewart_camera(len(results), stage_spacing(platform)))
        for cmd in [*cmds, _set_animation(tracks, self.fps)]:
            self.visualizer.window.send(_Lowered(cmd))
        return self

    def wait(self, seconds: float) -> None:
        """Keep the server up for ``seconds`` (Ctrl-C ends it early)."""
        try:
            time.sleep(seconds)
        except KeyboardInterrupt:
            pass

    def __exit__(self, *exc: object) -> None:
        """Stop the server subprocess."""
        proc = getattr(self, "server_proc", None)
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        self.visualizer = None


def _start_loopback_server(timeout: float = 60.0) -> tuple[Any, str, str]:
    """Run :mod:`stewart_pin.analysis.viewer_server`; returns the process, its ZeroMQ and its web address.

    Raises:
        ExportError: The server did not start (its output is in the message).
    """
    log = tempfile.TemporaryFile(mode="w+")  # its connection log (a pipe left unread would block it)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-u",
            "-P",
            "-m",
            "stewart_pin.analysis.viewer_server",
        ],  # -P: no folder of the caller on sys.path
        stdout=subprocess.PIPE,
        stderr=log,
        text=True,
        cwd=tempfile.gettempdir(),  # not a checkout's folder, whose stewart_pin/ would shadow the installed one
    )
    found: dict[str, str] = {}
    start = time.monotonic()
    while len(found) < 2:
        line = proc.stdout.readline() if proc.stdout is not None else ""
        if not line:
            proc.kill()
            proc.wait(timeout=10)
            log.seek(0)
            tail = " | ".join(log.read().strip().splitlines()[-3:])
            raise ExportError(f"meshcat's viewer server did not start: {tail or 'no output'}")
        key, _, value = line.strip().partition("=")
        if key in ("zmq_url", "web_url"):
            found[key] = value
        if time.monotonic() - start > timeout:  # pragma: no cover - a hung start
            proc.kill()
            raise ExportError(f"meshcat's viewer server did not start within {timeout:g} s")
    return proc, found["zmq_url"], found["web_url"]


class _Lowered:
    """A pre-lowered command for meshcat's ``window.send``."""

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data

    def lower(self) -> dict[str, Any]:
        return self.data
