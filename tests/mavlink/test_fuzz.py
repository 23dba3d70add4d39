"""Protocol fuzz (issue 15): random valid-CRC MAVLink messages of every type the vehicle handles,
with random, extreme, NaN and infinite fields, interleaved with a real upload.

Loopback only, bounded in count (FUZZ_COUNT messages) and time (FUZZ_SECONDS). The vehicle must keep
its heartbeat, log no traceback, and the real upload must either complete with exactly its items or
fail cleanly (a MISSION_ACK with an error, or a cancelled transfer); it is retried until accepted.
"""

from __future__ import annotations

import logging
import math
import os
import random
import socket
import threading
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from tests.mavlink.common import start_vehicle_thread  # noqa: E402
from tests.mavlink.test_protocol import Client, _items, _same  # noqa: E402

pytestmark = pytest.mark.timeout(120)

FUZZ_COUNT = 3000
FUZZ_SECONDS = 12.0
FUZZ_SYSID = 77
SEED = 15

_FLOATS = (math.nan, math.inf, -math.inf, 0.0, -0.0, 3.4e38, -3.4e38, 1e-45, 1.0, 0.5, 21196.0, 4.0, 3.0, 6.0)
_COMMANDS = (400, 176, 300, 224, 512, 511, 520, 21, 20, 22, 16, 178, 0, 65535)


def handled_types():
    """Every message type the vehicle has a handler for (its ``_on_<type>`` methods)."""
    from missionplan.mavlink.vehicle import MavlinkVehicle

    return sorted(name[4:].upper() for name in dir(MavlinkVehicle) if name.startswith("_on_"))


def _int_range(ftype):
    bits = int("".join(ch for ch in ftype if ch.isdigit()) or 8)
    if ftype.startswith("u"):
        return 0, 2 ** bits - 1
    return -(2 ** (bits - 1)), 2 ** (bits - 1) - 1


def _value(rng, name, ftype, length):
    if ftype == "char":
        return bytes(rng.randrange(256) for _ in range(rng.randrange(length + 1)))
    if length:
        return [_value(rng, name, ftype, 0) for _ in range(length)]
    if ftype in ("float", "double"):
        return rng.choice(_FLOATS) if rng.random() < 0.7 else rng.uniform(-1e7, 1e7)
    lo, hi = _int_range(ftype)
    if name == "target_system":
        return 1 if rng.random() < 0.9 else rng.randint(lo, hi)
    if name == "command":
        return rng.choice(_COMMANDS) if rng.random() < 0.8 else rng.randint(lo, hi)
    if name == "mission_type":
        return rng.choice((0, 0, 0, 1, 2, 255, hi))
    return rng.choice((lo, hi, 0, 1, 2, 3, 4, 5, 6)) if rng.random() < 0.6 else rng.randint(lo, hi)


def random_message(rng, kind):
    cls = getattr(mavlink, f"MAVLink_{kind.lower()}_message")
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))  # array_lengths follow the wire order
    types = dict(zip(cls.fieldnames, cls.fieldtypes))
    args = [_value(rng, f, types[f], lengths.get(f, 0)) for f in cls.fieldnames]
    return cls(*args)


class Fuzzer(threading.Thread):
    def __init__(self, targets, kinds, seed):
        super().__init__(daemon=True)
        self.targets, self.kinds = targets, kinds
        self.rng = random.Random(seed)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.mav = mavlink.MAVLink(None, srcSystem=FUZZ_SYSID, srcComponent=1)
        self.sent = {k: 0 for k in kinds}
        self.done = threading.Event()

    def run(self):
        end = time.monotonic() + FUZZ_SECONDS
        total = 0
        try:
            while total < FUZZ_COUNT and time.monotonic() < end:
                kind = self.rng.choice(self.kinds)
                data = random_message(self.rng, kind).pack(self.mav)
                self.sock.sendto(data, self.rng.choice(self.targets))
                self.sent[kind] += 1
                total += 1
                time.sleep(FUZZ_SECONDS / FUZZ_COUNT * 0.8)
        finally:
            self.done.set()
            self.sock.close()


def _upload(c, items, beats, timeout=4.0):
    """One upload attempt: ("accepted" | "refused" | "stalled", ack type)."""
    c.conn.mav.mission_count_send(1, 1, len(items), 0)
    last = time.monotonic()
    while time.monotonic() - last < timeout:
        m = c.conn.recv_match(blocking=True, timeout=0.1)
        if m is None:
            continue
        kind = m.get_type()
        if kind == "HEARTBEAT":
            beats.append(time.monotonic())
        if getattr(m, "target_system", 240) != 240:
            continue
        if kind == "MISSION_REQUEST_INT" and 0 <= m.seq < len(items):
            last = time.monotonic()
            c.item_send(m.seq, items[m.seq])
        elif kind == "MISSION_ACK" and m.mission_type == 0:
            return ("accepted" if m.type == mavlink.MAV_MISSION_ACCEPTED else "refused"), m.type
    return "stalled", None


def test_fuzz_interleaved_with_a_real_upload(caplog):
    caplog.set_level(logging.INFO, logger="missionplan.sitl")
    kinds = handled_types()
    assert {"MISSION_COUNT", "MISSION_ITEM_INT", "COMMAND_LONG", "PARAM_SET"} <= set(kinds)
    uploads = []
    c = Client(sysid=240, wait=False)  # both receivers bound (ports the system picks) before the vehicle sends
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    v, stop = start_vehicle_thread(outs=[f"udpout://127.0.0.1:{c.port}", f"udpout://127.0.0.1:{sink.getsockname()[1]}"],
                                   speedup=20, on_event=lambda k, d: uploads.append(d) if k == "uploaded" else None)
    try:
        c.wait_heartbeat()
        targets = [lk.sock.getsockname() for lk in v.links]
        fuzz = Fuzzer(targets, kinds, SEED)
        fuzz.start()
        items = _items(40, dlon=200)
        beats, outcomes = [time.monotonic()], []
        while not fuzz.done.is_set():
            outcome, _ = _upload(c, items, beats)
            outcomes.append(outcome)
            if outcome == "accepted":
                mine = [u for u in uploads if tuple(u["partner"]) == (240, 190)]
                assert mine, f"ACCEPTED, but no mission from us was stored; stored: {[u['partner'] for u in uploads]}"
                assert _same(mine[-1]["items"], items), "ACCEPTED, but not with exactly our items"
            time.sleep(0.5)
        fuzz.join(FUZZ_SECONDS + 5)
        end = time.monotonic() + 2.5
        while time.monotonic() < end:
            if c.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2) is not None:
                beats.append(time.monotonic())
        gaps = [b - a for a, b in zip(beats, beats[1:])]
        print(f"fuzz: {sum(fuzz.sent.values())} messages of {len(kinds)} types; uploads {outcomes}; "
              f"longest heartbeat gap {max(gaps):.2f} s")
        assert max(gaps) < 2.5, f"heartbeat stopped for {max(gaps):.2f} s"
        assert "accepted" in outcomes, f"the real upload never completed: {outcomes}"
        assert "stalled" not in outcomes, f"an upload was left without an answer: {outcomes}"
        assert all(n > 0 for n in fuzz.sent.values()), fuzz.sent
        bad = [r for r in caplog.records if r.exc_info or r.levelno >= logging.ERROR]
        assert not bad, f"{len(bad)} tracebacks/errors logged, first: {bad[0].getMessage()}"
        c.close()
    finally:
        sink.close()
        stop.set()
        v._thread.join(5)
