"""Scenarios: frozen dataclasses, loadable from and writable to TOML, with built-ins.

A scenario file::

    name = "my-case"
    duration = 10.0          # [s]
    payload_mass = 350.0     # [kg] true payload (default: the rig's); the nominal keeps the rig's
    plant = "linear"         # or "hydraulic", or a registered plant's name
    urdf = "my_platform.urdf"  # the rig's platform (relative to this file); or a [geometry] table
    [actuator]               # fields of HydraulicActuator (Eq. 20 and the valve limit u_max)
    K_sv = 2500.0
    [hydraulics]             # fields of HydraulicParameters (the full plant)
    supply_pressure = 150e5
    [motion]                 # sum of sines per pose axis about the home pose [m, rad, Hz]
    ramp_time = 1.0
    z     = [{amplitude = 0.05, frequency = 0.5, phase = 0.0}]
    pitch = [{amplitude = 0.087, frequency = 0.3}]

The rig (the machine; :class:`~stewart_pin.Rig`): ``rig = "reference"`` (a built-in, the
default), ``urdf = "path"``, ``mjcf = "path"`` or a ``[geometry]`` table (fields of ``StewartGeometry``) for
the platform, ``[actuator]`` and ``[hydraulics]`` tables for the cylinders, valve and supply,
``rig_name`` for reports. A URDF or MJCF rig carries its payload in the file: ``payload_mass``,
``nominal_payload_mass`` and ``[payload_step]`` are refused with it.

Optional keys: ``dt``, ``transient`` (metrics ignore the first seconds),
``nominal_payload_mass``, ``nominal`` (``"auto"``: analytic on the linear plant, identified
on the hydraulic one; or ``"analytic"``, ``"identified"``),
``ksv_error`` (true ``K_sv = (1 + ksv_error)`` nominal), ``friction_scale``,
``sensor_noise``, ``sensor_resolution``, ``seed``, ``steps_per_sample`` (RK4 steps per
control period: ``"auto"``, the default, derives them from the plant's fastest mode; or an
integer), ``[controller.NAME]`` (options of a
registered controller: its gains, e.g. ``sliding = {c = 20.0, K = 40.0, Phi = 1.0}``; what
each controller accepts is declared where it is registered), ``[disturbance]`` (a sine wrench
on one pose axis), ``[payload_step]`` (``time``, ``mass``), ``[[event]]`` (from ``time`` on,
optionally ramped over ``ramp`` seconds, the payload's mass or offset, the friction factor or
the spool-gain error change: :class:`Event`), ``[washout]`` (motion from a recorded
acceleration profile through a classical washout filter).
Unknown keys and wrong types are errors, and so is a motion that leaves the
workspace (checked by :func:`check_reachable` before a run).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from stewart_pin.errors import ParameterError, StewartError
from stewart_pin.files import FileRefused, read_bounded
from stewart_pin.rig import BUILTIN_RIGS, Rig, rig_from_dict
from stewart_pin.simulation.plants import default_plants
from stewart_pin.simulation.simulator import MAX_SAMPLES
from stewart_pin.simulation.trajectory import AXES, Sine

from .arm import ROBOTS, ArmError, ArmSpec, arm_urdf

__all__ = [
    "ScenarioError",
    "Motion",
    "Disturbance",
    "PayloadStep",
    "Event",
    "EVENT_FIELDS",
    "Washout",
    "Scenario",
    "BUILTIN",
    "load_scenario",
    "scenario_to_toml",
    "scenario_from_dict",
    "scenario_to_dict",
]


class ScenarioError(StewartError, ValueError):
    """A scenario file or value is wrong: unknown key, wrong type, unreachable motion.

    Attributes:
        where: The key path (``"motion.z[0].frequency"``) or file.
    """

    def __init__(self, where: str, problem: str) -> None:
        self.where = where
        super().__init__(f"{where}: {problem}")


#: Largest run a scenario may ask for [samples]: the simulator's own limit (about 0.8 kB of series per sample).
#: Most RK4 steps per control period a scenario may ask for (beyond it, a typo rather than a need).
MAX_STEPS = 10_000
#: Control periods a scenario may use [s].
DT_RANGE = (1e-4, 0.5)


def _number(value: Any, where: str, minimum: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(where, f"expected a finite number, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise ScenarioError(where, f"must be {'>' if strict else '>='} {minimum}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Motion:
    """Sum of sines per pose axis about the home pose, ramped in.

    Attributes:
        ramp_time: Ramp-in duration [s].
        axes: Axis name -> sines ([m] or [rad], [Hz], [rad]).
    """

    ramp_time: float = 1.0
    axes: dict[str, tuple[Sine, ...]] = field(default_factory=dict)


@dataclass(frozen=True)
class Disturbance:
    """A sine external wrench on one pose axis: ``amplitude sin(2 pi frequency t) + offset``.

    Attributes:
        axis: Pose axis (``x y z roll pitch yaw``).
        amplitude: [N] or [N m].
        frequency: [Hz].
        offset: Constant part [N] or [N m].
    """

    axis: str = "z"
    amplitude: float = 0.0
    frequency: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class PayloadStep:
    """The payload changes at ``time`` [s] to ``mass`` [kg] (the controllers are not told)."""

    time: float = 5.0
    mass: float = 350.0


#: What an event may change: the payload's mass [kg] and position on the platform [m] (geometry
#: fields), the seal friction's factor and the spool gain's error (fields of the scenario).
EVENT_FIELDS = ("payload_mass", "payload_offset_x", "payload_offset_y", "friction_scale", "ksv_error")
#: A ramped event is realised as this many equal steps over its ramp (the plant switches at each).
RAMP_STEPS = 20


@dataclass(frozen=True)
class Event:
    """From ``time`` [s] on, the machine changes (the controllers are not told): ``[[event]]`` in a file.

    Each field left ``None`` keeps its value; a later event starts from what the earlier ones
    set. With ``ramp`` > 0 the change is reached linearly over ``ramp`` seconds, in
    :data:`RAMP_STEPS` equal steps (a valve gain that drifts, a load that slides).

    Attributes:
        time: When it starts [s].
        ramp: Over how long it is reached [s] (0: at once).
        payload_mass: The payload from then on [kg].
        payload_offset_x: The payload's offset along the platform's x axis [m] (a load that shifts).
        payload_offset_y: The same along y [m].
        friction_scale: The seal friction's factor (a seal that wears or sticks).
        ksv_error: The spool gain's relative error (a valve that drifts).
    """

    time: float = 0.0
    ramp: float = 0.0
    payload_mass: float | None = None
    payload_offset_x: float | None = None
    payload_offset_y: float | None = None
    friction_scale: float | None = None
    ksv_error: float | None = None

    def __post_init__(self) -> None:
        """A time and ramp >= 0 and at least one change, each in its range."""
        _number(self.time, "event.time", 0.0)
        _number(self.ramp, "event.ramp", 0.0)
        if all(getattr(self, k) is None for k in EVENT_FIELDS):
            raise ScenarioError("event", f"changes nothing: give one of {', '.join(EVENT_FIELDS)}")
        for k in EVENT_FIELDS:
            if getattr(self, k) is not None:
                _number(getattr(self, k), f"event.{k}", 0.0 if k in ("payload_mass", "friction_scale") else None)
        if self.ksv_error is not None and not -0.9 <= self.ksv_error <= 10:
            raise ScenarioError("event.ksv_error", f"must lie in [-0.9, 10], got {self.ksv_error}")

    def changes(self) -> dict[str, float]:
        """The fields it sets."""
        return {k: float(getattr(self, k)) for k in EVENT_FIELDS if getattr(self, k) is not None}


@dataclass(frozen=True)
class Washout:
    """Classical washout of a recorded surge acceleration profile.

    The built-in profile is a car's drive-off, cruise, and braking (0-3 m/s^2
    pulses). Translation: second-order high-pass ``s^2 / (s^2 + 2 zeta w s + w^2)``
    of the acceleration, integrated twice; tilt coordination: first-order
    low-pass of the acceleration divided by ``g`` as pitch.

    Attributes:
        frequency: High-pass break frequency [Hz].
        damping: High-pass damping ratio.
        tilt_frequency: Low-pass break frequency of the tilt channel [Hz].
        scale: Scale of the recorded acceleration.
    """

    frequency: float = 0.4
    damping: float = 1.0
    tilt_frequency: float = 0.3
    scale: float = 0.5


@dataclass(frozen=True)
class Scenario:
    """One simulation case (see the module doc for the file format)."""

    name: str = "paper"
    duration: float = 10.0
    dt: float = 0.01
    transient: float = 1.0
    payload_mass: float | None = None
    nominal_payload_mass: float | None = None
    plant: str = "linear"
    nominal: str = "auto"
    ksv_error: float = 0.0
    friction_scale: float = 1.0
    sensor_noise: float = 0.0
    sensor_resolution: float = 0.0
    seed: int = 0
    steps_per_sample: int | str = "auto"
    motion: Motion = field(default_factory=Motion)
    disturbance: Disturbance | None = None
    payload_step: PayloadStep | None = None
    washout: Washout | None = None
    events: tuple[Event, ...] = ()
    arm: ArmSpec | None = None
    rig: Rig = field(default_factory=lambda: BUILTIN_RIGS["reference"])
    controller: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Validate ranges (types are checked when read from a dict or file)."""
        if not isinstance(self.controller, dict) or not all(
            isinstance(k, str) and isinstance(v, dict) for k, v in self.controller.items()
        ):
            raise ScenarioError("controller", "expected a table of tables: [controller.NAME] with option = value")
        if not self.name:
            raise ScenarioError("name", "must be a non-empty string")
        _number(self.duration, "duration", 0.0, strict=True)
        _number(self.dt, "dt", 0.0, strict=True)
        _number(self.transient, "transient", 0.0)
        if self.transient >= self.duration:
            raise ScenarioError("transient", f"must be shorter than the duration {self.duration}")
        if not isinstance(self.rig, Rig):
            raise ScenarioError("rig", f"expected a Rig, got {self.rig!r}")
        if self.payload_mass is not None:
            _number(self.payload_mass, "payload_mass", 0.0)
        if self.nominal_payload_mass is not None:
            _number(self.nominal_payload_mass, "nominal_payload_mass", 0.0)
        if self.arm is not None:
            if not isinstance(self.arm, ArmSpec):
                raise ScenarioError("arm", f"expected an ArmSpec ([arm] table), got {self.arm!r}")
            if self.plant != "linear":
                raise ScenarioError("arm", f"an arm rides on the linear plant (Eq. 20), not {self.plant!r}")
        if not isinstance(self.events, tuple) or not all(isinstance(e, Event) for e in self.events):
            raise ScenarioError("event", "expected a tuple of Event ([[event]] tables in a file)")
        for i, e in enumerate(self.events):
            if e.time + e.ramp > self.duration:
                raise ScenarioError(
                    f"event[{i}]", f"ends at {e.time + e.ramp:g} s, after the run's {self.duration:g} s"
                )
        if any(b.time < a.time + a.ramp for a, b in zip(self.events, self.events[1:])):
            raise ScenarioError("event", "events must be in time order, each starting after the last one's ramp")
        if self.rig.has_own_payload:
            geometry_events = [e for e in self.events if any(k.startswith("payload") for k in e.changes())]
            if geometry_events:
                raise ScenarioError(
                    "event",
                    f"this rig carries its payload in {self.rig.file.name}; an event cannot change it",  # type: ignore[union-attr]
                )
            for key in ("payload_mass", "nominal_payload_mass", "payload_step"):
                if getattr(self, key) is not None:
                    raise ScenarioError(
                        key,
                        f"this rig carries its payload in {self.rig.file.name}; change it there",  # type: ignore[union-attr]
                    )
        if self.plant not in default_plants:
            raise ScenarioError(
                "plant", f"must be a registered plant ({', '.join(default_plants.names())}), got {self.plant!r}"
            )
        if self.nominal not in ("auto", "analytic", "identified"):
            raise ScenarioError("nominal", f"must be 'auto', 'analytic' or 'identified', got {self.nominal!r}")
        if not -0.9 <= _number(self.ksv_error, "ksv_error") <= 10:
            raise ScenarioError("ksv_error", f"must lie in [-0.9, 10], got {self.ksv_error}")
        _number(self.friction_scale, "friction_scale", 0.0)
        sps = self.steps_per_sample
        if sps != "auto" and not (isinstance(sps, int) and not isinstance(sps, bool) and 1 <= sps <= MAX_STEPS):
            raise ScenarioError(
                "steps_per_sample",
                f'must be "auto" (from the plant\'s fastest mode) or an integer in [1, {MAX_STEPS}], got {sps!r}',
            )
        _number(self.sensor_noise, "sensor_noise", 0.0)
        _number(self.sensor_resolution, "sensor_resolution", 0.0)
        if not DT_RANGE[0] <= self.dt <= DT_RANGE[1]:
            raise ScenarioError("dt", f"must lie in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] s, got {self.dt!r}")
        n = round(self.duration / self.dt)
        if n > MAX_SAMPLES:
            raise ScenarioError(
                "duration",
                f"{self.duration:g} s at dt = {self.dt:g} s is {n} samples; at most {MAX_SAMPLES} "
                f"(about {MAX_SAMPLES * 0.8e-6:.1f} GB of series)",
            )
        if abs(n * self.dt - self.duration) > 1e-9 * self.duration:
            raise ScenarioError("duration", f"must be a whole number of periods dt = {self.dt}")
        nyquist = 0.5 / self.dt
        for axis, sines in self.motion.axes.items():
            for i, sine in enumerate(sines):
                if sine.frequency >= 0.5 * nyquist:
                    raise ScenarioError(
                        f"motion.{axis}[{i}].frequency",
                        f"{sine.frequency:g} Hz is too fast for the control period: the loop samples at "
                        f"{1 / self.dt:g} Hz (Nyquist {nyquist:g} Hz); keep motions below {0.5 * nyquist:g} Hz",
                    )

    def __repr__(self) -> str:
        """One line: name, length, period, plant, rig and what moves (not every field)."""
        axes = ",".join(self.motion.axes) or "no motion"
        extra = [k for k, on in (("washout", self.washout is not None), ("arm", self.arm is not None),
                                 ("disturbance", self.disturbance is not None), ("events", bool(self.events))) if on]  # fmt: skip
        payload = "the rig's payload" if self.payload_mass is None else f"payload {self.payload_mass:g} kg"
        return (
            f"Scenario({self.name!r}: {self.duration:g} s at T = {self.dt:g} s, {self.plant} plant, rig "
            f"{self.rig.name!r}, {payload}, motion on {axes}" + "".join(f", {e}" for e in extra) + ")"
        )

    @property
    def true_payload(self) -> float | None:
        """The payload the plant carries [kg]: ``payload_mass``, else the rig's (``None``: a URDF rig's own)."""
        return self.rig.payload_mass if self.payload_mass is None else self.payload_mass

    @property
    def nominal_payload(self) -> float | None:
        """Payload the nominal model is built for [kg]: ``nominal_payload_mass``, else the rig's own."""
        return self.rig.payload_mass if self.nominal_payload_mass is None else self.nominal_payload_mass

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)


