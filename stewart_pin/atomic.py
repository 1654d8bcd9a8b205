"""Atomic file replacement: write to a temporary file beside the target, then rename.

A reader never sees a half-written file, and a failure leaves the previous file
untouched and no temporary behind. :func:`staged_folder` does the same for a set of files
that belong together (a comparison's figures, page and records): they are written in a
hidden folder beside their final place and renamed in only once every one is written, so
a full disk or a killed process mid-way leaves the previous set whole, never a mix.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "atomic_write", "staged_folder", "clean_staging", "STAGING_PREFIX"]

#: Name prefix of the hidden folder a set of files is written in before it is moved into place.
STAGING_PREFIX = ".incoming-"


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


@contextmanager
def staged_folder(dest: str | os.PathLike[str], last: Iterable[str] = ()) -> Iterator[Path]:
    """Yield a hidden empty folder inside ``dest``; on success its files replace their namesakes in ``dest``.

    The files are renamed in one by one (a rename needs no space and does not follow a link
    planted at the name), those named in ``last`` after the others (a manifest that vouches for
    the rest); on an error inside the block the folder is removed and ``dest`` is untouched.

    Args:
        dest: The folder the files belong in (made if missing).
        last: Names to move in after every other file.
    """
    folder = Path(dest)
    folder.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=folder))
    try:
        yield stage
        tail = set(last)
        names = sorted(p.name for p in stage.iterdir())
        for name in [n for n in names if n not in tail] + [n for n in names if n in tail]:
            src = stage / name
            if src.is_file() and not src.is_symlink():
                os.replace(src, folder / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def clean_staging(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove the staging folders a killed writer left in ``folder`` (:data:`STAGING_PREFIX`); returns them."""
    removed = []
    for d in Path(folder).glob(f"{STAGING_PREFIX}*"):
        if d.is_dir() and not d.is_symlink():
            shutil.rmtree(d, ignore_errors=True)
            removed.append(d)
    return removed
