"""The sampled-data check on the plant itself: a controller's loop on the plant linearised at rest.

The check of :mod:`stewart_pin.control.loop_check` closes a controller's loop on the nominal
leg of Eq. 22, which on the hydraulic plant has no oil column. This one closes the same
controller object, with the gains it will run with, on the whole plant as the designer knows
it (the nominal machine: no valve or friction error; ``analysis.design.designer_plant``)
linearised at rest at home (:func:`stewart_pin.simulation.linearisation.linearise`: the oil columns, the spools, the
coupled rigid body, the seals' damping at rest; sampled exactly over the period) and reads the
spectral radius off the response as the nominal check does (all six legs ``1e-4`` of the half
stroke off; each leg's position and ``T`` times its velocity;
:func:`~stewart_pin.control.loop_check.decay_rate`). It runs for a plant whose
nominal model leaves a mode out (``Plant.unmodelled_mode``: the hydraulic plant); on the linear
plant the nominal leg is the plant's own.

What it predicts (``docs/results.md``, "The sampled-data check against the plant itself"): on
the rig zoo's four rigs, smc-fan's and smc-eso's loops grow at 2 ms on the three rigs where
their runs chatter and decay on the one where they do not, and decay at 10 ms; it misses one
oscillation that builds up only in motion (smc-eso on the cockpit at 10 ms). A growing loop
(radius above :data:`GROWS`) is a warning naming the gains, before any run.

The design uses it too (:func:`lowered_until_it_decays`): a sliding controller whose designed
gains grow on the plant at rest gets its surface slope ``c`` and reaching bandwidth ``K / Phi``
lowered together until its loop decays there (smc-fan at 2 ms on the hydraulic zoo: by 0.13-0.33
x, to about what the 10 ms design gives); where no step makes it decay (smc-eso at 2 ms: its
observer's loop, not the surface's), the designed gains stay and the warning says so.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
from stewart_pin.control.errors import ControlError
from stewart_pin.control.gains import SlidingGains
from stewart_pin.control.loop_check import OFFSET, decay_rate

from stewart_pin.simulation.linearisation import LinearisedPlant, linearise

__all__ = [
    "GROWS",
    "LOWER_STEP",
    "LOWER_STEPS",
    "RESPONSE",
    "PlantLoopCheck",
    "linearised_plant",
    "lowered_until_it_decays",
    "plant_loop_check",
    "plant_radius",
]

#: Length of the response [s]: 300 samples at 10 ms, as the nominal check's. In time, not in samples:
#: at 2 ms an oil column's growing mode rises above the decaying ones only after about a second
#: (on the reference rig smc-eso's response reads 0.988 over 300 samples, 1.026 over 1500).
RESPONSE = 3.0
#: A radius above this is a loop that grows: a response of 1.001 per sample grows 20-fold in
#: 3000 samples, one of exactly 1 is a mode that stays (conventional SMC's steady offset on the
#: linearised hydraulic plant), which is no warning.
GROWS = 1.001
#: The designed sliding gains' bandwidths (``c`` and ``K / Phi``) are lowered by this factor at a
#: step while the loop grows on the plant at rest, at most :data:`LOWER_STEPS` times (to 0.07 x).
LOWER_STEP = 0.8
LOWER_STEPS = 12


@dataclass(frozen=True)
class PlantLoopCheck:
    """One controller's loop on the plant linearised at rest.

    Attributes:
        controller: Its name.
        radius: Spectral radius of the sampled loop (``inf``: the response overflowed or the
            controller refused it).
        gains: The gains it was checked at (``option -> value`` text), named in the warning.
        slowest_mode: The plant's slowest oscillatory mode at rest [rad/s] (an oil column).
        damping: That mode's damping ratio at rest.
    """

    controller: str
    radius: float
    gains: Mapping[str, str]
    slowest_mode: float
    damping: float

    @property
    def grows(self) -> bool:
        """Whether the loop grows (:data:`GROWS`)."""
        return not self.radius <= GROWS

    @property
    def warning(self) -> str | None:
        """One line naming the gains when the loop grows, else ``None``."""
        if not self.grows:
            return None
        gains = "; ".join(f"{n} = {v}" for n, v in self.gains.items()) or "its defaults"
        return (
            f"{self.controller}: on the plant linearised at rest the sampled loop grows (spectral radius "
            f"{self.radius:.3f}; slowest oil column {self.slowest_mode:.4g} rad/s, damping {self.damping:.3f}): "
            f"expect chattering at the oil columns; its gains: {gains}"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "controller": self.controller,
            "radius": self.radius,
            "grows": self.grows,
            "slowest_mode_rad_s": self.slowest_mode,
            "damping": self.damping,
            "gains": dict(self.gains),
        }


def plant_radius(lin: LinearisedPlant, ctrl: Any, dt: float, stroke_half: float, samples: int | None = None) -> float:
    """Spectral radius of ``ctrl``'s sampled loop on ``lin`` (deviations about its rest state).

    Args:
        lin: The linearised plant.
        ctrl: A controller with the simulator's interface (``reset`` optional, ``step``).
        dt: Control period [s].
        stroke_half: Half the stroke [m]: the legs start ``OFFSET`` of it off.
        samples: Length of the response [samples] (default: :data:`RESPONSE` over ``dt``).
    """
    Ad, Bd = lin.sampled(dt)
    x = np.zeros(lin.x0.size)
    x[:6] = np.linalg.pinv(lin.C[:, :6]) @ np.full(6, OFFSET * stroke_half)  # every leg offset alike
    ref = SimpleNamespace(l=lin.l0.copy(), ld=np.zeros(6), ldd=np.zeros(6))
    J = lin.C[:, :6]  # the leg velocities are J qd: every plant's state starts with the pose and its rate
    reset = getattr(ctrl, "reset", None)
    samples = round(RESPONSE / dt) if samples is None else samples
    z = np.empty((samples, 6))
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            if callable(reset):
                reset(0.0, lin.l0 + lin.C @ x)
            for k in range(samples):
                y = lin.l0 + lin.C @ x
                u = np.asarray(ctrl.step(k * dt, y.copy(), ref), dtype=float)
                x = Ad @ x + Bd @ u
                z[k] = np.hypot(lin.C @ x, dt * (J @ x[6:12]))  # after the step: as the nominal check reads it
                if not np.all(np.isfinite(z[k])):
                    return math.inf
        except ControlError:
            return math.inf  # the controller refused a state that ran away
    return decay_rate(z)


def plant_loop_check(
    name: str, ctrl: Any, lin: LinearisedPlant, dt: float, stroke_half: float, gains: Mapping[str, str]
) -> PlantLoopCheck:
    """:func:`plant_radius` of a built controller, with the plant's slowest mode, as a :class:`PlantLoopCheck`."""
    w, zeta = lin.modes()
    slowest, damping = (float(w[0]), float(zeta[0])) if w.size else (math.nan, math.nan)
    return PlantLoopCheck(name, plant_radius(lin, ctrl, dt, stroke_half), dict(gains), slowest, damping)