# ------------------------------------------------------------------ dict / TOML
_TABLES = ("motion", "disturbance", "payload_step", "washout", "rig", "controller", "arm")
SIMPLE_FIELDS = {f.name: f for f in fields(Scenario) if f.name not in _TABLES + ("events",)}
#: Keys of a scenario file that describe its rig.
RIG_KEYS = ("rig", "rig_name", "urdf", "mjcf", "geometry", "actuator", "hydraulics")


def _sines(value: Any, where: str) -> tuple[Sine, ...]:
    if not isinstance(value, list):
        raise ScenarioError(where, f"expected a list of {{amplitude, frequency, phase}} tables, got {value!r}")
    out = []
    for i, item in enumerate(value):
        w = f"{where}[{i}]"
        if not isinstance(item, dict):
            raise ScenarioError(w, f"expected a table, got {item!r}")
        unknown = set(item) - {"amplitude", "frequency", "phase"}
        if unknown:
            raise ScenarioError(w, f"unknown keys {sorted(unknown)}")
        if "amplitude" not in item or "frequency" not in item:
            raise ScenarioError(w, "needs amplitude and frequency")
        out.append(
            Sine(
                _number(item["amplitude"], f"{w}.amplitude"),
                _number(item["frequency"], f"{w}.frequency", 0.0, strict=True),
                _number(item.get("phase", 0.0), f"{w}.phase"),
            )
        )
    return tuple(out)


