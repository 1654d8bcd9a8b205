"""Pose references: a sum of sines per pose axis about the home pose, ramped in from rest.

A reference is any object with ``pose(t) -> (q, qd, qdd)`` (shapes (6,)); the
simulator turns it into the leg-space reference the controllers see through the
kinematics (``l_d = l(q_d)``, ``ld_d = J qd_d``, ``ldd_d = J qdd_d + Jdot qd_d``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import InputError, ParameterError, as_finite_array
from ..lazy import lazy_module
from ..params import check_number

interpolate = lazy_module("scipy.interpolate")  # imported at its first use: a sampled reference (stewart_pin.lazy)

__all__ = [
    "PoseReference",
    "Sine",
    "SumOfSines",
    "SampledReference",
    "LegReference",
    "AXES",
    "pose_samples",
    "pose_row",
    "JointMotion",
]

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@runtime_checkable
class PoseReference(Protocol):
    """Anything that gives the desired pose, its rate and its acceleration at time ``t`` [s]."""

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` [m, rad; /s; /s^2], each of shape (6,)."""
        ...


@dataclass(frozen=True)
class Sine:
    """One sine component ``amplitude * sin(2 pi frequency t + phase)``.

    Attributes:
        amplitude: [m] for x, y, z; [rad] for roll, pitch, yaw.
        frequency: [Hz], > 0.
        phase: [rad].
    """

    amplitude: float
    frequency: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        """Validate the fields."""
        check_number(self, "amplitude", self.amplitude)
        check_number(self, "phase", self.phase, unit="rad")
        check_number(self, "frequency", self.frequency, 0.0, low_open=True, unit="Hz")


def _ramp(t: float, T: float) -> tuple[float, float, float]:
    """Smooth 0 -> 1 ramp over ``[0, T]`` (quintic smoothstep) and its two derivatives."""
    if T <= 0 or t >= T:
        return 1.0, 0.0, 0.0
    if t <= 0:
        return 0.0, 0.0, 0.0
    s = t / T
    r = s**3 * (10 - 15 * s + 6 * s * s)
    rd = 30 * s * s * (1 - s) ** 2 / T
    rdd = 60 * s * (1 - s) * (1 - 2 * s) / (T * T)
    return r, rd, rdd