def linearised_plant(plant: Any) -> LinearisedPlant | None:
    """The plant linearised at rest at home, for a plant whose nominal model leaves a mode out; else ``None``."""
    mode = plant.unmodelled_mode() if callable(getattr(plant, "unmodelled_mode", None)) else None
    return None if mode is None else linearise(plant)


def lowered_until_it_decays(
    build: Callable[[SlidingGains], Any], designed: SlidingGains, lin: LinearisedPlant, dt: float, stroke_half: float
) -> tuple[SlidingGains, int]:
    """The designed sliding gains, with ``c`` and ``K / Phi`` lowered by :data:`LOWER_STEP` until the loop decays on ``lin``.

    Args:
        build: Builds the controller with given sliding gains (a fresh one at each call).
        designed: The gains the rig's nominal leg gives.
        lin: The plant linearised at rest.
        dt: Control period [s].
        stroke_half: Half the stroke [m].

    Returns:
        The gains and how many steps lowered them: ``(designed, 0)`` when the designed loop
        decays, or when none of :data:`LOWER_STEPS` steps makes it decay.
    """
    if plant_radius(lin, build(designed), dt, stroke_half) <= GROWS:
        return designed, 0
    for k in range(1, LOWER_STEPS + 1):
        f = LOWER_STEP**k
        gains = SlidingGains(c=designed.c * f, K=designed.K, Phi=designed.Phi / f)
        if plant_radius(lin, build(gains), dt, stroke_half) <= GROWS:
            return gains, k
    return designed, 0
