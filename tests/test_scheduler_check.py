"""``--scheduler ADDRESS`` is checked with dask's own handshake, within seconds, before a store.

What is checked, through the real CLI (``gridnoise run --scheduler``): a port that
accepts connections and says nothing, a server that answers in HTTP, a dask worker's
address, a transport that is not installed and an ``inproc://`` address each give one
line, exit 2, and no store; a real scheduler passes the check. The servers bind
127.0.0.1 only and are closed at the end of each test.
"""

from __future__ import annotations

import contextlib
import importlib.util
import socket
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from test_cli import GOOD  # a small valid sweep on case118

from gridnoise._scheduler import check_scheduler
from gridnoise.cli import main

HTTP_400 = b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"


@contextlib.contextmanager
def _server(reply: bytes | None) -> Iterator[str]:
    """A TCP server on 127.0.0.1 accepting every connection: it answers the first bytes
    it receives with ``reply``, or (None) says nothing. Yields its ``tcp://`` address."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(16)
    sock.settimeout(0.1)
    stop, conns = threading.Event(), []

    def serve() -> None:
        while not stop.is_set():
            try:
                conn, _ = sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            conns.append(conn)
            if reply is None:
                continue
            conn.settimeout(10.0)
            with contextlib.suppress(OSError):
                if conn.recv(4096):  # a closed probe sends nothing
                    conn.sendall(reply)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{sock.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(15.0)
        sock.close()
        for conn in conns:
            conn.close()


def _refused(tmp_path: Path, capsys, address: str) -> str:
    """Run the small sweep against ``address``: exit 2, one line, nothing written."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)
    store = tmp_path / "out.zarr"
    rc = main(["run", str(cfg), "-o", str(store), "--scheduler", address, "--no-progress"])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("gridnoise: error: --scheduler: "), err
    assert "Traceback" not in err
    assert not store.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]
    return lines[0]


def test_a_port_that_accepts_and_says_nothing_is_refused_before_a_store(tmp_path, capsys):
    with _server(None) as address:
        line = _refused(tmp_path, capsys, address)
    assert f"{address}: it accepts connections but sent no dask handshake within 5 s" in line


def test_an_http_server_is_refused_before_a_store(tmp_path, capsys):
    with _server(HTTP_400) as address:
        line = _refused(tmp_path, capsys, address)
    assert "it answers in another protocol than dask's" in line


def test_a_dask_worker_address_is_refused_as_not_a_scheduler(tmp_path, capsys):
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, processes=False, protocol="tcp://", dashboard_address=None
    ) as cluster:
        (worker,) = cluster.workers.values()
        line = _refused(tmp_path, capsys, worker.address)
    assert "a dask Worker answers there, not a scheduler" in line


@pytest.mark.skipif(
    any(importlib.util.find_spec(m) for m in ("ucp", "distributed_ucxx")),
    reason="UCX is installed here",
)
def test_a_transport_that_is_not_installed_is_refused(tmp_path, capsys):
    line = _refused(tmp_path, capsys, "ucx://127.0.0.1:8786")
    assert "the ucx:// transport is not installed" in line


def test_an_inproc_address_is_refused(tmp_path, capsys):
    line = _refused(tmp_path, capsys, "inproc://127.0.0.1/1234/1")
    assert "inproc:// addresses exist inside one process only" in line


def test_a_real_scheduler_passes_the_check():
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=0, processes=False, protocol="tcp://", dashboard_address=None
    ) as cluster:
        assert check_scheduler(cluster.scheduler_address, timeout=10.0) is None
