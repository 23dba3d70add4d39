"""The built-in vehicle behaves like an autopilot (issue 15): items in sequence, time that never
jumps, always a way down, honest mission states, and every command acknowledged.

Each test drives an in-process vehicle (the kinematic stand-in simulator) with a plain pymavlink
ground station (``tests.mavlink.test_protocol.Client``).
"""

from __future__ import annotations

import logging
import math
import os
import threading
import time

import numpy as np
import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from tests.mavlink.common import HOME, start_vehicle_thread, wait_until  # noqa: E402
from tests.mavlink.test_protocol import LAT, LON, Client, _items  # noqa: E402

pytestmark = pytest.mark.timeout(90)

A = mavlink
PX4_MISSION, PX4_LOITER, PX4_RTL, PX4_LAND = 4, 3, 5, 6


class Recorder:
    """on_event callback: every event with the vehicle's position at that moment."""

    def __init__(self):
        self.events = []
        self.vehicle = None
        self.lock = threading.Lock()

    def __call__(self, kind, data):
        pos = None if self.vehicle is None else np.asarray(self.vehicle.position, float).copy()
        with self.lock:
            self.events.append((kind, dict(data), pos))

    def reached(self, after=0):
        with self.lock:
            return [(d["seq"], d["t"], p) for k, d, p in self.events[after:] if k == "reached"]


@pytest.fixture
def rig():
    rec = Recorder()
    c = Client(wait=False)  # bound before the vehicle starts sending to it
    v, stop = start_vehicle_thread(outs=[f"udpout://127.0.0.1:{c.port}"], speedup=5, on_event=rec)
    rec.vehicle = v
    c.wait_heartbeat()
    yield v, c, rec
    c.close()
    stop.set()
    v._thread.join(5)


def _cmd(c, command, *params, timeout=3.0):
    p = list(params) + [0.0] * (7 - len(params))
    c.conn.mav.command_long_send(1, 1, command, 0, *p)
    ack = c.recv("COMMAND_ACK", timeout=timeout, cond=lambda m: m.command == command)
    assert ack is not None, f"no COMMAND_ACK for command {command}"
    return ack.result


def _mode(c, sub):
    return _cmd(c, A.MAV_CMD_DO_SET_MODE, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, sub)


def _fly(c, items):
    assert c.send_items(items).type == A.MAV_MISSION_ACCEPTED
    assert _cmd(c, A.MAV_CMD_COMPONENT_ARM_DISARM, 1) == A.MAV_RESULT_ACCEPTED
    assert _cmd(c, A.MAV_CMD_MISSION_START) == A.MAV_RESULT_ACCEPTED


def _wait_reached(c, seq, timeout=30):
    m = c.recv("MISSION_ITEM_REACHED", timeout=timeout, cond=lambda m: m.seq >= seq)
    assert m is not None, f"item {seq} never reached"
    return m


