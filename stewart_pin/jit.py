"""How the package's numerical kernels are compiled, and where their compiled code is cached.

Every kernel is decorated with :data:`kernel` (numba's ``njit`` with the on-disk cache,
no fast-math, the GIL released). numba caches beside the source by default, which for an
installed package means inside ``site-packages``: the files outlive ``pip uninstall`` and a
stale copy can confuse a later editable install of another checkout. This module puts the
cache of this package's kernels (and of no other code) in the user's cache folder instead:

- ``$NUMBA_CACHE_DIR`` if the user set it (numba's own rule, left alone);
- else ``$STEWART_PIN_CACHE_DIR`` if set;
- else the platform's user cache folder: ``$XDG_CACHE_HOME/stewart-pin`` or
  ``~/.cache/stewart-pin`` (Linux), ``~/Library/Caches/stewart-pin`` (macOS),
  ``%LOCALAPPDATA%\\stewart-pin`` (Windows).

Inside it, one folder per source folder (hashed from its path, as numba does), so two
checkouts never share an entry. Deleting the folder is always safe: the kernels then
compile again on their next call.

It also holds the two low-level helpers compiled code needs: reading a buffer it is handed by
address (:func:`data_address` outside a kernel, :func:`float_pointer` inside; the batch's
force law reads each run's Pinocchio mass matrix and bias where Pinocchio wrote them), and
scratch arrays on the kernel's own stack (:func:`stack_floats`), which the kernels called once
per derivative evaluation use instead of ``np.empty``: a heap array costs about 25 ns to make
and free, and those kernels made 23 of them per evaluation.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.core.caching import CacheImpl, UserProvidedCacheLocator
from numba.extending import intrinsic

from .errors import InputError

__all__ = ["kernel", "cache_dir", "PACKAGE_ROOT", "float_pointer", "stack_floats", "data_address"]

#: The package's own folder (``stewart_pin/``): only kernels defined under it are cached here.
PACKAGE_ROOT = Path(__file__).resolve().parent


def cache_dir() -> Path:
    """The folder this package's compiled kernels are cached in (see the module doc for the rule)."""
    own = os.environ.get("STEWART_PIN_CACHE_DIR")
    if own:
        return Path(own)
    if sys.platform == "win32":  # pragma: no cover - not the CI platform
        return Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local")) / "stewart-pin"
    if sys.platform == "darwin":  # pragma: no cover - not the CI platform
        return Path.home() / "Library" / "Caches" / "stewart-pin"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "stewart-pin"


class _PackageCacheLocator(UserProvidedCacheLocator):
    """numba's user-directory locator, pointed at :func:`cache_dir`, for this package's own files only."""

    def __init__(self, py_func: Any, py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(cache_dir() / self.get_suitable_cache_subpath(py_file))

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> Any:
        """A locator for a function of this package (``None`` for other code, or under ``NUMBA_CACHE_DIR``)."""
        if numba.config.CACHE_DIR or not Path(py_file).resolve().is_relative_to(PACKAGE_ROOT):
            return None
        if not os.path.exists(py_file):  # pragma: no cover - a function without a source file
            return None
        return cls(py_func, py_file)


if _PackageCacheLocator not in CacheImpl._locator_classes:  # numba's documented extension point for locators
    CacheImpl._locator_classes.insert(0, _PackageCacheLocator)

#: The decorator of every compiled kernel: ``@kernel`` over a function numba can compile.
kernel = numba.njit(cache=True, fastmath=False, nogil=True)


@intrinsic
def float_pointer(typingctx: Any, address: Any) -> Any:
    """Inside a kernel: the address of a float64 buffer (an integer) as a pointer, for ``numba.carray``.

    How a compiled loop reads arrays it is handed by address (:func:`data_address`) rather than
    as arguments: each run of a batch keeps its own Pinocchio ``Data``, whose mass matrix and
    bias the kernel reads where Pinocchio wrote them. The owner must outlive the call.
    """
    if not isinstance(address, types.Integer):
        return None
    signature = types.CPointer(types.float64)(address)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return builder.inttoptr(args[0], context.get_value_type(sig.return_type))

    return signature, codegen


@intrinsic
def _stack_floats(typingctx: Any, size: Any) -> Any:
    """Inside a kernel: room for ``size`` float64 on the calling kernel's stack, as a pointer for ``numba.carray``.

    ``numba.carray(stack_floats(9), (3, 3))`` is a 3 x 3 scratch array that lives until the kernel
    that wrote the call returns, uninitialised like ``np.empty`` but without the heap allocation.
    A literal ``size`` is reserved once in the kernel's entry block; a run-time one (the tree's
    ``nv``) where the call stands, so it must not stand inside a loop (each pass would take more
    stack until the kernel returns). The array must not be returned or kept past the kernel.
    """
    if not isinstance(size, types.Integer):
        return None
    signature = types.CPointer(types.float64)(size)
    literal = size.literal_value if isinstance(size, types.IntegerLiteral) else None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        ty = context.get_value_type(types.float64)
        if literal is not None:
            return cgutils.alloca_once(builder, ty, size=literal)
        return builder.alloca(ty, size=args[0])

    return signature, codegen


#: :func:`_stack_floats` as kernels call it, ``stack_floats(size)`` (typed so for mypy, which
#: otherwise reads the intrinsic's typing function as its call).
stack_floats = cast(Callable[[int], Any], _stack_floats)


def data_address(array: np.ndarray, shape: tuple[int, ...], order: str) -> int:
    """The address of ``array``'s float64 buffer, checked to be ``shape`` and contiguous in ``order`` ("C" or "F").

    A kernel reads it back with ``numba.carray(float_pointer(address), shape)`` (C order; the
    transpose of the reversed shape for F order), so a buffer laid out otherwise is refused
    here rather than read wrong.
    """
    flags = array.flags
    contiguous = flags.c_contiguous if order == "C" else flags.f_contiguous
    if array.dtype != np.float64 or array.shape != shape or not contiguous:
        raise InputError(
            "array read by address",
            f"must be float64, {order}-contiguous and of shape {shape}; got {array.dtype}, shape {array.shape}",
        )
    return int(array.ctypes.data)
