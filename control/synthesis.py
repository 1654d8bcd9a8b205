"""Every controller's default gains, designed from the machine: its nominal leg, control period, valve and stroke.

A gain written as a number holds for one machine. Here each default comes from a few
physical specifications (:class:`DesignSpec`) whose values do not depend on the rig, applied
to what the controller is told of it: the nominal leg ``xdd = -a xd + b u + Psi_a``
(Eq. 22), the period ``T``, and the rig's limits (:class:`~stewart_pin.control.model.LegLimits`:
the valve limit ``u_max``, the stroke, the rigid body's modal masses and the slowest mode the
nominal model leaves out, ``w_u``). The rules (``docs/physics.md``, "Gains designed from the rig"):

- surface slope ``c = surface_per_sample / T`` (20 1/s at 10 ms): the tracking bandwidth, a
  fixed fraction of the sampling rate (the sampled surface ``s = e' + c e`` keeps ``c T`` small);
- reaching gain ``K = reaching_share * b u_max`` [m/s^2]: the reaching term alone uses that
  share of the valve (``b`` the mean over the legs), so a heavy or a weak-valved rig is not
  driven into saturation by it;
- boundary layer ``Phi = K T / r`` [m/s]: inside it the sampled reaching law contracts ``s`` by
  ``1 - r`` per sample (``r = 1``: deadbeat); ``r`` is the largest of ``reaching_ratio``,
  ``0.8`` times it, ... for which the controller's sampled loop
  (:mod:`~stewart_pin.control.loop_check`) has a spectral radius of at most ``radius_target``
  in every rigid-body mode of the rig (a larger layer where a light mode would otherwise ring);
- observers: the extended-state and the perturbation observer's error poles at
  ``min(observer_per_sample / T, observer_per_mode * w_u)`` (80 rad/s at 10 ms, lowered on a
  rig whose oil columns are slow); the extended-state observer's lowered further, by the same
  steps as the reaching ratio, until its controller's sampled loop meets ``radius_target`` in
  every rigid-body mode (:func:`observer_in_modes`); the sliding state observer is the paper's;
- ``pid``'s triple pole and ``ctc``'s error bandwidth at ``pid_per_sample / T`` and
  ``surface_per_sample / T``, each at most ``loop_per_mode * w_u``;
- the network's learning rate from its adaptation time, as before
  (:func:`~stewart_pin.control.design.fan_learning_rate`).

The paper's printed gains stay as the ``*-paper`` presets.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .errors import GainError
from .gains import ESOGains, SlidingGains, SPOGains
from .loop_check import closed_loop_radii
from .model import LegLimits, StateForm, check_positive

__all__ = [
    "DesignSpec",
    "surface_slope",
    "reaching_gains",
    "observer_bandwidth",
    "observer_in_modes",
    "design_in_modes",
    "loop_bandwidth",
    "designed",
]

#: Factor by which the reaching ratio ``K T / Phi`` is lowered at each step of the search.
RATIO_STEP = 0.8
#: The search goes no lower than this ratio (a boundary layer 20x the deadbeat one).
RATIO_FLOOR = 0.05
#: Length of the sampled-loop responses the search reads [samples].
SEARCH_SAMPLES = 200


@dataclass(frozen=True)
class DesignSpec:
    """The physical specifications the default gains are designed from; none depends on the rig.

    Attributes:
        surface_per_sample: ``c T``: the sliding surface's slope times the control period.
        reaching_share: ``K / (b u_max)``: the share of the valve the reaching term may use alone.
        reaching_ratio: The largest ``K T / Phi`` (1: deadbeat inside the boundary layer), in (0, 2).
        radius_target: The sampled loop's spectral radius the reaching ratio is lowered to, in
            every rigid-body mode, in (0, 1).
        observer_per_sample: An observer's error-pole bandwidth times ``T``.
        observer_per_mode: An observer's bandwidth over the slowest unmodelled mode.
        pid_per_sample: ``pid``'s triple pole times ``T``.
        loop_per_mode: ``pid``'s and ``ctc``'s bandwidth over the slowest unmodelled mode.
    """

    surface_per_sample: float = 0.2
    reaching_share: float = 0.35
    reaching_ratio: float = 1.0
    radius_target: float = 0.99
    observer_per_sample: float = 0.8
    observer_per_mode: float = 0.35
    pid_per_sample: float = 0.12
    loop_per_mode: float = 0.1

    def __post_init__(self) -> None:
        """Every field finite and > 0; the ratio below 2 and the radius target below 1."""
        check_positive(self, *(f.name for f in fields(self)))
        if self.reaching_ratio >= 2.0:
            raise GainError("DesignSpec.reaching_ratio", self.reaching_ratio, "below 2 (the sampled law's limit)")
        if self.radius_target >= 1.0:
            raise GainError("DesignSpec.radius_target", self.radius_target, "below 1")


def surface_slope(dt: float, spec: DesignSpec = DesignSpec()) -> float:
    """``c = surface_per_sample / T`` [1/s]."""
    return spec.surface_per_sample / dt


def _capped(per_sample: float, per_mode: float, dt: float, limits: LegLimits) -> float:
    w = per_sample / dt
    if limits.unmodelled_mode is not None:
        w = min(w, per_mode * limits.unmodelled_mode)
    return w


def observer_bandwidth(dt: float, limits: LegLimits, spec: DesignSpec = DesignSpec()) -> float:
    """An observer's error-pole bandwidth [rad/s]: ``min(observer_per_sample / T, observer_per_mode w_u)``."""
    return _capped(spec.observer_per_sample, spec.observer_per_mode, dt, limits)


