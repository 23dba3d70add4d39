"""MAVSDK edge: raw items, the Mission plugin's items, RTL off."""

from __future__ import annotations

import math

import pytest

from missionplan.export import mission_items
from missionplan.export.mavsdk import (
    disable_return_to_launch,
    mavsdk_mission_items,
    mavsdk_mission_plan,
    mavsdk_mission_raw_items,
    mavsdk_system,
)


def test_raw_items_are_mission_item_int(camera_mission):
    """seq from 0, current on the first, int 1e-7 degrees, mission_type 0."""
    raw = mavsdk_mission_raw_items(camera_mission)
    ours = mission_items(camera_mission)
    assert [r.seq for r in raw] == list(range(len(ours)))
    assert [r.current for r in raw] == [1] + [0] * (len(ours) - 1)
    assert all(r.mission_type == 0 and r.autocontinue == 1 for r in raw)
    for r, o in zip(raw, ours):
        assert isinstance(r.x, int) and isinstance(r.y, int)
        if o.positional:
            assert abs(r.x * 1e-7 - o.x) <= 0.5e-7 and abs(r.y * 1e-7 - o.y) <= 0.5e-7


def test_mission_plugin_items(camera_mission):
    """Take-off, one item per waypoint with yaw and fly-through flags, landing; all keyword-built."""
    from mavsdk.plugins.mission import MissionItem

    items = mavsdk_mission_items(camera_mission)
    m = camera_mission
    assert len(items) == len(m) + 2
    assert items[0].vehicle_action == MissionItem.VehicleAction.TAKEOFF
    assert items[0].relative_altitude_m == m.takeoff_height
    assert items[-1].vehicle_action == MissionItem.VehicleAction.LAND
    assert items[-1].relative_altitude_m == 0.0
    assert (items[0].latitude_deg, items[0].longitude_deg) == (items[-1].latitude_deg, items[-1].longitude_deg)
    wps = items[1:-1]
    assert [w.yaw_deg for w in wps] == list(m.yaw)
    assert [w.is_fly_through for w in wps] == [not s for s in m.stop]
    assert [w.acceptance_radius_m for w in wps] == list(m.acceptance)
    for w, s, h, p in zip(wps, m.stop, m.hold, m.gimbal_pitch):
        if s:
            assert w.loiter_time_s == h and w.gimbal_pitch_deg == p
            assert w.camera_action == MissionItem.CameraAction.TAKE_PHOTO
        else:
            assert math.isnan(w.loiter_time_s) and math.isnan(w.gimbal_pitch_deg)
            assert w.camera_action == MissionItem.CameraAction.NONE
    assert len(mavsdk_mission_plan(m).mission_items) == len(items)


def test_return_to_launch_switched_off():
    """disable_return_to_launch really turns the plugin's RTL flag off."""
    from mavsdk.plugins.mission import Mission

    with mavsdk_system() as system:
        plugin = Mission(system)
        plugin.set_return_to_launch_after_mission(True)
        assert plugin.get_return_to_launch_after_mission() is True
        disable_return_to_launch(plugin)
        assert plugin.get_return_to_launch_after_mission() is False
        plugin.destroy()


def test_no_origin(build_mission):
    from missionplan.errors import ExportError

    with pytest.raises(ExportError, match="origin"):
        mavsdk_mission_raw_items(build_mission(origin=None))
    with pytest.raises(ExportError, match="origin"):
        mavsdk_mission_items(build_mission(origin=None))
