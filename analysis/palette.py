"""Colours shared by every figure, the animation page and the report.

A controller keeps its colour everywhere (figures, the page's labels and
plot): a registered controller has the colour it declares
(:class:`~stewart_pin.control.ControllerSpec`), other names take the next free
colour of the spare palette in the order they come. The leg-error colour scale
of the animated rods is one fixed logarithmic map, stated in the page.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping

import numpy as np

from .runs import registry

__all__ = [
    "controller_colours",
    "ERROR_SCALE_M",
    "error_rgb",
    "error_scale_stops",
]

_SPARE = ("#ff7f0e", "#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd", "#e6550d")

#: Leg errors mapped to rod colours, [m]: green at or below the first, red at or above the second,
#: logarithmic in between (tracking errors of the controllers span 0.01 to 15 mm).
ERROR_SCALE_M = (1e-4, 1e-2)


def controller_colours(names: Iterable[str], declared: Mapping[str, str] | None = None) -> dict[str, str]:
    """Name -> ``#rrggbb`` for ``names``: each controller's declared colour, spare colours for others in order.

    Args:
        names: The controllers to draw.
        declared: Name -> colour as registered (default: the analysis registry's,
            :func:`~stewart_pin.analysis.runs.registry`).
    """
    if declared is None:
        declared = registry().colours()
    out: dict[str, str] = {}
    taken = set(declared.values())
    # the spares no controller declared first, then the whole spare palette over and over: any number of names
    spare = itertools.chain([c for c in _SPARE if c not in taken], itertools.cycle(_SPARE))
    for name in names:
        out[name] = declared.get(name) or next(spare)
    return out


def _ramp(x: np.ndarray) -> np.ndarray:
    """Green (0) through yellow (0.5) to red (1), shape (..., 3) in [0, 1]."""
    x = np.clip(x, 0.0, 1.0)
    return np.stack([np.minimum(1.0, 2 * x), np.minimum(1.0, 2 * (1 - x)) * 0.85, np.full_like(x, 0.1)], axis=-1)


def _position(err_m: np.ndarray) -> np.ndarray:
    lo, hi = ERROR_SCALE_M
    e = np.maximum(np.abs(np.asarray(err_m, dtype=float)), lo)
    return (np.log10(e) - math.log10(lo)) / (math.log10(hi) - math.log10(lo))


def error_rgb(err_m: np.ndarray) -> np.ndarray:
    """Rod colour of a leg error [m] (any shape) on :data:`ERROR_SCALE_M`: RGB in [0, 1], shape (..., 3)."""
    return _ramp(_position(err_m))


def error_scale_stops(n: int = 5) -> list[tuple[float, str]]:
    """``n`` (error [m], ``#rrggbb``) stops of the scale, evenly spaced in log, for the page's colour bar."""
    lo, hi = ERROR_SCALE_M
    errs = np.logspace(math.log10(lo), math.log10(hi), n)
    return [(float(e), to_hex(c)) for e, c in zip(errs, error_rgb(errs), strict=True)]


def to_hex(rgb: Iterable[float]) -> str:
    """``#rrggbb`` of an RGB triple in [0, 1]."""
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in list(rgb)[:3])
    return f"#{r:02x}{g:02x}{b:02x}"
