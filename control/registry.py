"""Controllers found by name, so the comparison CLI and a user's script use the same names.

A factory is called as ``factory(nominal, dt, limits=limits, **options)`` and
returns a controller; ``limits`` (:class:`~stewart_pin.control.model.LegLimits`)
are the rig's valve limit and stroke, so no controller assumes a machine's sizes. The registry is an explicit object: :data:`default_registry` holds
the built-ins (``smc``, ``smc-fan``, ``smc-fan-paper``, ``smc-spo``, ``smc-spo-paper``,
``smc-eso``, ``smc-eso-fan``, ``pid``); the analysis layer adds
``ctc``, which needs the exact model; a user adds their own with
:meth:`ControllerRegistry.register`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .errors import GainError, RegistryError, UnknownControllerError
from .fuzzy import FANConfig
from .gains import SPOGains
from .model import LegLimits
from .pid import LegPID
from .smc import ConventionalSMC, SMCWithESO, SMCWithESOFAN, SMCWithFAN, SMCWithSPO

__all__ = ["ControllerRegistry", "PresetFactory", "default_registry"]

Factory = Callable[..., Any]


class ControllerRegistry:
    """Name -> controller factory."""

    def __init__(self) -> None:
        """Empty registry."""
        self._factories: dict[str, Factory] = {}
        self._docs: dict[str, str] = {}

    def register(self, name: str, factory: Factory, description: str = "", *, replace: bool = False) -> None:
        """Add a factory under ``name`` (``replace=True`` to overwrite an existing one)."""
        if not name or not isinstance(name, str):
            raise RegistryError(f"controller name must be a non-empty string, got {name!r}")
        if name in self._factories and not replace:
            raise RegistryError(f"a controller named {name!r} is already registered (pass replace=True)")
        self._factories[name] = factory
        self._docs[name] = description

    def create(self, name: str, nominal: Any, dt: float = 0.01, *, limits: LegLimits, **options: Any) -> Any:
        """Build the controller registered as ``name`` for a rig's ``limits``.

        Raises:
            UnknownControllerError: No such name (the message lists the known ones).
        """
        try:
            factory = self._factories[name]
        except KeyError:
            raise UnknownControllerError(f"unknown controller {name!r}; known: {', '.join(self.names())}") from None
        return factory(nominal, dt, limits=limits, **options)

    def factory(self, name: str) -> Factory:
        """The factory registered as ``name``."""
        if name not in self._factories:
            raise UnknownControllerError(f"unknown controller {name!r}; known: {', '.join(self.names())}")
        return self._factories[name]

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._factories)

    def describe(self) -> dict[str, str]:
        """Name -> one-line description."""
        return {n: self._docs[n] for n in self.names()}

    def __contains__(self, name: object) -> bool:
        return name in self._factories

    def copy(self) -> ControllerRegistry:
        """An independent registry with the same entries."""
        new = ControllerRegistry()
        new._factories = dict(self._factories)
        new._docs = dict(self._docs)
        return new


@dataclass(frozen=True)
class PresetFactory:
    """A factory of ``cls`` whose ``key`` option is fixed to ``preset()`` (the paper's gains); picklable.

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
        return self.cls(nominal, dt, limits=limits, **{self.key: self.preset()}, **options)


def _builtins() -> ControllerRegistry:
    r = ControllerRegistry()
    r.register(
        "smc-fan",
        SMCWithFAN,
        "SMC with the paper's observer-based fuzzy adaptive network, learning rate designed per leg",
    )
    r.register(
        "smc-fan-paper",
        PresetFactory(SMCWithFAN, "fan", FANConfig.paper, "smc-fan-paper"),
        "smc-fan with the paper's printed learning rate (gamma 0.95)",
    )
    r.register("smc", ConventionalSMC, "conventional SMC of Eq. 25 with the same nominal model")
    r.register(
        "smc-spo",
        SMCWithSPO,
        "SMC with a third-order sliding perturbation observer, sampled error poles placed per leg",
    )
    r.register(
        "smc-spo-paper",
        PresetFactory(SMCWithSPO, "observer", SPOGains.paper, "smc-spo-paper"),
        "smc-spo with the classical continuous design (all error poles at -20 1/s)",
    )
    r.register("smc-eso", SMCWithESO, "SMC with a discrete extended-state observer on the ZOH-exact nominal leg")
    r.register(
        "smc-eso-fan",
        SMCWithESOFAN,
        "smc-eso with the fuzzy adaptive network learning, from the ESO's estimate, what recurs with the state",
    )
    r.register("pid", LegPID, "PID per leg with feed-forward, scaled by the nominal model")
    return r


default_registry = _builtins()
