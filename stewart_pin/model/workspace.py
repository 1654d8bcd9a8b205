"""Workspace analysis of a platform: single-axis reach and the reachable fraction of a pose box.

Both rest on :meth:`~stewart_pin.model.kinematics.StewartKinematics.workspace_mask`
(stroke, universal and spherical joint limits, conditioning of ``J``), so they
report exactly what the simulator and the scenario checks accept.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .kinematics import StewartKinematics

__all__ = ["AXES", "DEFAULT_SPAN", "single_axis_reach", "workspace_fraction", "platform_summary"]

#: Pose axes in the order of ``q``.
AXES = ("x", "y", "z", "roll", "pitch", "yaw")
#: Half-widths of the pose box searched about home [m, m, m, rad, rad, rad].
DEFAULT_SPAN = np.array([0.3, 0.3, 0.3, np.radians(30), np.radians(30), np.radians(40)])


def single_axis_reach(
    kinematics: StewartKinematics, home: np.ndarray, span: np.ndarray = DEFAULT_SPAN, iterations: int = 40
) -> dict[str, list[float]]:
    """Largest pure excursion from ``home`` along each pose axis, both signs, by bisection.

    Args:
        kinematics: The mechanism's kinematics.
        home: Start pose [m, rad], shape (6,), inside the workspace.
        span: Half-width of the search per axis; the bracket is ``[0, 2 span]``.
        iterations: Bisection steps (40 resolves 1e-12 of the bracket).

    Returns:
        ``{axis: [negative reach, positive reach]}`` [m or rad].

    """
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


def platform_summary(platform: Any) -> dict[str, Any]:
    """Masses, home geometry and workspace figures of a :class:`~stewart_pin.StewartPlatform` (JSON-ready)."""
    kin = platform.kinematics
    home = platform.home_pose
    fraction, inside = workspace_fraction(kin, home)
    return {
        "urdf": str(platform.urdf_path) if platform.urdf_path else None,
        "total_moving_mass_kg": platform.total_moving_mass,
        "body_masses_kg": platform.body_masses(),
        "home_pose": home.tolist(),
        "home_leg_lengths_m": platform.leg_lengths(home).tolist(),
        "stroke_limits_m": platform.stroke_limits.tolist(),
        "home_jacobian_condition": float(kin.condition_number(platform.leg_jacobian(home))),
        "single_axis_reach": single_axis_reach(kin, home),
        "workspace_fraction_of_box": fraction,
        "workspace_samples": inside,
    }
