"""The mission protocol under faults (issue 15): a killed client and a new one with the same ids,
a second link, stray datagrams on a listening link.

A mission is ACCEPTED only when every item came from the one transfer acknowledged; a MISSION_COUNT
from a new transfer restarts it cleanly; a transfer belongs to the link it came on.
"""

from __future__ import annotations

import os
import socket
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from tests.mavlink.common import start_vehicle_thread  # noqa: E402
from tests.mavlink.test_protocol import Client, _items, _same  # noqa: E402

pytestmark = pytest.mark.timeout(90)

A = mavlink
MAVSDK_IDS = (245, 190)  # MAVSDK's ground-station system and component ids


def _raw_client(port, sysid, compid=190):
    """A pymavlink ground station that starts as soon as it hears anything from the vehicle (it must hear
    it once to know where to send; on a link in retries that is the next re-request, within 250 ms)."""
    c = Client.__new__(Client)
    c.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=sysid, source_component=compid,
                                        dialect="common")
    assert c.conn.recv_match(blocking=True, timeout=2) is not None, "nothing heard from the vehicle"
    return c


def _partial_upload(c, items, upto):
    """Begin an upload of ``items`` and answer requests for seq < ``upto``, then stop (as if killed)."""
    c.conn.mav.mission_count_send(1, 1, len(items), 0)
    sent = 0
    while sent < upto:
        m = c.recv("MISSION_REQUEST_INT", timeout=3)
        assert m is not None
        if m.seq < upto:
            c.item_send(m.seq, items[m.seq])
            sent = max(sent, m.seq + 1)
    c.close()


def _vehicle(sysids=(240,)):
    """A vehicle with one link per ground station; each station bound (a port the system picks) before it starts.

    The stations have heard the vehicle's heartbeat when this returns.
    """
    clients = [Client(sysid=s, wait=False) for s in sysids]
    v, stop = start_vehicle_thread(outs=[f"udpout://127.0.0.1:{c.port}" for c in clients], speedup=5)
    for c in clients:
        c.wait_heartbeat()
    return v, stop, clients


def test_killed_client_then_same_ids_same_length_upload_is_not_mixed():
    """pymavlink: a client killed after 49 items, a new one with the same ids uploading a mission of the
    same length within the vehicle's 1.25 s of retries: the new upload restarts cleanly from item 0."""
    v, stop, (a,) = _vehicle()
    try:
        old, new = _items(60, dlon=300), _items(60, dlon=500)
        _partial_upload(a, old, 49)
        b = _raw_client(a.port, 240)  # restarted on the same port, as a killed ground station is
        ack = b.send_items(new)
        assert ack.type == A.MAV_MISSION_ACCEPTED
        got = b.download()
        assert _same(got, new), "the accepted mission is not the new client's: a mixed mission"
        b.close()
    finally:
        stop.set()
        v._thread.join(5)


def test_same_ids_on_a_second_link_take_the_transfer_over():
    """A client on another link with the same ids: the transfer moves to that link and completes there;
    the dead link is sent nothing more."""
    v, stop, (a, b) = _vehicle((240, 240))  # b already listening on the second link when the first client dies
    try:
        old, new = _items(30, dlon=300), _items(30, dlon=500)
        _partial_upload(a, old, 12)
        ack = b.send_items(new)
        assert ack.type == A.MAV_MISSION_ACCEPTED
        assert _same(b.download(), new)
        b.close()
    finally:
        stop.set()
        v._thread.join(5)


def test_killed_pymavlink_client_then_mavsdk_upload():
    """A pymavlink client with MAVSDK's ids killed mid-upload, then MAVSDK uploads the small mission:
    verified round trip, no 'sequence incorrect'."""
    pytest.importorskip("mavsdk")
    from missionplan.mavlink.client import VehicleLink, upload_mission
    from tests.mavlink.common import write_small_plan

    v, stop, (a,) = _vehicle((MAVSDK_IDS[0],))
    port = a.port
    link = None
    try:
        import tempfile
        from pathlib import Path

        folder = Path(tempfile.mkdtemp())
        plan = write_small_plan(folder)
        from missionplan.export.items import mission_items
        from tests.mavlink.common import small_mission

        n = len(mission_items(small_mission()))
        old = _items(n - 3, dlon=300)  # the small mission's length
        _partial_upload(a, old, n - 2)
        link = VehicleLink(f"udpin://127.0.0.1:{port}", timeout=8)
        link.open()
        items, _ = link.import_plan(plan)
        assert len(items) == len(old) == n
        rep = upload_mission(link, items)
        assert rep.verified, rep
    finally:
        if link is not None:
            link.close()
        stop.set()
        v._thread.join(5)


def _udpin_vehicle():
    v, stop = start_vehicle_thread(outs=["udpin://127.0.0.1:0"], speedup=5)  # the vehicle binds a free port
    port = v.links[0].port
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=240, source_component=190,
                                     dialect="common")
    return v, stop, port, gcs


@pytest.mark.parametrize("stray", [b"\x00", b"\xfd", "bad-crc"])
def test_stray_datagram_does_not_move_a_listening_link(stray):
    """--out udpin://: a 1-byte datagram, a lone frame start byte or a frame with a wrong CRC from another
    socket does not redirect the output; the ground station keeps its heartbeats and its next message
    is still understood."""
    v, stop, port, gcs = _udpin_vehicle()
    other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    other.bind(("127.0.0.1", 0))
    other.settimeout(0.2)
    try:
        gcs.mav.heartbeat_send(6, 8, 0, 0, 4)
        assert gcs.wait_heartbeat(timeout=5) is not None
        if stray == "bad-crc":
            frame = bytearray(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(
                mavlink.MAVLink(None, srcSystem=9, srcComponent=9)))
            frame[-1] ^= 0xFF
            stray = bytes(frame)
        other.sendto(stray, ("127.0.0.1", port))
        time.sleep(0.1)
        end = time.monotonic() + 2.5
        beats = 0
        while time.monotonic() < end:
            if gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2) is not None:
                beats += 1
        assert beats >= 2, "the ground station lost its heartbeats to a stray datagram"
        with pytest.raises(socket.timeout):
            other.recvfrom(65535)
        gcs.mav.mission_request_list_send(1, 1, 0)
        assert gcs.recv_match(type="MISSION_COUNT", blocking=True, timeout=3) is not None
    finally:
        other.close()
        gcs.close()
        stop.set()
        v._thread.join(5)


def test_a_valid_frame_from_a_new_address_moves_the_link():
    """The output target follows a ground station that really talks MAVLink from elsewhere."""
    v, stop, port, gcs = _udpin_vehicle()
    try:
        gcs.mav.heartbeat_send(6, 8, 0, 0, 4)
        assert gcs.wait_heartbeat(timeout=5) is not None
        gcs.close()
        g2 = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=241, source_component=190,
                                        dialect="common")
        g2.mav.heartbeat_send(6, 8, 0, 0, 4)
        assert g2.wait_heartbeat(timeout=5) is not None
        g2.close()
    finally:
        stop.set()
        v._thread.join(5)
