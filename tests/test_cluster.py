"""Reaching a Dask cluster: an address that is not a scheduler, a scheduler lost mid-sweep.

The probe must refuse within its stated time whatever listens at the address (a bare TCP
listener that never answers is the case that hung ``distributed.Client`` for minutes), and a
lost cluster must be one error of the package's own type, the finished records kept.
"""

from __future__ import annotations

import socket
import threading
import time
from concurrent.futures import Future

import pytest

pytest.importorskip("distributed")

from stewart_pin.analysis.cluster import ClusterError, probe, result  # noqa: E402

from stewart_pin.errors import InputError, StewartError  # noqa: E402


@pytest.fixture
def silent_listener():
    """A TCP port that accepts connections and never says anything (a web server waiting for a request)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept() -> None:
        srv.settimeout(0.1)
        while not stop.is_set():
            try:
                held.append(srv.accept()[0])
            except OSError:
                continue

    th = threading.Thread(target=accept, daemon=True)
    th.start()
    yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    stop.set()
    th.join()
    for c in held:
        c.close()
    srv.close()


@pytest.fixture
def talking_listener():
    """A TCP port that answers every connection with an HTTP error and closes it."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    stop = threading.Event()

    def serve() -> None:
        srv.settimeout(0.1)
        while not stop.is_set():
            try:
                c = srv.accept()[0]
            except OSError:
                continue
            c.sendall(b"HTTP/1.0 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 64)
            c.close()

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    stop.set()
    th.join()
    srv.close()


def test_a_listener_that_never_answers_is_refused_within_the_timeout(silent_listener):
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="did not answer as a Dask scheduler within 3 s"):
        probe(silent_listener, timeout=1.5)
    # the whole exchange is bounded at twice the timeout: it waited that long, and not much longer
    # (3 s of slack for a loaded machine; the hang was minutes)
    assert 2.9 <= time.perf_counter() - t0 < 6.0


def test_the_documented_waits_are_the_codes():
    """docs/failures.md states the waits; they are CONNECT_TIMEOUT and twice it."""
    from pathlib import Path

    from stewart_pin.analysis.cluster import CONNECT_TIMEOUT

    text = " ".join((Path(__file__).resolve().parents[1] / "docs" / "failures.md").read_text().split())
    assert CONNECT_TIMEOUT == 10.0
    assert (
        f"fails after {CONNECT_TIMEOUT:g} s" in text
        and f"never answers (a web server, a database) after {2 * CONNECT_TIMEOUT:g} s" in text
    )


def test_a_listener_speaking_another_protocol_is_refused(talking_listener):
    with pytest.raises(InputError, match="not a Dask scheduler|cannot reach|did not answer"):
        probe(talking_listener, timeout=2.0)


def test_a_closed_port_is_refused_by_name():
    with socket.socket() as s:  # a port that was free a moment ago, now closed
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(InputError, match="cannot reach the Dask scheduler|did not answer"):
        probe(f"tcp://127.0.0.1:{port}", timeout=1.0)


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "10"])
def test_the_timeout_is_checked(bad, silent_listener):
    with pytest.raises(InputError, match="timeout"):
        probe(silent_listener, timeout=bad)


def test_a_cancelled_future_is_a_cluster_error_naming_the_run():
    fut: Future[int] = Future()
    fut.cancel()
    with pytest.raises(ClusterError, match="run-7") as info:
        result(fut, "run-7")
    assert isinstance(info.value, StewartError)


def test_a_local_future_passes_its_own_result_and_errors_through():
    ok: Future[int] = Future()
    ok.set_result(3)
    assert result(ok, "x") == 3
    bad: Future[int] = Future()
    bad.set_exception(ZeroDivisionError("boom"))
    with pytest.raises(ZeroDivisionError):
        result(bad, "x")


def test_an_error_of_distributed_itself_is_a_cluster_error():
    from distributed.comm.core import CommClosedError

    fut: Future[int] = Future()
    fut.set_exception(CommClosedError("in <TCP (closed)>: Stream is closed"))
    with pytest.raises(ClusterError, match="cluster failed while computing x: CommClosedError"):
        result(fut, "x")


@pytest.mark.slow
def test_a_scheduler_stopped_mid_sweep_is_one_line_and_the_finished_records_stay(tmp_path, capsys):
    """A real scheduler and worker on loopback; the scheduler closed after the first record is written."""
    import distributed
    from stewart_pin.analysis.cli import main

    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0", scheduler_port=0
    )
    out = tmp_path / "sw"
    runs = out / "runs"

    def stop_after_first() -> None:
        deadline = time.time() + 240
        while time.time() < deadline and not (runs.exists() and any(runs.glob("*.json"))):
            time.sleep(0.05)
        cluster.close()

    th = threading.Thread(target=stop_after_first, daemon=True)
    th.start()
    argv = ["sweep", "--scheduler", cluster.scheduler_address, "--param", "payload_mass=100,150,200,250,300,350",
            "--controllers", "smc,pid", "--scenario", "heave", "--out", str(out), "--no-progress"]  # fmt: skip
    status = main(argv)
    th.join()
    err = capsys.readouterr().err.strip().splitlines()
    kept = len(list(runs.glob("*.json")))
    if status == 0:  # pragma: no cover - every run finished before the scheduler went (a very fast machine)
        assert kept == 12
        return
    assert status == 2
    assert [ln for ln in err if ln.startswith("stewart-pin: error:")] == [err[-1]]
    assert "the same sweep again" in err[-1] and f"{kept} of the 12 runs" in err[-1]
    assert not any("Traceback" in ln for ln in err)
    assert 1 <= kept < 12
