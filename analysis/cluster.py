"""Reaching a Dask cluster for a sweep: a bounded probe of the address, then the client.

``distributed.Client(address, timeout=...)`` bounds the TCP connection but not the
handshake after it: pointed at a port where something else listens (a web server, a
database), it waits for a reply that never comes, for minutes. :func:`connect` asks the
address for its identity first, within ``timeout`` seconds of wall time in all, and refuses
anything that does not answer as a Dask scheduler. A scheduler lost during a sweep is
:class:`ClusterError` from :func:`result` (the records already written are kept; the sweep
resumes from them when run again).
"""

from __future__ import annotations

import asyncio
import math
from concurrent.futures import CancelledError, Future
from typing import Any

from stewart_pin.errors import InputError, MissingExtraError, StewartError

__all__ = ["ClusterError", "connect", "probe", "result", "CONNECT_TIMEOUT"]

#: Wall time [s] the connection and the scheduler's reply may each take before the address is refused.
CONNECT_TIMEOUT = 10.0


class ClusterError(StewartError, RuntimeError):
    """The Dask cluster failed during a sweep (the scheduler stopped, the connection was lost)."""


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise MissingExtraError("distributed", "dask") from None
    return distributed


async def _identity(address: str, timeout: float) -> Any:
    from distributed.comm import connect as comm_connect

    comm = await comm_connect(address, timeout=timeout)  # retries a refused connection until the timeout
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def probe(address: str, timeout: float = CONNECT_TIMEOUT) -> dict[str, Any]:
    """The scheduler's identity at ``address`` (``tcp://host:port``) within ``2 timeout`` [s] in all.

    A refused or unreachable address fails once the connection's own ``timeout`` is over; a
    listener that accepts and never answers, once the whole exchange has taken ``2 timeout``.

    Raises:
        InputError: Nothing answers there in time, or what answers is not a Dask scheduler.
        MissingExtraError: The ``dask`` extra is not installed.
    """
    _distributed()
    if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
        raise InputError("timeout", f"must be a finite time > 0 [s], got {timeout!r}")
    try:
        # connect() also reads the peer's handshake, without a bound of its own: the whole exchange is bounded here
        ident = asyncio.run(asyncio.wait_for(_identity(address, timeout), 2 * timeout))
    except (TimeoutError, asyncio.TimeoutError):
        raise InputError(
            "--scheduler", f"{address} did not answer as a Dask scheduler within {2 * timeout:g} s (is it one?)"
        ) from None
    except (OSError, ValueError, TypeError) as exc:  # refused, unreachable, a malformed address
        raise InputError("--scheduler", f"cannot reach the Dask scheduler at {address}: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - a peer that speaks another protocol fails in the decoder
        raise InputError(
            "--scheduler", f"{address} is not a Dask scheduler ({type(exc).__name__} in the handshake)"
        ) from None
    if not (isinstance(ident, dict) and ident.get("type") == "Scheduler"):
        kind = ident.get("type") if isinstance(ident, dict) else type(ident).__name__
        raise InputError("--scheduler", f"{address} answers as {kind!r}, not as a Dask scheduler")
    return ident


def connect(address: str, timeout: float = CONNECT_TIMEOUT) -> tuple[Any, list[str]]:
    """A ``distributed.Client`` on the scheduler at ``address`` once :func:`probe` says it is one, and warnings.

    The warnings say what will make the sweep wait (a scheduler with no workers yet).
    """
    ident = probe(address, timeout)
    warnings = []
    if not ident.get("n_workers"):
        warnings.append(f"the scheduler at {address} has no workers yet; the sweep waits until one joins")
    try:
        client = _distributed().Client(address, timeout=f"{timeout}s")
    except (OSError, TimeoutError) as exc:
        raise InputError("--scheduler", f"cannot reach the Dask scheduler at {address}: {exc}") from exc
    return client, warnings


def result(future: Future[Any], what: str) -> Any:
    """``future.result()``, with a lost cluster said as :class:`ClusterError` naming ``what`` it was computing.

    A local pool's future is passed through unchanged; a Dask future cancelled or failed because the
    scheduler went away (``CancelledError``, an error of ``distributed``'s own, such as its closed comm) is a
    cluster error.
    """
    try:
        return future.result()
    except CancelledError as exc:
        raise ClusterError(f"the run {what} was cancelled: the Dask scheduler stopped or the client lost it") from exc
    except Exception as exc:
        module = type(exc).__module__ or ""
        if module.startswith("distributed"):
            raise ClusterError(f"the cluster failed while computing {what}: {type(exc).__name__}: {exc}") from exc
        raise
