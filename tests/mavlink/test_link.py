"""missionplan.mavlink.client (MAVSDK) against the SITL vehicle in this process, and against silent peers."""

from __future__ import annotations

import threading

import pytest

from missionplan.errors import LinkError
from missionplan.mavlink.client import VehicleLink, compare_items, fly_mission, upload_mission
from tests.mavlink.common import HOME, listening_vehicle, quiet_port, wait_until, write_small_plan

pytestmark = pytest.mark.timeout(90)


@pytest.fixture
def vehicle_link(tmp_path, request):
    yaw_mode = getattr(request, "param", 0)
    v, stop, url = listening_vehicle(speedup=20, yaw_mode=yaw_mode)
    link = VehicleLink(url, timeout=8)
    link.open()
    yield v, link, write_small_plan(tmp_path)
    link.close()
    stop.set()
    v._thread.join(5)


def test_round_trip_identical_and_flight_in_order(vehicle_link):
    """Upload, download (identical item by item), arm, start: every item reached in order, landed at home."""
    v, link, plan = vehicle_link
    items, home = link.import_plan(plan)
    rep = fly_mission(link, items, home=home, flight_timeout=60)
    assert rep.upload.verified and rep.upload.warnings == []
    assert rep.outcome == "landed"
    assert rep.reached == list(range(len(items))) and rep.in_order
    assert rep.landing_offset_m < 0.1
    assert [s for s, _ in v.reached_log] == list(range(len(items)))
    assert rep.vehicle_flight_time_s is not None and rep.vehicle_flight_time_s > 0
    assert compare_items(items, link.download()) == []


@pytest.mark.parametrize("vehicle_link", [1], indirect=True)
def test_yaw_mode_warning_and_set(vehicle_link):
    """MIS_YAWMODE = 1 gives a warning naming --set-yaw-mode; with it the parameter becomes 0."""
    v, link, plan = vehicle_link
    items, home = link.import_plan(plan)
    rep = upload_mission(link, items)
    assert rep.yaw_mode == 1 and any("--set-yaw-mode" in w for w in rep.warnings)
    rep = upload_mission(link, items, set_yaw_mode=True)
    assert rep.yaw_mode == 0 and rep.yaw_mode_set and rep.warnings == []
    assert v.px4_params["MIS_YAWMODE"][0] == 0


def test_second_upload_while_flying(vehicle_link, tmp_path):
    """A new mission uploaded during a flight is accepted whole, replaces the old one, and is flown to the end."""
    v, link, plan = vehicle_link
    items, home = link.import_plan(plan)
    upload_mission(link, items)
    v.speedup = 2.0  # slow enough to upload mid-flight
    done = {}
    th = threading.Thread(target=lambda: done.update(r=link.fly(len(items), home=home, timeout=60)), daemon=True)
    th.start()
    assert wait_until(lambda: v.current >= 3, 30)
    second = list(items)
    second[3].param4 = 45.0  # a different yaw at a waypoint not yet reached: the vehicle's copy must show it
    second[4].param4 = 135.0
    v.speedup = 20.0
    link.upload(second)
    assert compare_items(second, link.download()) == []
    th.join(60)
    assert done["r"].outcome == "landed"
    seqs = [s for s, _ in v.reached_log]
    assert seqs[-1] == len(items) - 1 and seqs == sorted(seqs)


def test_no_vehicle_is_a_clear_timeout():
    """Nothing answers on the port (a socket the test holds): LinkError naming the wait, not a hang."""
    sock, port = quiet_port()
    with sock, pytest.raises(LinkError, match=r"no MAVLink autopilot heard within 1.5 s"):
        VehicleLink(f"udpout://127.0.0.1:{port}", timeout=1.5).open()


def test_vehicle_that_never_answers_the_mission_protocol(tmp_path):
    """A heartbeat-only vehicle: the upload fails with a clear LinkError within a bounded time."""
    from pymavlink.dialects.v20 import common as mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    stop = threading.Event()
    sock, port = quiet_port()  # the "vehicle": bound first, answers whoever talks to it with heartbeats only
    sock.settimeout(0.2)
    peer = []

    def beat():
        while not stop.is_set():
            try:
                peer[:] = [sock.recvfrom(65535)[1]]
            except TimeoutError:
                pass
            if peer:
                msg = mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 3)
                sock.sendto(msg.pack(mav), peer[0])

    th = threading.Thread(target=beat, daemon=True)
    th.start()
    try:
        with VehicleLink(f"udpout://127.0.0.1:{port}", timeout=3) as link:
            items, _ = link.import_plan(write_small_plan(tmp_path))
            with pytest.raises(LinkError, match="mission upload"):
                link.upload(items, timeout=8)
    finally:
        stop.set()
        th.join(2)
        sock.close()


def test_flying_into_an_obstacle_is_a_crash(tmp_path):
    """With a scene, a leg through an obstacle ends in a crash: STATUSTEXT naming it, vehicle disarmed."""
    from missionplan.scene import parse_scene

    scene = parse_scene({
        "missionplan": 1, "origin": {"lat": HOME[0], "lon": HOME[1], "alt": HOME[2]}, "start": [0.0, 0.0, 0.0],
        "obstacles": [{"name": "wall", "box": {"min": [-2.0, 3.0, 0.0], "max": [2.0, 5.0, 10.0]}}],
        "inspection_points": [[6.0, 8.0, 5.0]],
    })
    v, stop, url = listening_vehicle(home=None, scene=scene, speedup=20)
    try:
        with VehicleLink(url, timeout=8) as link:
            items, home = link.import_plan(write_small_plan(tmp_path))
            upload_mission(link, items)
            rep = link.fly(len(items), home=home, timeout=60)
    finally:
        stop.set()
        v._thread.join(5)
    assert rep.outcome == "crashed"
    assert any("crash: hit wall" in t for t in rep.statustext)
    assert v.crashed and not v.armed
    assert 2.9 <= v.position[1] <= 5.1  # stopped where it hit