def test_home_line_as_item_zero_is_refused_as_px4_does(rig):
    """A .waypoints line 0 (home, a NAV_WAYPOINT) uploaded as item 0 before the take-off: PX4's
    feasibility check refuses the mission ("takeoff not first waypoint item"); nothing is flown."""
    v, c, rec = rig
    home = (0, 16, 1, 0.0, 0.0, 0.0, 0.0, LAT, LON, HOME[2])
    items = [home] + _items(2)
    assert c.send_items(items).type == A.MAV_MISSION_ACCEPTED
    txt = c.recv("STATUSTEXT", cond=lambda m: "takeoff" in m.text.lower())
    assert txt is not None and txt.severity <= A.MAV_SEVERITY_ERROR, "no rejection said"
    _cmd(c, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert _cmd(c, A.MAV_CMD_MISSION_START) in (A.MAV_RESULT_DENIED, A.MAV_RESULT_FAILED)
    assert _mode(c, PX4_MISSION) in (A.MAV_RESULT_DENIED, A.MAV_RESULT_FAILED)
    assert c.recv("MISSION_ITEM_REACHED", timeout=1.5) is None
    assert rec.reached() == [] and abs(v.position[2]) < 1e-9


def test_pause_keeps_simulated_time_running(rig):
    """AUTO.LOITER for 2 wall seconds, then AUTO.MISSION: time_boot_ms never decreases, advances at
    the speedup while paused, MISSION_CURRENT says PAUSED, and the items after the pause are reached
    after it in simulated time (not flown through at CPU speed)."""
    v, c, rec = rig
    items = _items(6, dlon=3000)  # ~23 m legs at 5 m/s: ~1 wall second each at speedup 5
    _fly(c, items)
    _wait_reached(c, 3)
    assert _mode(c, PX4_LOITER) == A.MAV_RESULT_ACCEPTED
    stamps, states = [], []
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        m = c.conn.recv_match(type=["ATTITUDE", "MISSION_CURRENT"], blocking=True, timeout=0.1)
        if m is None:
            continue
        if m.get_type() == "ATTITUDE":
            stamps.append((time.monotonic(), m.time_boot_ms))
        else:
            states.append(m.mission_state)
    assert A.MISSION_STATE_PAUSED in states, f"mission states while paused: {set(states)}"
    (w0, t0), (w1, t1) = stamps[0], stamps[-1]
    assert (t1 - t0) / 1000.0 == pytest.approx(5 * (w1 - w0), rel=0.25), "paused time does not run at the speedup"
    t_resume = stamps[-1][1] / 1000.0
    n_before = len(rec.reached())
    assert _mode(c, PX4_MISSION) == A.MAV_RESULT_ACCEPTED
    last = t1
    end = time.monotonic() + 30
    while time.monotonic() < end and len(rec.reached()) < len(items):
        m = c.conn.recv_match(type=["ATTITUDE", "GLOBAL_POSITION_INT"], blocking=True, timeout=0.1)
        if m is not None:
            assert m.time_boot_ms >= last, f"time_boot_ms went back from {last} to {m.time_boot_ms}"
            last = m.time_boot_ms
    after = rec.reached()[n_before:]
    assert after, "nothing reached after the resume"
    assert all(t > t_resume for _, t, _ in after), f"items after the pause reached in the past: {after[:3]}"
    assert [s for s, _, _ in rec.reached()] == list(range(len(items)))


def test_mission_state_complete_after_the_last_item(rig):
    """After the landing (the last item) MISSION_CURRENT's mission_state is COMPLETE."""
    v, c, rec = rig
    items = _items(1)
    _fly(c, items)
    _wait_reached(c, len(items) - 1)
    assert wait_until(lambda: not v.armed, 10)
    m = c.recv("MISSION_CURRENT", timeout=3, cond=lambda m: m.mission_state == A.MISSION_STATE_COMPLETE)
    assert m is not None, "no MISSION_CURRENT with mission_state COMPLETE after the landing"


def _clear_in_flight(v, c, items):
    _fly(c, items)
    _wait_reached(c, 3)
    c.conn.mav.mission_clear_all_send(1, 1, 0)
    assert c.recv("MISSION_ACK").type == A.MAV_MISSION_ACCEPTED
    time.sleep(0.3)
    assert v.armed and v.position[2] > 1.0
    assert _cmd(c, A.MAV_CMD_COMPONENT_ARM_DISARM, 0) == A.MAV_RESULT_DENIED, "disarm in the air must stay refused"


@pytest.mark.parametrize("how", ["NAV_RETURN_TO_LAUNCH", "AUTO.RTL"])
def test_return_to_launch_after_clear_in_flight(rig, how):
    """After MISSION_CLEAR_ALL in flight, RTL (command or mode) climbs to RTL_RETURN_ALT above home
    (set to 12 m here), flies home level and lands there, disarmed."""
    v, c, rec = rig
    c.conn.mav.param_set_send(1, 1, b"RTL_RETURN_ALT", 12.0, A.MAV_PARAM_TYPE_REAL32)
    assert c.recv("PARAM_VALUE", cond=lambda m: m.param_id == "RTL_RETURN_ALT") is not None
    _clear_in_flight(v, c, _items(3, dlon=3000))
    n0 = len(rec.events)
    res = _cmd(c, A.MAV_CMD_NAV_RETURN_TO_LAUNCH) if how.startswith("NAV") else _mode(c, PX4_RTL)
    assert res == A.MAV_RESULT_ACCEPTED
    top = 0.0
    end = time.monotonic() + 30
    while time.monotonic() < end and v.armed:
        top = max(top, float(v.position[2]))
        time.sleep(0.02)
    assert not v.armed, "RTL did not end landed"
    assert top >= 12.0 - 0.1, f"RTL climbed only to {top:.2f} m"
    assert np.linalg.norm(v.position[:2]) < 0.5 and abs(v.position[2]) < 0.1
    assert any(k == "landed" for k, _, _ in rec.events[n0:])


@pytest.mark.parametrize("how", ["NAV_LAND", "AUTO.LAND"])
def test_land_after_clear_in_flight(rig, how):
    """After MISSION_CLEAR_ALL in flight, LAND (command or mode) descends where the vehicle is."""
    v, c, rec = rig
    _clear_in_flight(v, c, _items(3, dlon=3000))
    here = np.asarray(v.position, float).copy()
    res = _cmd(c, A.MAV_CMD_NAV_LAND) if how.startswith("NAV") else _mode(c, PX4_LAND)
    assert res == A.MAV_RESULT_ACCEPTED
    assert wait_until(lambda: not v.armed, 20), "LAND did not end landed"
    assert np.linalg.norm(v.position[:2] - here[:2]) < 0.5 and abs(v.position[2]) < 0.1


def test_mission_started_in_the_air_flies_the_takeoff_as_a_waypoint(rig):
    """PX4: 'On copters PX4 will treat a takeoff item as a normal waypoint if already flying'. Cleared and
    re-uploaded mid-air, MISSION_START reaches item 0 at the take-off item's position, not at its altitude
    wherever the vehicle happens to be; the landed state never says TAKEOFF in the air."""
    v, c, rec = rig
    items = _items(3, dlon=3000)
    _clear_in_flight(v, c, items)
    assert c.send_items(items).type == A.MAV_MISSION_ACCEPTED
    n0 = len(rec.events)
    assert _cmd(c, A.MAV_CMD_MISSION_START) == A.MAV_RESULT_ACCEPTED
    states = []
    end = time.monotonic() + 20
    while time.monotonic() < end and not any(s == 0 for s, _, _ in rec.reached(n0)):
        m = c.conn.recv_match(type="EXTENDED_SYS_STATE", blocking=True, timeout=0.1)
        if m is not None:
            states.append(m.landed_state)
    first = [(s, p) for s, _, p in rec.reached(n0) if s == 0]
    assert first, "item 0 never reached after the in-air start"
    assert np.linalg.norm(first[0][1] - np.array([0.0, 0.0, 4.0])) < 0.6, f"item 0 reached at {first[0][1]}"
    assert A.MAV_LANDED_STATE_TAKEOFF not in states


def test_clear_all_of_type_all_is_acknowledged_with_that_type(rig):
    v, c, rec = rig
    assert c.send_items(_items(1)).type == A.MAV_MISSION_ACCEPTED
    c.conn.mav.mission_clear_all_send(1, 1, A.MAV_MISSION_TYPE_ALL)
    ack = c.recv("MISSION_ACK")
    assert ack.type == A.MAV_MISSION_ACCEPTED and ack.mission_type == A.MAV_MISSION_TYPE_ALL
    assert c.download() == []


def test_legacy_mission_request_answered_with_mission_item(rig):
    """A legacy MISSION_REQUEST gets a float MISSION_ITEM (degrees), as PX4 answers it; never an INT item."""
    v, c, rec = rig
    items = _items(1)
    assert c.send_items(items).type == A.MAV_MISSION_ACCEPTED
    for seq in range(len(items)):
        c.conn.mav.mission_request_send(1, 1, seq, 0)
        m = c.recv(["MISSION_ITEM", "MISSION_ITEM_INT"], cond=lambda m, s=seq: m.seq == s)
        assert m is not None and m.get_type() == "MISSION_ITEM", f"item {seq}: {m}"
        fr, cmd, ac, p1, p2, p3, p4, x, y, z = items[seq]
        assert (m.frame, m.command) == (fr, cmd)
        if fr == 3:
            assert m.x == pytest.approx(x * 1e-7, abs=1e-5) and m.y == pytest.approx(y * 1e-7, abs=1e-5)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 3.4e38])
