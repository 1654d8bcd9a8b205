"""A plant linearised at rest, and its sampled (zero-order-hold) form.

``linearise(plant)`` differentiates any plant's ``derivative`` (``docs/physics.md``, "The
plant linearised at rest") at its state at rest at a pose (the plant's own ``initial_state``:
on the hydraulic plant the spools centred and the pressures holding the static load), by
central differences:

.. math:: \\delta\\dot x = A\\, \\delta x + B\\, \\delta u, \\qquad \\delta l = C\\, \\delta x

with ``l`` the leg lengths. What it is for: the coupled modes of the whole plant (every oil
column, the spools, the rigid body, the seals' damping at rest), and a plant against which to
close a loop of one's own design (``to_lti``, ``to_control``: a ``scipy.signal`` or python-control
state-space system from the six commands to the six leg lengths). What it leaves out: the plant's drift at the rest state
(the cylinders' leakage, which the valve makes up for in a run) and everything that depends
on the motion (the valve's flow-pressure slope at an open spool, the Coulomb friction's slope
away from zero velocity), so it is the machine at rest, not the machine in motion.

At a centred spool the flow law has a kink (the supply edge on one side, the return edge on the
other): the central difference takes the mean of the two one-sided slopes, the slope of a small
oscillation through the null (a test holds the odd part of the responses to ``+u`` and ``-u`` to it).

The step of each state is ``step * max(|x0_i|, 1)`` (pressures of 1e7 Pa get steps of about
1 Pa, lengths and spool positions 1e-7): the central difference's truncation error is of the
order of the step squared, far below the figures it is used for (a test holds the oil-column
frequencies to the plant's own modal computation to 1e-6).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from ..errors import InputError
from ..lazy import lazy_module
from ..model.nominal import python_control

signal = lazy_module("scipy.signal")  # imported at its first use (stewart_pin.lazy)

__all__ = ["LinearisedPlant", "linearise"]


@dataclass(frozen=True, eq=False)
class LinearisedPlant:
    """``x' = A x + B u``, ``l = C x`` about a rest state (deviations from ``x0``, ``u = 0``, ``l0``).

    Attributes:
        A: State matrix (n, n) [1/s].
        B: Input matrix (n, 6) [state units per s and V].
        C: Leg lengths' sensitivity to the state (6, n) [m per state unit].
        x0: The rest state it was taken at (n,).
        l0: Its leg lengths [m] (6,).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    x0: np.ndarray
    l0: np.ndarray

    def sampled(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The exact zero-order-hold map over a period ``dt`` [s]: ``x_k+1 = Ad x_k + Bd u_k``.

        ``Ad = exp(A dt)``, ``Bd = int_0^dt exp(A s) ds B``, both from one matrix exponential of
        the augmented matrix ``[[A, B], [0, 0]] dt``.
        """
        if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
            raise InputError("dt", f"must be a finite number > 0 [s], got {dt!r}")
        n, m = self.B.shape
        aug = np.zeros((n + m, n + m))
        aug[:n, :n], aug[:n, n:] = self.A * dt, self.B * dt
        E = scipy.linalg.expm(aug)
        return E[:n, :n], E[:n, n:]

    def to_lti(self, dt: float | None = None) -> Any:
        """The plant as a ``scipy.signal.StateSpace`` from the six commands [V] to the six leg lengths [m].

        Args:
            dt: Sample period [s]: the exact zero-order-hold map (:meth:`sampled`), a discrete system
                with ``dt``; ``None``: continuous.
        """
        D = np.zeros((6, 6))
        if dt is None:
            return signal.StateSpace(self.A, self.B, self.C, D)
        Ad, Bd = self.sampled(dt)
        return signal.StateSpace(Ad, Bd, self.C, D, dt=float(dt))

    def to_control(self, dt: float | None = None) -> Any:
        """The same system as :meth:`to_lti`, as a python-control ``StateSpace`` (the ``control`` extra).

        Raises:
            MissingExtraError: python-control is not installed (``pip install 'stewart-pin[control]'``).
        """
        ct = python_control()
        D = np.zeros((6, 6))
        if dt is None:
            return ct.ss(self.A, self.B, self.C, D)
        Ad, Bd = self.sampled(dt)
        return ct.ss(Ad, Bd, self.C, D, float(dt))

    def modes(self, min_frequency: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """The oscillatory modes: natural frequencies [rad/s] and damping ratios, ascending, one per conjugate pair.

        Eigenvalues ``lambda`` with ``|Im lambda| > min_frequency`` [rad/s]: ``omega = |lambda|``,
        ``zeta = -Re lambda / |lambda|``.
        """
        ev = np.linalg.eigvals(self.A)
        pairs = ev[ev.imag > min_frequency]
        order = np.argsort(np.abs(pairs))
        pairs = pairs[order]
        return np.abs(pairs), -pairs.real / np.abs(pairs)


def linearise(plant: Any, q0: np.ndarray | None = None, step: float = 1e-7) -> LinearisedPlant:
    """``plant`` linearised at rest at pose ``q0`` (default: the platform's home) by central differences.

    Args:
        plant: Any plant (:class:`~stewart_pin.simulation.plants.base.Plant`): its
            ``initial_state``, ``derivative`` and ``legs`` are what is differentiated.
        q0: Pose [m, rad], shape (6,).
        step: Relative step of the differences (see the module doc), in (0, 1e-3].

    Returns:
        The :class:`LinearisedPlant`.

    Raises:
        InputError: ``step`` out of range, or ``q0`` not a finite pose of shape (6,).
    """
    if not (isinstance(step, (int, float)) and 0 < step <= 1e-3):
        raise InputError("step", f"must be a number in (0, 1e-3], got {step!r}")
    q0 = plant.platform.home_pose if q0 is None else np.asarray(q0, dtype=float)
    if q0.shape != (6,) or not np.all(np.isfinite(q0)):
        raise InputError("q0", f"must be a finite pose of shape (6,), got {q0!r}")
    x0 = np.asarray(plant.initial_state(q0), dtype=float)
    n = x0.size
    u0 = np.zeros(6)
    h = step * np.maximum(np.abs(x0), 1.0)
    A, C = np.empty((n, n)), np.empty((6, n))
    for i in range(n):
        d = np.zeros(n)
        d[i] = h[i]
        A[:, i] = (plant.derivative(0.0, x0 + d, u0) - plant.derivative(0.0, x0 - d, u0)) / (2 * h[i])
        C[:, i] = (plant.legs(x0 + d)[0] - plant.legs(x0 - d)[0]) / (2 * h[i])
    B = np.empty((n, 6))
    for i in range(6):
        d = np.zeros(6)
        d[i] = step
        B[:, i] = (plant.derivative(0.0, x0, u0 + d) - plant.derivative(0.0, x0, u0 - d)) / (2 * step)
    return LinearisedPlant(A, B, C, x0, plant.legs(x0)[0])
