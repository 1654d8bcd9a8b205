"""Read a closed-chain 6-UPS URDF: the tree, the loop closures, and their checks.

The XML is parsed by the standard library after refusing any ``<!DOCTYPE>`` or
``<!ENTITY>`` declaration, so no entity (internal or external) is ever expanded
or fetched. The document is then checked to describe a 6-UPS platform in the
project's convention (see :mod:`stewart_pin.model.urdf_writer`): six legs, each a chain
``revolute x -> revolute y -> prismatic z`` from the base, each rod joined to the
platform by one spherical ``<loop_joint>``, the platform on a floating joint.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import defusedxml
import defusedxml.ElementTree as DET
import numpy as np

from ..errors import UnsafeURDFError, URDFError
from ..files import FileRefused, read_bounded
from .rotations import rpy_to_matrix
from .urdf_writer import LOOP_JOINT_TAG

__all__ = ["LoopClosure", "JointSpec", "LegSpec", "URDFDescription", "parse_urdf", "read_floats", "read_urdf_text"]

FORBIDDEN_DECLARATIONS = re.compile(rb"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)


@dataclass(frozen=True)
class JointSpec:
    """One ``<joint>`` of the tree (as written, before any model is built)."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class LoopClosure:
    """A declared spherical loop closure between two links.

    Attributes:
        name: Name of the ``<loop_joint>``.
        link1: Link on the leg side (the rod).
        xyz1: Joint centre in ``link1``'s frame [m].
        link2: Link on the platform side.
        xyz2: Joint centre in ``link2``'s frame [m].
        limit: Largest angle between the leg and the platform normal [rad].

    """

    name: str
    link1: str
    xyz1: tuple[float, float, float]
    link2: str
    xyz2: tuple[float, float, float]
    limit: float


@dataclass(frozen=True)
class LegSpec:
    """The three tree joints and the loop closure of one leg."""

    ujoint_x: JointSpec
    ujoint_y: JointSpec
    prismatic: JointSpec
    closure: LoopClosure


@dataclass(frozen=True)
class URDFDescription:
    """What the loader found in a URDF that checks out as a 6-UPS platform.

    Attributes:
        file: Source path or ``"<string>"``.
        text: The document (already checked to declare no entities).
        base_link: Link carrying the universal joints and the floating joint.
        platform_link: Child link of the floating joint.
        platform_joint: Name of the floating joint.
        legs: Six legs in file order of their loop closures.

    """

    file: str
    text: str
    base_link: str
    platform_link: str
    platform_joint: str
    legs: tuple[LegSpec, ...]

    def base_joint_centres(self) -> np.ndarray:
        """Universal-joint centres ``b_i`` in the base frame [m], shape (6, 3)."""
        return np.array([leg.ujoint_x.xyz for leg in self.legs])

    def ujoint_frames(self) -> np.ndarray:
        """Orientations of the universal-joint frames in the base frame, shape (6, 3, 3)."""
        return rpy_to_matrix(np.array([leg.ujoint_x.rpy for leg in self.legs]))

    def platform_joint_centres(self) -> np.ndarray:
        """Spherical-joint centres ``a_i`` in the platform frame [m], shape (6, 3)."""
        return np.array([leg.closure.xyz2 for leg in self.legs])


#: Largest mass [kg] and inertia entry [kg m^2] a body may have: far beyond any machine (10,000 t), and
#: far enough below the float range that the dynamics' sums cannot overflow (1e308 passed a check once).
MAX_MASS = 1e7
MAX_INERTIA = 1e9
#: Most links a URDF may have (a 6-UPS platform has 26, a humanoid about 60): beyond it, Pinocchio's
#: and yourdfpy's parsers take minutes or overflow their stack on a chain.
MAX_LINKS = 1000
#: Most XML elements and deepest nesting a robot description may have, checked before any parser
#: but the package's own sees it.
MAX_ELEMENTS = 200_000
MAX_DEPTH = 64


def check_size(root: ET.Element, file: str) -> None:
    """Refuse a description with more than :data:`MAX_LINKS` links, :data:`MAX_ELEMENTS` elements or :data:`MAX_DEPTH` levels.

    Raises:
        URDFError: Naming the count and the limit.
    """
    links = sum(1 for el in root.iter() if el.tag in ("link", "body"))
    if links > MAX_LINKS:
        raise URDFError(file, "link", f"{links} links or bodies; at most {MAX_LINKS} are read")
    count, depth, stack = 0, 0, [(root, 1)]
    while stack:  # iterative: a deep file cannot overflow this check's own stack
        el, d = stack.pop()
        count += 1
        depth = max(depth, d)
        if count > MAX_ELEMENTS:
            raise URDFError(file, "", f"more than {MAX_ELEMENTS} XML elements; refused before parsing")
        if depth > MAX_DEPTH:
            raise URDFError(file, el.tag, f"nested more than {MAX_DEPTH} levels deep; refused before parsing")
        stack.extend((child, d + 1) for child in el)