def loop_bandwidth(per_sample: float, dt: float, limits: LegLimits, spec: DesignSpec = DesignSpec()) -> float:
    """A loop's bandwidth [rad/s]: ``min(per_sample / T, loop_per_mode w_u)``."""
    return _capped(per_sample, spec.loop_per_mode, dt, limits)


def reaching_gains(
    factory: Callable[..., Any] | None,
    nominal: Any,
    form: StateForm,
    dt: float,
    limits: LegLimits,
    spec: DesignSpec = DesignSpec(),
    **options: Any,
) -> SlidingGains:
    """Surface slope, reaching gain and boundary layer for a sliding controller on this rig (see the module doc).

    Args:
        factory: The controller's class (its sampled loop is checked with these gains in every
            rigid-body mode); ``None``: no check, ``r = reaching_ratio``.
        nominal: Its nominal model.
        form: The nominal model's state form (``b`` sets the valve's authority).
        dt: Control period [s].
        limits: The rig's limits.
        spec: The specifications.
        **options: The controller's other options, as it will be built.
    """
    c = surface_slope(dt, spec)
    K = spec.reaching_share * float(np.mean(form.b)) * limits.u_max
    r = spec.reaching_ratio
    if factory is not None:
        modes = sorted(set(limits.modal_mass_factors))

        def worst(ratio: float) -> float:
            sliding = SlidingGains(c=c, K=K, Phi=K * dt / ratio)
            cases = [(m, 1.0) for m in modes]  # every mode in one batched loop (closed_loop_radii)
            return max(
                closed_loop_radii(
                    factory, nominal, dt, limits, cases, samples=SEARCH_SAMPLES, sliding=sliding, **options
                )
            )

        # the largest ratio that meets the target, scanning down; if none does, the largest within
        # 0.005 of the best reached (a slow mode the reaching law does not set, such as the
        # network's adaptation, is left to its own gains)
        first = worst(r)
        if first > spec.radius_target and worst(RATIO_FLOOR) >= first - 0.005:
            return SlidingGains(c=c, K=K, Phi=K * dt / r)  # the reaching ratio does not set the slowest mode
        tried = [(r, first)]
        while tried[-1][1] > spec.radius_target and r * RATIO_STEP >= RATIO_FLOOR:
            r *= RATIO_STEP
            tried.append((r, worst(r)))
        if tried[-1][1] > spec.radius_target:
            best = min(w for _, w in tried)
            r = next(ratio for ratio, w in tried if w <= best + 0.005)
    return SlidingGains(c=c, K=K, Phi=K * dt / r)


