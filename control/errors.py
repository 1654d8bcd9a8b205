"""Errors of the control layer (numpy only, independent of the model package).

``ControlError`` is the root; each specific error also derives from the builtin
a caller would catch. The simulator of the model package wraps them, with the
run's partial result, in its own ``SimulationError``.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "ControlError",
    "GainError",
    "ControlInputError",
    "ControllerStateError",
    "UnknownControllerError",
    "RegistryError",
    "CallOrderError",
]


class ControlError(Exception):
    """Root of every error raised by ``stewart_pin.control``.

    Every subclass pickles with its message and data attributes (process pools
    and Dask send errors between processes), whatever its constructor takes.
    """

    def __reduce__(self) -> tuple[Any, ...]:
        """Rebuild from the message arguments and the attribute dict, not the constructor."""
        return (_rebuild, (type(self), self.args, self.__dict__))


def _rebuild(cls: type[BaseException], args: tuple[Any, ...], state: dict[str, Any]) -> BaseException:
    err = cls.__new__(cls)
    BaseException.__init__(err, *args)
    err.__dict__.update(state)
    return err


class GainError(ControlError, ValueError):
    """A gain, boundary layer or model parameter is out of range.

    Attributes:
        field: ``Class.field`` that is wrong.
        value: The value given.
        allowed: The allowed range, in words.
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r}: must be {allowed}")


class ControlInputError(ControlError, ValueError):
    """A measurement or reference has the wrong shape or is not finite."""


class ControllerStateError(ControlError, FloatingPointError):
    """The controller's internal state became non-finite; it refuses to command the valve.

    Attributes:
        time: Sample time [s].
        what: Which internal quantity.
    """

    def __init__(self, time: float, what: str) -> None:
        self.time = time
        self.what = what
        super().__init__(f"t = {time:.6g} s: controller state {what} is not finite")


class UnknownControllerError(ControlError, KeyError):
    """No controller is registered under that name."""

    def __str__(self) -> str:
        """The message itself (``KeyError`` would show its repr, quotes included)."""
        return str(self.args[0]) if self.args else ""


class RegistryError(ControlError, ValueError):
    """A controller cannot be registered under that name (empty, or taken without ``replace=True``)."""


class CallOrderError(ControlError, RuntimeError):
    """A method was called outside the part of a control step where its value is defined."""