def _sub(cls: type, value: Any, where: str) -> Any:
    if not isinstance(value, dict):
        raise ScenarioError(where, f"expected a table, got {value!r}")
    names = {f.name: f for f in fields(cls)}
    unknown = set(value) - set(names)
    if unknown:
        raise ScenarioError(where, f"unknown keys {sorted(unknown)}; allowed: {sorted(names)}")
    kw = {}
    for k, v in value.items():
        if k == "axis":
            if v not in AXES:
                raise ScenarioError(f"{where}.axis", f"must be one of {AXES}, got {v!r}")
            kw[k] = v
        else:
            kw[k] = _number(v, f"{where}.{k}")
    return cls(**kw)


def _arm(value: Any, base_dir: Path | None) -> ArmSpec:
    """An ``[arm]`` table (:mod:`~stewart_pin.analysis.arm`): lists of numbers, a robot name or URDF path."""
    if not isinstance(value, dict):
        raise ScenarioError("arm", f"expected a table, got {value!r}")
    names = {f.name for f in fields(ArmSpec)}
    unknown = set(value) - names
    if unknown:
        raise ScenarioError("arm", f"unknown keys {sorted(unknown)}; allowed: {sorted(names)}")
    kw: dict[str, Any] = {}
    for k, v in value.items():
        if k == "robot":
            if not isinstance(v, str):
                raise ScenarioError("arm.robot", f"expected a robot name or a URDF path, got {v!r}")
            try:
                kw[k] = v if v in ROBOTS else str(arm_urdf(v, base_dir))  # a file: resolved where the scenario is
            except ArmError as exc:
                raise ScenarioError("arm.robot", str(exc)) from exc
        elif k in ("yaw", "ramp_time"):
            kw[k] = _number(v, f"arm.{k}")
        else:
            if not isinstance(v, list):
                raise ScenarioError(f"arm.{k}", f"expected a list of numbers, got {v!r}")
            kw[k] = tuple(_number(x, f"arm.{k}[{i}]") for i, x in enumerate(v))
    try:
        return ArmSpec(**kw)
    except ArmError as exc:
        raise ScenarioError("arm", str(exc)) from exc


