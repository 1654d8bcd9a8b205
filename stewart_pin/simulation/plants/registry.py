"""Plants found by name: the scenario's ``plant = "..."`` and the CLI's ``--plant`` read this registry.

A plant class registered here (its ``name``, its :meth:`~.base.Plant.from_rig`) reaches every
command: scenarios, comparisons, sweeps. :data:`default_plants` holds the built-ins
(``linear``, ``hydraulic``); a user's plant is one class and one call::

    from stewart_pin.simulation.plants import Plant, default_plants

    class MyPlant(Plant):
        name = "my-plant"
        ...

    default_plants.register(MyPlant)
"""

from __future__ import annotations

from ...errors import InputError
from .base import Plant
from .hydraulic import HydraulicPlant
from .linear import LinearPlant

__all__ = ["PlantRegistry", "default_plants"]


class PlantRegistry:
    """Name -> plant class."""

    def __init__(self) -> None:
        """Empty registry."""
        self._classes: dict[str, type[Plant]] = {}

    def register(self, cls: type[Plant], *, replace: bool = False) -> type[Plant]:
        """Add a :class:`~.base.Plant` subclass under its ``name`` (``replace=True`` to overwrite); returns it.

        Raises:
            InputError: Not a plant class, no name, or a name already taken.
        """
        if not (isinstance(cls, type) and issubclass(cls, Plant)):
            raise InputError("plant", f"must be a subclass of Plant, got {cls!r}")
        name = cls.name
        if not name or not isinstance(name, str):
            raise InputError(f"{cls.__name__}.name", "a registered plant needs a non-empty name")
        if name in self._classes and not replace and self._classes[name] is not cls:
            raise InputError("plant", f"a plant named {name!r} is already registered (pass replace=True)")
        self._classes[name] = cls
        return cls

    def unregister(self, name: str) -> None:
        """Remove a plant (a test's or a script's own)."""
        self._classes.pop(name, None)

    def get(self, name: str) -> type[Plant]:
        """The class registered as ``name``.

        Raises:
            InputError: No such plant (the message lists the known ones).
        """
        try:
            return self._classes[name]
        except KeyError:
            raise InputError("plant", f"unknown plant {name!r}; known: {', '.join(self.names())}") from None

    def names(self) -> list[str]:
        """Registered names, in registration order."""
        return list(self._classes)

    def describe(self) -> dict[str, str]:
        """Name -> one-line description."""
        return {n: c.description for n, c in self._classes.items()}

    def __contains__(self, name: object) -> bool:
        return name in self._classes


#: The built-in plants; a user's plant registered here reaches every command.
default_plants = PlantRegistry()
default_plants.register(LinearPlant)
default_plants.register(HydraulicPlant)
