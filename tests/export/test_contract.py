"""Contract tests over every exporter, each read back through a third-party parser.

Every family member gives (home, items) as plain tuples
``(command, frame, p1, p2, p3, p4, x, y, z)`` with x, y in degrees for
positional frames, so one set of assertions covers them all.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink import mavwp

from missionplan.export import home_position, mission_items, write_qgc_plan, write_qgc_wpl
from missionplan.export.mavsdk import mavsdk_import_plan, mavsdk_import_wpl, mavsdk_mission_raw_items
from missionplan.geometry.geodesy import geodetic_to_enu_at_height

POSITIONAL = (0, 3, 5, 6)


def _from_mavsdk(it):
    pos = it.frame in POSITIONAL
    scale = 1e-7 if pos else 1.0
    return (it.command, it.frame, it.param1, it.param2, it.param3, it.param4, it.x * scale, it.y * scale, it.z)


def _ours(m):
    return [(i.command, i.frame, *i.params, i.x, i.y, i.z) for i in mission_items(m)]


def via_mavsdk_plan(m, tmp_path):
    path = write_qgc_plan(m, tmp_path / "m.plan")
    return home_position(m), [_from_mavsdk(it) for it in mavsdk_import_plan(path)]


def via_mavsdk_wpl(m, tmp_path):
    path = write_qgc_wpl(m, tmp_path / "m.waypoints")
    items = [_from_mavsdk(it) for it in mavsdk_import_wpl(path)]
    home = items[0]
    assert home[:2] == (16, 0)
    return (home[6], home[7], home[8]), items[1:]


def via_pymavlink_wpl(m, tmp_path):
    path = write_qgc_wpl(m, tmp_path / "m.waypoints")
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(path))
    wps = [loader.wp(i) for i in range(n)]
    items = [(w.command, w.frame, w.param1, w.param2, w.param3, w.param4, w.x, w.y, w.z) for w in wps]
    return (wps[0].x, wps[0].y, wps[0].z), items[1:]


def via_mavsdk_raw_items(m, tmp_path):
    return home_position(m), [_from_mavsdk(it) for it in mavsdk_mission_raw_items(m)]


EXPORTERS = [via_mavsdk_plan, via_mavsdk_wpl, via_pymavlink_wpl, via_mavsdk_raw_items]
MISSIONS = ["mission", "camera_mission", "mount_mission"]


@pytest.fixture(params=MISSIONS)
def any_mission(request):
    return request.getfixturevalue(request.param)


@pytest.mark.parametrize("export", EXPORTERS, ids=lambda f: f.__name__)
def test_home_is_start(export, any_mission, tmp_path):
    """Home (plannedHomePosition / item 0) is `start` in WGS84, altitude AMSL."""
    home, _ = export(any_mission, tmp_path)
    back = geodetic_to_enu_at_height([home[0]], [home[1]], [0.0], any_mission.origin)[0]
    assert np.allclose(back[:2], any_mission.start[:2], atol=0.012)  # 1e-7 deg quantisation at most
    assert home[2] == pytest.approx(any_mission.origin.alt + any_mission.start[2], abs=1e-3)


@pytest.mark.parametrize("export", EXPORTERS, ids=lambda f: f.__name__)
def test_items_match_ours(export, any_mission, tmp_path):
    """The parser's items equal `mission_items`: x, y within 1e-7 deg, z within 1 mm, params within float32."""
    _, got = export(any_mission, tmp_path)
    want = _ours(any_mission)
    assert len(got) == len(want)
    for k, (g, w) in enumerate(zip(got, want)):
        assert g[:2] == w[:2], f"item {k}: command/frame {g[:2]} != {w[:2]}"
        for a, b in zip(g[2:6], w[2:6]):
            if math.isnan(b):  # a NaN param (no yaw preference) must stay NaN
                assert math.isnan(a), f"item {k}: {a} for NaN"
            else:
                assert a == pytest.approx(b, rel=1e-6, abs=1e-6), f"item {k}"
        tol_xy = 1e-7 if w[1] in POSITIONAL else 0.0
        assert abs(g[6] - w[6]) <= tol_xy and abs(g[7] - w[7]) <= tol_xy, f"item {k}: x/y"
        assert abs(g[8] - w[8]) <= 1e-3, f"item {k}: z"


@pytest.mark.parametrize("export", EXPORTERS, ids=lambda f: f.__name__)
def test_layout_contract(export, any_mission, tmp_path):
    """Take-off and landing at start, frame 3 positional, DO_* frame 2, yaw in param4, no RTL."""
    m = any_mission
    home, items = export(m, tmp_path)
    commands = [it[0] for it in items]
    assert 20 not in commands
    assert commands[0] == 22 and commands[-1] == 21
    assert commands.count(16) == len(m)
    for it in items:
        if it[0] in (16, 21, 22):
            assert it[1] == 3
        else:
            assert it[0] in (178, 205, 1000, 2000) and it[1] == 2
    takeoff, land = items[0], items[-1]
    for it in (takeoff, land):
        assert abs(it[6] - home[0]) <= 1e-7 and abs(it[7] - home[1]) <= 1e-7
    assert takeoff[8] == pytest.approx(m.takeoff_height)
    assert land[8] == 0.0
    assert takeoff[5] == pytest.approx(m.yaw[0]) and land[5] == pytest.approx(m.yaw[-1])
    wps = [it for it in items if it[0] == 16]
    assert [w[5] for w in wps] == pytest.approx(list(m.yaw), abs=1e-4)
    assert [w[2] for w in wps] == pytest.approx([h if s else 0.0 for h, s in zip(m.hold, m.stop)])
    assert [w[3] for w in wps] == pytest.approx(list(m.acceptance))
    assert [w[8] for w in wps] == pytest.approx(list(m.positions[:, 2] - m.start[2]), abs=1e-3)
    speed = [it for it in items if it[0] == 178]
    assert len(speed) == 1 and speed[0][2:6] == pytest.approx((1.0, m.speed, -1.0, 0.0))


def test_camera_items_placement(camera_mission):
    """Gimbal pitch before each stop, one photo after it, numbered from 1; nothing at pass-throughs."""
    cmds = [(i.command, i.params) for i in mission_items(camera_mission)]
    seq = [c for c, _ in cmds]
    assert seq == [22, 178, 1000, 16, 2000, 16, 1000, 16, 2000, 16, 21]
    gimbal = [p for c, p in cmds if c == 1000]
    assert [g[0] for g in gimbal] == [-30.0, -90.0]
    photos = [p for c, p in cmds if c == 2000]
    assert [p[2] for p in photos] == [1.0, 1.0] and [p[3] for p in photos] == [1.0, 2.0]


def test_mount_protocol(mount_mission):
    """camera.protocol 'mount' gives DO_MOUNT_CONTROL (pitch in p1, MAVLink targeting mode in p7); no photos."""
    items = mission_items(mount_mission)
    mounts = [i for i in items if i.command == 205]
    assert [i.params[0] for i in mounts] == [-30.0, -90.0]
    assert all(i.z == 2 and i.frame == 2 for i in mounts)
    assert not any(i.command in (1000, 2000) for i in items)
