"""The rig: everything a run needs to know about the machine, in one validated object.

A :class:`Rig` holds the platform (a :class:`~stewart_pin.StewartGeometry`, a
closed-chain URDF file, or an MJCF file read by Pinocchio), the actuator of Eq. 20 (``M_A``, ``C_A``, ``K_sv``, seal
friction and the valve command limit ``u_max``, the one definition of that limit),
and the hydraulic parameters of the full plant (cylinder, valve, supply, oil). Plants,
controllers (through the analysis layer), computed torque, metrics and the animation
take their limits from it. A rig saves to and loads from plain data (TOML tables)
losslessly; :meth:`Rig.summary` sizes it (static leg forces, valve-limited speeds,
force margins) and says what cannot work.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .display import html_table
from .errors import ParameterError
from .model.actuator import HydraulicActuator
from .model.geometry import StewartGeometry
from .model.hydraulics import HydraulicParameters
from .model.platform import STANDARD_GRAVITY, StewartPlatform

__all__ = ["Rig", "RigSummary", "SizingProblem", "BUILTIN_RIGS", "rig_from_dict"]


def _per_leg_list(value: Any) -> Any:
    arr = np.asarray(value, dtype=float)
    return float(arr[0]) if np.all(arr == arr.flat[0]) else arr.tolist()


@dataclass(frozen=True, eq=False)
class Rig:
    """One machine: platform, actuator (Eq. 20) and hydraulics.

    Attributes:
        name: A label for reports.
        geometry: The platform as a geometry (built through the URDF generator), or ``None``
            when ``urdf`` is given.
        urdf: A closed-chain URDF file of the platform (its masses and payload are the file's).
        mjcf: An MJCF file of the platform (``<connect>`` closures; see :mod:`stewart_pin.model.mjcf`).
        actuator: The linear cylinder model of Eq. 20 and the valve limit ``u_max`` [V].
        hydraulics: Cylinder, valve, supply and oil of the full hydraulic plant.
        gravity: Gravitational acceleration along -z [m/s^2].
    """

    name: str = "reference"
    geometry: StewartGeometry | None = None
    urdf: Path | None = None
    mjcf: Path | None = None
    actuator: HydraulicActuator = field(default_factory=HydraulicActuator)
    hydraulics: HydraulicParameters = field(default_factory=HydraulicParameters)
    gravity: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        """Exactly one platform source; the file exists; the actuators can hold the static load."""
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError("Rig", "name", self.name, "a non-empty string")
        sources = [k for k in ("geometry", "urdf", "mjcf") if getattr(self, k) is not None]
        if len(sources) > 1:
            raise ParameterError("Rig", sources[1], str(getattr(self, sources[1])), f"give one platform, not {sources}")
        if not sources:
            object.__setattr__(self, "geometry", StewartGeometry())
        for key in ("urdf", "mjcf"):
            if getattr(self, key) is not None:
                p = Path(getattr(self, key))
                if not p.is_file():
                    raise ParameterError("Rig", key, str(p), "no such file")
                object.__setattr__(self, key, p.resolve())
        if not isinstance(self.actuator, HydraulicActuator):
            raise ParameterError("Rig", "actuator", self.actuator, "a HydraulicActuator")
        if not isinstance(self.hydraulics, HydraulicParameters):
            raise ParameterError("Rig", "hydraulics", self.hydraulics, "HydraulicParameters")

    # ------------------------------------------------------------ the platform
    @property
    def file(self) -> Path | None:
        """The platform's file (URDF or MJCF), or ``None`` for a geometry."""
        return self.urdf if self.urdf is not None else self.mjcf

    @property
    def has_own_payload(self) -> bool:
        """Whether the payload is fixed by a file (a URDF or MJCF rig) rather than a geometry field."""
        return self.file is not None

    @property
    def payload_mass(self) -> float | None:
        """The geometry's payload [kg]; ``None`` for a URDF rig (its payload is merged into the platform body)."""
        return None if self.geometry is None else float(self.geometry.payload_mass)

    def platform(self, payload_mass: float | None = None, **geometry: float) -> StewartPlatform:
        """The platform model, with ``payload_mass`` [kg] and other ``geometry`` fields changed.

        ``payload_offset_x`` [m] and the other fields replace the geometry's; a URDF rig refuses them.

        Raises:
            ParameterError: A payload or geometry change asked of a URDF rig; a bad field.
            URDFError: The URDF is not a loadable 6-UPS platform.
        """
        if self.file is not None:
            if payload_mass is not None or geometry:
                name = "payload_mass" if payload_mass is not None else next(iter(geometry))
                raise ParameterError(
                    "Rig",
                    name,
                    payload_mass if payload_mass is not None else geometry[name],
                    f"this rig carries its payload in {self.file.name}; change it there "
                    f"(stewart-pin urdf --set {name}=...)",
                )
            if self.mjcf is not None:
                return StewartPlatform.from_mjcf(self.mjcf, gravity=self.gravity)
            return StewartPlatform.from_urdf(self.urdf, gravity=self.gravity)
        g = self.geometry if self.geometry is not None else StewartGeometry()
        changes = dict(geometry)
        if payload_mass is not None:
            changes["payload_mass"] = payload_mass
        for k in changes:
            if not hasattr(g, k):
                raise ParameterError("Rig", k, changes[k], "a field of StewartGeometry")
        changes = {k: v for k, v in changes.items() if getattr(g, k) != v}
        if changes:
            g = g.replace(**changes)
        return StewartPlatform.from_geometry(g, gravity=self.gravity)

    @property
    def u_max(self) -> float:
        """The valve command limit [V] (the actuator's)."""
        return float(self.actuator.u_max)

    def replace(self, **changes: Any) -> Rig:
        """A copy with some fields changed; ``"actuator.K_sv"``-style keys change one sub-field."""
        direct = {k: v for k, v in changes.items() if "." not in k}
        nested: dict[str, dict[str, Any]] = {}
        for k, v in changes.items():
            if "." in k:
                part, sub = k.split(".", 1)
                nested.setdefault(part, {})[sub] = v
        for part, subs in nested.items():
            if part not in ("geometry", "actuator", "hydraulics"):
                raise ParameterError("Rig", part, subs, "geometry.*, actuator.* or hydraulics.*")
            current = direct.get(part, getattr(self, part))
            if current is None:
                raise ParameterError("Rig", part, subs, "this rig has no geometry (its platform is a URDF file)")
            known = {f.name for f in dataclasses.fields(current)}
            unknown = set(subs) - known
            if unknown:
                raise ParameterError("Rig", f"{part}.{sorted(unknown)[0]}", subs, f"unknown; known: {sorted(known)}")
            direct[part] = dataclasses.replace(current, **subs)
        return dataclasses.replace(self, **direct)

    # ------------------------------------------------------------ plain data
    def __repr__(self) -> str:
        """One line: its name, where the platform comes from, the valve and the supply."""
        f = self.file
        source = f.name if f is not None else repr(self.geometry)
        K = np.broadcast_to(np.asarray(self.actuator.K_sv, dtype=float), (6,))
        return (
            f"Rig({self.name!r}: {source}, K_sv {K.mean():.4g} N/V, u_max {self.u_max:.4g} V, "
            f"supply {self.hydraulics.supply_pressure / 1e5:.4g} bar)"
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain data (TOML/JSON-ready): ``name``, ``urdf`` or ``[geometry]``, ``[actuator]``, ``[hydraulics]``."""
        out: dict[str, Any] = {"name": self.name}
        if self.urdf is not None:
            out["urdf"] = str(self.urdf)
        elif self.mjcf is not None:
            out["mjcf"] = str(self.mjcf)
        else:
            out["geometry"] = _fields(self.geometry)
        out["actuator"] = {
            k: _per_leg_list(v) if k != "coulomb_velocity" and k != "u_max" else v
            for k, v in _fields(self.actuator).items()
        }
        out["hydraulics"] = _fields(self.hydraulics)
        if self.gravity != STANDARD_GRAVITY:
            out["gravity"] = self.gravity
        return out

    def source(self) -> dict[str, Any]:
        """Where the platform comes from: ``{"kind", "file", "sha256"}`` (the file's hash for a URDF rig)."""
        f = self.file
        if f is not None:
            digest = hashlib.sha256(f.read_bytes()).hexdigest()
            return {"kind": "urdf" if self.urdf is not None else "mjcf", "file": f.name, "sha256": digest}
        return {"kind": "geometry", "file": None, "sha256": None}

    def fingerprint(self) -> str:
        """sha256 of the rig's parameters and its URDF file's content: two runs on one rig share it."""
        data = self.to_dict()
        data.pop("name")
        data.pop("urdf", None)
        data.pop("mjcf", None)
        data["source"] = self.source()
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode("utf-8")).hexdigest()

    def describe(self) -> dict[str, Any]:
        """What a result records of its rig: name, source (file, sha256), fingerprint and parameters."""
        return {"name": self.name, "source": self.source(), "fingerprint": self.fingerprint(), **self.to_dict()}

    # ------------------------------------------------------------ sizing
    def summary(self, payload_mass: float | None = None, platform: StewartPlatform | None = None) -> RigSummary:
        """Sizing figures at the home pose (static load, valve-limited speeds, force margins) and warnings.

        Args:
            payload_mass: As for :meth:`platform`.
            platform: The platform already built for that payload (saves building it again).
        """
        p = platform if platform is not None else self.platform(payload_mass)
        home = p.home_pose
        G = np.asarray(p.cylinder_space_dynamics(home, np.zeros(6)).G, dtype=float)
        h = self.hydraulics
        A_A, A_B, K = h.area_cap, h.area_rod, h.flow_gain
        push = A_A * h.supply_pressure - A_B * h.return_pressure  # stall force, extending [N]
        pull = A_B * h.supply_pressure - A_A * h.return_pressure  # stall force, retracting [N]
        # full spool, steady flow through both edges against the static load F = G~:
        # extending A_A p_s - A_B p_r - F = (A_A^3 + A_B^3) v^2 / K^2, retracting with the signs turned
        denom = (A_A**3 + A_B**3) / K**2
        v_ext = np.sqrt(np.maximum(push - G, 0.0) / denom)
        v_ret = np.sqrt(np.maximum(pull + G, 0.0) / denom)
        linear_force = np.asarray(self.actuator.K_sv, dtype=float) * self.u_max
        problems: list[SizingProblem] = []
        if G.max() >= push or -G.min() >= pull:  # the supply pressure that holds both ways, A_A/A_B fixed
            need = max((G.max() + A_B * h.return_pressure) / A_A, (-G.min() + A_A * h.return_pressure) / A_B)
            worst = int(np.argmax(np.maximum(G / push, -G / pull)))
            problems.append(
                SizingProblem(
                    "hydraulics.supply_pressure",
                    h.supply_pressure,
                    need,
                    "Pa",
                    f"for the cylinders to hold leg {worst + 1}'s static load of {G[worst]:.0f} N at home "
                    f"(stall force {push:.0f} N extending, {pull:.0f} N retracting now)",
                )
            )
        ratio = np.abs(G) / linear_force
        if ratio.max() >= 1.0:
            worst = int(np.argmax(ratio))
            K = np.asarray(self.actuator.K_sv, dtype=float)
            problems.append(
                SizingProblem(
                    "actuator.K_sv",
                    float(K[worst]),
                    float(K[worst] * ratio.max()),
                    "N/V",
                    f"for K_sv u_max to hold leg {worst + 1}'s static load of {G[worst]:.0f} N at home "
                    f"on the linear plant (Eq. 20; u_max = {self.u_max:g} V)",
                )
            )
        if self.geometry is not None:  # drawn sizes that do not fit the joints: the page would show it
            for name, value, least, why in self.geometry.visual_problems():
                what = "the rod" if name == "rod_length" else "the plate"
                problems.append(SizingProblem(f"geometry.{name}", value, least, "m", f"for {what} {why}"))
        return RigSummary(
            name=self.name,
            moving_mass=float(p.total_moving_mass),
            static_leg_force=G,
            valve_speed_extend=v_ext,
            valve_speed_retract=v_ret,
            stall_push=float(push),
            stall_pull=float(pull),
            linear_force_limit=linear_force,
            rated_flow=float(h.rated_flow),
            problems=tuple(problems),
        )


@dataclass(frozen=True)
class SizingProblem:
    """Something the rig cannot do, with the field to change and a value that would suffice.

    Attributes:
        field: The rig field, as a scenario or ``--set`` names it (``hydraulics.rated_flow``).
        value: Its present value [``unit``].
        needed: The least value that would suffice (the printed one is rounded up, 2 digits).
        unit: Its unit.
        reason: What it is needed for.
    """

    field: str
    value: float
    needed: float
    unit: str
    reason: str

    @property
    def suggested(self) -> float:
        """``needed`` rounded up to two significant digits, plus 1 % so that it suffices after rounding."""
        x = self.needed * 1.01
        step = 10.0 ** (math.floor(math.log10(abs(x))) - 1) if x != 0 else 1.0
        return math.ceil(x / step) * step

    def __str__(self) -> str:
        return f"{self.field} = {self.value:.3g} {self.unit}: at least {self.suggested:.2g} needed {self.reason}"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "field": self.field,
            "value": self.value,
            "needed": self.suggested,
            "unit": self.unit,
            "reason": self.reason,
        }


@dataclass(frozen=True, eq=False)
class RigSummary:
    """Sizing of a rig at its home pose (see :meth:`Rig.summary`).

    Attributes:
        moving_mass: Platform, payload and legs [kg].
        static_leg_force: ``G~`` at home: the force each leg holds at rest [N], shape (6,).
        valve_speed_extend: Leg speed at full spool against the static load, extending [m/s], (6,).
        valve_speed_retract: The same retracting [m/s], (6,).
        stall_push: Largest cylinder force extending, at supply pressure [N].
        stall_pull: Largest cylinder force retracting [N].
        linear_force_limit: ``K_sv u_max`` of the linear model of Eq. 20 [N], (6,).
        rated_flow: The valve's rated flow the speeds are computed for [m^3/s].
        problems: What cannot work at home, each naming the field to change and a value that would do.
    """

    name: str
    moving_mass: float
    static_leg_force: np.ndarray
    valve_speed_extend: np.ndarray
    valve_speed_retract: np.ndarray
    stall_push: float
    stall_pull: float
    linear_force_limit: np.ndarray
    rated_flow: float
    problems: tuple[SizingProblem, ...] = ()

    @property
    def warnings(self) -> tuple[str, ...]:
        """The problems as sentences."""
        return tuple(str(p) for p in self.problems)

    @property
    def force_margin(self) -> float:
        """Stall push over the largest static leg force (above 1: the cylinders can hold the platform)."""
        return self.stall_push / max(float(np.max(self.static_leg_force)), 1e-9)

    def speed_problems(self, leg_speed: np.ndarray) -> list[SizingProblem]:
        """For desired leg speeds [m/s] of shape (n, 6): the rated flow that would give every leg its speed.

        The valve-limited speed is proportional to the valve's flow gain, so to the rated flow:
        the flow that suffices is the present one times the largest ratio of needed to given speed.
        One problem for all legs (the one field to change), naming the leg that needs the most.
        """
        v = np.asarray(leg_speed, dtype=float)
        up, down = v.max(axis=0), -v.min(axis=0)
        have_up = np.where(self.valve_speed_extend > 0, self.valve_speed_extend, np.inf)
        have_down = np.where(self.valve_speed_retract > 0, self.valve_speed_retract, np.inf)
        ratios = np.concatenate([up / have_up, down / have_down])
        if ratios.max() <= 1.0:
            return []
        k = int(np.argmax(ratios))
        leg, how, speed = k % 6, ("extend" if k < 6 else "retract"), (up if k < 6 else down)[k % 6]
        return [
            SizingProblem(
                "hydraulics.rated_flow",
                self.rated_flow,
                self.rated_flow * float(ratios.max()),
                "m^3/s",
                f"for leg {leg + 1} to {how} at {speed:.3f} m/s against its static load "
                f"(the valve gives {(self.valve_speed_extend if k < 6 else self.valve_speed_retract)[leg]:.3f} m/s)",
            )
        ]

    def speed_warnings(self, leg_speed: np.ndarray) -> list[str]:
        """:meth:`speed_problems` as sentences."""
        return [str(p) for p in self.speed_problems(leg_speed)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready figures."""
        return {
            "name": self.name,
            "moving_mass_kg": self.moving_mass,
            "static_leg_force_N": self.static_leg_force.tolist(),
            "valve_speed_extend_m_s": self.valve_speed_extend.tolist(),
            "valve_speed_retract_m_s": self.valve_speed_retract.tolist(),
            "stall_push_N": self.stall_push,
            "stall_pull_N": self.stall_pull,
            "force_margin": self.force_margin,
            "linear_force_limit_N": self.linear_force_limit.tolist(),
            "warnings": list(self.warnings),
            "problems": [p.to_dict() for p in self.problems],
        }

    def __repr__(self) -> str:
        """Its text (:meth:`text`), not the raw fields."""
        return self.text()

    def _repr_html_(self) -> str:
        """A notebook's view: per leg its static load, valve-limited speeds and force limit; the warnings under it."""
        rows = [
            [i + 1, f"{self.static_leg_force[i]:.0f}", f"{self.valve_speed_extend[i]:.3f}",
             f"{self.valve_speed_retract[i]:.3f}", f"{self.linear_force_limit[i]:.0f}"]
            for i in range(6)
        ]  # fmt: skip
        header = ["leg", "static force [N]", "extend [m/s]", "retract [m/s]", "K_sv u_max [N]"]
        caption = (
            f"rig {self.name}: moving mass {self.moving_mass:.1f} kg, stall force {self.stall_push:.0f} N pushing, "
            f"{self.stall_pull:.0f} N pulling (margin {self.force_margin:.2f} x the static load)"
        )
        return html_table(caption, header, rows, [f"WARNING: {w}" for w in self.warnings])

    def text(self) -> str:
        """A few lines for a terminal."""
        G = self.static_leg_force
        lines = [
            f"rig {self.name}: moving mass {self.moving_mass:.1f} kg",
            f"  static leg force at home: {G.min():.0f} .. {G.max():.0f} N",
            f"  cylinder stall force: {self.stall_push:.0f} N pushing, {self.stall_pull:.0f} N pulling "
            f"(margin {self.force_margin:.2f} x the static load)",
            f"  valve-limited leg speed against the static load: extend {self.valve_speed_extend.min():.3f} m/s, "
            f"retract {self.valve_speed_retract.min():.3f} m/s (slowest leg)",
            f"  linear model force limit K_sv u_max: {self.linear_force_limit.min():.0f} N",
        ]
        lines += [f"  WARNING: {w}" for w in self.warnings]
        return "\n".join(lines)


def _fields(obj: Any) -> dict[str, Any]:
    out = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out


def rig_from_dict(data: dict[str, Any], base_dir: Path | None = None, where: str = "rig") -> Rig:
    """A rig from plain data (see :meth:`Rig.to_dict`); a relative ``urdf`` path is relative to ``base_dir``.

    Raises:
        ParameterError: Unknown keys or tables, wrong types, out-of-range values (naming the field).
    """
    allowed = {"name", "urdf", "mjcf", "geometry", "actuator", "hydraulics", "gravity"}
    if not isinstance(data, dict):
        raise ParameterError(where, "", data, "a table")
    unknown = set(data) - allowed
    if unknown:
        raise ParameterError(
            where, sorted(unknown)[0], data[sorted(unknown)[0]], f"unknown key; allowed: {sorted(allowed)}"
        )
    kw: dict[str, Any] = {}
    if "name" in data:
        kw["name"] = data["name"]
    for key in ("urdf", "mjcf"):
        if key in data:
            if not isinstance(data[key], str):
                raise ParameterError(where, key, data[key], "a file path (text)")
            p = Path(data[key])
            kw[key] = p if p.is_absolute() or base_dir is None else base_dir / p
    for key, cls in (
        ("geometry", StewartGeometry),
        ("actuator", HydraulicActuator),
        ("hydraulics", HydraulicParameters),
    ):
        if key not in data:
            continue
        table = data[key]
        if not isinstance(table, dict):
            raise ParameterError(where, key, table, "a table of fields")
        known = {f.name for f in dataclasses.fields(cls)}
        bad = set(table) - known
        if bad:
            raise ParameterError(
                f"{where}.{key}", sorted(bad)[0], table[sorted(bad)[0]], f"unknown field; known: {sorted(known)}"
            )
        values = {}
        for k, v in table.items():
            if isinstance(v, bool) or not isinstance(v, (int, float, list)):
                raise ParameterError(f"{where}.{key}", k, v, "a number (or six, per leg)")
            values[k] = (
                tuple(v)
                if isinstance(v, list) and key == "geometry"
                else (np.asarray(v, dtype=float) if isinstance(v, list) else v)
            )
        kw[key] = cls(**values)
    if "gravity" in data:
        g = data["gravity"]
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g) or g < 0:
            raise ParameterError(where, "gravity", g, "a number >= 0 [m/s^2]")
        kw["gravity"] = float(g)
    return Rig(**kw)


#: Built-in rigs by name.
BUILTIN_RIGS: dict[str, Rig] = {"reference": Rig()}
