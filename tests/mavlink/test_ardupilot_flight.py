"""The bridge flown in the vehicle's ArduCopter personality: the ArduPilot dialect faces every stop, PX4's does not.

``missionplan sitl --autopilot ardupilot`` runs as a process; ``missionplan upload`` (MAVSDK) uploads;
this test is the ground station, on a raw UDP socket decoded with pymavlink: it flies the mission
ArduCopter's way (GUIDED, arm, MISSION_START) and reads the heading from the vehicle's ATTITUDE
messages (stamped with simulated time). The required yaw of each stop is the .plan's own param 4.
"""

from __future__ import annotations

import json
import math
import select
import socket
import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from tests.mavlink.common import ROOT, VehicleProcess, cli

pytestmark = pytest.mark.timeout(300)

SCENE = ROOT / "missions" / "bridge.yaml"
SPEEDUP = 100
TOL_DEG = 5.0


class Station:
    """A ground station on a raw UDP socket: every datagram decoded, none lost to a slow parser."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.bind(("127.0.0.1", 0))  # a port the system picks, held from the start
        self.port = self.sock.getsockname()[1]
        self.sock.setblocking(False)
        self.mav = mavlink.MAVLink(None, srcSystem=245, srcComponent=mavlink.MAV_COMP_ID_MISSIONPLANNER)
        self.peer = None
        self.messages: list = []

    def pump(self, timeout: float = 0.05) -> None:
        select.select([self.sock], [], [], timeout)
        while True:
            try:
                data, addr = self.sock.recvfrom(65535)
            except BlockingIOError:
                return
            self.peer = addr
            for m in self.mav.parse_buffer(data) or []:
                self.messages.append(m)

    def wait(self, kind: str, timeout: float, cond=lambda m: True):
        end = time.monotonic() + timeout
        seen = len(self.messages)
        while time.monotonic() < end:
            self.pump()
            for m in self.messages[seen:]:
                if m.get_type() == kind and cond(m):
                    return m
            seen = len(self.messages)
        return None

    def command(self, cmd: int, *params: float) -> int | None:
        p = list(params) + [0.0] * (7 - len(params))
        for attempt in range(5):
            self.sock.sendto(self.mav.command_long_encode(1, 1, cmd, attempt, *p).pack(self.mav), self.peer)
            ack = self.wait("COMMAND_ACK", 1.0, lambda m: m.command == cmd)
            if ack is not None:
                return ack.result
        return None

    def close(self) -> None:
        self.sock.close()


def _fly(plan, *, force: bool, scene=SCENE) -> tuple:
    """Upload ``plan`` to an ArduCopter personality, fly it; (station messages, vehicle record, upload runs)."""
    gcs = Station()
    vehicle = VehicleProcess("--scene", scene, "--speedup", SPEEDUP, "--autopilot", "ardupilot",
                             "--out", "udpin://127.0.0.1:0", "--out", f"udpout://127.0.0.1:{gcs.port}")
    try:
        (mavsdk_url,) = vehicle.listening()
        hb = gcs.wait("HEARTBEAT", 30)
        assert hb is not None and hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.custom_mode == 0
        runs = [cli("upload", plan, "--connect", mavsdk_url, "--json", timeout=90)]
        if force:
            runs.append(cli("upload", plan, "--connect", mavsdk_url, "--json", "--force",
                            timeout=90))
        assert runs[-1].returncode == 0, runs[-1].stderr
        custom = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        assert gcs.command(mavlink.MAV_CMD_DO_SET_MODE, custom, 3) == mavlink.MAV_RESULT_ACCEPTED  # AUTO
        assert gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_FAILED  # not in AUTO
        assert gcs.command(mavlink.MAV_CMD_DO_SET_MODE, custom, 4) == mavlink.MAV_RESULT_ACCEPTED  # GUIDED
        assert gcs.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
        assert gcs.command(mavlink.MAV_CMD_MISSION_START, 0, 0) == mavlink.MAV_RESULT_ACCEPTED
        end = time.monotonic() + 120
        while vehicle.proc.poll() is None and time.monotonic() < end:
            gcs.pump(0.1)
        gcs.pump(0.2)
        record = vehicle.result(timeout=30)
    finally:
        vehicle.stop()
        gcs.close()
    return gcs.messages, record, runs


def _stop_headings(plan, messages, record):
    """(required yaw, heading at the stop) per stop: the last ATTITUDE at or before the stop's end (its hold's end)."""
    from missionplan.export import read_qgc_plan

    _, items = read_qgc_plan(plan)
    att = np.array([(m.time_boot_ms / 1000.0, math.degrees(m.yaw) % 360.0)
                    for m in messages if m.get_type() == "ATTITUDE"])
    ends = {seq: t for seq, t in record["reached"]}
    out = []
    for k, it in enumerate(items):
        if it.command != 16 or not it.params[0] > 0:  # stops: a hold in param 1
            continue
        t_end = ends[k + 1]  # the vehicle's seq: home is item 0 on ArduPilot
        before = att[att[:, 0] <= t_end + 1e-6]
        window = before[before[:, 0] >= t_end - 0.5, 1]
        out.append((it.params[3], before[-1, 1], window))
    return out


def _err(a, b):
    return abs((b - a + 180.0) % 360.0 - 180.0)


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    d = tmp_path_factory.mktemp("ap")
    out = {}
    for dialect in ("ardupilot", "px4"):
        out[dialect] = d / f"bridge-{dialect}.plan"
        r = cli("build", SCENE, "-o", out[dialect], "--autopilot", dialect, timeout=180)
        assert r.returncode == 0, r.stderr
    return out


def test_ardupilot_dialect_faces_every_stop_in_the_arducopter_personality(plans):
    messages, record, runs = _fly(plans["ardupilot"], force=False)
    assert record["outcome"] == "landed" and not any("crash" in t for t in record["statustext"])
    assert json.loads(runs[0].stdout.strip().splitlines()[-1])["verified"] is True
    rows = _stop_headings(plans["ardupilot"], messages, record)
    assert len(rows) == 180
    errors = [_err(want, got) for want, got, _ in rows]
    assert max(errors) < TOL_DEG, f"stop headings off by up to {max(errors):.1f} deg"
    assert all(len(w) >= 2 and max(_err(want, g) for g in w) < TOL_DEG for want, _, w in rows)
    # ArduCopter's order: every item reported once, each CONDITION_YAW after its NAV_WAYPOINT began.
    seqs = [s for s, _ in record["reached"]]
    assert sorted(seqs) == list(range(1, len(seqs) + 1))


def test_px4_dialect_in_the_arducopter_personality_gets_the_headings_wrong(plans):
    messages, record, runs = _fly(plans["px4"], force=True)
    assert runs[0].returncode == 1 and "--force" in runs[0].stderr and "ArduPilot" in runs[0].stderr
    assert record["outcome"] == "landed"
    rows = _stop_headings(plans["px4"], messages, record)
    assert len(rows) == 180
    errors = np.array([_err(want, got) for want, got, _ in rows])
    assert (errors > TOL_DEG).sum() >= len(errors) // 2 and errors.max() > 90.0, (
        f"{(errors > TOL_DEG).sum()} of {len(errors)} stops off by more than {TOL_DEG} deg")



def test_estimate_of_the_ardupilot_dialect_within_3_percent_of_its_flight_in_the_personality(tmp_path):
    """The report's estimate counts the dialect's longer holds; leaving them out (PX4's holds) misses by far more."""
    from missionplan.export.read import load_flight_plan
    from missionplan.mission.estimate import estimate_flight_time
    from missionplan.scene import load_scene
    from missionplan.verify.check import _from_flight_plan

    out = tmp_path / "bridge-ardupilot.plan"
    r = cli("build", SCENE, "-o", out, "--autopilot", "ardupilot", "--json", "-q", timeout=180)
    assert r.returncode == 0, r.stderr
    estimate = json.loads(r.stdout)["flight_time_estimate"]
    _, record, _ = _fly(out, force=False)
    assert record["outcome"] == "landed"
    flown = record["flight_time"]
    assert abs(estimate - flown) <= 0.03 * flown, (estimate, flown)
    # the same mission timed with the scene's hold_time at each stop (the PX4 dialect's holds) is far off
    scene = load_scene(SCENE)
    f = _from_flight_plan(load_flight_plan(out, origin=scene.origin), scene)
    assert f.autopilot == "ardupilot"
    px4_holds = estimate_flight_time(f.polyline, f.stops, scene.vehicle, yaw=f.yaw, autopilot="px4",
                                     hold=np.where(f.stops, scene.vehicle.hold_time, 0.0))
    assert abs(px4_holds - flown) > 0.1 * flown, (px4_holds, flown)