def rig_of(data: dict[str, Any], base_dir: Path | None = None, where: str = "scenario") -> Rig | None:
    """The rig a scenario's data selects (``None``: none of :data:`RIG_KEYS` given, the default rig).

    Raises:
        ScenarioError: An unknown built-in rig, a bad table or field (naming it).
    """
    given = {k: data[k] for k in RIG_KEYS if k in data}
    if not given:
        return None
    base: dict[str, Any] = {}
    choice = given.pop("rig", None)
    if isinstance(choice, str):
        if choice not in BUILTIN_RIGS:
            raise ScenarioError("rig", f"no built-in rig {choice!r}; built-in: {sorted(BUILTIN_RIGS)}")
        base = BUILTIN_RIGS[choice].to_dict()
    elif isinstance(choice, dict):
        base = dict(choice)
    elif choice is not None:
        raise ScenarioError("rig", f"expected a built-in rig's name or a table, got {choice!r}")
    if "rig_name" in given:
        base["name"] = given.pop("rig_name")
    elif choice is None and where.endswith(".toml"):  # a file's own rig is named after the file
        base["name"] = Path(where).stem
    if "urdf" in given or "mjcf" in given or "geometry" in given:
        for key in ("urdf", "mjcf", "geometry"):
            base.pop(key, None)
    for key, table in given.items():
        if key in base and isinstance(base[key], dict) and isinstance(table, dict):
            base[key] = {**base[key], **table}  # a built-in's table, some fields changed
        else:
            base[key] = table
    try:
        return rig_from_dict(base, base_dir, "rig")
    except ParameterError as exc:
        raise ScenarioError(f"{exc.owner}.{exc.field}" if exc.field else exc.owner, exc.allowed) from exc
    except StewartError as exc:
        raise ScenarioError("rig", str(exc)) from exc


