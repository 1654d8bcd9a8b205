"""Nominal linear model (Eq. 22) and the ground-truth perturbation it leaves.

The controllers see each leg as the constant linear system

.. math::
    M_{TL} \\ddot l + C_{TL} \\dot l + \\Psi = K_{sv} u \\qquad (Eq.~22)

with ``M_TL``, ``C_TL`` constant diagonal. Everything else is the perturbation
``Psi``. Along any trajectory of the true plant (Eq. 21)

.. math::
    \\Psi = K_{sv} u - M_{TL} \\ddot l - C_{TL} \\dot l
         = (M_T - M_{TL}) \\ddot l + (C_T - C_{TL}) \\dot l + G_T + F_{fr}
           - J^{-T} w + (K_{sv} - K_{sv}^{true})\\, \\mathrm{sat}(u)

(the last term vanishes when the nominal spool constant is the true one). In
the observer's state form the perturbation is an acceleration,
``Psi_a = -Psi / M_TL`` (``xdd = -(C_TL/M_TL) xd + (K_sv/M_TL) u + Psi_a``).
"""

from __future__ import annotations

import importlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, MissingExtraError, as_finite_array
from ..lazy import lazy_module
from ..params import check_per_leg
from .actuator import HydraulicActuator, TotalDynamics

signal = lazy_module("scipy.signal")  # imported at its first use (stewart_pin.lazy)

__all__ = [
    "NominalModel",
    "PerturbationDecomposition",
    "decompose_perturbation",
    "perturbation_from_input",
    "perturbation_rows",
    "interval_mean_perturbation",
]


@dataclass(frozen=True, eq=False)
class NominalModel:
    """Constant diagonal nominal model of Eq. 22 (one value per leg).

    Attributes:
        M_TL: Nominal leg mass [kg], shape (6,).
        C_TL: Nominal leg damping [N s/m], shape (6,).
        K_sv: Nominal spool constant [N/V], shape (6,).
        source: Where the numbers come from (``"analytic"``, ``"identified"``, ...).

    """

    M_TL: np.ndarray | float
    C_TL: np.ndarray | float
    K_sv: np.ndarray | float
    source: str = "given"

    def __post_init__(self) -> None:
        """Broadcast to six legs and require positive values."""
        for name in ("M_TL", "C_TL", "K_sv"):
            object.__setattr__(self, name, check_per_leg(self, name, getattr(self, name), 0.0, strict=True))

    @classmethod
    def analytic(cls, total_at_home: TotalDynamics, actuator: HydraulicActuator) -> NominalModel:
        """Diagonals of ``M_T`` and ``C_T`` at rest at the home pose.

        At rest ``C~ = 0``, so ``C_TL = C_A + viscous friction``; ``K_sv`` is the
        actuator's. Build ``total_at_home`` on a platform carrying the payload
        the controller is designed for.
        """
        M = np.diag(total_at_home.M_T).copy()
        C = np.diag(total_at_home.C_T) + np.asarray(actuator.viscous_friction)
        return cls(M, C, np.array(actuator.K_sv), source="analytic")

    @classmethod
    def identified(cls, M_TL: np.ndarray, C_TL: np.ndarray, K_sv: np.ndarray) -> NominalModel:
        """A nominal model from fitted values (for example, signal-compression identification)."""
        return cls(M_TL, C_TL, K_sv, source="identified")

    def with_pole_at_most(self, w: float | None) -> NominalModel:
        """The same leg with its pole ``a = C_TL / M_TL`` at most ``w`` [rad/s], its velocity gain kept.

        A leg whose velocity follows the valve through an oil column of natural frequency ``w``
        cannot answer a command faster than about ``1 / w``, but an open-loop fit of the first-order
        velocity response (:func:`~stewart_pin.simulation.identification.identify_nominal`) can put
        its pole far above it (the spool and the first pressure transient). Where it does, ``M_TL``
        is raised to ``C_TL / w``: the pole moves to ``w``, ``C_TL`` and ``K_sv`` stay, so the
        steady velocity per volt ``K_sv / C_TL`` is the identified one (``docs/physics.md``,
        "The nominal leg on the hydraulic plant"). Legs already slower are unchanged; ``w = None``
        (a plant with no mode the nominal model leaves out) returns this model.

        Raises:
            InputError: ``w`` is not ``None`` or a finite number > 0.
        """
        if w is None:
            return self
        if isinstance(w, bool) or not (isinstance(w, (int, float)) and math.isfinite(w) and w > 0):
            raise InputError("w", f"must be None or a finite number > 0 [rad/s], got {w!r}")
        C = np.asarray(self.C_TL, dtype=float)
        M = np.maximum(np.asarray(self.M_TL, dtype=float), C / float(w))
        if np.array_equal(M, self.M_TL):
            return self
        return NominalModel(M, C, self.K_sv, source=f"{self.source}, pole capped at {float(w):.4g} rad/s")

    def acceleration_form(self) -> tuple[np.ndarray, np.ndarray]:
        """``(a, b)`` of the observer's model ``xdd = -a xd + b u + Psi_a``: ``a = C_TL/M_TL``, ``b = K_sv/M_TL``."""
        return np.asarray(self.C_TL) / self.M_TL, np.asarray(self.K_sv) / self.M_TL

    def _leg(self, leg: int) -> tuple[float, float, float]:
        if isinstance(leg, bool) or not isinstance(leg, (int, np.integer)) or not 0 <= leg < 6:
            raise InputError("leg", f"must be 0..5, got {leg!r}")
        return float(np.asarray(self.M_TL)[leg]), float(np.asarray(self.C_TL)[leg]), float(np.asarray(self.K_sv)[leg])

    def to_lti(self, leg: int | None = None, dt: float | None = None) -> Any:
        """The nominal leg ``l(s)/u(s) = K_sv / (M_TL s^2 + C_TL s)`` as a ``scipy.signal`` system.

        Args:
            leg: 0-5 for one leg; ``None`` for a list of the six.
            dt: Sample period [s]: the zero-order-hold equivalent (a discrete ``TransferFunction``
                with ``dt``, the model the identification fits); ``None``: continuous.

        Returns:
            ``scipy.signal.TransferFunction`` [m/V] (or a list of six).
        """
        if leg is None:
            return [self.to_lti(i, dt) for i in range(6)]
        M, C, K = self._leg(leg)
        num, den = [K], [M, C, 0.0]
        if dt is None:
            return signal.TransferFunction(num, den)
        if isinstance(dt, bool) or not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise InputError("dt", f"must be a finite number > 0 [s], got {dt!r}")
        numd, dend, _ = signal.cont2discrete((num, den), float(dt), method="zoh")
        numd = np.atleast_1d(np.squeeze(numd))
        first = int(np.argmax(np.abs(numd) > 1e-12 * np.abs(numd).max()))  # the ZOH leaves a zero leading term
        return signal.TransferFunction(numd[first:], dend, dt=float(dt))

    def to_control(self, leg: int | None = None, dt: float | None = None) -> Any:
        """The same system as :meth:`to_lti`, as a python-control ``TransferFunction`` (the ``control`` extra).

        Python-control is imported only here, by its own name: ``import control`` keeps
        meaning python-control beside ``stewart_pin.control``.

        Raises:
            MissingExtraError: python-control is not installed (``pip install 'stewart-pin[control]'``).
        """
        ct = python_control()
        if leg is None:
            return [self.to_control(i, dt) for i in range(6)]
        M, C, K = self._leg(leg)
        sys = ct.tf([K], [M, C, 0.0])
        if dt is None:
            return sys
        if isinstance(dt, bool) or not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise InputError("dt", f"must be a finite number > 0 [s], got {dt!r}")
        return ct.sample_system(sys, float(dt), method="zoh")

    def to_dict(self) -> dict[str, object]:
        """Plain-data form (JSON-ready)."""
        return {
            "M_TL": np.asarray(self.M_TL).tolist(),
            "C_TL": np.asarray(self.C_TL).tolist(),
            "K_sv": np.asarray(self.K_sv).tolist(),
            "source": self.source,
        }


