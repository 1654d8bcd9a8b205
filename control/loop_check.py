"""The sampled-data check: a controller's discrete closed loop on its nominal leg, before any run.

Each controller of this package is linear near its operating point (inside its boundary
layers, the valve unsaturated, the network's basis frozen). Its sampled closed loop with
the nominal leg of Eq. 22 (``xdd = -a xd + b u``, held over each period ``T``: the ZOH-exact
map of :func:`~stewart_pin.control.sampling.zoh_coefficients`) is then a linear map whose
spectral radius says whether a small error dies out (below 1) and how fast.

The check runs the controller object itself, so it holds for any controller with the
simulator's interface (a user's too) and needs none of its internals: all six legs start
``1e-4`` of the half stroke off a constant reference (small enough to stay linear), and the
spectral radius is read off the decay of the response (position and ``T`` times velocity) over
windows of 20 samples: ``(W_j / W_i)^(1 / (20 (j - i)))`` over the second half of the response
above its round-off floor, the dominant mode's rate (for a growing response, up to where it
has grown a hundredfold). A response that grows is unstable; one at
1 is a mode that does not decay (a chattering limit cycle in the nonlinear loop).

The margin is the same check on a leg that is not the nominal: its moving mass ``M_TL``
(payload) and its spool constant ``K_sv`` off by declared factors, both ways (four corners):
``a = C_TL / M_TL`` and ``b = K_sv / M_TL`` move as the true machine's would. A controller with
a batched form (:mod:`.batching`) runs all its cases as one loop, one row per case
(:func:`closed_loop_radii`: the same radii bit for bit as one case at a time, in about a third
of the time for five cases).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from .errors import ControlError, GainError
from .model import LegLimits, NominalLegModel, state_form
from .sampling import zoh_coefficients

__all__ = ["LoopMargins", "LoopCheck", "closed_loop_radius", "closed_loop_radii", "check_loop", "decay_rate"]

#: Offset of the initial error, as a fraction of the half stroke: inside every boundary layer.
OFFSET = 1e-4
#: Window of the decay estimate [samples].
WINDOW = 20
#: Below this fraction of the first window the response is at round-off and no longer counted.
FLOOR = 1e-8
#: Above this multiple of the first window a growing response is no longer read (it may have left
#: the linear range).
CEILING = 100.0


@dataclass(frozen=True)
class LoopMargins:
    """How far from the nominal leg the sampled loop must stay stable, and when it is near its margin.

    Attributes:
        mass_factor: The true moving mass ``M_TL`` is between ``1 / mass_factor`` and
            ``mass_factor`` times the nominal (a payload error), > 1.
        ksv_factor: The true ``K_sv`` is between ``1 / ksv_factor`` and ``ksv_factor`` times the
            nominal (a valve-gain error), > 1.
        warn_radius: A spectral radius at or above this, on the nominal leg or at a corner, is
            near the margin (a warning), in (0, 1].
        samples: Length of each response [samples].
    """

    mass_factor: float = 1.5
    ksv_factor: float = 1.3
    warn_radius: float = 0.99
    samples: int = 300

    def __post_init__(self) -> None:
        """Factors finite and > 1, ``warn_radius`` in (0, 1], ``samples`` at least 4 windows."""
        for name in ("mass_factor", "ksv_factor"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 1):
                raise GainError(f"LoopMargins.{name}", v, "a finite number > 1")
        if not (isinstance(self.warn_radius, (int, float)) and 0 < self.warn_radius <= 1):
            raise GainError("LoopMargins.warn_radius", self.warn_radius, "a number in (0, 1]")
        if not (isinstance(self.samples, int) and self.samples >= 4 * WINDOW):
            raise GainError("LoopMargins.samples", self.samples, f"an integer >= {4 * WINDOW}")

    def corners(self) -> tuple[tuple[float, float], ...]:
        """The four ``(mass factor, K_sv factor)`` pairs checked beside the nominal ``(1, 1)``."""
        m, k = self.mass_factor, self.ksv_factor
        return ((1 / m, 1 / k), (1 / m, k), (m, 1 / k), (m, k))


@dataclass(frozen=True)
class LoopCheck:
    """The sampled-data check of one controller.

    Attributes:
        controller: Its name.
        radius: Spectral radius of the sampled loop on the nominal leg.
        worst_radius: The largest over the nominal leg and the margin's corners.
        worst_case: ``(mass factor, K_sv factor)`` of the worst.
        gains: The gains it was checked at (``option -> value`` text), named in the warning.
        margins: What it was checked against.
        modal_radius: The largest over the rig's rigid-body modes, each taken as a leg of that
            mass (``limits.modal_mass_factors``). Reported, and what the reaching ratio is designed
            on, but not a warning: a mode is a leg of that mass only for a controller that is the
            same on every leg and linear, and the network's basis makes smc-fan's loop depend on
            its operating point (on the reference rig the check puts its heaviest mode at 1.005
            where the coupled plant holds a pose to 0.06 mm).
        modal_case: The mass factor of that mode.
    """

    controller: str
    radius: float
    worst_radius: float
    worst_case: tuple[float, float]
    gains: Mapping[str, str]
    margins: LoopMargins
    modal_radius: float = 0.0
    modal_case: float = 1.0

    @property
    def stable(self) -> bool:
        """Stable on the nominal leg and at every corner."""
        return self.worst_radius < 1.0

    @property
    def warning(self) -> str | None:
        """One line naming the gains when the loop is unstable or near its margin, else ``None``."""
        if self.worst_radius < self.margins.warn_radius:
            return None
        m, k = self.worst_case
        where = "on the nominal leg" if (m, k) == (1.0, 1.0) else f"with M_TL x{m:.3g}, K_sv x{k:.3g}"
        state = "unstable" if self.worst_radius >= 1.0 else "near its margin"
        gains = "; ".join(f"{n} = {v}" for n, v in self.gains.items()) or "its defaults"
        return (
            f"{self.controller}: the sampled loop is {state} {where} (spectral radius {self.worst_radius:.3f}, "
            f"nominal leg {self.radius:.3f}); its gains: {gains}"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "controller": self.controller,
            "radius": self.radius,
            "worst_radius": self.worst_radius,
            "worst_case": {"mass_factor": self.worst_case[0], "ksv_factor": self.worst_case[1]},
            "modal_radius": self.modal_radius,
            "modal_mass_factor": self.modal_case,
            "gains": dict(self.gains),
            "stable": self.stable,
        }


def decay_rate(z: np.ndarray) -> float:
    """The dominant rate of a response ``z`` (samples, legs): the largest over the legs."""
    n = (z.shape[0] // WINDOW) * WINDOW
    W = np.sqrt((z[:n].reshape(-1, WINDOW, z.shape[1]) ** 2).sum(axis=1))
    rates = []
    for w in W.T:
        if not np.all(np.isfinite(w)):
            return math.inf
        grown = np.nonzero(w > CEILING * w[0])[0]
        if grown.size:  # growing: read before it leaves the linear range (the valve, the boundary layers)
            last = int(grown[0])
            first = last // 2
            rates.append(float((w[last] / w[first]) ** (1.0 / (WINDOW * max(last - first, 1)))))
            continue
        last = int(np.nonzero(w >= FLOOR * w[0])[0][-1])  # never empty: the first window is above
        first = last // 2
        if last - first < 1 or w[first] == 0.0:
            rates.append(0.0)  # at round-off within two windows: faster than anything measurable
            continue
        rates.append(float((w[last] / w[first]) ** (1.0 / (WINDOW * (last - first)))))
    return max(rates)


def closed_loop_radius(
    factory: Callable[..., Any],
    nominal: NominalLegModel,
    dt: float,
    limits: LegLimits,
    *,
    mass_factor: float = 1.0,
    ksv_factor: float = 1.0,
    samples: int = 300,
    **options: Any,
) -> float:
    """Spectral radius of ``factory``'s controller in closed loop with the sampled leg (see the module doc).

    Args:
        factory: Called as ``factory(nominal, dt, limits=limits, **options)``.
        nominal: The controller's nominal model (``M_TL``, ``C_TL``, ``K_sv`` per leg).
        dt: Control period [s].
        limits: The rig's limits.
        mass_factor: True ``M_TL`` over the nominal.
        ksv_factor: True ``K_sv`` over the nominal.
        samples: Response length [samples].
        **options: The controller's options (its gains).

    Returns:
        The spectral radius (``inf`` if the response overflows).
    """
    return _radius_of(
        factory(nominal, dt, limits=limits, **options), nominal, dt, limits, mass_factor, ksv_factor, samples
    )


def _sampled_leg(
    nominal: NominalLegModel, dt: float, limits: LegLimits, mass_factor: Any, ksv_factor: Any
) -> tuple[Any, ...]:
    """The check's sampled leg and start: ``(e, p, g12, b, l0, x1, x2, reference)``.

    ``mass_factor`` and ``ksv_factor`` are numbers (arrays (6,)) or columns (n, 1) (arrays (n, 6),
    one row per case).
    """
    form = state_form(nominal)
    a = form.a / mass_factor
    b = form.b * ksv_factor / mass_factor
    e, p, _, g12 = zoh_coefficients(a, dt)
    shape = np.broadcast_shapes(np.shape(mass_factor), (6,))
    l0 = np.full(shape, limits.stroke_centre)
    x1 = l0 + OFFSET * limits.stroke_half
    ref = SimpleNamespace(l=l0, ld=np.zeros(shape), ldd=np.zeros(shape))
    return e, p, g12, b, l0, x1, np.zeros(shape), ref


def _radius_of(
    ctrl: Any,
    nominal: NominalLegModel,
    dt: float,
    limits: LegLimits,
    mass_factor: float,
    ksv_factor: float,
    samples: int,
) -> float:
    """:func:`closed_loop_radius` of a controller already built."""
    e, p, g12, b, l0, x1, x2, ref = _sampled_leg(nominal, dt, limits, mass_factor, ksv_factor)
    reset = getattr(ctrl, "reset", None)  # optional, as for the simulator
    if callable(reset):
        try:
            reset(0.0, x1.copy())
        except Exception:  # noqa: BLE001 - as a failing step: the run itself reports it
            return math.inf
    z = np.empty((samples, 6))
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(samples):
            try:
                u = np.asarray(ctrl.step(k * dt, x1.copy(), ref), dtype=float)
            except ControlError:
                return math.inf  # the controller refused a state that ran away
            except Exception:  # noqa: BLE001 - a user's controller that fails: no loop to check (the run will say why)
                return math.inf
            x1, x2 = x1 + p * x2 + g12 * (b * u), e * x2 + p * (b * u)
            z[k] = np.hypot(x1 - l0, dt * x2)
            if not np.all(np.isfinite(z[k])):
                return math.inf
    return decay_rate(z)


def closed_loop_radii(
    factory: Callable[..., Any],
    nominal: NominalLegModel,
    dt: float,
    limits: LegLimits,
    cases: Sequence[tuple[float, float]],
    *,
    samples: int = 300,
    **options: Any,
) -> list[float]:
    """:func:`closed_loop_radius` at each ``(mass factor, K_sv factor)`` of ``cases``, equal to it case by case.

    A controller with a batched form (:mod:`.batching`) runs every case at once, one row per
    case (the same numbers row by row as one case alone, so the same radius bit for bit);
    any other, or one whose batched form fails as a whole, case by case.
    """
    cases = [(float(m), float(k)) for m, k in cases]
    if not cases:
        return []
    ctrl = factory(nominal, dt, limits=limits, **options)
    batched = getattr(ctrl, "batched", None)
    if len(cases) > 1 and callable(batched) and getattr(ctrl, "rows", 0) is None:
        radii = _radii_at_once(ctrl.batched(len(cases)), nominal, dt, limits, cases, samples)
        if radii is not None:
            return radii
    first = _radius_of(ctrl, nominal, dt, limits, *cases[0], samples)  # the controller built is the first case's
    return [first] + [
        closed_loop_radius(factory, nominal, dt, limits, mass_factor=m, ksv_factor=k, samples=samples, **options)
        for m, k in cases[1:]
    ]


def _radii_at_once(
    ctrl: Any, nominal: NominalLegModel, dt: float, limits: LegLimits, cases: list[tuple[float, float]], samples: int
) -> list[float] | None:
    """The batched form's closed loop, one row per case; ``None`` if the form fails as a whole."""
    n = len(cases)
    mass = np.array([m for m, _ in cases])[:, None]
    ksv = np.array([k for _, k in cases])[:, None]
    e, p, g12, b, l0, x1, x2, ref = _sampled_leg(nominal, dt, limits, mass, ksv)
    out = [math.nan] * n
    reset = getattr(ctrl, "reset", None)
    if callable(reset):
        try:
            reset(0.0, x1.copy())
        except Exception:  # noqa: BLE001 - the form itself: case by case instead
            return None
    z = np.empty((samples, n, 6))
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(samples):
            try:
                u = np.asarray(ctrl.step(k * dt, x1.copy(), ref), dtype=float)
            except Exception:  # noqa: BLE001 - the form itself: case by case instead
                return None
            for r in getattr(ctrl, "row_errors", {}):
                if math.isnan(out[r]):
                    out[r] = math.inf  # that case's controller refused a state that ran away (as one alone would)
            x1, x2 = x1 + p * x2 + g12 * (b * u), e * x2 + p * (b * u)
            z[k] = np.hypot(x1 - l0, dt * x2)
            for r in np.flatnonzero(~np.isfinite(z[k]).all(axis=1)).tolist():
                if math.isnan(out[r]):
                    out[r] = math.inf
    return [decay_rate(z[:, r]) if math.isnan(v) else v for r, v in enumerate(out)]


