"""Sampled-data simulation: continuous plant, controller every ``T`` with zero-order hold.

The simulator owns the small interface it calls on a controller
(:class:`Controller`): at each sample ``t_k = k T`` it passes the time, the
measured leg lengths and the leg reference, and holds the six valve commands it
gets back until ``t_{k+1}``. Any object with a ``step`` method of that shape
serves; ``reset`` and ``report`` are optional.

Integrators (between two samples the command is constant):

- ``"rk4"``: classical Runge-Kutta with ``steps_per_sample`` fixed steps (default);
- ``"scipy"``: ``scipy.integrate.solve_ivp`` (``DOP853`` by default) per interval
  with ``rtol``/``atol``, restarted at each sample (the command jumps there).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..errors import InputError, SimulationError, StewartError
from ..jit import kernel as _jit
from ..lazy import lazy_module
from ..model.nominal import NominalModel, perturbation_from_input
from ..params import check_number
from .plants import Plant
from .results import SimulationResult
from .trajectory import LegReference, PoseReference, pose_row, pose_samples

integrate = lazy_module("scipy.integrate")  # imported at its first use: the adaptive integrator (stewart_pin.lazy)

__all__ = ["Controller", "Sensor", "simulate", "leg_reference"]


@runtime_checkable
class Controller(Protocol):
    """What the simulator calls on a controller.

    ``step(t, lengths, reference)`` gets the sample time [s], the measured leg
    lengths [m] (shape (6,)) and the :class:`~stewart_pin.simulation.trajectory.LegReference`,
    and returns six valve commands [V]. Optional: ``dt``, the control period [s] it was
    designed for (a run at another period is refused), ``reset(t0, lengths)`` before
    the first sample, and ``report() -> Mapping[str, array]`` after each step
    for the internals it wants recorded (estimates, observer errors).
    """

    def step(self, t: float, lengths: np.ndarray, reference: LegReference) -> np.ndarray:
        """Six valve commands [V] for the interval starting at ``t``."""
        ...


@dataclass(frozen=True)
class Sensor:
    """Leg-length sensors: Gaussian noise, then quantisation.

    Attributes:
        noise: Standard deviation of the noise [m], >= 0.
        resolution: Quantisation step [m], >= 0 (0: none).
    """

    noise: float = 0.0
    resolution: float = 0.0

    def __post_init__(self) -> None:
        """Validate."""
        for name in ("noise", "resolution"):
            check_number(self, name, getattr(self, name), 0.0, unit="m")

    def measure(self, lengths: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Measured lengths [m], shape (6,)."""
        out = lengths + self.noise * rng.standard_normal(6) if self.noise > 0 else lengths.copy()
        if self.resolution > 0:
            out = np.round(out / self.resolution) * self.resolution
        return out


def leg_reference(platform: Any, reference: PoseReference, t: float) -> LegReference:
    """Leg-space reference of a pose reference at ``t``: IK, ``J qd``, ``J qdd + Jdot qd``."""
    q, qd, qdd = pose_row(reference.pose(t), t)
    rows = _leg_rows(platform, platform.dynamics.workspace(), q, qd, qdd)
    return LegReference(rows[1], rows[2], rows[3], rows[0])