def python_control() -> Any:
    """The python-control module (``import control``), even from inside a checkout of this package.

    In a checkout, the source folder ``control/`` (this package's controllers, installed as
    ``stewart_pin.control``) can sit on ``sys.path`` before python-control and refuses to be
    imported as ``control``; the search then skips that folder.

    Raises:
        MissingExtraError: python-control is not installed.
    """
    try:
        module = importlib.import_module("control")
        if hasattr(module, "tf"):
            return module
    except ImportError as exc:
        if "stewart_pin.control" not in str(exc):
            raise MissingExtraError("control", "control") from exc
    sys.modules.pop("control", None)

    def ours(entry: str) -> bool:
        init = Path(entry or ".").resolve() / "control" / "__init__.py"
        return init.is_file() and "stewart_pin.control" in init.read_text(encoding="utf-8", errors="replace")

    saved = list(sys.path)
    try:
        sys.path[:] = [p for p in saved if not ours(p)]
        module = importlib.import_module("control")
    except ImportError as exc:
        raise MissingExtraError("control", "control") from exc
    finally:
        sys.path[:] = saved
    if not hasattr(module, "tf"):
        raise MissingExtraError("control", "control")
    return module


def perturbation_from_input(
    nominal: NominalModel, u_applied: np.ndarray, ld: np.ndarray, ldd: np.ndarray
) -> np.ndarray:
    """``Psi = K_sv u - M_TL ldd - C_TL ld`` [N] (Eq. 22 solved for Psi), shape (6,) or (N, 6).

    Args:
        nominal: The nominal model.
        u_applied: Valve command after saturation [V].
        ld: Leg velocities [m/s].
        ldd: Leg accelerations [m/s^2].

    """
    return perturbation_rows(nominal.K_sv, nominal.M_TL, nominal.C_TL, u_applied, ld, ldd)  # type: ignore[arg-type]