def observer_in_modes(
    factory: Callable[..., Any],
    nominal: Any,
    dt: float,
    limits: LegLimits,
    make: Callable[[float], Any],
    spec: DesignSpec = DesignSpec(),
    **options: Any,
) -> Any:
    """An observer's gains at the largest bandwidth of ``w0``, ``0.8 w0``, ... whose loop is stable in every mode.

    ``w0`` is :func:`observer_bandwidth`. A leg-by-leg law that brings its predicted surface to
    its target in one sample (smc-eso) over-corrects in a light rigid-body mode, whose ``b`` is
    the nominal's over the modal mass factor; a faster observer makes that worse. So, as the
    boundary layer's ratio in :func:`reaching_gains`, the bandwidth is lowered by
    ``RATIO_STEP`` until the controller's sampled loop (its sliding gains designed anew for each
    bandwidth) has a spectral radius of at most ``radius_target`` in every mode, down to
    ``RATIO_FLOOR`` of ``w0``; if none does, the one with the smallest worst radius.

    Args:
        factory: The controller's class, built as ``factory(nominal, dt, limits=limits,
            observer=make(w), **options)``.
        nominal: Its nominal model.
        dt: Control period [s].
        limits: The rig's limits (``modal_mass_factors``).
        make: The observer's gains at a bandwidth [rad/s] (for example ``ESOGains(bandwidth=w)``).
        spec: The specifications.
        **options: The controller's other options.
    """
    return design_in_modes(factory, nominal, dt, limits, make, spec, **options)[0]


def design_in_modes(
    factory: Callable[..., Any],
    nominal: Any,
    dt: float,
    limits: LegLimits,
    make: Callable[[float], Any],
    spec: DesignSpec = DesignSpec(),
    **options: Any,
) -> tuple[Any, SlidingGains]:
    """:func:`observer_in_modes` with the sliding gains the controller designed for the gains found.

    The controller built at each bandwidth designs its own sliding gains (:func:`reaching_gains`);
    they are returned beside the observer's, so the controller that takes both needs no search again.
    """
    w0 = observer_bandwidth(dt, limits, spec)
    cases = [(m, 1.0) for m in sorted(set(limits.modal_mass_factors))]
    tried = []
    w = w0
    while w >= RATIO_FLOOR * w0:
        gains = make(w)
        sliding = factory(nominal, dt, limits=limits, observer=gains, **options).sliding
        worst = max(
            closed_loop_radii(
                factory, nominal, dt, limits, cases, samples=SEARCH_SAMPLES, observer=gains, sliding=sliding, **options
            )
        )
        if worst <= spec.radius_target:
            return gains, sliding
        tried.append((worst, -w, gains, sliding))
        w *= RATIO_STEP
    best = min(tried, key=lambda t: (t[0], t[1]))
    return best[2], best[3]


def designed(name: str, dt: float, limits: LegLimits, spec: DesignSpec = DesignSpec()) -> dict[str, Any]:
    """The designed observer gains and loop bandwidths that need no search, by the option they set.

    ``name``: ``"eso"``, ``"spo"``, ``"pid"`` or ``"ctc"``. Returns ``{"observer": ESOGains}``,
    ``{"observer": SPOGains}``, ``{"omega": float}`` (pid's triple pole) or ``{"omega": float}``.
    """
    if name == "eso":
        return {"observer": ESOGains(bandwidth=observer_bandwidth(dt, limits, spec))}
    if name == "spo":
        return {"observer": SPOGains(lam=min(surface_slope(dt, spec), observer_bandwidth(dt, limits, spec)))}
    if name == "pid":
        return {"omega": loop_bandwidth(spec.pid_per_sample, dt, limits, spec)}
    if name == "ctc":
        return {"omega": loop_bandwidth(spec.surface_per_sample, dt, limits, spec)}
    raise GainError("designed", name, "'eso', 'spo', 'pid' or 'ctc'")