@dataclass(frozen=True)
class SumOfSines:
    """Sum of sines per pose axis about a centre pose, multiplied by a smooth ramp.

    ``q(t) = centre + r(t) * sum_k A_k sin(2 pi f_k t + phi_k)`` per axis, with ``r``
    a quintic ramp from 0 to 1 over ``ramp_time``, so the motion starts from rest
    at the centre with zero velocity and acceleration.

    Attributes:
        centre: Centre pose [m, rad], shape (6,) (usually the home pose).
        components: Per axis (``x y z roll pitch yaw``) a tuple of :class:`Sine`.
        ramp_time: Ramp-in duration [s], >= 0.
    """

    centre: tuple[float, ...]
    components: dict[str, tuple[Sine, ...]] = field(default_factory=dict)
    ramp_time: float = 1.0

    def __post_init__(self) -> None:
        """Validate axes and the centre."""
        c = as_finite_array(self.centre, "centre", (6,))
        object.__setattr__(self, "centre", tuple(float(x) for x in c))
        for axis, comps in self.components.items():
            if axis not in AXES:
                raise ParameterError(self, "components", axis, f"unknown axis; expected one of {AXES}")
            for s in comps:
                if not isinstance(s, Sine):
                    raise ParameterError(self, f"components[{axis!r}]", s, "must be a Sine")
        check_number(self, "ramp_time", self.ramp_time, 0.0, unit="s")
        amp = np.zeros(0)
        rows = [(AXES.index(a), s) for a, comps in self.components.items() for s in comps]
        amp = np.array([s.amplitude for _, s in rows])
        object.__setattr__(self, "_axis", np.array([i for i, _ in rows], dtype=int))
        object.__setattr__(self, "_amp", amp)
        object.__setattr__(self, "_w", np.array([2 * math.pi * s.frequency for _, s in rows]))
        object.__setattr__(self, "_phi", np.array([s.phase for _, s in rows]))

    def raw(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The sines without the ramp: offset, rate, acceleration, each (6,)."""
        arg = self._w * t + self._phi  # type: ignore[attr-defined]
        s = self._amp * np.sin(arg)  # type: ignore[attr-defined]
        sd = self._amp * self._w * np.cos(arg)  # type: ignore[attr-defined]
        sdd = -self._amp * self._w**2 * np.sin(arg)  # type: ignore[attr-defined]
        out = [np.zeros(6), np.zeros(6), np.zeros(6)]
        for arr, vals in zip(out, (s, sd, sdd)):
            np.add.at(arr, self._axis, vals)  # type: ignore[attr-defined]
        return out[0], out[1], out[2]

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` at time ``t`` [s]."""
        s, sd, sdd = self.raw(t)
        r, rd, rdd = _ramp(t, self.ramp_time)
        q = np.array(self.centre) + r * s
        qd = r * sd + rd * s
        qdd = r * sdd + 2 * rd * sd + rdd * s
        return q, qd, qdd

    def samples(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` at many times ``t`` [s] (shape (n,)), each (n, 6).

        The same operations as :meth:`pose` in the same order, on whole columns, so row ``k``
        equals ``pose(t[k])`` bit for bit (a test checks); the simulator takes a run's
        reference from it before the first sample.
        """
        t = np.ascontiguousarray(as_finite_array(t, "t", (-1,)))
        arg = np.multiply.outer(t, self._w) + self._phi  # type: ignore[attr-defined]
        sin, cos = np.sin(arg), np.cos(arg)
        amp, w = self._amp, self._w  # type: ignore[attr-defined]
        terms = (amp * sin, amp * w * cos, -amp * w**2 * sin)
        s, sd, sdd = (np.zeros((t.shape[0], 6)) for _ in range(3))
        for out, vals in zip((s, sd, sdd), terms):
            for j, axis in enumerate(self._axis):  # type: ignore[attr-defined]
                out[:, axis] += vals[:, j]  # the order of np.add.at in raw()
        ramp = np.array([_ramp(float(ti), self.ramp_time) for ti in t]).reshape(-1, 3)
        r, rd, rdd = ramp[:, :1], ramp[:, 1:2], ramp[:, 2:]
        q = np.array(self.centre) + r * s
        qd = r * sd + rd * s
        qdd = r * sdd + (2 * rd) * sd + rdd * s
        return q, qd, qdd

    def poses(self, t: np.ndarray) -> np.ndarray:
        """Poses at many times, shape (len(t), 6) (for workspace checks before a run)."""
        return self.samples(t)[0]


@dataclass(frozen=True, eq=False)
class LegReference:
    """The leg-space reference a controller sees at one sample.

    Attributes:
        l: Desired leg lengths ``l_d`` [m], shape (6,).
        ld: Desired leg velocities [m/s], shape (6,).
        ldd: Desired leg accelerations [m/s^2], shape (6,).
        q: Desired pose [m, rad], shape (6,).
    """

    l: np.ndarray
    ld: np.ndarray
    ldd: np.ndarray
    q: np.ndarray


class SampledReference:
    """A pose reference through samples, interpolated by cubic splines (rates and accelerations too).

    Args:
        t: Sample times [s], increasing, shape (n,).
        q: Poses [m, rad], shape (n, 6).
    """

    def __init__(self, t: np.ndarray, q: np.ndarray) -> None:
        """Fit the splines."""
        t = as_finite_array(t, "t", (-1,))
        q = as_finite_array(q, "q", (t.shape[0], 6))
        if t.shape[0] < 4 or np.any(np.diff(t) <= 0):
            raise InputError("t", "must hold at least 4 increasing times [s]")
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self._s = interpolate.CubicSpline(t, q, axis=0)
        self._d1 = self._s.derivative(1)
        self._d2 = self._s.derivative(2)

    def pose(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` at ``t`` (held constant outside the sampled span)."""
        if t <= self.t0 or t >= self.t1:
            tc = min(max(t, self.t0), self.t1)
            return np.asarray(self._s(tc)), np.zeros(6), np.zeros(6)
        return np.asarray(self._s(t)), np.asarray(self._d1(t)), np.asarray(self._d2(t))

    def samples(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` at many times ``t`` [s] (shape (n,)), each (n, 6); row ``k`` is ``pose(t[k])``."""
        t = as_finite_array(t, "t", (-1,))
        inside = (t > self.t0) & (t < self.t1)
        q = np.asarray(self._s(np.clip(t, self.t0, self.t1)))
        qd, qdd = np.zeros_like(q), np.zeros_like(q)
        qd[inside], qdd[inside] = self._d1(t[inside]), self._d2(t[inside])
        return q, qd, qdd

    def poses(self, t: np.ndarray) -> np.ndarray:
        """Poses at many times, shape (len(t), 6)."""
        return np.asarray(self._s(np.clip(np.asarray(t, dtype=float), self.t0, self.t1)))


def pose_samples(reference: PoseReference, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q, qd, qdd)`` of any pose reference at many times, each (n, 6).

    Through the reference's own ``samples(t)`` when it has one (the package's references),
    else one :meth:`PoseReference.pose` call per time. Row ``k`` is ``reference.pose(t[k])``.
    """
    batch = getattr(reference, "samples", None)
    if callable(batch):
        return batch(t)
    out = np.empty((3, len(t), 6))
    for k, ti in enumerate(t):
        out[:, k] = pose_row(reference.pose(float(ti)), float(ti))
    return out[0], out[1], out[2]


def pose_row(value: object, t: float) -> np.ndarray:
    """What a reference's ``pose(t)`` returned as a (3, 6) float array ``[q, qd, qdd]`` (non-finite values pass).

    Raises:
        InputError: It is not three arrays of six numbers.
    """
    try:
        arr = np.array([np.asarray(v, dtype=float) for v in value], dtype=float)  # type: ignore[attr-defined]
    except (TypeError, ValueError) as exc:
        raise InputError("reference.pose", f"at t = {t:g} s returned {type(value).__name__}, not (q, qd, qdd)") from exc
    if arr.shape != (3, 6):
        raise InputError("reference.pose", f"at t = {t:g} s returned shape {arr.shape}, expected three of (6,)")
    return arr


@dataclass(frozen=True)
class JointMotion:
    """A prescribed joint trajectory: one sine per joint about a home configuration, ramped in.

    ``q_j(t) = home_j + r(t) A_j sin(2 pi f_j t + phi_j)``, ``r`` the quintic ramp of
    :class:`SumOfSines` over ``ramp_time`` (the arm starts at rest at ``home``).

    Attributes:
        home: Joint positions about which it moves [rad], one per joint.
        amplitude: Each joint's amplitude [rad].
        frequency: Each joint's frequency [Hz] (> 0).
        phase: Each joint's phase [rad].
        ramp_time: Ramp-in duration [s].
    """

    home: tuple[float, ...]
    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    phase: tuple[float, ...] = ()
    ramp_time: float = 1.0

    def __post_init__(self) -> None:
        """Every field finite, one entry per joint (``phase`` may be left empty: zeros)."""
        n = len(self.home)
        if not self.phase:
            object.__setattr__(self, "phase", (0.0,) * n)
        for name in ("amplitude", "frequency", "phase"):
            if len(getattr(self, name)) != n:
                raise InputError(f"arm.{name}", f"needs one value per joint ({n}), got {len(getattr(self, name))}")
        for name in ("home", "amplitude", "phase"):
            for v in getattr(self, name):
                check_number(self, name, v, unit="rad")
        for v in self.frequency:
            check_number(self, "frequency", v, 0.0, low_open=True, unit="Hz")
        check_number(self, "ramp_time", self.ramp_time, 0.0, unit="s")

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint positions [rad], velocities [rad/s] and accelerations [rad/s^2] at ``t`` [s]."""
        r, rd, rdd = _ramp(t, self.ramp_time)
        w = 2 * math.pi * np.asarray(self.frequency)
        arg = w * t + np.asarray(self.phase)
        A = np.asarray(self.amplitude)
        s, c = A * np.sin(arg), A * w * np.cos(arg)
        return (
            np.asarray(self.home) + r * s,
            rd * s + r * c,
            rdd * s + 2 * rd * c - r * A * w * w * np.sin(arg),
        )
