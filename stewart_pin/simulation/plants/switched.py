"""A plant that switches between plants of one state layout at given times: events during a run.

A payload that changes at 5 s is two plants (one per payload) switched at 5 s; any other
event that changes the machine but not its state layout (a friction step, a valve that
drifts in steps) is the same construction. The controllers are not told.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...errors import InputError
from .base import Plant

__all__ = ["SwitchedPlant"]


class SwitchedPlant(Plant):
    """``plants[i]`` is in force from ``times[i - 1]`` (from the start for ``i = 0``) until ``times[i]``.

    Args:
        plants: Two or more plants with the same ``n_states`` and state layout
            (the first one's ``legs``, ``pose`` and initial state are used throughout).
        times: The switching times [s], increasing, one fewer than ``plants``.

    Raises:
        InputError: Fewer than two plants, times not increasing, or state sizes that differ.
    """

    description = "plants of one state layout switched at given times (payload steps, events)"

    def __init__(self, plants: Sequence[Plant], times: Sequence[float]) -> None:
        """Check and store the plants and the switching times."""
        self.plants = tuple(plants)
        self.times = tuple(float(t) for t in times)
        if len(self.plants) < 2 or len(self.times) != len(self.plants) - 1:
            raise InputError("times", f"needs one time fewer than plants, got {len(self.times)} for {len(self.plants)}")
        if any(not isinstance(p, Plant) for p in self.plants):
            raise InputError("plants", "every entry must be a Plant")
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise InputError("times", f"must increase, got {self.times}")
        sizes = {p.n_states for p in self.plants}
        if len(sizes) != 1:
            raise InputError("plants", f"must share one state size, got {sorted(sizes)}")
        first = self.plants[0]
        self.platform = first.platform
        self.n_states = first.n_states
        self.name = first.name  # type: ignore[misc]

    def index(self, t: float) -> int:
        """Which plant is in force at ``t`` [s]."""
        return bisect.bisect_right(self.times, t)

    def steps_per_sample(self, dt: float) -> int:
        """The most steps any of the plants needs."""
        return max(p.steps_per_sample(dt) for p in self.plants)

    def unmodelled_mode(self) -> float | None:
        """The slowest unmodelled mode over the plants (``None`` if none has one)."""
        modes = [w for w in (p.unmodelled_mode() for p in self.plants) if w is not None]
        return min(modes) if modes else None

    def gravity_load(self, t: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Each sample's static load on the plant in force at its time [N], shape (n, 6)."""
        q = np.asarray(q, dtype=float)
        which = np.array([self.index(float(tk)) for tk in t], dtype=int)
        out = np.empty_like(q)
        for i in np.unique(which):
            rows = which == i
            out[rows] = self.plants[i].gravity_load(np.asarray(t)[rows], q[rows])
        return out

    def initial_state(self, q0: np.ndarray) -> np.ndarray:
        """The first plant's state at rest at ``q0``."""
        return self.plants[0].initial_state(q0)

    def derivative(self, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The derivative of the plant in force at ``t``."""
        return self.plants[self.index(t)].derivative(t, x, u)

    def hold(self, u: np.ndarray, previous: Any = None) -> tuple[Any, ...]:
        """Each plant's ``hold``, each with its own previous result."""
        if previous is None:
            return tuple(p.hold(u) for p in self.plants)
        return tuple(p.hold(u, prev) for p, prev in zip(self.plants, previous, strict=True))

    def held_derivative(self, t: float, x: np.ndarray, held: tuple[Any, ...]) -> np.ndarray:
        """The held derivative of the plant in force at ``t``."""
        i = self.index(t)
        return self.plants[i].held_derivative(t, x, held[i])

    def held_leg_motion(
        self, t: float, x: np.ndarray, u: np.ndarray, held: tuple[Any, ...], xdot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The leg motion of the plant in force at ``t``."""
        i = self.index(t)
        return self.plants[i].held_leg_motion(t, x, u, held[i], xdot)

    def leg_motion(self, t: float, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The leg motion of the plant in force at ``t``."""
        return self.plants[self.index(t)].leg_motion(t, x, u)

    def applied_command(self, u: np.ndarray) -> np.ndarray:
        """The first plant's saturation (the valves do not change)."""
        return self.plants[0].applied_command(u)

    def legs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Leg lengths and velocities (kinematics: the same for every plant)."""
        return self.plants[0].legs(x)

    def pose(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pose and rate (the same for every plant)."""
        return self.plants[0].pose(x)
