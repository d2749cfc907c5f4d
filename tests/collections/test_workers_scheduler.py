"""Issue 33 (F7): ``--scheduler`` to a peer that accepts and never answers, or answers
like an HTTP server, is exit 2 within the timeout; a real scheduler is accepted."""

from __future__ import annotations

import socket
import threading

import pytest

from morph_app import InputError
from morph_app.cli import collections as command


def _server(answer: bytes | None):
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(4)
    held = []

    def serve():
        while True:
            try:
                conn, _ = sock.accept()
            except OSError:
                return
            held.append(conn)
            if answer is not None:
                conn.sendall(answer)

    threading.Thread(target=serve, daemon=True).start()
    return sock, held


@pytest.mark.parametrize("answer, words", [
    (None, "did not answer"),
    (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n", "not as a Dask scheduler"),
    (b"\x10\x00\x00\x00\x00\x00\x00\x00abc", "did not answer"),  # a handshake cut short
])
def test_a_peer_that_is_not_a_scheduler_is_refused_in_time(answer, words):
    sock, held = _server(answer)
    try:
        address = f"tcp://127.0.0.1:{sock.getsockname()[1]}"
        with pytest.raises(InputError, match=words):
            command._probe_scheduler(address, timeout=0.5)
    finally:
        sock.close()
        for c in held:
            c.close()


def test_nothing_listening_is_refused():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(InputError, match="cannot reach"):
        command._probe_scheduler(f"127.0.0.1:{port}", timeout=0.5)


def test_a_bad_address_is_refused():
    with pytest.raises(InputError, match="not host:port"):
        command._probe_scheduler("tcp://somewhere", timeout=0.5)


def test_a_real_scheduler_passes_the_probe():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) \
            as cluster:
        command._probe_scheduler(cluster.scheduler_address, timeout=5.0)
        with command._Client(cluster.scheduler_address) as client:
            assert client.scheduler_info()["address"] == cluster.scheduler_address