def check_loop(
    name: str,
    factory: Callable[..., Any],
    nominal: NominalLegModel,
    dt: float,
    limits: LegLimits,
    margins: LoopMargins | None = None,
    gains: Mapping[str, str] | None = None,
    modes: bool = True,
    options: Mapping[str, Any] | None = None,
) -> LoopCheck:
    """The sampled-data check of one controller: the nominal leg and the margin's four corners (and the rig's modes).

    The rig's rigid-body modes are ``limits.modal_mass_factors`` (each a leg of that mass, the
    nominal ``K_sv``); see :attr:`LoopCheck.modal_radius`.

    Args:
        name: The controller's name (for the warning).
        factory: As for :func:`closed_loop_radius`.
        nominal: The nominal model.
        dt: Control period [s].
        limits: The rig's limits.
        margins: What to check against (default :class:`LoopMargins`).
        gains: Gains to name in the warning (default: ``options`` as text).
        modes: Also check the rig's rigid-body modes (:attr:`LoopCheck.modal_radius`; ``False``:
            the nominal leg stands for them).
        options: The controller's factory options (a mapping, so an option named like a parameter
            here, such as ``pid``'s ``gains``, reaches the controller).
    """
    options = dict(options or {})
    margins = margins if margins is not None else LoopMargins()
    cases = ((1.0, 1.0), *margins.corners())

    factors = sorted(set(limits.modal_mass_factors)) if modes else [1.0]
    extra = [(m, 1.0) for m in factors if m != 1.0]
    # every case in one batched loop where the controller has a batched form
    every = closed_loop_radii(factory, nominal, dt, limits, [*cases, *extra], samples=margins.samples, **options)
    radii = every[: len(cases)]
    worst = int(np.argmax(radii))
    at = dict(zip(extra, every[len(cases) :]))
    modal = [at[(m, 1.0)] if m != 1.0 else radii[0] for m in factors]
    named = dict(gains) if gains is not None else {k: str(v) for k, v in options.items()}
    k = int(np.argmax(modal))
    return LoopCheck(name, radii[0], radii[worst], cases[worst], named, margins, modal[k], factors[k])
