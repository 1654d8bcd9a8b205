"""Reading a user's file: a regular file only, of a bounded size per kind, never blocking.

Every file the package reads on a user's behalf (a scenario, a URDF or MJCF, a gains file, a
sweep's record, a run's ``.npz``) goes through :func:`read_bounded` or :func:`check_readable`:

- it is opened without blocking (``O_NONBLOCK``: a FIFO does not hang the open) and
  ``fstat``-ed: anything but a regular file (a FIFO, a device such as ``/dev/zero``, a
  folder, a socket) is refused by name;
- its size is checked against :data:`LIMITS` before a byte is read, and no more than the
  limit is ever read (a file that grows while it is read is refused too).

Symbolic links to a regular file are followed (the user named the file); what is written
never follows one (:mod:`stewart_pin.atomic` replaces the name itself).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import InputError

__all__ = ["LIMITS", "FileRefused", "read_bounded", "check_readable"]

_MIB = 1024 * 1024

#: Largest file of each kind [bytes]. A 6-UPS URDF is about 20 kB and a robot with meshes
#: referenced, not inlined, under 1 MB; a scenario or gains file a few kB; a sweep record a few
#: kB; a 10^6-sample run's ``.npz`` (the longest run a scenario may ask for) about 0.8 GB.
LIMITS = {
    "scenario": 1 * _MIB,
    "gains": 1 * _MIB,
    "urdf": 16 * _MIB,
    "mjcf": 16 * _MIB,
    "record": 16 * _MIB,
    "run": 2048 * _MIB,
}


class FileRefused(InputError):
    """A file the package will not read: missing, unreadable, not a regular file, too large.

    Attributes:
        path: The file.
        reason: Why, without the path (for a caller that names the file itself).
    """

    def __init__(self, kind: str, path: str | os.PathLike[str], reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(kind, f"{path}: {reason}")


def _open_regular(path: str | os.PathLike[str], kind: str) -> tuple[int, int]:
    """An open descriptor of ``path`` and its size, after the type and size checks."""
    if kind not in LIMITS:
        raise InputError("kind", f"one of {', '.join(LIMITS)}, got {kind!r}")
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise FileRefused(kind, p, "cannot read the file: no such file") from None
    except OSError as exc:
        raise FileRefused(kind, p, f"cannot read the file: {exc.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            what = (
                "a folder"
                if stat.S_ISDIR(st.st_mode)
                else "a FIFO"
                if stat.S_ISFIFO(st.st_mode)
                else "a device"
                if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "not a regular file"
            )
            raise FileRefused(kind, p, f"is {what}; only a regular file is read")
        if st.st_size > LIMITS[kind]:
            raise FileRefused(kind, p, f"is {st.st_size} bytes; a {kind} file may be at most {LIMITS[kind]} bytes")
    except BaseException:
        os.close(fd)
        raise
    return fd, st.st_size


def read_bounded(path: str | os.PathLike[str], kind: str) -> bytes:
    """The bytes of ``path``, a regular file of at most ``LIMITS[kind]`` bytes.

    Read in pieces of at most 1 MiB and never more than ``LIMITS[kind] + 1`` bytes in all, so a file
    that grows while it is read costs no more memory than one at the limit.

    Raises:
        InputError: No such file, not readable, not a regular file, or too large (naming the limit).
    """
    fd, _ = _open_regular(path, kind)
    limit = LIMITS[kind]
    try:
        os.set_blocking(fd, True)
        chunks, total = [], 0
        while True:
            chunk = os.read(fd, min(1 * _MIB, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise FileRefused(kind, path, f"grew past {limit} bytes while it was read")
        return b"".join(chunks)
    finally:
        os.close(fd)


def check_readable(path: str | os.PathLike[str], kind: str) -> Path:
    """``path`` if it is a regular file of at most ``LIMITS[kind]`` bytes (for a reader that opens it itself).

    Raises:
        InputError: As :func:`read_bounded`.
    """
    fd, _ = _open_regular(path, kind)
    os.close(fd)
    return Path(path)
