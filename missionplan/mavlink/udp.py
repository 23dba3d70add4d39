"""The vehicle's side of a MAVLink link: PX4 mode encoding, UDP endpoints and sockets.

Part of :mod:`missionplan.mavlink.vehicle`; see there.
"""

from __future__ import annotations

import logging
import socket
import struct
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

__all__ = ["Endpoint", "parse_endpoint", "px4_custom_mode", "Link", "PX4_MAIN_AUTO", "PX4_SUB_AUTO_LOITER",
           "PX4_SUB_AUTO_MISSION", "PX4_SUB_AUTO_RTL", "PX4_SUB_AUTO_LAND"]

log = logging.getLogger("missionplan.sitl")

# PX4 main and sub modes (px4_custom_mode.h).
PX4_MAIN_AUTO = 4
PX4_SUB_AUTO_LOITER = 3
PX4_SUB_AUTO_MISSION = 4
PX4_SUB_AUTO_RTL = 5
PX4_SUB_AUTO_LAND = 6


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4's HEARTBEAT ``custom_mode``: main mode in bits 16-23, sub mode in 24-31.

    Examples
    --------
    >>> hex(px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_MISSION))
    '0x4040000'
    """
    return (int(main) << 16) | (int(sub) << 24)


@dataclass(frozen=True)
class Endpoint:
    """One UDP link of the vehicle.

    ``mode`` "out": the vehicle sends to ``host:port`` from an ephemeral port
    (like PX4 SITL sending to 14540); "in": the vehicle listens on
    ``host:port`` and answers whoever talks to it.
    """

    mode: str
    host: str
    port: int

    @property
    def url(self) -> str:
        return f"udp{self.mode}://{self.host}:{self.port}"


def parse_endpoint(url: str) -> Endpoint:
    """Parse MAVSDK-style ``udpout://HOST:PORT`` or ``udpin://HOST:PORT``.

    Raises
    ------
    ValueError
        Another scheme, or no valid port. The message quotes the URL.

    Examples
    --------
    >>> parse_endpoint("udpout://127.0.0.1:14540")
    Endpoint(mode='out', host='127.0.0.1', port=14540)
    """
    text = str(url).strip()
    scheme, sep, rest = text.partition("://")
    if not sep or scheme not in ("udpout", "udpin"):
        raise ValueError(f"{url!r}: expected udpout://HOST:PORT or udpin://HOST:PORT")
    host, sep, port = rest.rpartition(":")
    lowest = 0 if scheme == "udpin" else 1  # udpin on port 0: the system picks a free port (see Link.port)
    if not sep or not host or not port.isdigit() or not lowest <= int(port) < 65536:
        raise ValueError(f"{url!r}: expected udpout://HOST:PORT or udpin://HOST:PORT with a port 1-65535")
    return Endpoint(scheme[3:], host, int(port))


class Link:
    """A UDP socket plus its MAVLink parser; knows whom it talks to."""

    def __init__(self, endpoint: Endpoint, bind_host: str) -> None:
        self.endpoint = endpoint
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        if endpoint.mode == "in":
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self.sock.bind((endpoint.host, endpoint.port))
            self.remote = None
        else:
            self.sock.bind((bind_host, 0))
            self.remote = (endpoint.host, endpoint.port)
        self.sock.setblocking(False)
        self.parser = mavlink.MAVLink(None, srcSystem=255, srcComponent=0)
        self.parser.robust_parsing = True

    @property
    def port(self) -> int:
        """The local port the socket is bound to (the one picked for ``udpin://HOST:0``)."""
        return int(self.sock.getsockname()[1])

    @property
    def url(self) -> str:
        """The endpoint's URL with the port actually bound for ``udpin`` (so ``udpin://HOST:0`` shows the real one)."""
        e = self.endpoint
        return f"udpin://{e.host}:{self.port}" if e.mode == "in" else e.url

    def send(self, data: bytes) -> None:
        if self.remote is None:
            return
        try:
            self.sock.sendto(data, self.remote)
        except OSError:  # nobody listening (ICMP port unreachable) is normal for UDP
            pass

    def receive(self) -> list:
        """The messages waiting on the socket (never blocks).

        A socket error (e.g. ICMP port unreachable from an earlier send,
        reported on this call) ends this turn's reading: the next turn reads
        on, so an error that persists cannot keep this loop spinning.
        """
        out = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return out
            except OSError as exc:
                log.debug("link %s: %s", self.endpoint.url, exc)
                return out
            msgs = self._parse_datagram(data)
            if msgs and self.endpoint.mode == "in":
                # Only a CRC-checked MAVLink frame moves the output target: a stray datagram
                # from another local socket must not take the ground station's place.
                self.remote = addr
            out.extend(msgs)

    def _parse_datagram(self, data: bytes) -> list:
        """The valid (CRC-checked) messages of one datagram, parsed on its own.

        MAVLink over UDP puts whole frames in each datagram; a partial frame
        left by one sender must not swallow the next sender's frames.
        """
        p = self.parser
        p.buf = bytearray()
        p.buf_index = 0
        p.expected_length = mavlink.HEADER_LEN_V1 + 2
        p.have_prefix_error = False
        try:
            msgs = p.parse_buffer(data) or []
        except (mavlink.MAVError, ValueError, struct.error):  # malformed frames pymavlink raises on
            return []
        return [m for m in msgs if m.get_type() != "BAD_DATA"]

    def close(self) -> None:
        self.sock.close()
