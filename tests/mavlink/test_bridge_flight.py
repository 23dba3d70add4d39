"""The bridge mission (``missions/bridge.yaml``: 6 pylons, 180 inspection points, 201 mission items)
flown end to end over MAVLink, as a user runs it: ``missionplan build``, then ``missionplan sitl`` and
``missionplan upload`` / ``missionplan fly --connect`` as separate processes, with a pymavlink ground
station beside MAVSDK.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

from pymavlink.dialects.v20 import common as mavlink

from tests.mavlink.common import ROOT, VehicleProcess, cli, listening_gcs  # noqa: E402

pytestmark = pytest.mark.timeout(240)

SCENE = ROOT / "missions" / "bridge.yaml"
SPEEDUP = 100             # the ~683 s simulated flight takes ~7 s of wall clock
FLIGHT_TIME_TOL_S = 0.25  # see the test's docstring
NAV = (16, 21, 22)        # NAV_WAYPOINT, NAV_LAND, NAV_TAKEOFF: the items the simulator flies


def _recv(conn, kind, timeout, cond=lambda m: True):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = conn.recv_match(type=kind, blocking=True, timeout=0.1)
        if m is not None and cond(m):
            return m
    return None


def _pymavlink_download(conn, sysid: int, retries: int = 5, timeout: float = 1.0) -> list:
    """The vehicle's mission over the MAVLink mission protocol (MISSION_ITEM_INT), re-requesting what is lost."""
    mine = lambda m: m.target_system == sysid  # noqa: E731 - answers to this ground station only
    count = None
    for _ in range(retries):
        conn.mav.mission_request_list_send(1, 1, mavlink.MAV_MISSION_TYPE_MISSION)
        count = _recv(conn, "MISSION_COUNT", timeout, mine)
        if count is not None:
            break
    assert count is not None, "pymavlink: no MISSION_COUNT from the vehicle"
    items = []
    for seq in range(count.count):
        for _ in range(retries):
            conn.mav.mission_request_int_send(1, 1, seq, mavlink.MAV_MISSION_TYPE_MISSION)
            m = _recv(conn, "MISSION_ITEM_INT", timeout, lambda m, s=seq: mine(m) and m.seq == s)
            if m is not None:
                items.append(m)
                break
        else:
            pytest.fail(f"pymavlink: no MISSION_ITEM_INT {seq} after {retries} requests")
    conn.mav.mission_ack_send(1, 1, mavlink.MAV_MISSION_ACCEPTED, mavlink.MAV_MISSION_TYPE_MISSION)
    return items


