"""Exception hierarchy of stewart-pin.

Every error the package raises derives from :class:`StewartError`. Each specific
error also derives from the builtin a caller would naturally catch
(``ValueError`` for bad input, ``RuntimeError`` for failed numerics) and carries
the data that explains it as attributes, so a script can react without parsing
the message.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class StewartError(Exception):
    """Root of every error raised by stewart-pin.

    Every subclass pickles with its message and its data attributes (process
    pools and Dask send errors between processes), whatever its constructor takes.
    """

    def __reduce__(self) -> tuple[Any, ...]:
        """Rebuild from the message arguments and the attribute dict, not the constructor."""
        return (_rebuild_error, (type(self), self.args, self.__dict__))


def _rebuild_error(cls: type[BaseException], args: tuple[Any, ...], state: dict[str, Any]) -> BaseException:
    err = cls.__new__(cls)
    BaseException.__init__(err, *args)
    err.__dict__.update(state)
    return err


class ParameterError(StewartError, ValueError):
    """A parameter of a frozen dataclass (geometry, actuator, hydraulics, sensor, motion) is out of range.

    Attributes:
        owner: The class whose field it is.
        field: The field's name.
        value: The value given.
        allowed: The allowed values, in words (with the unit).

    """

    def __init__(self, owner: str, field: str, value: Any, allowed: str) -> None:
        self.owner = owner
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{owner}.{field} = {value!r}: {allowed}")


class MissingExtraError(StewartError, ImportError):
    """A feature needs an optional dependency that is not installed.

    Attributes:
        module: The module that could not be imported.
        extra: The extra that installs it (``pip install "stewart-pin[<extra>]"``).
    """

    def __init__(self, module: str, extra: str) -> None:
        self.module = module
        self.extra = extra
        super().__init__(f"this needs {module!r}: pip install 'stewart-pin[{extra}]'")


class InputError(StewartError, ValueError):
    """An argument has the wrong shape, type or a non-finite value.

    Attributes:
        name: Name of the offending argument.
        problem: What is wrong with it.

    """

    def __init__(self, name: str, problem: str) -> None:
        self.name = name
        self.problem = problem
        super().__init__(f"{name}: {problem}")


class WorkspaceError(StewartError, ValueError):
    """A pose or leg length lies outside the mechanism's workspace."""


class StrokeLimitError(WorkspaceError):
    """A leg length lies outside the cylinder stroke.

    Attributes:
        leg: Leg index, 1-based as in the paper.
        length: The leg length that was asked for [m].
        lower: Shortest admissible length [m].
        upper: Longest admissible length [m].

    """

    def __init__(self, leg: int, length: float, lower: float, upper: float) -> None:
        self.leg = leg
        self.length = length
        self.lower = lower
        self.upper = upper
        super().__init__(f"leg {leg}: length {length:.6g} m is outside the stroke [{lower:.6g}, {upper:.6g}] m")


class JointLimitError(WorkspaceError):
    """A passive joint (universal or spherical) exceeds its angular limit.

    Attributes:
        leg: Leg index, 1-based.
        joint: Name of the joint.
        angle: The angle reached [rad].
        limit: The largest admissible magnitude [rad].

    """

    def __init__(self, leg: int, joint: str, angle: float, limit: float) -> None:
        self.leg = leg
        self.joint = joint
        self.angle = angle
        self.limit = limit
        super().__init__(
            f"leg {leg}: {joint} angle {np.degrees(angle):.4g} deg exceeds the limit of {np.degrees(limit):.4g} deg"
        )


class SingularityError(StewartError, np.linalg.LinAlgError):
    """The leg Jacobian (or a leg's joint Jacobian) is singular or nearly so.

    Attributes:
        condition_number: Estimated condition number of the matrix.
        limit: The largest condition number accepted.
        what: Which matrix.

    """

    def __init__(self, condition_number: float, limit: float, what: str = "leg Jacobian J") -> None:
        self.condition_number = condition_number
        self.limit = limit
        self.what = what
        super().__init__(
            f"{what} is singular or nearly so: condition number {condition_number:.3e} exceeds {limit:.3e}"
        )


class ForwardKinematicsError(StewartError, RuntimeError):
    """Newton's method for the forward kinematics did not converge.

    Attributes:
        residual: Largest leg-length residual at the last iterate [m].
        iterations: Number of iterations performed.
        lengths: The leg lengths that were asked for [m], shape (6,).

    """

    def __init__(self, residual: float, iterations: int, lengths: np.ndarray, reason: str = "") -> None:
        self.residual = residual
        self.iterations = iterations
        self.lengths = np.array(lengths, dtype=float)
        detail = f" ({reason})" if reason else ""
        super().__init__(
            f"forward kinematics did not converge after {iterations} iterations: "
            f"leg-length residual {residual:.3e} m{detail}"
        )


class URDFError(StewartError, ValueError):
    """A URDF file is malformed or does not describe a 6-UPS platform.

    Attributes:
        file: Path of the file (or ``"<string>"``).
        element: The element concerned (tag and name), or ``""``.
        problem: What is missing or wrong.

    """

    def __init__(self, file: str, element: str, problem: str) -> None:
        self.file = file
        self.element = element
        self.problem = problem
        where = f" [{element}]" if element else ""
        super().__init__(f"{file}{where}: {problem}")


class UnsafeURDFError(URDFError):
    """A URDF declares entities or a DOCTYPE, or names a file outside its package.

    Such files are refused, never resolved: an external entity or an absolute
    mesh path can pull local files into a result meant to be shared.
    """


class SimulationError(StewartError, RuntimeError):
    """A simulation stopped before its end.

    Attributes:
        time: Simulation time at which it stopped [s].
        state: The last finite state, or ``None``.
        partial: Whatever the simulator computed up to the failure.
        message: What went wrong, without the time the text starts with.

    """

    def __init__(self, message: str, time: float, state: Any = None, partial: Any = None) -> None:
        self.message = message
        self.time = time
        self.state = state
        self.partial = partial
        super().__init__(f"t = {time:.6g} s: {message}")


def as_finite_array(value: Any, name: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Convert ``value`` to a float array and check its shape and finiteness.

    Args:
        value: Array-like input.
        name: Argument name used in the error message.
        shape: Required shape; ``-1`` in a position accepts any size there.

    Returns:
        A float64 array (a copy when conversion was needed; never a view the
        caller could later see mutated by the package).

    Raises:
        InputError: On wrong shape, non-numeric or non-finite values.

    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(name, f"cannot be read as a float array ({exc})") from exc
    if shape is not None:
        ok = arr.ndim == len(shape) and all(s == -1 or s == n for s, n in zip(shape, arr.shape))
        if not ok:
            want = "(" + ", ".join("N" if s == -1 else str(s) for s in shape) + ")"
            raise InputError(name, f"expected shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(name, "contains NaN or inf")
    return arr