def test_every_command_with_non_finite_params_is_acknowledged(rig, caplog, bad):
    """COMMAND_LONG and COMMAND_INT with a NaN / infinite / huge param in any position: a COMMAND_ACK
    (never ACCEPTED for the NaN / infinite ones of the commands that read them), never a traceback."""
    v, c, rec = rig
    assert c.send_items(_items(1)).type == A.MAV_MISSION_ACCEPTED
    caplog.set_level(logging.WARNING, logger="missionplan.sitl")
    commands = [A.MAV_CMD_COMPONENT_ARM_DISARM, A.MAV_CMD_DO_SET_MODE, A.MAV_CMD_MISSION_START,
                A.MAV_CMD_DO_SET_MISSION_CURRENT, A.MAV_CMD_REQUEST_MESSAGE, A.MAV_CMD_SET_MESSAGE_INTERVAL,
                A.MAV_CMD_NAV_LAND, A.MAV_CMD_NAV_RETURN_TO_LAUNCH, A.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES]
    for cmd in commands:
        for k in range(7):
            p = [0.0] * 7
            p[k] = bad
            res = _cmd(c, cmd, *p)
            assert res in (A.MAV_RESULT_ACCEPTED, A.MAV_RESULT_DENIED, A.MAV_RESULT_FAILED,
                           A.MAV_RESULT_UNSUPPORTED, A.MAV_RESULT_TEMPORARILY_REJECTED)
        c.conn.mav.command_int_send(1, 1, 0, cmd, 0, 0, bad, bad, bad, bad, 0, 0, bad)
        assert c.recv("COMMAND_ACK", cond=lambda m, cmd=cmd: m.command == cmd) is not None
    tracebacks = [r for r in caplog.records if r.exc_info]
    assert not tracebacks, tracebacks[0].getMessage()
    assert c.conn.wait_heartbeat(timeout=3) is not None
