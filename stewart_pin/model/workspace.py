"""Workspace analysis of a platform: single-axis reach and the reachable fraction of a pose box.

Both rest on :meth:`~stewart_pin.model.kinematics.StewartKinematics.workspace_mask`
(stroke, universal and spherical joint limits, conditioning of ``J``), so they
report exactly what the simulator and the scenario checks accept.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .kinematics import StewartKinematics

__all__ = ["AXES", "DEFAULT_SPAN", "reach_span", "single_axis_reach", "workspace_fraction", "platform_summary"]

#: Pose axes in the order of ``q``.
AXES = ("x", "y", "z", "roll", "pitch", "yaw")
#: Half-widths of the reference rig's pose box [m, m, m, rad, rad, rad] (its workspace fraction's box).
DEFAULT_SPAN = np.array([0.3, 0.3, 0.3, np.radians(30), np.radians(30), np.radians(40)])


def reach_span(kinematics: StewartKinematics) -> np.ndarray:
    """Half-widths of a search that holds any rig's whole reach [m, m, m, rad, rad, rad].

    The search brackets ``[0, 2 span]``: translations up to twice the longest leg (no pose
    beyond it keeps every leg within its stroke) and rotations up to pi (a half turn).
    """
    l_max = float(np.max(kinematics.stroke[:, 1]))
    return np.array([l_max, l_max, l_max, np.pi / 2, np.pi / 2, np.pi / 2])


def single_axis_reach(
    kinematics: StewartKinematics,
    home: np.ndarray,
    span: np.ndarray | None = None,
    iterations: int = 40,
    edges: dict[str, list[bool]] | None = None,
) -> dict[str, list[float]]:
    """Largest pure excursion from ``home`` along each pose axis, both signs, by bisection.

    Args:
        kinematics: The mechanism's kinematics.
        home: Start pose [m, rad], shape (6,), inside the workspace.
        span: Half-width of the search per axis; the bracket is ``[0, 2 span]``
            (default: :func:`reach_span`, from the geometry).
        iterations: Bisection steps (40 resolves 1e-12 of the bracket).
        edges: If given, filled with ``{axis: [bool, bool]}``: whether that reach is the edge of the
            search (the true reach is then at least it).

    Returns:
        ``{axis: [negative reach, positive reach]}`` [m or rad].

    """
    span = reach_span(kinematics) if span is None else np.asarray(span, dtype=float)
    reach = {}
    for i, axis in enumerate(AXES):
        limits = []
        for sign in (-1.0, 1.0):
            lo, hi = 0.0, float(span[i]) * 2
            for _ in range(iterations):
                mid = 0.5 * (lo + hi)
                pose = np.array(home, dtype=float)
                pose[i] += sign * mid
                if kinematics.workspace_mask(pose):
                    lo = mid
                else:
                    hi = mid
            limits.append(sign * lo)
            if edges is not None:
                edges.setdefault(axis, []).append(lo >= 2 * float(span[i]) * (1 - 1e-9))
        reach[axis] = limits
    return reach


def workspace_fraction(
    kinematics: StewartKinematics,
    home: np.ndarray,
    span: np.ndarray = DEFAULT_SPAN,
    samples: int = 20000,
    seed: int = 0,
) -> tuple[float, int]:
    """Fraction of uniformly drawn poses in ``home +- span`` that satisfy every workspace limit.

    Returns:
        ``(fraction, number of poses inside)``.

    """
    rng = np.random.default_rng(seed)
    cand = np.asarray(home, dtype=float) + rng.uniform(-1, 1, size=(samples, 6)) * span
    mask = kinematics.workspace_mask(cand)
    return float(mask.mean()), int(mask.sum())


def _size(kinematics: StewartKinematics) -> np.ndarray:
    """Scale of the workspace box: translations with the stroke (the reference's 0.5 m), rotations as they are."""
    stroke = float(np.mean(kinematics.stroke[:, 1] - kinematics.stroke[:, 0]))
    return np.array([stroke / 0.5] * 3 + [1.0] * 3)


def platform_summary(platform: Any) -> dict[str, Any]:
    """Masses, home geometry and workspace figures of a :class:`~stewart_pin.StewartPlatform` (JSON-ready)."""
    kin = platform.kinematics
    home = platform.home_pose
    fraction, inside = workspace_fraction(kin, home, DEFAULT_SPAN * _size(kin))
    edges: dict[str, list[bool]] = {}
    reach = single_axis_reach(kin, home, edges=edges)
    return {
        "urdf": str(platform.urdf_path) if platform.urdf_path else None,
        "total_moving_mass_kg": platform.total_moving_mass,
        "body_masses_kg": platform.body_masses(),
        "home_pose": home.tolist(),
        "home_leg_lengths_m": platform.leg_lengths(home).tolist(),
        "stroke_limits_m": platform.stroke_limits.tolist(),
        "home_jacobian_condition": float(kin.condition_number(platform.leg_jacobian(home))),
        "single_axis_reach": reach,
        "single_axis_reach_at_search_edge": edges,
        "workspace_fraction_of_box": fraction,
        "workspace_box_half_widths": (DEFAULT_SPAN * _size(kin)).tolist(),
        "workspace_samples": inside,
    }
