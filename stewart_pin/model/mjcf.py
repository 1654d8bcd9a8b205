"""MJCF input and output: a 6-UPS platform described for MuJoCo, read through Pinocchio's own parser.

Reading (:func:`mjcf_to_urdf`): Pinocchio's MJCF parser builds the open tree and returns
the ``<connect>`` equality constraints as point constraints; from its model (joint
types, placements, limits, inertias) and those constraints this module writes the
package's closed-chain URDF dialect, which then goes through the same checks as any
URDF (six ``revolute x, revolute y, prismatic z`` legs, one closure per leg, joint
centroids at the frame origins). What is supported:

- one root body fixed to the world (the base) holding the six legs, and the platform on a
  ``<freejoint>``, either beside the base at the top level of ``<worldbody>`` (MuJoCo's layout:
  MuJoCo allows a free joint only there) or inside the base (Pinocchio's parser reads one tree
  from the world, so MuJoCo's layout is nested in the base first, :func:`nest_free_bodies`);
- the model assembled at ``qpos0``: the rods at their home lengths, the platform at its
  home pose (MuJoCo computes each connect's second anchor there, and so does Pinocchio);
- each leg: hinge about x, hinge about y, slide along z, the connect's anchor at the rod
  body's origin (the spherical-joint centre); inertias as ``diaginertia`` or ``fullinertia``;
  visuals from ``box``, ``cylinder`` and ``sphere`` geoms;
- angles in radians (``<compiler angle="radian"/>``).

Writing (:func:`~stewart_pin.model.mjcf_writer.write_mjcf`): the package's URDF of a geometry as MJCF, assembled at home,
in MuJoCo's layout by default (MuJoCo loads it, and so does this reader; ``tests/test_mujoco.py``
checks MuJoCo's static equilibrium against Eq. 19's ``G~``), or nested.
"""

from __future__ import annotations

import math
import re
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import defusedxml
import defusedxml.ElementTree as DET
import numpy as np
import pinocchio as pin

from ..errors import UnsafeURDFError, URDFError
from ..files import FileRefused, read_bounded
from .geometry import StewartGeometry
from .rotations import matrix_to_rpy, rpy_to_matrix
from .urdf_loader import FORBIDDEN_DECLARATIONS, check_size, parse_urdf

__all__ = ["mjcf_to_urdf", "urdf_to_mjcf", "check_mjcf"]

#: Names MJCF input may use (they become URDF names and XML attributes): no quotes, no markup.
_NAME = re.compile(r"^[A-Za-z0-9_.:/-]{1,128}$")
#: Attributes whose values are names (everything else numeric is checked for finiteness).
_NAME_ATTRS = {"name", "body1", "body2", "joint1", "joint2", "site1", "site2", "class", "childclass", "material",
               "mesh", "texture", "joint", "tendon", "site", "body", "target", "file", "type", "angle",
               "coordinate", "inertiafromgeom", "mode", "limited", "contype", "conaffinity", "rgba",
               "fitscale", "model", "content_type", "builtin", "mark", "gravcomp", "solref", "solimp",
               "eulerseq", "meshdir", "texturedir", "autolimits", "balanceinertia", "boundmass",
               "boundinertia", "settotalmass", "discardvisual", "convexhull", "fusestatic", "inertiagrouprange",
               "exactmeshinertia", "strippath", "alignfree", "dir", "group", "user"}  # fmt: skip
#: Elements that Pinocchio's parser would drop or misread, refused by name.
_UNSUPPORTED = {"include": "an <include> is not followed (inline the included file)",
                "weld": "a <weld> equality is not supported (only <connect>)",
                "joint": "a <joint> equality is not supported (only <connect>)",
                "tendon": "a <tendon> equality is not supported (only <connect>)",
                "distance": "a <distance> equality is not supported (only <connect>)",
                "flex": "a <flex> equality is not supported (only <connect>)"}  # fmt: skip