def scenario_from_dict(data: dict[str, Any], where: str = "scenario", base_dir: Path | None = None) -> Scenario:
    """Build a :class:`Scenario` from plain data (a parsed TOML document).

    Args:
        data: The document.
        where: Where it comes from (error messages).
        base_dir: Folder a relative ``urdf`` path is relative to (the TOML file's).

    Raises:
        ScenarioError: Unknown keys, wrong types, out-of-range values.
    """
    allowed = set(SIMPLE_FIELDS) | set(_TABLES) | set(RIG_KEYS) | {"event"}
    unknown = set(data) - allowed
    if unknown:
        raise ScenarioError(where, f"unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")
    kw: dict[str, Any] = {}
    rig = rig_of(data, base_dir, where)
    if rig is not None:
        kw["rig"] = rig
    for k, v in data.items():
        if k in RIG_KEYS:
            continue
        if k in ("name", "plant", "nominal"):
            if not isinstance(v, str):
                raise ScenarioError(k, f"expected a string, got {v!r}")
            kw[k] = v
        elif k == "steps_per_sample":
            if v != "auto" and (isinstance(v, bool) or not isinstance(v, int)):
                raise ScenarioError(k, f'expected "auto" or an integer, got {v!r}')
            kw[k] = v
        elif k == "seed":
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ScenarioError(k, f"expected an integer >= 0, got {v!r}")
            kw[k] = v
        elif k == "motion":
            if not isinstance(v, dict):
                raise ScenarioError("motion", f"expected a table, got {v!r}")
            bad = set(v) - set(AXES) - {"ramp_time"}
            if bad:
                raise ScenarioError("motion", f"unknown keys {sorted(bad)}; axes are {AXES} plus ramp_time")
            axes = {a: _sines(v[a], f"motion.{a}") for a in AXES if a in v}
            kw[k] = Motion(_number(v.get("ramp_time", 1.0), "motion.ramp_time", 0.0), axes)
        elif k == "disturbance":
            kw[k] = _sub(Disturbance, v, k)
        elif k == "payload_step":
            kw[k] = _sub(PayloadStep, v, k)
        elif k == "washout":
            kw[k] = _sub(Washout, v, k)
        elif k == "arm":
            kw[k] = _arm(v, base_dir)
        elif k == "event":
            if not isinstance(v, list):
                raise ScenarioError("event", "expected [[event]] tables (a list of them)")
            kw["events"] = tuple(_sub(Event, e, f"event[{i}]") for i, e in enumerate(v))
        elif k == "controller":
            if not isinstance(v, dict) or not all(isinstance(t, dict) for t in v.values()):
                raise ScenarioError(
                    "controller", "expected [controller.NAME] tables of options, e.g. sliding = {Phi = 1.0}"
                )
            kw[k] = {name: dict(t) for name, t in v.items()}
        else:
            kw[k] = _number(v, k)
    return Scenario(**kw)


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    """Plain data of a scenario (TOML- and JSON-ready; ``None`` fields omitted)."""
    out: dict[str, Any] = {}
    for name in SIMPLE_FIELDS:
        v = getattr(s, name)
        if v is not None:
            out[name] = v
    motion: dict[str, Any] = {"ramp_time": s.motion.ramp_time}
    for axis, sines in s.motion.axes.items():
        motion[axis] = [{"amplitude": x.amplitude, "frequency": x.frequency, "phase": x.phase} for x in sines]
    out["motion"] = motion
    for name in ("disturbance", "payload_step", "washout"):
        v = getattr(s, name)
        if v is not None:
            out[name] = dataclasses.asdict(v)
    if s.arm is not None:
        out["arm"] = {
            k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(s.arm).items() if v != ()
        }
    if s.events:
        out["event"] = [{k: v for k, v in dataclasses.asdict(e).items() if v is not None} for e in s.events]
    if s.rig is not BUILTIN_RIGS["reference"]:
        out["rig"] = s.rig.to_dict()
    if s.controller:
        out["controller"] = {name: dict(t) for name, t in s.controller.items()}
    return out


