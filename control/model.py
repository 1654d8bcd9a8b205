"""What a controller may know: a nominal leg model, measurements and the reference.

The controllers never see the plant. They take any object with the fields of
:class:`NominalLegModel` (``M_TL``, ``C_TL``, ``K_sv`` per leg, the Eq. 22 model
``M_TL ldd + C_TL ld + Psi = K_sv u``), measured leg lengths, and a reference
with fields ``l``, ``ld``, ``ldd``. In the observer's state form

.. math:: \\ddot x = f(x) + b u + \\Psi_a, \\quad f = -(C_{TL}/M_{TL})\\,\\dot x, \\quad b = K_{sv}/M_{TL}
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .errors import ControlInputError, GainError

__all__ = [
    "NominalLegModel",
    "LegLimits",
    "LegReferenceLike",
    "StateForm",
    "state_form",
    "vector6",
    "check_positive",
    "sat",
    "clip",
]


class NominalLegModel(Protocol):
    """The nominal model of Eq. 22, one value per leg."""

    M_TL: Any
    C_TL: Any
    K_sv: Any


@dataclass(frozen=True)
class LegLimits:
    """What a controller must know of the machine beyond the nominal model: the rig's limits.

    The caller takes them from its rig (``stewart_pin.Rig``: the actuator's ``u_max``, the
    platform's stroke), so a controller never assumes a machine's sizes.

    Two more facts of the machine let the controllers' defaults be designed for it
    (:mod:`~stewart_pin.control.synthesis`); a caller that does not know them leaves the defaults:

    Attributes:
        u_max: Valve command limit [V], > 0.
        stroke_centre: Mid-stroke leg length [m] (the FAN's input scaling maps it to 0).
        stroke_half: Half the stroke [m], > 0 (mapped to +-1 by the FAN).
        modal_mass_factors: The rigid body's moving masses seen by the legs in its six coupled
            modes, over the nominal ``M_TL`` (the eigenvalues of the cylinder-space inertia over the
            nominal; ``(1.0,)``: the legs taken as decoupled). A leg-by-leg controller meets each
            mode as a leg of that mass, so its sampled loop must be stable for each.
        unmodelled_mode: The slowest mode the nominal model leaves out [rad/s] (the oil columns
            on the rigid body, for a valve-controlled rig), or ``None`` if there is none: a loop
            or an observer faster than about a third of it excites it.
    """

    u_max: float
    stroke_centre: float
    stroke_half: float
    modal_mass_factors: tuple[float, ...] = (1.0,)
    unmodelled_mode: float | None = None

    def __post_init__(self) -> None:
        """All finite; ``u_max``, ``stroke_half``, every factor and the mode > 0."""
        check_positive(self, "u_max", "stroke_half")
        if not (isinstance(self.stroke_centre, (int, float)) and math.isfinite(self.stroke_centre)):
            raise GainError("LegLimits.stroke_centre", self.stroke_centre, "a finite number [m]")
        f = self.modal_mass_factors
        if not (
            isinstance(f, tuple)
            and f
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0 for v in f)
        ):
            raise GainError("LegLimits.modal_mass_factors", f, "a non-empty tuple of finite numbers > 0")
        w = self.unmodelled_mode
        if w is not None and not (
            isinstance(w, (int, float)) and not isinstance(w, bool) and math.isfinite(w) and w > 0
        ):
            raise GainError("LegLimits.unmodelled_mode", w, "None or a finite number > 0 [rad/s]")


class LegReferenceLike(Protocol):
    """Desired leg lengths [m], velocities [m/s] and accelerations [m/s^2], each (6,)."""

    l: np.ndarray
    ld: np.ndarray
    ldd: np.ndarray


@dataclass(frozen=True, eq=False)
class StateForm:
    """Per-leg state-form coefficients: ``xdd = -a xd + b u + Psi_a``.

    Attributes:
        a: ``C_TL / M_TL`` [1/s], shape (6,).
        b: ``K_sv / M_TL`` [m/(s^2 V)], shape (6,).
        M_TL: Nominal mass [kg], shape (6,) (to turn ``Psi_a`` back into force).
    """

    a: np.ndarray
    b: np.ndarray
    M_TL: np.ndarray


def state_form(model: NominalLegModel) -> StateForm:
    """Validate a nominal model and return its state-form coefficients.

    Raises:
        GainError: A non-positive or non-finite mass, damping or spool constant.
    """
    vals = {}
    for name in ("M_TL", "C_TL", "K_sv"):
        try:
            arr = np.broadcast_to(np.asarray(getattr(model, name), dtype=float), (6,)).copy()
        except (AttributeError, TypeError, ValueError) as exc:
            raise GainError(f"nominal.{name}", getattr(model, name, None), "six finite numbers > 0") from exc
        if not np.all(np.isfinite(arr) & (arr > 0)):
            raise GainError(f"nominal.{name}", arr.tolist(), "finite and > 0 for every leg")
        vals[name] = arr
    return StateForm(vals["C_TL"] / vals["M_TL"], vals["K_sv"] / vals["M_TL"], vals["M_TL"])


def vector6(value: Any, name: str, check_finite: bool = True, rows: int | None = None) -> np.ndarray:
    """A float array of shape (6,) (or ``(rows, 6)``), finite unless ``check_finite`` is false, or :class:`ControlInputError`."""
    shape = (6,) if rows is None else (rows, 6)
    if type(value) is np.ndarray and value.shape == shape and value.dtype == np.float64 and not check_finite:
        return value
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ControlInputError(f"{name}: expected shape {shape}, got {arr.shape}")
    if check_finite and not np.isfinite(arr).all():
        raise ControlInputError(f"{name}: contains NaN or inf")
    return arr


def check_positive(obj: object, *names: str, allow_zero: tuple[str, ...] = ()) -> None:
    """Raise :class:`GainError` unless each named field is a finite number > 0 (>= 0 if allowed)."""
    for name in names:
        v = getattr(obj, name)
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        ok = ok and (v >= 0 if name in allow_zero else v > 0)
        if not ok:
            raise GainError(f"{type(obj).__name__}.{name}", v, ">= 0" if name in allow_zero else "a finite number > 0")


def sat(x: np.ndarray) -> np.ndarray:
    """Unit saturation: ``x`` inside [-1, 1], its sign outside (NaN stays NaN)."""
    return np.minimum(np.maximum(x, -1.0), 1.0)


def clip(x: np.ndarray, lo: float, hi: float, out: np.ndarray | None = None) -> np.ndarray:
    """``x`` clipped to ``[lo, hi]`` (NaN stays NaN), optionally in place."""
    if out is None:
        return np.minimum(np.maximum(x, lo), hi)
    np.maximum(x, lo, out=out)
    return np.minimum(out, hi, out=out)