def parser_message(exc: BaseException) -> str:
    """A C++ parser's error in one line: its first line, without the source file names it carries."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    text = next((ln for ln in lines if not re.search(r"\.(cpp|hpp|hxx|h|cc):\d+", ln)), lines[0] if lines else "")
    return re.sub(r"\S+\.(cpp|hpp|hxx|h|cc)(:\d+)?:?\s*", "", text)[:300] or type(exc).__name__


def check_mjcf(raw: bytes, file: str) -> None:
    """Hold MJCF input to the URDF input's rules before Pinocchio's parser sees it.

    Refused: a DOCTYPE or entities, more bodies, elements or nesting than a URDF may have
    (:func:`~stewart_pin.model.urdf_loader.check_size`), a non-finite number, a negative
    mass or inertia, a name with characters other than letters, digits and ``_.:/-``, and
    every element Pinocchio would drop or misread (``<include>``, equalities other than
    ``<connect>``), each by name.

    Raises:
        UnsafeURDFError: A DOCTYPE or entity declaration.
        URDFError: Any other rule broken (naming the element and attribute).
    """
    if FORBIDDEN_DECLARATIONS.search(raw):
        raise UnsafeURDFError(file, "DOCTYPE", "declares a DOCTYPE or entities; refused (entities are never resolved)")
    try:
        root = DET.fromstring(raw, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except defusedxml.DefusedXmlException as exc:
        raise UnsafeURDFError(file, "DOCTYPE", f"declares a DOCTYPE or entities; refused ({exc})") from exc
    except (ET.ParseError, ValueError) as exc:
        raise URDFError(file, "", f"not well-formed XML: {exc}") from exc
    if root.tag != "mujoco":
        raise URDFError(file, root.tag, "the root element must be <mujoco>")
    check_size(root, file)
    in_equality = {id(c) for eq in root.iter("equality") for c in eq}
    for el in root.iter():
        if el.tag == "include" or (id(el) in in_equality and el.tag != "connect"):
            reason = _UNSUPPORTED.get(el.tag, f"a <{el.tag}> equality is not supported (only <connect>)")
            raise URDFError(file, f"<{el.tag}>", reason)
        where = f"<{el.tag} name={el.get('name', '?')!r}>"
        for key, value in el.attrib.items():
            if key == "name" or key in ("body1", "body2", "joint1", "joint2"):
                if not _NAME.match(value):
                    raise URDFError(file, f"{where} {key}", "letters, digits and _.:/- only (up to 128)")
                continue
            if key in _NAME_ATTRS:
                continue
            numbers = value.split()
            try:
                parsed = [float(v) for v in numbers]
            except ValueError:
                continue  # a keyword attribute of MJCF
            if not all(math.isfinite(v) for v in parsed):
                raise URDFError(file, f"{where} {key}", f"{value!r} is not finite")
            if (key in ("mass", "diaginertia") and any(v < 0 for v in parsed)) or (
                key == "fullinertia" and any(v < 0 for v in parsed[:3])
            ):
                raise URDFError(file, f"{where} {key}", f"{value!r}: a mass or inertia is >= 0")


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v: Any) -> str:
    return " ".join(_f(x) for x in np.asarray(v, dtype=float).ravel())


# ------------------------------------------------------------------ reading
def nest_free_bodies(raw: bytes, folder: Path, file: str) -> bytes | None:
    """MuJoCo's layout (the platform's free body beside the base in ``<worldbody>``) nested in the base, or ``None``.

    Pinocchio's MJCF parser reads one tree from the world; MuJoCo allows a free joint only on a
    child of ``<worldbody>``. A file with the base first (no joint, at the world's origin) and
    each further top-level body on a ``<freejoint>`` is the same mechanism with those bodies in the
    base: this returns that text (the compiler's ``meshdir``/``assetdir`` made absolute from the
    file's ``folder``, for the copy elsewhere). ``None``: the file has one top-level body.

    Raises:
        URDFError: Several top-level bodies that are not the base and free bodies.
    """
    root = DET.fromstring(raw, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    world = root.find("worldbody")
    bodies = [] if world is None else world.findall("body")
    if len(bodies) < 2:
        return None
    base, *free = bodies
    moved = (base.get("pos"), base.get("quat"), base.get("euler"), base.get("axisangle"), base.get("xyaxes"))
    at_origin = all(v is None for v in moved[2:]) and (
        moved[0] is None or np.allclose([float(x) for x in moved[0].split()], 0.0)
    ) and (moved[1] is None or np.allclose([float(x) for x in moved[1].split()], [1.0, 0.0, 0.0, 0.0]))  # fmt: skip
    if base.find("joint") is not None or base.find("freejoint") is not None or not at_origin:
        raise URDFError(file, f"<body name={base.get('name')!r}>", "with several top-level bodies the first must be "
                        "the base, without a joint, at the world's origin")  # fmt: skip
    for b in free:
        if b.find("freejoint") is None and not any(j.get("type") == "free" for j in b.findall("joint")):
            raise URDFError(file, f"<body name={b.get('name')!r}>", "a top-level body beside the base must be free")
        world.remove(b)  # type: ignore[union-attr]
        base.append(b)
    compiler = root.find("compiler")
    if compiler is not None:
        for key in ("meshdir", "assetdir", "texturedir"):
            if compiler.get(key) is not None and not Path(compiler.get(key)).is_absolute():  # type: ignore[arg-type]
                compiler.set(key, str(folder / compiler.get(key)))  # type: ignore[operator]
    return ET.tostring(root)


def mjcf_to_urdf(path: str | Path, spherical_limit: float | None = None) -> str:
    """The closed-chain URDF text of a 6-UPS platform described in MJCF.

    Args:
        path: The MJCF file.
        spherical_limit: Largest angle of the spherical joints [rad] (MJCF's connect has
            none; default: the reference geometry's).

    Raises:
        URDFError: Pinocchio cannot read the file, or it is not a 6-UPS platform as
            supported here (the message names the body, joint or constraint).
    """
    p = Path(path)
    file = str(p)
    try:
        raw = read_bounded(p, "mjcf")
        check_mjcf(raw, file)
    except FileRefused as exc:
        raise URDFError(file, "", exc.reason) from exc
    nested = nest_free_bodies(raw, p.resolve().parent, file)
    try:
        with tempfile.TemporaryDirectory() as d:
            source = file
            if nested is not None:  # MuJoCo's layout, nested for Pinocchio's parser (one tree from the world)
                source = str(Path(d) / p.name)
                Path(source).write_bytes(nested)
            model, constraints = pin.buildModelAndLegacyConstraintsFromMJCF(source)[:2]
            visual = pin.buildGeomFromMJCF(model, source, pin.GeometryType.VISUAL)
    except Exception as exc:  # Pinocchio raises bare ValueError/RuntimeError with its own message
        raise URDFError(file, "", f"Pinocchio cannot read the MJCF: {parser_message(exc)}") from exc
    limit = StewartGeometry().spherical_limit if spherical_limit is None else float(spherical_limit)
    link = {0: "base"}
    for f in model.frames:
        if str(f.type).endswith("BODY") and f.parentJoint > 0 and f.parentJoint not in link:
            link[f.parentJoint] = f.name
    free = [j for j in range(1, model.njoints) if model.joints[j].shortname() == "JointModelFreeFlyer"]
    if len(free) != 1:
        raise URDFError(file, "freejoint", f"exactly one free joint (the platform) is needed, found {len(free)}")
    out = ['<?xml version="1.0"?>', f'<robot name="{p.stem}">', '  <link name="world"/>']
    out += ['  <joint name="base_fixed" type="fixed">', '    <parent link="world"/>', '    <child link="base"/>']
    out += ['    <origin xyz="0 0 0" rpy="0 0 0"/>', "  </joint>"]
    out.append(_link_xml("base", None, _visuals(visual, 0, model)))
    kinds = {
        "JointModelRX": ("revolute", "1 0 0"),
        "JointModelRY": ("revolute", "0 1 0"),
        "JointModelRZ": ("revolute", "0 0 1"),
        "JointModelPX": ("prismatic", "1 0 0"),
        "JointModelPY": ("prismatic", "0 1 0"),
        "JointModelPZ": ("prismatic", "0 0 1"),
        "JointModelFreeFlyer": ("floating", None),
    }
    for j in range(1, model.njoints):
        name, short = model.names[j], model.joints[j].shortname()
        if short not in kinds:
            raise URDFError(file, f"joint {name!r}", f"{short} is not supported (hinge or slide on a body axis, free)")
        kind, axis = kinds[short]
        M = model.jointPlacements[j]
        xyz, R = np.array(M.translation), np.array(M.rotation)
        lo = hi = None
        if kind != "floating":
            iq = model.joints[j].idx_q
            lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
        if kind == "prismatic":
            # the package's prismatic coordinate is the leg length: an offset along the axis moves into the limits
            ax = np.array([float(c) for c in axis.split()])  # type: ignore[union-attr]
            along = float(ax @ xyz)
            if not (np.allclose(R, np.eye(3), atol=1e-12) and np.allclose(xyz, along * ax, atol=1e-12)):
                raise URDFError(file, f"joint {name!r}", "a slide's body must sit on the slide axis, unrotated")
            xyz, lo, hi = np.zeros(3), lo + along, hi + along  # type: ignore[operator]
        if kind == "floating":
            xyz, R = np.zeros(3), np.eye(3)  # the pose coordinates are the platform frame's world pose
        parent = link.get(int(model.parents[j]), "base")
        out += [f'  <joint name="{name}" type="{kind}">', f'    <parent link="{parent}"/>']
        out += [f'    <child link="{link[j]}"/>', f'    <origin xyz="{_vec(xyz)}" rpy="{_vec(matrix_to_rpy(R))}"/>']
        if axis is not None:
            out.append(f'    <axis xyz="{axis}"/>')
            out.append(f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="0" velocity="10"/>')  # type: ignore[arg-type]
        out.append("  </joint>")
        out.append(_link_xml(link[j], model.inertias[j], _visuals(visual, j, model)))
    platform = free[0]
    if len(constraints) != 6:
        raise URDFError(file, "equality", f"six <connect> closures are needed, found {len(constraints)}")
    for k, c in enumerate(constraints):
        rod, other = int(c.joint1_id), int(c.joint2_id)
        a1, a2 = np.array(c.joint1_placement.translation), np.array(c.joint2_placement.translation)
        if rod == platform:
            rod, other, a1, a2 = other, rod, a2, a1
        if other != platform:
            raise URDFError(file, f"connect {k + 1}", "each connect must join a rod to the platform body")
        out += [f'  <loop_joint name="{link[rod]}_spherical" type="spherical">']
        out += [
            f'    <link1 link="{link[rod]}" xyz="{_vec(a1)}"/>',
            f'    <link2 link="{link[platform]}" xyz="{_vec(a2)}"/>',
        ]
        out += [f'    <limit upper="{_f(limit)}"/>', "  </loop_joint>"]
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _link_xml(name: str, inertia: Any, visuals: list[str]) -> str:
    lines = [f'  <link name="{name}">']
    if inertia is not None and inertia.mass > 0:
        Ic = np.array(inertia.inertia)
        lines += ["    <inertial>", f'      <origin xyz="{_vec(inertia.lever)}" rpy="0 0 0"/>']
        lines.append(f'      <mass value="{_f(inertia.mass)}"/>')
        lines.append(
            f'      <inertia ixx="{_f(Ic[0, 0])}" ixy="{_f(Ic[0, 1])}" ixz="{_f(Ic[0, 2])}" '
            f'iyy="{_f(Ic[1, 1])}" iyz="{_f(Ic[1, 2])}" izz="{_f(Ic[2, 2])}"/>'
        )
        lines.append("    </inertial>")
    lines += visuals
    lines.append("  </link>")
    return "\n".join(lines)


def _visuals(geometry_model: Any, joint: int, model: Any) -> list[str]:
    """URDF ``<visual>`` elements of the box, cylinder and sphere geoms attached to ``joint`` (others skipped)."""
    out = []
    for g in geometry_model.geometryObjects:
        if int(g.parentJoint) != joint:
            continue
        shape, kind = g.geometry, type(g.geometry).__name__
        if kind == "Box":
            geo = f'<box size="{_vec(2 * np.asarray(shape.halfSide))}"/>'
        elif kind == "Cylinder":
            geo = f'<cylinder radius="{_f(shape.radius)}" length="{_f(2 * shape.halfLength)}"/>'
        elif kind == "Sphere":
            geo = f'<sphere radius="{_f(shape.radius)}"/>'
        else:
            continue
        M = g.placement
        rgba = " ".join(_f(c) for c in np.asarray(g.meshColor, dtype=float))
        out.append(
            f'    <visual><origin xyz="{_vec(M.translation)}" rpy="{_vec(matrix_to_rpy(np.array(M.rotation)))}"/>'
            f'<geometry>{geo}</geometry><material name="{g.name}"><color rgba="{rgba}"/></material></visual>'
        )
    return out


# ------------------------------------------------------------------ writing
def urdf_to_mjcf(
    urdf_text: str,
    home_lengths: np.ndarray,
    home_pose: np.ndarray,
    name: str = "stewart_platform",
    free_body_at_top: bool = True,
) -> str:
    """MJCF of a platform in the package's URDF dialect, assembled at home (rods at ``home_lengths`` [m]).

    The legs' hinge angles are zero at home by the dialect's construction (each universal-joint
    frame has its z axis along the home leg direction); the platform's free body sits at
    ``home_pose`` ([m, rad], zero rotation supported). With ``free_body_at_top`` (the default)
    the platform's body is a child of ``<worldbody>``, beside the base (the base is at the world's
    origin, so its pose is the same), as MuJoCo requires of a free joint; without it the
    platform is nested in the base, as the URDF's tree is (Pinocchio reads both).
    """
    desc = parse_urdf(urdf_text, "<mjcf export>")
    root = ET.fromstring(urdf_text)
    links = {el.get("name"): el for el in root.findall("link")}
    joints = root.findall("joint")
    children: dict[str, list[ET.Element]] = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)  # type: ignore[union-attr]
    rod_length = {leg.prismatic.child: float(home_lengths[i]) for i, leg in enumerate(desc.legs)}
    if not np.allclose(home_pose[3:], 0.0):
        raise URDFError("<mjcf export>", "home pose", "a rotated home pose is not supported")

    def inertial(link: ET.Element) -> list[str]:
        el = link.find("inertial")
        if el is None:
            return []
        o = el.find("origin")
        xyz = o.get("xyz", "0 0 0") if o is not None else "0 0 0"
        rpy = [float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
        m = float(el.find("mass").get("value"))  # type: ignore[union-attr]
        i = el.find("inertia").attrib  # type: ignore[union-attr]
        I_ = np.array(
            [
                [float(i["ixx"]), float(i["ixy"]), float(i["ixz"])],
                [float(i["ixy"]), float(i["iyy"]), float(i["iyz"])],
                [float(i["ixz"]), float(i["iyz"]), float(i["izz"])],
            ]
        )
        R = rpy_to_matrix(np.array(rpy))
        I_ = R @ I_ @ R.T  # the inertia about the centre of mass, in the body frame
        full = [I_[0, 0], I_[1, 1], I_[2, 2], I_[0, 1], I_[0, 2], I_[1, 2]]
        return [f'<inertial pos="{xyz}" mass="{_f(m)}" fullinertia="{_vec(full)}"/>']

    def geoms(link: ET.Element) -> list[str]:
        out = []
        for k, v in enumerate(link.findall("visual")):
            o = v.find("origin")
            xyz = o.get("xyz", "0 0 0") if o is not None else "0 0 0"
            rpy = np.array([float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()])
            g = v.find("geometry")
            quat = _quat(rpy_to_matrix(rpy))
            if g.find("box") is not None:  # type: ignore[union-attr]
                size = np.array([float(x) for x in g.find("box").get("size").split()]) / 2  # type: ignore[union-attr]
                shape = f'type="box" size="{_vec(size)}"'
            elif g.find("cylinder") is not None:  # type: ignore[union-attr]
                c = g.find("cylinder")  # type: ignore[union-attr]
                shape = f'type="cylinder" size="{c.get("radius")} {_f(float(c.get("length")) / 2)}"'  # type: ignore[union-attr, arg-type]
            elif g.find("sphere") is not None:  # type: ignore[union-attr]
                shape = f'type="sphere" size="{g.find("sphere").get("radius")}"'  # type: ignore[union-attr]
            else:
                continue
            out.append(
                f'<geom name="{link.get("name")}_visual{k}" {shape} pos="{xyz}" quat="{_vec(quat)}" '
                f'contype="0" conaffinity="0" mass="0"/>'
            )
        return out

    top: list[str] = []  # the free body's lines, written at the world's level

    def body(joint: ET.Element | None, link_name: str, depth: int) -> list[str]:
        if free_body_at_top and joint is not None and joint.get("type") == "floating" and depth != 2:
            top.extend(body(joint, link_name, 2))
            return []
        pad = "  " * depth
        link = links[link_name]
        if joint is None:
            head = f'{pad}<body name="{link_name}">'
            inner = []
        else:
            o = joint.find("origin")
            xyz = np.array([float(x) for x in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
            rpy = np.array([float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()])
            kind = joint.get("type")
            jname = joint.get("name")
            inner = []
            if kind == "floating":
                xyz = np.asarray(home_pose[:3], dtype=float)
                inner.append(f'<freejoint name="{jname}"/>')
            elif kind in ("revolute", "prismatic"):
                lim = joint.find("limit")
                lo, hi = float(lim.get("lower")), float(lim.get("upper"))  # type: ignore[union-attr, arg-type]
                axis = joint.find("axis").get("xyz")  # type: ignore[union-attr]
                if kind == "prismatic":
                    L = rod_length[link_name]
                    xyz = xyz + L * np.array([float(x) for x in axis.split()])  # type: ignore[union-attr]
                    lo, hi = lo - L, hi - L
                mj = "hinge" if kind == "revolute" else "slide"
                inner.append(f'<joint name="{jname}" type="{mj}" axis="{axis}" range="{_f(lo)} {_f(hi)}"/>')
            head = f'{pad}<body name="{link_name}" pos="{_vec(xyz)}" quat="{_vec(_quat(rpy_to_matrix(rpy)))}">'
        lines = [head] + [f"{pad}  {x}" for x in inner + inertial(link) + geoms(link)]
        for child in children.get(link_name, []):
            lines += body(child, child.find("child").get("link"), depth + 1)  # type: ignore[union-attr, arg-type]
        lines.append(f"{pad}</body>")
        return lines

    world_children = children.get("world", [])
    if len(world_children) != 1 or world_children[0].get("type") != "fixed":
        raise URDFError("<mjcf export>", "world", "one fixed joint from the world to the base is expected")
    base = world_children[0].find("child").get("link")  # type: ignore[union-attr]
    out = [f'<mujoco model="{name}">', '  <compiler angle="radian" autolimits="true"/>', "  <worldbody>"]
    base_origin = world_children[0].find("origin")
    if base_origin is not None and not (
        np.allclose([float(x) for x in base_origin.get("xyz", "0 0 0").split()], 0.0)
        and np.allclose([float(x) for x in base_origin.get("rpy", "0 0 0").split()], 0.0)
    ):
        raise URDFError("<mjcf export>", "world", "the base must be at the world's origin")
    out += body(None, base, 2)  # type: ignore[arg-type]
    out += top
    out += ["  </worldbody>", "  <equality>"]
    for leg in desc.legs:
        c = leg.closure
        out.append(f'    <connect name="{c.name}" body1="{c.link1}" body2="{c.link2}" anchor="{_vec(c.xyz1)}"/>')
    out += ["  </equality>", "</mujoco>"]
    return "\n".join(out) + "\n"


def _quat(R: np.ndarray) -> np.ndarray:
    """``[w, x, y, z]`` of a rotation matrix (MJCF's order)."""
    x, y, z, w = pin.Quaternion(R).coeffs()
    return np.array([w, x, y, z])