def scenario_to_toml(s: Scenario) -> str:
    """TOML text of a scenario (``load_scenario`` reads it back to an equal scenario)."""
    return tomli_w.dumps(scenario_to_dict(s))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A built-in scenario by name, or a TOML file.

    Raises:
        ScenarioError: Unknown name, unreadable file, malformed TOML, bad content.
    """
    key = str(name_or_path)
    if key in BUILTIN:
        return BUILTIN[key]
    p = Path(key)
    if not p.exists():
        raise ScenarioError(key, f"no such scenario file, and not a built-in ({', '.join(sorted(BUILTIN))})")
    try:
        data = tomllib.loads(read_bounded(p, "scenario").decode("utf-8"))
    except FileRefused as exc:
        raise ScenarioError(key, exc.reason) from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(key, f"cannot read TOML: {exc}") from exc
    if "name" not in data:  # an empty or truncated file must not quietly become the paper's scenario
        raise ScenarioError(key, 'a scenario file needs a name (name = "...")')
    return scenario_from_dict(data, key, base_dir=p.resolve().parent)


def _paper_motion() -> Motion:
    """A smooth multi-axis cue like the paper's Fig. 5-6: every leg moves by tens of mm at 0.2-0.6 Hz."""
    return Motion(
        ramp_time=1.0,
        axes={
            "x": (Sine(0.03, 0.4),),
            "y": (Sine(0.02, 0.3, 1.0),),
            "z": (Sine(0.05, 0.5),),
            "roll": (Sine(math.radians(3.0), 0.6, 0.5),),
            "pitch": (Sine(math.radians(5.0), 0.3),),
            "yaw": (Sine(math.radians(4.0), 0.25, 2.0),),
        },
    )


