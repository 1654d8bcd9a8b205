"""Running independent jobs on a process pool, with one progress bar fed from every worker.

A comparison's controllers (and its figures) are independent computations on
the same scenario, so they run on a pool of ``fork``ed workers (on Linux: the
workers inherit the loaded model, the compiled kernels and the registry, and
start in milliseconds). Workers send ``(job, done)`` progress counts through a
queue; the parent drains it into a ``tqdm`` bar while it waits. Each job is the
same deterministic computation it would be in the parent, so results equal the
serial ones bit for bit (a test checks).
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import queue as queue_module
import signal
from collections.abc import Callable, Iterable
from concurrent.futures import Future, ProcessPoolExecutor, wait
from typing import Any

__all__ = ["available_workers", "worker_context", "ProgressPool"]

_PROGRESS: Any = None  # the progress queue, in a worker process only (set by the pool's initializer)


def available_workers() -> int:
    """CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def worker_context() -> mp.context.BaseContext:
    """``fork`` where the platform has it (workers start with everything loaded), else ``spawn``."""
    return mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")


def die_with_parent() -> None:
    """Ask the kernel to end this process when its parent dies (Linux; elsewhere nothing).

    Called in pool workers and in the viewer's server: no orphan is left computing or
    listening after the command that started it is killed, even with SIGKILL.
    """
    try:
        ctypes.CDLL("libc.so.6").prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


def _init(progress_queue: Any) -> None:
    global _PROGRESS
    _PROGRESS = progress_queue
    die_with_parent()


def report_progress(job: str, done: int) -> None:
    """From inside a job: tell the parent how many units of ``job`` are done (a no-op in the parent)."""
    if _PROGRESS is not None:
        _PROGRESS.put((job, done))


class ProgressPool:
    """A process pool whose jobs report progress to one bar in the parent.

    Args:
        workers: Worker processes (at least 1).

    Use as a context manager; :meth:`submit` jobs, then :meth:`wait` with a bar.
    """

    def __init__(self, workers: int) -> None:
        ctx = worker_context()
        self._queue = ctx.Queue()
        self._pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, initializer=_init, initargs=(self._queue,)
        )

    def __enter__(self) -> ProgressPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._queue.close()

    def submit(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Future[Any]:
        """Schedule ``fn(*args, **kwargs)`` on a worker."""
        return self._pool.submit(fn, *args, **kwargs)

    def wait(self, futures: Iterable[Future[Any]], on_progress: Callable[[str, int], None] | None = None) -> None:
        """Block until every future is done, passing each progress report to ``on_progress(job, done)``."""
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=0.05)
            self._drain(on_progress)
        self._drain(on_progress)

    def _drain(self, on_progress: Callable[[str, int], None] | None) -> None:
        while True:
            try:
                job, n = self._queue.get_nowait()
            except queue_module.Empty:
                return
            if on_progress is not None:
                on_progress(job, n)
