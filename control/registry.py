"""Controllers found by name, so the comparison CLI and a user's script use the same names.

A factory is called as ``factory(nominal, dt, limits=limits, **options)`` and
returns a controller; ``limits`` (:class:`~stewart_pin.control.model.LegLimits`)
are the rig's valve limit and stroke, so no controller assumes a machine's sizes. The registry is an explicit object: :data:`default_registry` holds
the built-ins (``smc``, ``smc-fan``, ``smc-fan-paper``, ``smc-spo``, ``smc-spo-paper``,
``smc-eso``, ``smc-eso-fan``, ``pid``, the printed Eq. 25 ``smc-paper-printed`` and the
ablation variants ``smc-fan-no-network`` and ``smc-fan-differenced``); the analysis layer adds
``ctc``, which needs the exact model; a user adds their own with
:meth:`ControllerRegistry.register`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any

import numpy as np

from .errors import GainError, RegistryError, UnknownControllerError
from .fuzzy import FANConfig
from .gains import ESOGains, ObserverGains, SlidingGains, SPOGains
from .model import LegLimits
from .pid import LegPID, PIDGains
from .smc import ConventionalSMC, PrintedSMC, SMCWithESO, SMCWithESOFAN, SMCWithFAN, SMCWithSPO

__all__ = ["ControllerRegistry", "ControllerSpec", "PresetFactory", "Variant", "default_registry"]

Factory = Callable[..., Any]


@dataclass(frozen=True)
class ControllerSpec:
    """Everything about a registered controller, declared once where it is registered.

    Attributes:
        name: The registered name (also a file name: ``run-<name>.npz``).
        factory: ``factory(nominal, dt, limits=limits, **options)`` returns the controller.
        description: One line for listings.
        colour: ``#rrggbb`` it is drawn in everywhere (``None``: the next spare colour).
        sliding: Whether it takes ``sliding`` gains (an SMC-type controller; a sweep over
            ``sliding.*`` leaves the others out).
        needs_model: Whether the factory also gets the exact ``platform`` and ``actuator``
            (a model-based controller such as computed torque).
        default_rank: Its place in the default comparison (``None``: not in it).
        options: Option name -> its type, for the options a scenario file may set
            (``[controller.NAME]`` tables): a gains dataclass is built from a table
            (``sliding = {c = 20.0, K = 40.0, Phi = 0.4}``), a number or string taken as is.
    """

    name: str
    factory: Factory
    description: str = ""
    colour: str | None = None
    sliding: bool = False
    needs_model: bool = False
    default_rank: int | None = None
    options: Mapping[str, type] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Check the name and colour."""
        if not self.name or not isinstance(self.name, str):
            raise RegistryError(f"controller name must be a non-empty string, got {self.name!r}")
        if not callable(self.factory):
            raise RegistryError(f"controller {self.name!r}: factory must be callable, got {self.factory!r}")
        c = self.colour
        if c is not None and not (
            isinstance(c, str) and len(c) == 7 and c[0] == "#" and all(ch in "0123456789abcdefABCDEF" for ch in c[1:])
        ):
            raise RegistryError(f"controller {self.name!r}: colour must be '#rrggbb', got {c!r}")

    def options_from_data(self, data: Mapping[str, Any]) -> dict[str, Any]:
        """Factory options from plain data (a scenario's ``[controller.NAME]`` table).

        Raises:
            GainError: An option the controller does not declare, a value of the wrong kind, or
                a gain its dataclass refuses (naming the option and field).
        """
        out: dict[str, Any] = {}
        for key, value in data.items():
            kind = self.options.get(key)
            where = f"controller.{self.name}.{key}"
            if kind is None:
                allowed = ", ".join(sorted(self.options)) or "none"
                raise GainError(where, value, f"an option a scenario may set for {self.name}: {allowed}")
            if is_dataclass(kind):
                if not isinstance(value, Mapping):
                    raise GainError(where, value, f"a table of {kind.__name__} fields")
                names = {f.name for f in fields(kind)}
                unknown = sorted(set(value) - names)
                if unknown:
                    raise GainError(where, unknown, f"fields of {kind.__name__}: {', '.join(sorted(names))}")
                try:
                    out[key] = kind(**value)
                except GainError:
                    raise
                except (TypeError, ValueError) as exc:
                    raise GainError(where, value, str(exc)) from exc
            elif kind is float:
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise GainError(where, value, "a number")
                out[key] = float(value)
            elif not isinstance(value, kind):
                raise GainError(where, value, f"a {kind.__name__}")
            else:
                out[key] = value
        return out

    def options_to_data(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """Plain data (TOML-ready) of factory options: the inverse of :meth:`options_from_data`."""
        out: dict[str, Any] = {}
        for key, value in options.items():
            if is_dataclass(value) and not isinstance(value, type):
                out[key] = {
                    f.name: _plain(getattr(value, f.name)) for f in fields(value) if getattr(value, f.name) is not None
                }
            else:
                out[key] = _plain(value)
        return out


def _plain(value: Any) -> Any:
    """A gain value as TOML-ready data (arrays as lists of floats)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


class ControllerRegistry:
    """Name -> :class:`ControllerSpec`."""

    def __init__(self) -> None:
        """Empty registry."""
        self._specs: dict[str, ControllerSpec] = {}

    def register(
        self,
        name: str,
        factory: Factory,
        description: str = "",
        *,
        colour: str | None = None,
        sliding: bool = False,
        needs_model: bool = False,
        default_rank: int | None = None,
        options: Mapping[str, type] | None = None,
        replace: bool = False,
    ) -> ControllerSpec:
        """Add a controller under ``name`` (``replace=True`` to overwrite an existing one); see :class:`ControllerSpec`."""
        spec = ControllerSpec(
            name, factory, description, colour, sliding, needs_model, default_rank, dict(options or {})
        )
        if name in self._specs and not replace:
            raise RegistryError(f"a controller named {name!r} is already registered (pass replace=True)")
        self._specs[name] = spec
        return spec

    def unregister(self, name: str) -> None:
        """Remove a controller (a test's or a script's own)."""
        self._specs.pop(name, None)

    def spec(self, name: str) -> ControllerSpec:
        """Everything registered about ``name``.

        Raises:
            UnknownControllerError: No such name (the message lists the known ones).
        """
        try:
            return self._specs[name]
        except KeyError:
            raise UnknownControllerError(f"unknown controller {name!r}; known: {', '.join(self.names())}") from None

    def create(self, name: str, nominal: Any, dt: float = 0.01, *, limits: LegLimits, **options: Any) -> Any:
        """Build the controller registered as ``name`` for a rig's ``limits``.

        Raises:
            UnknownControllerError: No such name (the message lists the known ones).
        """
        spec = self.spec(name)
        try:
            return spec.factory(nominal, dt, limits=limits, **options)
        except TypeError as exc:
            if "unexpected keyword argument" not in str(exc):
                raise
            unknown = sorted(k for k in options if k not in spec.options)
            allowed = ", ".join(sorted(spec.options)) or "none"
            raise GainError(
                f"{name}.{unknown[0] if unknown else '?'}", options, f"an option of {name}: {allowed}"
            ) from None

    def factory(self, name: str) -> Factory:
        """The factory registered as ``name``."""
        return self.spec(name).factory

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._specs)

    def defaults(self) -> tuple[str, ...]:
        """The default comparison's controllers, by their ``default_rank``."""
        ranked = [s for s in self._specs.values() if s.default_rank is not None]
        return tuple(s.name for s in sorted(ranked, key=lambda s: (s.default_rank, s.name)))

    def colours(self) -> dict[str, str]:
        """Name -> declared colour, for the controllers that declare one."""
        return {n: s.colour for n, s in self._specs.items() if s.colour is not None}

    def sliding(self) -> tuple[str, ...]:
        """The SMC-type controllers (those that take ``sliding`` gains), sorted."""
        return tuple(n for n in self.names() if self._specs[n].sliding)

    def describe(self) -> dict[str, str]:
        """Name -> one-line description."""
        return {n: self._specs[n].description for n in self.names()}

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def copy(self) -> ControllerRegistry:
        """An independent registry with the same entries."""
        new = ControllerRegistry()
        new._specs = dict(self._specs)
        return new


@dataclass(frozen=True)
class PresetFactory:
    """A factory of ``cls`` whose ``key`` option is fixed to ``preset()`` (the paper's gains); picklable.

    Its sliding gains default to :meth:`SlidingGains.tuned` (c 20, K 40, Phi 0.4: the reference
    rig's at 10 ms), not the rig's designed ones: a preset is a fixed published gain set.

    Attributes:
        cls: The controller class.
        key: The option it fixes (``"fan"``, ``"observer"``).
        preset: Returns the option's value (``FANConfig.paper``, ``SPOGains.paper``).
        name: The registered name, for error messages.
    """

    cls: type
    key: str
    preset: Callable[[], Any]
    name: str

    def __call__(self, nominal: Any, dt: float = 0.01, *, limits: LegLimits, **options: Any) -> Any:
        """``cls(nominal, dt, limits=limits, key=preset(), **options)``; ``key`` among ``options`` is refused."""
        if self.key in options:
            raise GainError(
                f"{self.name}.{self.key}",
                options[self.key],
                f"not given: {self.name} uses the paper's; pass it to {self.cls.__name__}'s own name",
            )
        # the presets keep the sliding gains they were published with (the reference rig's), not the designed ones
        options.setdefault("sliding", SlidingGains.tuned())
        return self.cls(nominal, dt, limits=limits, **{self.key: self.preset()}, **options)


@dataclass(frozen=True)
class Variant:
    """A factory of ``cls`` with some of its options fixed (an ablation variant); picklable.

    Attributes:
        cls: The controller class.
        fixed: ``(option, value)`` pairs it fixes.
        name: The registered name, for error messages.
    """

    cls: type
    fixed: tuple[tuple[str, Any], ...]
    name: str

    def __call__(self, nominal: Any, dt: float = 0.01, *, limits: LegLimits, **options: Any) -> Any:
        """``cls(nominal, dt, limits=limits, **fixed, **options)``; a fixed option among ``options`` is refused."""
        for key, _ in self.fixed:
            if key in options:
                raise GainError(f"{self.name}.{key}", options[key], f"not given: {self.name} fixes it")
        return self.cls(nominal, dt, limits=limits, **dict(self.fixed), **options)


def _builtins() -> ControllerRegistry:
    """The control layer's controllers, with their colours (matplotlib's "tab10" hues)."""
    r = ControllerRegistry()
    r.register(
        "smc",
        ConventionalSMC,
        "conventional SMC of Eq. 25 with the same nominal model",
        colour="#d62728",
        sliding=True,
        default_rank=0,
        options={"sliding": SlidingGains},
    )
    r.register(
        "smc-paper-printed",
        PrintedSMC,
        "Eq. 25 as printed: no nominal model (no 1/b, no a x2), K in volts; the paper's record",
        colour="#ff9896",
        sliding=True,
        options={"sliding": SlidingGains},
    )
    r.register(
        "smc-fan-no-network",
        Variant(SMCWithFAN, (("network", False),), "smc-fan-no-network"),
        "ablation: smc-fan with the network off (the sliding state observer and Eq. 17 only, Psi^ = 0)",
        colour="#aec7e8",
        sliding=True,
        options={"sliding": SlidingGains, "observer": ObserverGains, "fan": FANConfig},
    )
    r.register(
        "smc-fan-differenced",
        Variant(SMCWithFAN, (("velocity", "differenced"),), "smc-fan-differenced"),
        "ablation: smc-fan's network estimate on Eq. 25, the velocity differenced (no observer in the law)",
        colour="#98df8a",
        sliding=True,
        options={"sliding": SlidingGains, "observer": ObserverGains, "fan": FANConfig},
    )
    r.register(
        "smc-fan-paper",
        PresetFactory(SMCWithFAN, "fan", FANConfig.paper, "smc-fan-paper"),
        "smc-fan with the paper's printed learning rate (gamma 0.95)",
        colour="#17becf",
        sliding=True,
        default_rank=1,
        options={"sliding": SlidingGains, "observer": ObserverGains},
    )
    r.register(
        "smc-fan",
        SMCWithFAN,
        "SMC with the paper's observer-based fuzzy adaptive network, learning rate designed per leg",
        colour="#1f77b4",
        sliding=True,
        default_rank=2,
        options={"sliding": SlidingGains, "observer": ObserverGains, "fan": FANConfig},
    )
    r.register(
        "smc-eso",
        SMCWithESO,
        "SMC with a discrete extended-state observer on the ZOH-exact nominal leg",
        colour="#9467bd",
        sliding=True,
        default_rank=3,
        options={"sliding": SlidingGains, "observer": ESOGains},
    )
    r.register(
        "smc-spo",
        SMCWithSPO,
        "SMC with a third-order sliding perturbation observer, sampled error poles placed per leg",
        colour="#2ca02c",
        sliding=True,
        options={"sliding": SlidingGains, "observer": SPOGains},
    )
    r.register(
        "smc-spo-paper",
        PresetFactory(SMCWithSPO, "observer", SPOGains.paper, "smc-spo-paper"),
        "smc-spo with the classical continuous design (all error poles at -20 1/s)",
        colour="#bcbd22",
        sliding=True,
        options={"sliding": SlidingGains},
    )
    r.register(
        "smc-eso-fan",
        SMCWithESOFAN,
        "smc-eso with the fuzzy adaptive network learning, from the ESO's estimate, what recurs with the state",
        colour="#e377c2",
        sliding=True,
        options={"sliding": SlidingGains, "observer": ESOGains, "fan": FANConfig},
    )
    r.register(
        "pid",
        LegPID,
        "PID per leg with feed-forward, scaled by the nominal model",
        colour="#8c564b",
        default_rank=5,
        options={"gains": PIDGains},
    )
    return r


#: The control layer's built-in controllers; the analysis layer adds ``ctc`` (rank 4 of the defaults).
default_registry = _builtins()
