"""Scenarios: frozen dataclasses, loadable from and writable to TOML, with built-ins.

A scenario file::

    name = "my-case"
    duration = 10.0          # [s]
    payload_mass = 250.0     # [kg] true payload; the nominal keeps its own unless nominal_payload_mass is given
    plant = "linear"         # or "hydraulic"
    [motion]                 # sum of sines per pose axis about the home pose [m, rad, Hz]
    ramp_time = 1.0
    z     = [{amplitude = 0.05, frequency = 0.5, phase = 0.0}]
    pitch = [{amplitude = 0.087, frequency = 0.3}]

Optional keys: ``dt``, ``transient`` (metrics ignore the first seconds),
``nominal_payload_mass``, ``nominal`` (``"auto"``: analytic on the linear plant, identified
on the hydraulic one; or ``"analytic"``, ``"identified"``),
``ksv_error`` (true ``K_sv = (1 + ksv_error)`` nominal), ``friction_scale``,
``sensor_noise``, ``sensor_resolution``, ``seed``, ``[disturbance]`` (a sine wrench
on one pose axis), ``[payload_step]`` (``time``, ``mass``), ``[washout]`` (motion
from a recorded acceleration profile through a classical washout filter).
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

from stewart_pin.errors import StewartError
from stewart_pin.simulation.trajectory import AXES, Sine

__all__ = [
    "ScenarioError",
    "Motion",
    "Disturbance",
    "PayloadStep",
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
    payload_mass: float = 250.0
    nominal_payload_mass: float | None = None
    plant: str = "linear"
    nominal: str = "auto"
    ksv_error: float = 0.0
    friction_scale: float = 1.0
    sensor_noise: float = 0.0
    sensor_resolution: float = 0.0
    seed: int = 0
    motion: Motion = field(default_factory=Motion)
    disturbance: Disturbance | None = None
    payload_step: PayloadStep | None = None
    washout: Washout | None = None

    def __post_init__(self) -> None:
        """Validate ranges (types are checked when read from a dict or file)."""
        if not self.name:
            raise ScenarioError("name", "must be a non-empty string")
        _number(self.duration, "duration", 0.0, strict=True)
        _number(self.dt, "dt", 0.0, strict=True)
        _number(self.transient, "transient", 0.0)
        if self.transient >= self.duration:
            raise ScenarioError("transient", f"must be shorter than the duration {self.duration}")
        _number(self.payload_mass, "payload_mass", 0.0)
        if self.nominal_payload_mass is not None:
            _number(self.nominal_payload_mass, "nominal_payload_mass", 0.0)
        if self.plant not in ("linear", "hydraulic"):
            raise ScenarioError("plant", f"must be 'linear' or 'hydraulic', got {self.plant!r}")
        if self.nominal not in ("auto", "analytic", "identified"):
            raise ScenarioError("nominal", f"must be 'auto', 'analytic' or 'identified', got {self.nominal!r}")
        if not -0.9 <= _number(self.ksv_error, "ksv_error") <= 10:
            raise ScenarioError("ksv_error", f"must lie in [-0.9, 10], got {self.ksv_error}")
        _number(self.friction_scale, "friction_scale", 0.0)
        _number(self.sensor_noise, "sensor_noise", 0.0)
        _number(self.sensor_resolution, "sensor_resolution", 0.0)
        n = round(self.duration / self.dt)
        if abs(n * self.dt - self.duration) > 1e-9 * self.duration:
            raise ScenarioError("duration", f"must be a whole number of periods dt = {self.dt}")

    @property
    def nominal_payload(self) -> float:
        """Payload the nominal model is built for [kg] (the reference 250 kg unless given)."""
        return 250.0 if self.nominal_payload_mass is None else self.nominal_payload_mass

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)


# ------------------------------------------------------------------ dict / TOML
_SIMPLE = {f.name: f for f in fields(Scenario) if f.name not in ("motion", "disturbance", "payload_step", "washout")}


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


def scenario_from_dict(data: dict[str, Any], where: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from plain data (a parsed TOML document).

    Raises:
        ScenarioError: Unknown keys, wrong types, out-of-range values.
    """
    allowed = set(_SIMPLE) | {"motion", "disturbance", "payload_step", "washout"}
    unknown = set(data) - allowed
    if unknown:
        raise ScenarioError(where, f"unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")
    kw: dict[str, Any] = {}
    for k, v in data.items():
        if k in ("name", "plant", "nominal"):
            if not isinstance(v, str):
                raise ScenarioError(k, f"expected a string, got {v!r}")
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
        else:
            kw[k] = _number(v, k)
    return Scenario(**kw)


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    """Plain data of a scenario (TOML- and JSON-ready; ``None`` fields omitted)."""
    out: dict[str, Any] = {}
    for name in _SIMPLE:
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
    return out


def scenario_to_toml(s: Scenario) -> str:
    """TOML text of a scenario (``load_scenario`` reads it back to an equal scenario)."""
    import tomli_w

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
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(key, f"cannot read TOML: {exc}") from exc
    return scenario_from_dict(data, key)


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
}


def recorded_surge_acceleration(t: np.ndarray) -> np.ndarray:
    """The built-in recorded profile [m/s^2]: drive-off at 1 s, cruise, braking at 6 s, stop.

    Smooth pulses (raised cosines) so the reference has continuous derivatives.
    """

    def pulse(t0: float, width: float, amp: float) -> np.ndarray:
        x = np.clip((t - t0) / width, 0.0, 1.0)
        return amp * 0.5 * (1 - np.cos(2 * np.pi * x)) * ((t >= t0) & (t <= t0 + width))

    return pulse(1.0, 3.0, 3.0) + pulse(6.0, 2.0, -4.0) + pulse(9.0, 1.0, 1.0)
