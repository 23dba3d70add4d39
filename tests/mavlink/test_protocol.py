"""The SITL vehicle's mission protocol, driven by a plain pymavlink client (no MAVSDK).

Each test talks to an in-process vehicle (kinematic stand-in simulator) on its own ports.
"""

from __future__ import annotations

import time

import pytest

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from tests.mavlink.common import HOME, start_vehicle_thread, wait_until  # noqa: E402

pytestmark = pytest.mark.timeout(60)

LAT, LON = round(HOME[0] * 1e7), round(HOME[1] * 1e7)


def _items(n_wp=2, dlon=300):
    """Raw items as tuples: take-off, speed, n_wp waypoints going east, landing."""
    out = [(3, 22, 1, 0.0, 0.0, 0.0, 90.0, LAT, LON, 4.0), (2, 178, 1, 1.0, 5.0, -1.0, 0.0, 0, 0, 0.0)]
    for k in range(n_wp):
        out.append((3, 16, 1, 0.0, 0.5, 0.0, 90.0, LAT, LON + dlon * (k + 1), 4.0))
    out.append((3, 21, 1, 0.0, 0.0, 0.0, float("nan"), LAT, LON, 0.0))
    return out


class Client:
    """A minimal ground station on pymavlink: system id ``sysid``, listening on ``port``.

    ``port`` 0 (the default): a port the system picks, held from the start
    (``self.port``); make the client with ``wait=False``, start the vehicle
    sending to ``self.port``, then call :meth:`wait_heartbeat`. A port number
    re-binds a known port (a client restarted where an earlier one was).
    """

    def __init__(self, port=0, sysid=240, *, wait=True):
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=sysid, source_component=190,
                                               dialect="common")
        self.port = self.conn.port.getsockname()[1]
        if wait:
            self.wait_heartbeat()

    def wait_heartbeat(self):
        hb = self.conn.wait_heartbeat(timeout=10)
        assert hb is not None, "no heartbeat from the vehicle"
        assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4 and hb.type == mavlink.MAV_TYPE_QUADROTOR
        assert hb.get_srcComponent() == 1

    def recv(self, kind, timeout=3.0, cond=lambda m: True):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.conn.recv_match(type=kind, blocking=True, timeout=0.1)
            if m is not None and cond(m):
                return m
        return None

    def send_items(self, items, *, drop_final_ack=False):
        mav = self.conn.mav
        mav.mission_count_send(1, 1, len(items), 0)
        while True:
            m = self.recv(["MISSION_REQUEST_INT", "MISSION_ACK"], timeout=3)
            assert m is not None, "vehicle stopped asking for items"
            if m.get_type() == "MISSION_ACK":
                return m
            self.item_send(m.seq, items[m.seq])

    def item_send(self, seq, it):
        fr, cmd, ac, p1, p2, p3, p4, x, y, z = it
        self.conn.mav.mission_item_int_send(1, 1, seq, fr, cmd, 0, ac, p1, p2, p3, p4, x, y, z, 0)

    def download(self):
        mav = self.conn.mav
        mav.mission_request_list_send(1, 1, 0)
        count = self.recv("MISSION_COUNT")
        assert count is not None
        out = []
        for seq in range(count.count):
            mav.mission_request_int_send(1, 1, seq, 0)
            m = self.recv("MISSION_ITEM_INT", cond=lambda m, s=seq: m.seq == s)
            assert m is not None, f"no item {seq}"
            out.append((m.frame, m.command, m.autocontinue, m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z))
        mav.mission_ack_send(1, 1, 0, 0)
        return out

    def close(self):
        self.conn.close()


def _same(a, b):
    import math

    return all((math.isnan(x) and math.isnan(y)) if isinstance(x, float) and math.isnan(x) else
               abs(x - y) <= 1e-6 * max(1.0, abs(x)) for ra, rb in zip(a, b) for x, y in zip(ra, rb)) \
        and len(a) == len(b)


@pytest.fixture
def vehicle():
    """A vehicle on two links, each to a ground station bound before it (sysid 240 and 241): ``vehicle.gcs(i)``."""
    clients = (Client(sysid=240, wait=False), Client(sysid=241, wait=False))
    v, stop = start_vehicle_thread(outs=[f"udpout://127.0.0.1:{c.port}" for c in clients], speedup=5)

    def gcs(i):
        clients[i].wait_heartbeat()
        return clients[i]

    v.gcs = gcs
    yield v
    stop.set()
    v._thread.join(5)
    for c in clients:
        c.close()


