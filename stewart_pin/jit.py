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
scratch arrays on the kernel's own stack (:data:`stack_vector`, :data:`stack_matrix`), which the
kernels called once per derivative evaluation use instead of ``np.empty``.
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
from numba.np.arrayobj import make_array, populate_array

from .errors import InputError

__all__ = ["kernel", "cache_dir", "PACKAGE_ROOT", "float_pointer", "stack_vector", "stack_matrix", "data_address"]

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


def _stack_array_codegen(ndim: int, literal: tuple[int, ...] | None) -> Any:
    """The code of a C-contiguous float64 array on the calling kernel's stack (see :data:`stack_vector`)."""

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        intp = context.get_value_type(types.intp)
        if literal is not None:  # reserved once, in the kernel's entry block
            shape = [intp(n) for n in literal]
            size = 1
            for n in literal:
                size *= n
            data = cgutils.alloca_once(builder, context.get_value_type(types.float64), size=size)
        else:  # a run-time size: reserved where the call stands
            shape = [context.cast(builder, v, t, types.intp) for v, t in zip(args, sig.args)]
            count = shape[0]
            for n in shape[1:]:
                count = builder.mul(count, n)
            data = builder.alloca(context.get_value_type(types.float64), size=count)
        strides = [intp(8)] * ndim
        for k in range(ndim - 2, -1, -1):
            strides[k] = builder.mul(strides[k + 1], shape[k + 1])
        ary = make_array(sig.return_type)(context, builder)
        populate_array(
            ary,
            data=data,
            shape=cgutils.pack_array(builder, shape),
            strides=cgutils.pack_array(builder, strides),
            itemsize=intp(8),
            meminfo=None,
        )
        return ary._getvalue()

    return codegen


def _stack_typing(*sizes: Any) -> Any:
    if not all(isinstance(n, types.Integer) for n in sizes):
        return None
    literal = tuple(n.literal_value for n in sizes) if all(isinstance(n, types.IntegerLiteral) for n in sizes) else None
    signature = types.Array(types.float64, len(sizes), "C")(*sizes)
    return signature, _stack_array_codegen(len(sizes), literal)


@intrinsic
def _stack_vector(typingctx: Any, n: Any) -> Any:
    return _stack_typing(n)


@intrinsic
def _stack_matrix(typingctx: Any, rows: Any, cols: Any) -> Any:
    return _stack_typing(rows, cols)


#: Inside a kernel: an uninitialised float64 array of ``n`` entries on the calling kernel's stack
#: (``stack_vector(3)``, like ``np.empty(3)``); ``stack_matrix(rows, cols)`` a C-ordered matrix.
#: The kernels called once per derivative evaluation keep their scratch so: a heap array costs
#: about 25 ns to make and free, and they made 23 of them per evaluation. Literal sizes are
#: reserved once, in the kernel's entry block; a run-time one (the tree's ``nv``) where the call
#: stands, so such a call must not stand inside a loop (each pass would take more stack until
#: the kernel returns). The array lives until the kernel that made the call returns: it must not
#: be returned or kept. (Typed here for mypy, which otherwise reads the intrinsics' typing
#: functions as their calls.)
stack_vector = cast(Callable[[int], Any], _stack_vector)
stack_matrix = cast(Callable[[int, int], Any], _stack_matrix)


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