def _same_f32(a: float, b: float) -> bool:
    """``b`` (as carried in a float32 MAVLink field) is ``a`` rounded to float32; NaN equals NaN."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return float(np.float32(a)) == b


def test_bridge_mission_over_mavlink_two_processes(tmp_path):
    """Build the bridge mission, fly it through MAVSDK against ``missionplan sitl`` and compare.

    Checks: a pymavlink client downloads exactly the .plan's items from the running vehicle (command,
    frame, autocontinue, params as float32, lat/lon within 1e-7 deg, alt within 1 cm);
    ``fly --connect`` verifies its upload round trip, sees every item reached in order, lands within
    0.5 m of the scene's ``start`` with no crash; the vehicle's own record agrees.

    Flight time: the MAVLink flight and plain ``fly --sitl`` (no MAVLink) agree within
    FLIGHT_TIME_TOL_S = 0.25 s of the ~683 s flight, item by item as well as in total; measured:
    0.02 s (682.98 s against 683.00 s). The speedup plays no part: the vehicle's times are the
    simulator's step count times its 10 ms period, whatever the wall clock does (the same 682.98 s
    at speedup 50, 100, 200). The difference is MAVLink's precision: lat/lon travel as integers of
    1e-7 deg, so the uploaded waypoints sit up to ~6.5 mm from the .plan's float64 ones (altitudes
    and params float32, far less); the same simulator flying those shifted points takes 682.98 s
    in-process too. Each of the ~180 stop-to-stop legs gains or loses a few milliseconds (about
    6 mm / 1.1 m/s, in whole 10 ms steps) with varying sign: a sum of ~180 such terms has a
    spread of about 0.08 s, so 0.25 s keeps the check tight (~3 sigma) while a re-planned bridge
    mission would still pass; a vehicle flying other waypoints, another speed or a wall-clock
    time would miss it by seconds.
    """
    plan = tmp_path / "bridge.plan"
    build = cli("build", SCENE, "-o", plan, timeout=180)
    assert build.returncode == 0, build.stderr
    plain_run = cli("fly", "--sitl", plan, "--scene", SCENE, "--json", timeout=180)
    assert plain_run.returncode == 0, plain_run.stderr
    plain = json.loads(plain_run.stdout.strip().splitlines()[-1])
    assert plain["landed"] and plain["finished"]

    from missionplan.export import read_qgc_plan
    from missionplan.scene import load_scene

    _, file_items = read_qgc_plan(plan)
    start = np.asarray(load_scene(SCENE).start, float)
    n = len(file_items)
    assert n > 150  # the bridge mission, not a toy

    gcs_sysid = 245
    gcs, gcs_port = listening_gcs(gcs_sysid, mavlink.MAV_COMP_ID_MISSIONPLANNER)
    # MAVSDK's side: the vehicle listens on a port it picks and reports; the pymavlink station holds its own
    vehicle = VehicleProcess("--scene", SCENE, "--speedup", SPEEDUP, "--out", "udpin://127.0.0.1:0",
                             "--out", f"udpout://127.0.0.1:{gcs_port}")
    try:
        (mavsdk_url,) = vehicle.listening()
        assert gcs.wait_heartbeat(timeout=30) is not None, "no heartbeat from missionplan sitl"
        # 1. MAVSDK uploads (and verifies) the mission; the independent pymavlink client downloads it.
        up = cli("upload", plan, "--connect", mavsdk_url, "--json", timeout=90)
        assert up.returncode == 0, up.stderr
        up_rep = json.loads(up.stdout.strip().splitlines()[-1])
        got = _pymavlink_download(gcs, gcs_sysid)
        # 2. fly --connect uploads again, verifies, arms, flies to the landing.
        run = cli("fly", plan, "--connect", mavsdk_url, "--json", timeout=150)
        assert run.returncode == 0, run.stderr
        rep = json.loads(run.stdout.strip().splitlines()[-1])
        flown = vehicle.result(timeout=30)  # --exit-after-landing: the vehicle's own record
    finally:
        vehicle.stop()
        gcs.close()

    # The second client gets the .plan's items.
    assert up_rep["verified"] is True and up_rep["items"] == n
    assert len(got) == n
    for k, (want, m) in enumerate(zip(file_items, got)):
        assert (m.seq, m.command, m.frame, bool(m.autocontinue)) == (k, want.command, want.frame, want.autocontinue), k
        for i, (p_want, p_got) in enumerate(zip(want.params, (m.param1, m.param2, m.param3, m.param4))):
            assert _same_f32(p_want, p_got), f"item {k} param{i + 1}: {p_got!r} for {p_want!r}"
        if want.positional:  # lat, lon as integers of 1e-7 deg
            assert abs(m.x * 1e-7 - want.x) <= 1e-7 and abs(m.y * 1e-7 - want.y) <= 1e-7, k
        else:  # e.g. DO_CHANGE_SPEED: param5, param6 as plain integers
            assert (m.x, m.y) == (round(want.x), round(want.y)), k
        assert abs(m.z - want.z) <= 0.01, k

    # fly --connect: identical round trip, every item in order, landed at start, no crash.
    assert rep["upload"]["verified"] is True and rep["upload"]["items"] == n
    assert rep["outcome"] == "landed" and rep["total"] == n
    assert rep["reached"] == list(range(n)) and rep["in_order"] is True
    assert rep["landing_offset_m"] < 0.5
    assert not any("crash" in t for t in rep["statustext"])
    # The vehicle's record: MISSION_ITEM_REACHED for every item in order, touchdown at start.
    assert flown["outcome"] == "landed"
    assert [s for s, _ in flown["reached"]] == list(range(n))
    assert float(np.hypot(*(np.asarray(flown["position"][:2]) - start[:2]))) < 0.5
    assert not any("crash" in t for t in flown["statustext"])

    # Flight time: the same as plain fly --sitl, in total and at every flown item.
    assert abs(flown["flight_time"] - plain["flight_time"]) <= FLIGHT_TIME_TOL_S
    assert abs(rep["vehicle_flight_time_s"] - plain["flight_time"]) <= FLIGHT_TIME_TOL_S  # as sent over MAVLink
    t0 = flown["reached"][-1][1] - flown["flight_time"]  # simulated time of the mission start
    nav_times = [t - t0 for s, t in flown["reached"] if file_items[s].command in NAV]
    plain_times = [t for _, t in plain["reached"]]
    assert len(nav_times) == len(plain_times) == plain["waypoints"]
    assert max(abs(a - b) for a, b in zip(nav_times, plain_times)) <= FLIGHT_TIME_TOL_S
