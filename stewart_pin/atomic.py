"""Atomic file replacement: write to a temporary file beside the target, then rename.

A reader never sees a half-written file, and a failure leaves the previous file
untouched and no temporary behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "atomic_write"]


@contextmanager
def atomic_path(dest: str | os.PathLike[str], suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``dest``; on success it replaces ``dest``, on error it is removed.

    Args:
        dest: Final file.
        suffix: Suffix of the temporary (writers such as ``np.savez`` want their extension).
    """
    target = Path(dest)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=suffix, dir=target.parent if str(target.parent) else "."
    )
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, _mode_for(target))
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _mode_for(target: Path) -> int:
    """The mode a plain ``open()`` would give: the existing file's, else 0o666 less the umask."""
    try:
        return target.stat().st_mode & 0o7777
    except FileNotFoundError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def clean_temporaries(folder: str | os.PathLike[str], names: Iterable[str]) -> list[Path]:
    """Remove the temporaries an interrupted writer left for ``names`` in ``folder`` (``.<name>.*``); returns them."""
    d = Path(folder)
    removed = []
    for name in names:
        for tmp in d.glob(f".{name}.*"):
            if tmp.is_file():
                tmp.unlink()
                removed.append(tmp)
    return removed


def atomic_write(dest: str | os.PathLike[str], data: bytes | str) -> Path:
    """Write ``data`` (text as UTF-8) to ``dest`` atomically; returns the path."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_path(dest) as tmp:
        tmp.write_bytes(raw)
    return Path(dest)