def perturbation_rows(
    K_sv: np.ndarray, M_TL: np.ndarray, C_TL: np.ndarray, u_applied: np.ndarray, ld: np.ndarray, ldd: np.ndarray
) -> np.ndarray:
    """:func:`perturbation_from_input` on the nominal model's parameters as arrays: rows of several models at once.

    ``K_sv`` [N/V], ``M_TL`` [kg], ``C_TL`` [N s/m] each broadcast against the (N, 6) signals
    (one row per run of a batch, each its own nominal model), element by element the same arithmetic.
    """
    return K_sv * u_applied - M_TL * ldd - C_TL * ld


def interval_mean_perturbation(
    nominal: NominalModel, u_applied: np.ndarray, lengths: np.ndarray, ld: np.ndarray, dt: float
) -> np.ndarray:
    """``Psi_bar_k``: the exact mean of ``Psi`` over each control interval ``[t_k, t_k+1]`` [N], shape (n - 1, 6).

    With the command held over the interval (zero-order hold), Eq. 22 averaged over it gives

    .. math::
        \bar\\Psi_k = K_{sv} u_k - M_{TL} \frac{\\dot l_{k+1} - \\dot l_k}{T} - C_{TL} \frac{l_{k+1} - l_k}{T}

    computable from recorded samples alone: what an estimator that sees one
    sample per period can know of ``Psi`` (``docs/physics.md``, "Metrics").

    Args:
        nominal: The nominal model.
        u_applied: Commands as applied (after saturation) [V], shape (n, 6).
        lengths: True leg lengths at the samples [m], shape (n, 6).
        ld: True leg rates at the samples [m/s], shape (n, 6).
        dt: Control period ``T`` [s].

    """
    inv_t = 1.0 / dt
    return perturbation_from_input(
        nominal, u_applied[:-1], np.diff(lengths, axis=0) * inv_t, np.diff(ld, axis=0) * inv_t
    )


@dataclass(frozen=True, eq=False)
class PerturbationDecomposition:
    """The parts of ``Psi`` at one state [N], each of shape (6,).

    Attributes:
        inertia: Own-leg, configuration-dependent inertia ``(diag M_T - M_TL) ldd``.
        coupling: Inertial coupling between legs ``(M_T - diag M_T) ldd``.
        coriolis: Coriolis and centrifugal ``C~ ld``.
        damping: Damping mismatch ``(C_A - C_TL) ld``.
        gravity: ``G_T``.
        friction: Seal friction ``F_fr(ld)``.
        disturbance: External wrench seen by the legs, ``-J^-T w``.
        gain: Spool-constant mismatch ``(K_sv,nominal - K_sv,true) sat(u)``.

    """

    inertia: np.ndarray
    coupling: np.ndarray
    coriolis: np.ndarray
    damping: np.ndarray
    gravity: np.ndarray
    friction: np.ndarray
    disturbance: np.ndarray
    gain: np.ndarray

    PARTS = ("inertia", "coupling", "coriolis", "damping", "gravity", "friction", "disturbance", "gain")

    @property
    def total(self) -> np.ndarray:
        """``Psi``, the sum of the parts [N], shape (6,)."""
        return sum((getattr(self, p) for p in self.PARTS), np.zeros(6))

    def acceleration(self, nominal: NominalModel) -> np.ndarray:
        """``Psi_a = -Psi / M_TL`` [m/s^2], the observer's form."""
        return -self.total / nominal.M_TL


def decompose_perturbation(
    total: TotalDynamics,
    actuator: HydraulicActuator,
    nominal: NominalModel,
    u: np.ndarray,
    ld: np.ndarray,
    ldd: np.ndarray,
    wrench: np.ndarray | None = None,
) -> PerturbationDecomposition:
    """Split the perturbation of Eq. 22 into its physical parts at one state.

    Args:
        total: Eq. 21 terms at the state.
        actuator: True actuator.
        nominal: The controller's nominal model.
        u: Valve command before saturation [V], shape (6,).
        ld: Leg velocities [m/s], shape (6,).
        ldd: Leg accelerations [m/s^2], shape (6,).
        wrench: External wrench on the platform in pose coordinates
            (generalised force conjugate to ``q``) [N, N m], shape (6,), or ``None``.

    """
    u = as_finite_array(u, "u", (6,))
    ld = as_finite_array(ld, "ld", (6,))
    ldd = as_finite_array(ldd, "ldd", (6,))
    cyl = total.cylinder
    d_MT = np.diag(total.M_T)
    disturbance = np.zeros(6)
    if wrench is not None:
        disturbance = -(cyl.Jinv.T @ as_finite_array(wrench, "wrench", (6,)))
    return PerturbationDecomposition(
        inertia=(d_MT - nominal.M_TL) * ldd,
        coupling=total.M_T @ ldd - d_MT * ldd,
        coriolis=cyl.C @ ld,
        damping=(np.asarray(actuator.C_A) - nominal.C_TL) * ld,
        gravity=total.G_T.copy(),
        friction=actuator.friction(ld),
        disturbance=disturbance,
        gain=(np.asarray(nominal.K_sv) - np.asarray(actuator.K_sv)) * actuator.saturate(u),
    )
