"""Validation of parameter dataclasses: one helper for every frozen parameter set.

Each check raises :class:`~stewart_pin.errors.ParameterError` naming the class,
the field, the value and the allowed range, so a bad value in a scenario file
or a script is refused where it is given, before anything runs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import ParameterError

__all__ = ["check_number", "check_per_leg"]


def check_number(
    owner: object | str,
    field: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """A finite real number within ``[low, high]`` (open ends where asked); returned as ``float``.

    Args:
        owner: The dataclass instance (or its name) the field belongs to.
        field: The field's name.
        value: The value to check; ``bool`` is refused.
        low: Lower bound, or ``None``.
        high: Upper bound, or ``None``.
        low_open: Whether ``low`` itself is excluded.
        high_open: Whether ``high`` itself is excluded.
        unit: Unit for the message, for example ``"m"``.

    Raises:
        ParameterError: Not a finite number in range.

    """
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    ok = ok and math.isfinite(float(value))
    if ok and low is not None:
        ok = value > low if low_open else value >= low
    if ok and high is not None:
        ok = value < high if high_open else value <= high
    if not ok:
        raise ParameterError(_name(owner), field, value, "must be " + _allowed(low, high, low_open, high_open, unit))
    return float(value)


#: Largest per-leg quantity accepted (in SI: a force per volt, a damping, a friction): far beyond any
#: cylinder, and far enough below the float range that the force law's sums cannot overflow.
PER_LEG_MAX = 1e12


def check_per_leg(
    owner: object | str, field: str, value: Any, minimum: float, *, strict: bool, unit: str = ""
) -> np.ndarray:
    """One number or six, each finite and ``> minimum`` (``strict``) or ``>= minimum``; returned read-only, shape (6,).

    Raises:
        ParameterError: Not broadcastable to six legs, or a leg's value out of range.

    """
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (6,)).copy()
    except (TypeError, ValueError) as exc:
        raise ParameterError(_name(owner), field, value, "must be a number or six numbers") from exc
    bad = ~np.isfinite(arr) | ((arr <= minimum) if strict else (arr < minimum)) | (np.abs(arr) > PER_LEG_MAX)
    if np.any(bad):
        rel = ">" if strict else ">="
        u = f" [{unit}]" if unit else ""
        raise ParameterError(
            _name(owner),
            field,
            value,
            f"every leg's value must be finite, {rel} {minimum:g} and at most {PER_LEG_MAX:g}{u}",
        )
    arr.setflags(write=False)
    return arr


def _name(owner: object | str) -> str:
    return owner if isinstance(owner, str) else type(owner).__name__


def _allowed(low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str) -> str:
    u = f" [{unit}]" if unit else ""
    if low is None and high is None:
        return "a finite number" + u
    if high is None:
        return f"a finite number {'>' if low_open else '>='} {low:g}{u}"
    if low is None:
        return f"a finite number {'<' if high_open else '<='} {high:g}{u}"
    lb, rb = ("(" if low_open else "["), (")" if high_open else "]")
    return f"a finite number in {lb}{low:g}, {high:g}{rb}{u}"