def test_upload_download_clear(vehicle):
    """An upload is ACCEPTED and downloads back identical; MISSION_CLEAR_ALL empties the mission."""
    c = vehicle.gcs(0)
    items = _items()
    ack = c.send_items(items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert _same(c.download(), items)
    c.conn.mav.mission_clear_all_send(1, 1, 0)
    ack = c.recv("MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert c.download() == []
    c.close()


def test_lost_final_ack_is_repeated(vehicle):
    """If the final MISSION_ACK is lost, the sender repeats its last item and is acknowledged again."""
    c = vehicle.gcs(0)
    items = _items(1)
    assert c.send_items(items).type == mavlink.MAV_MISSION_ACCEPTED
    c.item_send(len(items) - 1, items[-1])  # as if our ACK had not arrived
    ack = c.recv("MISSION_ACK")
    assert ack is not None and ack.type == mavlink.MAV_MISSION_ACCEPTED
    c.close()


def test_second_partner_denied_then_stalled_upload_cancelled(vehicle):
    """During one ground station's upload another is DENIED; the stalled upload is cancelled
    after the protocol's retries (250 ms, 5 re-requests) and the old mission is kept."""
    a = vehicle.gcs(0)
    b = vehicle.gcs(1)
    old = _items(1)
    assert a.send_items(old).type == mavlink.MAV_MISSION_ACCEPTED
    a.conn.mav.mission_count_send(1, 1, 6, 0)          # begin, then never send an item
    first = a.recv("MISSION_REQUEST_INT")
    assert first is not None and first.seq == 0
    b.conn.mav.mission_count_send(1, 1, 3, 0)
    denied = b.recv("MISSION_ACK", cond=lambda m: m.target_system == 241)
    assert denied is not None and denied.type == mavlink.MAV_MISSION_DENIED
    requests = 1
    while True:
        m = a.recv(["MISSION_REQUEST_INT", "MISSION_ACK"], timeout=3)
        assert m is not None
        if m.get_type() == "MISSION_ACK":
            break
        requests += 1
    assert m.type == mavlink.MAV_MISSION_OPERATION_CANCELLED
    assert requests == 6  # the first request and 5 re-sends
    assert _same(b.download(), old)
    a.close()
    b.close()


def test_out_of_sequence_item_is_requested_again(vehicle):
    """An item sent ahead of its turn is dropped and the expected one asked for again."""
    c = vehicle.gcs(0)
    items = _items(1)
    c.conn.mav.mission_count_send(1, 1, len(items), 0)
    assert c.recv("MISSION_REQUEST_INT").seq == 0
    c.item_send(2, items[2])
    again = c.recv("MISSION_REQUEST_INT")
    assert again.seq == 0
    c.close()


def test_fly_reports_every_item_in_order(vehicle):
    """Arm + MISSION_START: MISSION_ITEM_REACHED for every item in order, landed and disarmed at home."""
    c = vehicle.gcs(0)
    items = _items(2)
    assert c.send_items(items).type == mavlink.MAV_MISSION_ACCEPTED
    c.conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert c.recv("COMMAND_ACK", cond=lambda m: m.command == 400).result == mavlink.MAV_RESULT_ACCEPTED
    c.conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
    assert c.recv("COMMAND_ACK", cond=lambda m: m.command == 300).result == mavlink.MAV_RESULT_ACCEPTED
    seen = []
    while len(seen) < len(items):
        m = c.recv("MISSION_ITEM_REACHED", timeout=20)
        assert m is not None, f"reached so far: {seen}"
        seen.append(m.seq)
    assert seen == list(range(len(items)))
    assert wait_until(lambda: not vehicle.armed, 10)
    assert abs(vehicle.position).max() < 0.05
    c.close()


def test_param_protocol_mis_yawmode(vehicle):
    """MIS_YAWMODE reads as INT32 (bytewise, as PX4 encodes it) and PARAM_SET changes it."""
    import struct

    c = vehicle.gcs(0)
    c.conn.mav.param_request_read_send(1, 1, b"MIS_YAWMODE", -1)
    m = c.recv("PARAM_VALUE", cond=lambda m: m.param_id == "MIS_YAWMODE")
    assert m.param_type == mavlink.MAV_PARAM_TYPE_INT32
    assert struct.unpack("<i", struct.pack("<f", m.param_value))[0] == 0
    wire = struct.unpack("<f", struct.pack("<i", 1))[0]
    c.conn.mav.param_set_send(1, 1, b"MIS_YAWMODE", wire, mavlink.MAV_PARAM_TYPE_INT32)
    m = c.recv("PARAM_VALUE", cond=lambda m: m.param_id == "MIS_YAWMODE")
    assert struct.unpack("<i", struct.pack("<f", m.param_value))[0] == 1
    assert vehicle.px4_params["MIS_YAWMODE"][0] == 1
    c.close()
