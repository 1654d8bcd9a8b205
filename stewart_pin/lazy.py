"""Heavy dependencies imported where they are first used, not when the package is.

A command that never discretises a transfer function, bootstraps an interval or loads a mesh
should not pay for importing ``scipy.signal`` (which imports ``scipy.stats``), ``trimesh`` or
``yourdfpy``: about a second of the command line's 2.6 s import on a 2-core machine (medians of
seven fresh interpreters, ``python -X importtime -c "import stewart_pin.analysis.cli"``;
``docs/performance.md``, "The main job"). :func:`lazy_module` is
named at the top of the module that uses the dependency, like an import, and returns a
stand-in module: the first attribute read imports the real one (through Python's import
system, with its lock: threads are safe) and every read is answered by it. Nothing is put in
``sys.modules`` before that import, so other code importing the dependency gets the real
module. A dependency that is not installed is an :class:`ImportError` at once, as an
``import`` statement would raise.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from types import ModuleType
from typing import Any

__all__ = ["lazy_module"]


class _Deferred(ModuleType):
    """A stand-in for the module of its name: the real one is imported at the first attribute read."""

    def __getattr__(self, attr: str) -> Any:
        """``attr`` of the real module (imported now if it is not yet)."""
        return getattr(importlib.import_module(self.__name__), attr)

    def __dir__(self) -> list[str]:
        """The real module's names."""
        return dir(importlib.import_module(self.__name__))

    def __repr__(self) -> str:
        """Says whether the real module has been imported."""
        state = "imported" if self.__name__ in sys.modules else "not imported yet"
        return f"<module {self.__name__!r}, imported at its first use ({state})>"


def lazy_module(name: str) -> ModuleType:
    """The module ``name``, imported at its first attribute read (the real module if it is imported already).

    Args:
        name: An absolute module name (``"scipy.signal"``). Finding a submodule imports its
            parent package now (``scipy``); the submodule itself is imported at its first use.

    Raises:
        ImportError: No module of that name is installed.
    """
    found = sys.modules.get(name)
    if found is not None:
        return found
    try:
        spec = importlib.util.find_spec(name)
    except ModuleNotFoundError as exc:  # a parent package that is not installed
        raise ImportError(f"No module named {name!r}", name=name) from exc
    if spec is None:
        raise ImportError(f"No module named {name!r}", name=name)
    return _Deferred(name)