BUILTIN: dict[str, Scenario] = {
    "paper": Scenario(name="paper", motion=_paper_motion()),
    "heave": Scenario(name="heave", motion=Motion(1.0, {"z": (Sine(0.08, 0.5),)})),
    "roll-pitch": Scenario(
        name="roll-pitch",
        motion=Motion(1.0, {"roll": (Sine(math.radians(8.0), 0.4),), "pitch": (Sine(math.radians(8.0), 0.3, 1.5),)}),
    ),
    "payload-step": Scenario(name="payload-step", motion=_paper_motion(), payload_step=PayloadStep(5.0, 350.0)),
    "washout": Scenario(name="washout", duration=12.0, motion=Motion(0.5, {}), washout=Washout()),
    "arm": Scenario(
        name="arm",
        motion=_paper_motion(),
        payload_mass=0.0,
        nominal_payload_mass=0.0,
        rig=BUILTIN_RIGS["reference"].replace(**{"name": "reference-light", "geometry.platform_mass": 40.0}),
        arm=ArmSpec(  # a UR10 (33 kg) swinging at 1-1.6 Hz on a 40 kg platform frame: Psi is mostly its reaction
            robot="ur10",
            amplitude=(1.2, 0.9, 1.2, 0.8, 0.8, 0.8),
            frequency=(1.0, 1.2, 1.5, 1.1, 1.6, 1.3),
        ),
    ),
    "events": Scenario(
        name="events",
        motion=_paper_motion(),
        events=(
            Event(time=2.0, friction_scale=3.0),  # the seals stick
            Event(time=3.0, ramp=4.0, ksv_error=-0.25),  # the valve's gain drifts down by a quarter
            Event(time=7.5, ramp=1.0, payload_offset_x=0.3, payload_offset_y=-0.15),  # the load slides
        ),
    ),
}


def recorded_surge_acceleration(t: np.ndarray) -> np.ndarray:
    """The built-in recorded profile [m/s^2]: drive-off at 1 s, cruise, braking at 6 s, stop.

    Smooth pulses (raised cosines) so the reference has continuous derivatives.
    """

    def pulse(t0: float, width: float, amp: float) -> np.ndarray:
        x = np.clip((t - t0) / width, 0.0, 1.0)
        return amp * 0.5 * (1 - np.cos(2 * np.pi * x)) * ((t >= t0) & (t <= t0 + width))

    return pulse(1.0, 3.0, 3.0) + pulse(6.0, 2.0, -4.0) + pulse(9.0, 1.0, 1.0)
