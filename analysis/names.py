"""The one place where a user's name (a scenario, a controller) becomes part of a file name.

A name is used as given when it is a safe file name: letters, digits, ``.``,
``_``, ``-`` (and ``+``), not starting with ``.``, at most 100 characters. Anything
else (path separators, ``..``, control characters) is refused with the
package's error, naming what was asked, so nothing is ever written outside the
folder it was asked to go.
"""

from __future__ import annotations

import re

from stewart_pin.errors import InputError

__all__ = ["safe_name"]

_SAFE = re.compile(r"[A-Za-z0-9_+\-][A-Za-z0-9._+\-]{0,99}")


def safe_name(name: object, what: str = "name") -> str:
    """``name`` if it is a safe file-name component, else :class:`~stewart_pin.errors.InputError`.

    Args:
        name: The name to use in a file name.
        what: What the name is, for the message (``"scenario name"``, ``"controller"``).

    """
    if not isinstance(name, str) or not _SAFE.fullmatch(name):
        raise InputError(
            what,
            f"{name!r} cannot be used in a file name: use letters, digits, '.', '_', '+', '-' "
            "(not starting with '.'), at most 100 characters",
        )
    return name