def read_urdf_text(data: bytes | str, file: str = "<string>") -> ET.Element:
    """Parse URDF text safely.

    Args:
        data: The document.
        file: Name used in error messages.

    Returns:
        The root ``<robot>`` element.

    Raises:
        UnsafeURDFError: The document declares a DOCTYPE or entities (found by the
            parser itself, defusedxml, whatever the encoding).
        URDFError: It is not UTF-8, not well-formed XML, or its root is not ``<robot>``.

    """
    raw = data.encode("utf-8") if isinstance(data, str) else data
    if FORBIDDEN_DECLARATIONS.search(raw):
        raise UnsafeURDFError(file, "DOCTYPE", "declares a DOCTYPE or entities; refused (entities are never resolved)")
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise URDFError(file, "", f"not UTF-8 text (byte {exc.start}); save the URDF as UTF-8") from exc
    try:
        root = DET.fromstring(raw, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except defusedxml.DefusedXmlException as exc:
        raise UnsafeURDFError(file, "DOCTYPE", f"declares a DOCTYPE or entities; refused ({exc})") from exc
    except (ET.ParseError, ValueError) as exc:  # ValueError: an encoding the parser does not take
        raise URDFError(file, "", f"not well-formed XML: {exc}") from exc
    if root.tag != "robot":
        raise URDFError(file, root.tag, "the root element must be <robot>")
    check_size(root, file)
    return root


def _check_inertials(root: ET.Element, file: str) -> None:
    """Refuse physically impossible bodies (naming the link).

    A mass must be finite and >= 0; an inertia finite, positive semi-definite and within the
    triangle inequality of its principal moments (``I1 + I2 >= I3``).
    """
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        where = f"link {link.get('name')!r}"
        mass_el = inertial.find("mass")
        try:
            mass = float(mass_el.get("value", "nan")) if mass_el is not None else float("nan")
        except ValueError:
            mass = float("nan")
        if not (math.isfinite(mass) and 0.0 <= mass <= MAX_MASS):
            value = None if mass_el is None else mass_el.get("value")
            raise URDFError(file, where, f"mass must be a finite number in [0, {MAX_MASS:g}] [kg], got {value!r}")
        origin = inertial.find("origin")
        if origin is not None:
            for key in ("xyz", "rpy"):
                read_floats(origin.get(key), 3, file, f"{where} inertial origin {key}", (0.0, 0.0, 0.0))
        el = inertial.find("inertia")
        if el is None:
            continue
        try:
            c = {k: float(el.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        except ValueError as exc:
            raise URDFError(file, where, f"inertia: cannot read numbers ({exc})") from exc
        if not all(math.isfinite(v) and abs(v) <= MAX_INERTIA for v in c.values()):
            raise URDFError(
                file, where, f"inertia entries must be finite, at most {MAX_INERTIA:g} kg m^2 in size, got {c}"
            )
        inertia = np.array(
            [[c["ixx"], c["ixy"], c["ixz"]], [c["ixy"], c["iyy"], c["iyz"]], [c["ixz"], c["iyz"], c["izz"]]]
        )
        moments = np.linalg.eigvalsh(inertia)
        tol = 1e-9 * max(float(np.abs(moments).max()), 1e-12)
        if moments[0] < -tol:
            raise URDFError(
                file, where, f"inertia is not positive semi-definite (principal moments {moments.tolist()})"
            )
        if moments[0] + moments[1] < moments[2] - tol:
            raise URDFError(
                file,
                where,
                f"inertia breaks the triangle inequality I1 + I2 >= I3 (principal moments {moments.tolist()})",
            )


def read_floats(text: str | None, n: int, file: str, where: str, default: tuple[float, ...]) -> tuple[float, ...]:
    """``n`` finite numbers from a URDF attribute's text (``default`` when it is absent).

    Raises:
        URDFError: Not ``n`` finite numbers, naming ``file`` and ``where``.
    """
    if text is None:
        return default
    try:
        vals = tuple(float(v) for v in text.split())
    except ValueError as exc:
        raise URDFError(file, where, f"cannot read numbers from {text!r}") from exc
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise URDFError(file, where, f"expected {n} finite numbers, got {text!r}")
    return vals


def _joint(el: ET.Element, file: str) -> JointSpec:
    name = el.get("name")
    jtype = el.get("type")
    where = f"joint {name!r}"
    if not name or not jtype:
        raise URDFError(file, "joint", "a <joint> needs name and type attributes")
    parent = el.find("parent")
    child = el.find("child")
    if parent is None or child is None or not parent.get("link") or not child.get("link"):
        raise URDFError(file, where, "needs <parent link=..> and <child link=..>")
    origin = el.find("origin")
    xyz = read_floats(origin.get("xyz") if origin is not None else None, 3, file, where, (0.0, 0.0, 0.0))
    rpy = read_floats(origin.get("rpy") if origin is not None else None, 3, file, where, (0.0, 0.0, 0.0))
    axis_el = el.find("axis")
    axis = read_floats(axis_el.get("xyz") if axis_el is not None else None, 3, file, where, (1.0, 0.0, 0.0))
    limit = el.find("limit")
    lower = upper = None
    if limit is not None:
        if limit.get("lower") is not None:
            lower = read_floats(limit.get("lower"), 1, file, where, (0.0,))[0]
        if limit.get("upper") is not None:
            upper = read_floats(limit.get("upper"), 1, file, where, (0.0,))[0]
    return JointSpec(name, jtype, parent.get("link", ""), child.get("link", ""), xyz, rpy, axis, lower, upper)  # type: ignore[arg-type]


def _closure(el: ET.Element, file: str, links: set[str]) -> LoopClosure:
    name = el.get("name", "")
    where = f"{LOOP_JOINT_TAG} {name!r}"
    if el.get("type") != "spherical":
        raise URDFError(file, where, f"type must be 'spherical', got {el.get('type')!r}")
    ends = []
    for tag in ("link1", "link2"):
        sub = el.find(tag)
        if sub is None or not sub.get("link"):
            raise URDFError(file, where, f"missing <{tag} link=..>")
        link = sub.get("link", "")
        if link not in links:
            raise URDFError(file, where, f"<{tag}> names link {link!r}, which does not exist")
        ends.append((link, read_floats(sub.get("xyz"), 3, file, where, (0.0, 0.0, 0.0))))
    lim_el = el.find("limit")
    limit = math.pi / 2
    if lim_el is not None and lim_el.get("upper") is not None:
        limit = read_floats(lim_el.get("upper"), 1, file, where, (limit,))[0]
    return LoopClosure(name, ends[0][0], ends[0][1], ends[1][0], ends[1][1], limit)  # type: ignore[arg-type]


def _require_axis(j: JointSpec, axis: tuple[float, float, float], jtype: str, file: str) -> None:
    if j.type != jtype:
        raise URDFError(file, f"joint {j.name!r}", f"must be {jtype}, got {j.type}")
    if not np.allclose(j.axis, axis, atol=1e-12):
        raise URDFError(file, f"joint {j.name!r}", f"axis must be {axis}, got {j.axis}")
    if j.lower is None or j.upper is None or not j.lower < j.upper:
        raise URDFError(file, f"joint {j.name!r}", "needs <limit lower=.. upper=..> with lower < upper")


def parse_urdf(data: bytes | str, file: str = "<string>") -> URDFDescription:
    """Parse and check a closed-chain 6-UPS URDF.

    Args:
        data: The document.
        file: Name used in error messages.

    Returns:
        The checked description.

    Raises:
        UnsafeURDFError: DOCTYPE or entity declarations.
        URDFError: Malformed XML, a missing or dangling loop closure, or a tree
            that is not six ``revolute x, revolute y, prismatic z`` legs.

    """
    root = read_urdf_text(data, file)
    text = data.decode("utf-8") if isinstance(data, bytes) else data  # checked to be UTF-8 above
    _check_inertials(root, file)
    links = {el.get("name", "") for el in root.findall("link")}
    joints = [_joint(el, file) for el in root.findall("joint")]
    by_child = {j.child: j for j in joints}
    for j in joints:
        for end in (j.parent, j.child):
            if end not in links:
                raise URDFError(file, f"joint {j.name!r}", f"names link {end!r}, which does not exist")
    closures = [_closure(el, file, links) for el in root.findall(LOOP_JOINT_TAG)]
    if len(closures) != 6:
        raise URDFError(
            file, LOOP_JOINT_TAG, f"a 6-UPS platform needs six spherical loop closures, found {len(closures)}"
        )
    floating = [j for j in joints if j.type == "floating"]
    if len(floating) != 1:
        raise URDFError(file, "joint", f"exactly one floating joint (the platform) is needed, found {len(floating)}")
    fj = floating[0]
    if not np.allclose(fj.xyz, 0, atol=1e-12) or not np.allclose(fj.rpy, 0, atol=1e-12):
        raise URDFError(file, f"joint {fj.name!r}", "the floating joint's origin must be the identity")
    platform = fj.child
    legs = []
    for c in closures:
        where = f"{LOOP_JOINT_TAG} {c.name!r}"
        if c.link2 != platform:
            raise URDFError(file, where, f"<link2> must be the platform link {platform!r}, got {c.link2!r}")
        if not np.allclose(c.xyz1, 0, atol=1e-12):
            raise URDFError(file, where, "<link1 xyz> must be 0 0 0: the rod frame is the spherical-joint centre")
        chain: list[JointSpec] = []
        link = c.link1
        for _ in range(3):
            parent_joint = by_child.get(link)
            if parent_joint is None:
                raise URDFError(file, where, f"link {link!r} has no parent joint; a leg needs three joints")
            chain.append(parent_joint)
            link = parent_joint.parent
        pz, ry, rx = chain
        _require_axis(pz, (0.0, 0.0, 1.0), "prismatic", file)
        _require_axis(ry, (0.0, 1.0, 0.0), "revolute", file)
        _require_axis(rx, (1.0, 0.0, 0.0), "revolute", file)
        for j in (pz, ry):
            if not (np.allclose(j.xyz, 0, atol=1e-12) and np.allclose(j.rpy, 0, atol=1e-12)):
                raise URDFError(
                    file, f"joint {j.name!r}", "origin must be the identity (axes of a leg meet at the joint centre)"
                )
        if rx.parent != fj.parent:
            raise URDFError(
                file, f"joint {rx.name!r}", f"a leg must start on the base link {fj.parent!r}, not {rx.parent!r}"
            )
        legs.append(LegSpec(rx, ry, pz, c))
    if len({leg.closure.link1 for leg in legs}) != 6:
        raise URDFError(file, LOOP_JOINT_TAG, "each of the six loop closures must close a different leg")
    desc = URDFDescription(file, text, fj.parent, platform, fj.name, tuple(legs))
    for name, pts in (("base", desc.base_joint_centres()), ("platform", desc.platform_joint_centres())):
        centroid = pts.mean(axis=0)
        if np.linalg.norm(centroid) > 1e-9:
            raise URDFError(
                file, f"{name} frame", f"origin must be the centroid of the six {name} joints; centroid is {centroid}"
            )
    return desc


def load_urdf_file(path: str | Path) -> URDFDescription:
    """Read and check a URDF file.

    Raises:
        URDFError: The file cannot be read or fails the checks of :func:`parse_urdf`.

    """
    p = Path(path)
    try:
        data = read_bounded(p, "urdf")
    except FileRefused as exc:
        raise URDFError(str(p), "", exc.reason) from exc
    return parse_urdf(data, str(p))


def package_root(urdf_dir: Path) -> Path:
    """The URDF's own package folder: the nearest ancestor holding a ``package.xml``, else the URDF's folder."""
    d = Path(urdf_dir).resolve()
    for cand in (d, *d.parents):
        if (cand / "package.xml").is_file():
            return cand
    return d


def _package_name(root: Path) -> str:
    try:
        el = ET.fromstring((root / "package.xml").read_bytes()).find("name")
    except (OSError, ET.ParseError):
        return root.name
    return el.text.strip() if el is not None and el.text else root.name


def resolve_mesh_path(filename: str, urdf_dir: str | Path, file: str = "<urdf>") -> Path:
    """Resolve a ``<mesh filename=..>`` strictly inside the URDF's own package folder.

    Accepted: ``package://<this package>/...``, ``file://`` or plain paths
    (relative to the URDF's folder) that stay inside :func:`package_root`.
    Anything else (another package, an absolute path elsewhere, ``..`` escaping
    the package) is refused, so no file from outside lands in an exported page.

    Raises:
        UnsafeURDFError: The path leaves the package folder or names another package.
        URDFError: The file does not exist.
    """
    root = package_root(Path(urdf_dir))
    name = _package_name(root)
    where = f"mesh {filename!r}"
    if filename.startswith("package://"):
        pkg, _, rest = filename[len("package://") :].partition("/")
        if pkg not in (name, root.name):
            raise UnsafeURDFError(file, where, f"names package {pkg!r}; only this URDF's package {name!r} is allowed")
        candidate = root / rest
    elif filename.startswith("file://"):
        candidate = Path(filename[len("file://") :])
    elif "://" in filename:
        raise UnsafeURDFError(file, where, "only package://, file:// and plain paths are accepted")
    else:
        candidate = Path(filename)
    if not candidate.is_absolute():
        candidate = Path(urdf_dir) / candidate
    resolved = candidate.resolve()
    if resolved != root and root not in resolved.parents:
        raise UnsafeURDFError(file, where, f"resolves to {resolved}, outside the package folder {root}")
    if not resolved.is_file():
        raise URDFError(file, where, f"no such mesh file {resolved}")
    return resolved
