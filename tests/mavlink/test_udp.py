"""The vehicle's UDP link: a socket error that persists ends a read, never spins."""

from __future__ import annotations

from missionplan.mavlink.udp import Link, parse_endpoint


class _BrokenSocket:
    """recvfrom always fails, as a socket with a persistent error would."""

    def __init__(self) -> None:
        self.calls = 0

    def recvfrom(self, n):
        self.calls += 1
        if self.calls > 1000:
            raise AssertionError("receive kept calling recvfrom after a persistent error")
        raise ConnectionRefusedError(111, "Connection refused")

    def close(self) -> None:
        pass


def test_receive_returns_on_a_persistent_socket_error():
    link = Link(parse_endpoint("udpout://127.0.0.1:9"), "127.0.0.1")
    real = link.sock
    link.sock = _BrokenSocket()
    try:
        assert link.receive() == []
        assert link.sock.calls == 1
    finally:
        real.close()


def test_udpin_port_0_binds_a_free_port_and_reports_it():
    """udpin://HOST:0 lets the system pick the port (Link.port says which); udpout needs a real port."""
    import pytest

    link = Link(parse_endpoint("udpin://127.0.0.1:0"), "127.0.0.1")
    try:
        assert 0 < link.port < 65536
        assert link.url == f"udpin://127.0.0.1:{link.port}"  # what `missionplan sitl` prints for scripts
    finally:
        link.close()
    with pytest.raises(ValueError, match="port 1-65535"):
        parse_endpoint("udpout://127.0.0.1:0")