def _leg_rows(platform: Any, work: Any, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """``[q, l, J qd, J qdd + Jdot qd]`` (4, 6) of one reference sample, on a workspace (the one place it is done)."""
    if not work.kinematics(np.concatenate((q, qd))):
        platform.state(q, qd)  # names the non-finite entry
        raise InputError("reference", "holds a NaN or inf")  # pragma: no cover - state() raises first
    out = np.empty((4, 6))
    out[0] = q
    out[1:3] = work.legs[:2]
    out[3] = work.leg_acceleration(qdd)
    return out


def _reference_rows(
    platform: Any, reference: PoseReference, times: np.ndarray
) -> tuple[np.ndarray, StewartError | None]:
    """The leg-space reference at every sample time before the run: rows ``[q, l, ld, ldd]`` (n, 4, 6).

    Each row equals :func:`leg_reference` at its time, bit for bit. If the reference fails at a
    sample (it leaves the workspace, it is not finite), the rows stop there and the error is
    returned with them, to be raised when the run reaches that sample (what ran before is kept).
    """
    out = np.full((times.shape[0], 4, 6), np.nan)
    try:
        Q, QD, QDD = pose_samples(reference, times)
    except StewartError:  # find the sample it fails at, one at a time
        Q = QD = QDD = None
    work = platform.dynamics.workspace()
    for k in range(times.shape[0]):
        try:
            if Q is None:
                q, qd, qdd = pose_row(reference.pose(float(times[k])), float(times[k]))
            else:
                q, qd, qdd = Q[k], QD[k], QDD[k]
            out[k] = _leg_rows(platform, work, q, qd, qdd)
        except StewartError as exc:
            return out[:k], exc
    return out, None


@_jit
def rk4_stage(x: np.ndarray, a: float, k: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """A Runge-Kutta stage's state ``x + a k`` (a new array): numpy's ``x + a * k``, element by element."""
    if k.shape[0] != x.shape[0]:
        raise InputError("derivative", "the plant's derivative has not the state's length")
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = x[i] + a * k[i]
    return out


@_jit
def rk4_update(
    x: np.ndarray, h6: float, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray, k4: np.ndarray
) -> np.ndarray:  # pragma: no cover - compiled
    """The RK4 step's new state ``x + h/6 (k1 + 2 (k2 + k3) + k4)``, in numpy's order of operations."""
    n = x.shape[0]
    if k1.shape[0] != n or k2.shape[0] != n or k3.shape[0] != n or k4.shape[0] != n:
        raise InputError("derivative", "the plant's derivative has not the state's length")
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = x[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
    return out


def rk4(
    f: Callable[[float, np.ndarray], np.ndarray],
    t: float,
    x: np.ndarray,
    dt: float,
    n: int,
    first: np.ndarray | None = None,
) -> np.ndarray:
    """``n`` classical Runge-Kutta steps over ``[t, t + dt]``; ``first``, if given, is ``f(t, x)``.

    The stage sums are compiled (:func:`rk4_stage`, :func:`rk4_update`): each is one call
    instead of two to six numpy operations, with the same result bit for bit (a test checks).
    """
    h = dt / n
    half = 0.5 * h
    x = np.ascontiguousarray(x, dtype=np.float64)
    for i in range(n):
        ti = t + i * h
        k1 = first if i == 0 and first is not None else f(ti, x)
        k2 = f(ti + half, rk4_stage(x, half, k1))
        k3 = f(ti + half, rk4_stage(x, half, k2))
        k4 = f(ti + h, rk4_stage(x, h, k3))
        x = rk4_update(x, h / 6.0, k1, k2, k3, k4)
    return x


def _control_period(controller: Controller, dt: float | None) -> float:
    """The run's control period: ``dt``, else the controller's declared ``dt``, else 10 ms; both must agree."""
    declared = getattr(controller, "dt", None)
    if declared is not None and not (isinstance(declared, (int, float)) and math.isfinite(declared) and declared > 0):
        raise InputError("controller.dt", f"must be a finite period > 0 [s], got {declared!r}")
    if dt is None:
        dt = 0.01 if declared is None else float(declared)
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError("dt", f"must be finite and > 0 [s], got {dt!r}")
    if declared is not None and abs(declared - dt) > 1e-12 * dt:
        raise InputError(
            "dt", f"the run's period {dt!r} s differs from the {declared!r} s the controller was designed for"
        )
    return float(dt)


def _all_finite(a: np.ndarray) -> bool:
    """Whether every entry is finite: a finite sum says so at once (a NaN or inf makes it non-finite)."""
    return math.isfinite(a.sum()) or bool(np.isfinite(a).all())


class _Recorder:
    """Collects rows; builds a :class:`SimulationResult` at the end or at a failure."""

    #: The recorded (n, 6) arrays, in the order of :class:`SimulationResult`'s fields.
    NAMES = ("q", "qd", "l", "ld", "l_measured", "q_ref", "l_ref", "ld_ref", "ldd_ref", "u", "u_applied")

    def __init__(
        self,
        n: int,
        meta: dict[str, Any],
        with_psi: bool,
        store: tuple[dict[str, np.ndarray], np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """``store``: the arrays to record into (views of a batch's, NaN-filled; ``psi``'s used if ``with_psi``)."""
        self.n = 0
        self.meta = meta
        if store is None:
            self.arrays = {k: np.full((n, 6), np.nan) for k in self.NAMES}
            self.t = np.full(n, np.nan)
            self.psi = np.full((n, 6), np.nan) if with_psi else None
        else:
            self.arrays, self.t, psi = store
            self.psi = psi if with_psi else None
        self.internals: dict[str, np.ndarray] = {}

    def record_internals(self, i: int, reported: dict[str, Any]) -> None:
        """Row ``i`` of each reported internal (copied in); a name first seen later has NaN rows before.

        Raises:
            InputError: A value whose shape differs from the earlier samples'.
        """
        for name, value in reported.items():
            if type(value) is not np.ndarray or value.dtype != np.float64:
                value = np.asarray(value, dtype=float)
            arr = self.internals.get(name)
            if arr is None:
                arr = self.internals[name] = np.full((self.t.shape[0], *value.shape), np.nan)
            if value.shape != arr.shape[1:]:
                raise InputError(f"report[{name!r}]", f"has shape {value.shape}, earlier samples {arr.shape[1:]}")
            arr[i] = value

    def result(self, status: str, message: str, final_state: np.ndarray | None) -> SimulationResult:
        k = self.n
        meta = dict(self.meta, status=status, message=message, samples=k)
        return SimulationResult(
            t=self.t[:k].copy(),
            **{name: arr[:k].copy() for name, arr in self.arrays.items()},
            psi=None if self.psi is None else self.psi[:k].copy(),
            internals={name: v[:k].copy() for name, v in self.internals.items()},
            meta=meta,
            final_state=None if final_state is None else np.array(final_state),
        )


class _Stop(Exception):
    """The run stops at its current sample, with this message and cause (the partial result is kept)."""

    def __init__(self, message: str, cause: BaseException | None = None) -> None:
        super().__init__(message)
        self.message, self.cause = message, cause


#: Most samples a run may have: its record holds about 0.8 kB per sample, so 10^6 is about 0.8 GB.
MAX_SAMPLES = 1_000_000


def _check_run(
    plant: Plant, controller: Controller, duration: float, dt: float | None, integrator: str, steps: int | None
) -> tuple[float, int, int]:
    """The run's control period, RK4 steps per sample and sample count, every argument checked first."""
    if not (math.isfinite(duration) and duration > 0):
        raise InputError("duration", f"must be finite and > 0 [s], got {duration!r}")
    dt = _control_period(controller, dt)
    if integrator not in ("rk4", "scipy"):
        raise InputError("integrator", f"must be 'rk4' or 'scipy', got {integrator!r}")
    if not isinstance(plant, Plant):
        raise InputError(
            "plant", f"must be a stewart_pin.simulation.plants.Plant (subclass the base), got {type(plant).__name__}"
        )
    if steps is None:
        steps = plant.steps_per_sample(dt)
    if not (isinstance(steps, int) and steps >= 1):
        raise InputError("steps_per_sample", f"must be an integer >= 1, got {steps!r}")
    if duration / dt > MAX_SAMPLES:
        raise InputError(
            "duration",
            f"{duration:g} s at dt = {dt:g} s is {duration / dt:.3g} samples; a run may have at most {MAX_SAMPLES} "
            "(its record is about 0.8 kB per sample)",
        )
    n = int(round(duration / dt))
    if n < 1 or abs(n * dt - duration) > 1e-9 * max(1.0, duration):
        raise InputError("duration", f"must be a whole number of control periods dt = {dt} s, got {duration}")
    return dt, steps, n


def _controller_command(
    controller: Controller, t: float, measured: np.ndarray, ref: LegReference, first: bool
) -> np.ndarray:
    """The controller's six commands [V] for the sample at ``t`` (reset before the first), checked.

    Raises:
        _Stop: The controller failed (any library's error) or returned anything but six finite numbers.
    """
    reset = getattr(controller, "reset", None)
    if first and callable(reset):
        try:
            reset(t, measured.copy())
        except Exception as exc:  # a controller's own error stops the run, keeping the partial result
            raise _Stop(f"controller reset failed: {type(exc).__name__}: {exc}", exc) from exc
    try:
        u = controller.step(t, measured, ref)
    except Exception as exc:  # a controller's own error (any library) stops the run, keeping the partial result
        raise _controller_failed(exc) from exc
    return _checked_command(u)


def _controller_failed(exc: BaseException) -> _Stop:
    """The stop for a controller's own error in its step."""
    return _Stop(f"controller failed: {type(exc).__name__}: {exc}", exc)


def _checked_command(u: Any) -> np.ndarray:
    """A controller's output as six finite commands [V].

    Raises:
        _Stop: Anything but six finite numbers.
    """
    try:
        u = np.asarray(u, dtype=float) if not isinstance(u, np.ndarray) else u
    except (TypeError, ValueError) as exc:
        raise _Stop(f"controller returned {type(u).__name__} {u!r:.60}, not six numbers", exc) from exc
    if u.shape != (6,):
        raise _Stop(f"controller returned shape {u.shape}, expected (6,)")
    if not _all_finite(u):
        raise _Stop(f"controller returned a non-finite command {u}")
    return u.astype(float, copy=False)  # the plant makes its own arrays from it within this sample


def run_meta(
    plant: Plant,
    controller: Controller,
    integrator: str,
    steps: int,
    rtol: float | None,
    dt: float,
    duration: float,
    seed: int,
    sensor: Sensor,
    nominal: NominalModel | None,
) -> dict[str, Any]:
    """A run's settings as its result's ``meta`` records them (the status and timings are added at its end)."""
    return {
        "plant": plant.name,
        "controller": type(controller).__name__,
        "integrator": integrator,
        "steps_per_sample": steps if integrator == "rk4" else None,
        "rtol": rtol if integrator == "scipy" else None,
        "dt": dt,
        "duration": duration,
        "seed": seed,
        "sensor_noise": sensor.noise,
        "sensor_resolution": sensor.resolution,
        "nominal": None if nominal is None else nominal.to_dict(),
    }


def simulate(
    plant: Plant,
    controller: Controller,
    reference: PoseReference,
    duration: float,
    *,
    dt: float | None = None,
    integrator: str = "rk4",
    steps_per_sample: int | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "DOP853",
    sensor: Sensor | None = None,
    seed: int = 0,
    nominal: NominalModel | None = None,
    q0: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SimulationResult:
    """Run a closed loop: the plant integrated between samples, the controller every ``dt``.

    Args:
        plant: A :class:`~stewart_pin.simulation.plants.Plant`.
        controller: A :class:`Controller`.
        reference: A :class:`~stewart_pin.simulation.trajectory.PoseReference`.
        duration: Run length [s]; the controller is called ``round(duration / dt)`` times.
        dt: Control period ``T`` [s] (``None``: the one the controller declares as its ``dt``,
            else the paper's 10 ms). A controller that declares another period is refused.
        integrator: ``"rk4"`` (fixed step) or ``"scipy"`` (adaptive).
        steps_per_sample: RK4 steps per control period (``None``: the plant's
            :meth:`~stewart_pin.simulation.plants.Plant.steps_per_sample`).
        rtol: Relative tolerance of the adaptive integrator.
        atol: Absolute tolerance of the adaptive integrator.
        method: ``solve_ivp`` method of the adaptive integrator.
        sensor: Leg-length sensors (``None``: exact).
        seed: Seed of the sensor noise (same seed, same result, bit for bit).
        nominal: If given, the true perturbation ``Psi`` of Eq. 22 with respect
            to this nominal model is recorded at every sample.
        q0: Initial pose at rest (default: the reference pose at ``t = 0``).
        progress: Called as ``progress(k, n)`` after each sample.

    Returns:
        The :class:`~stewart_pin.simulation.results.SimulationResult`.

    Raises:
        SimulationError: The run stopped early (non-finite state, a leg out of
            its stroke, a kinematic failure, a bad controller output); its
            ``partial`` attribute holds the result up to the failure.
    """
    dt, steps_per_sample, n = _check_run(plant, controller, duration, dt, integrator, steps_per_sample)
    sensor = sensor if sensor is not None else Sensor()
    rng = np.random.default_rng(seed)
    platform = plant.platform
    if q0 is None:
        q0 = reference.pose(0.0)[0]
    x = plant.initial_state(np.asarray(q0, dtype=float))
    meta = run_meta(plant, controller, integrator, steps_per_sample, rtol, dt, duration, seed, sensor, nominal)
    rec = _Recorder(n, meta, nominal is not None)
    previous = None  # the last sample's plant.hold, whose arrays the plant may reuse
    report = getattr(controller, "report", None)
    t = 0.0
    wall0 = _time.perf_counter()
    rows, ref_error = _reference_rows(platform, reference, np.arange(n) * dt)
    a = rec.arrays
    for j, name in enumerate(("q_ref", "l_ref", "ld_ref", "ldd_ref")):
        a[name][: rows.shape[0]] = rows[:, j]
    try:
        for k in range(n):
            t = k * dt
            try:
                if k == rows.shape[0] and ref_error is not None:
                    raise ref_error
                q, qd = plant.pose(x)
                lengths, ld = plant.legs(x)
            except StewartError as exc:
                raise _Stop(f"plant or reference failed: {exc}", exc) from exc
            measured = sensor.measure(lengths, rng)  # a new array
            i = rec.n  # the row is written now and counted once the sample is complete
            rec.t[i] = t
            a["q"][i], a["qd"][i], a["l"][i], a["ld"][i], a["l_measured"][i] = q, qd, lengths, ld, measured
            # the controller gets its own arrays: it may write into them, the record keeps what they were
            row = rows[k].copy()
            u = _controller_command(controller, t, measured, LegReference(row[1], row[2], row[3], row[0]), k == 0)
            a["u"][i], a["u_applied"][i] = u, plant.applied_command(u)
            first = None
            try:  # what depends on the held command alone, once per sample
                held = previous = plant.hold(u, previous)
            except StewartError as exc:
                raise _Stop(f"plant failed to hold the command at {t:.4f} s: {exc}", exc) from exc
            if nominal is not None and rec.psi is not None:
                try:  # the leg motion at t_k from the first RK4 stage, which the integrator then reuses
                    first = plant.held_derivative(t, x, held)
                    _, ld_k, ldd_k = plant.held_leg_motion(t, x, u, held, first)
                except StewartError as exc:
                    raise _Stop(f"plant failed during [{t:.4f}, {t + dt:.4f}] s: {exc}", exc) from exc
                rec.psi[i] = perturbation_from_input(nominal, a["u_applied"][i], ld_k, ldd_k)
            if callable(report):
                try:
                    rec.record_internals(i, dict(report()))  # type: ignore[arg-type]
                except Exception as exc:  # a report that fails, is not numbers or changes shape: the run so far is kept
                    raise _Stop(f"controller report failed: {type(exc).__name__}: {exc}", exc) from exc
            rec.n += 1
            try:
                x = _advance(plant, x, u, t, dt, integrator, steps_per_sample, rtol, atol, method, held, first)
            except StewartError as exc:
                raise _Stop(f"plant failed during [{t:.4f}, {t + dt:.4f}] s: {exc}", exc) from exc
            if not _all_finite(x):
                raise _Stop("the plant state became non-finite")
            if progress is not None:
                progress(k + 1, n)
    except _Stop as stop:  # the run stops at this sample; what ran before is kept
        res = rec.result("failed", stop.message, x)
        res.meta["wall_time_s"] = _time.perf_counter() - wall0
        err = SimulationError(stop.message, t, state=np.array(x), partial=res)
        raise err from stop.cause
    t = n * dt
    res = rec.result("completed", "", x)
    res.meta["wall_time_s"] = _time.perf_counter() - wall0
    return res


def _advance(
    plant: Plant,
    x: np.ndarray,
    u: np.ndarray,
    t: float,
    dt: float,
    integrator: str,
    steps: int,
    rtol: float,
    atol: float,
    method: str,
    held: Any,
    first: np.ndarray | None = None,
) -> np.ndarray:
    """The state at ``t + dt`` under ``u``.

    ``held``: the plant's ``hold(u)`` of this sample (the derivative is ``held_derivative``);
    ``first``, if given, the first RK4 stage, reused.
    """

    def f(tt: float, xx: np.ndarray) -> np.ndarray:
        return plant.held_derivative(tt, xx, held)

    if integrator == "rk4":
        return rk4(f, t, x, dt, steps, first)
    sol = integrate.solve_ivp(f, (t, t + dt), x, method=method, rtol=rtol, atol=atol)
    if not sol.success:
        raise SimulationError(f"solve_ivp failed: {sol.message}", t, state=x)
    return sol.y[:, -1]
