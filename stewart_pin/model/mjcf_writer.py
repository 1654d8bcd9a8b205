"""A geometry's platform written as MJCF (the reader and the translation are :mod:`.mjcf`)."""

from __future__ import annotations

from pathlib import Path

from ..atomic import atomic_write
from .geometry import StewartGeometry
from .mjcf import urdf_to_mjcf
from .platform import StewartPlatform
from .urdf_writer import generate_urdf

__all__ = ["write_mjcf"]


def write_mjcf(path: str | Path, geometry: StewartGeometry | None = None, *, free_body_at_top: bool = True) -> Path:
    """Write a geometry's platform as MJCF, assembled at its home pose (atomically); returns the path.

    MuJoCo and Pinocchio both load the file: the platform's free body is at the top level of
    ``<worldbody>`` (MuJoCo allows a free joint only there), the legs' ``<connect>`` constraints
    join it to the rods. ``free_body_at_top=False`` nests it in the base, as the URDF's tree is.
    """
    g = geometry if geometry is not None else StewartGeometry()
    text = generate_urdf(g)
    platform = StewartPlatform.from_geometry(g)
    home = platform.home_pose
    mjcf = urdf_to_mjcf(text, platform.leg_lengths(home), home, free_body_at_top=free_body_at_top)
    dest = Path(path)
    atomic_write(dest, mjcf)
    return dest
