"""The .plan writer and reader: QGC's format, determinism, atomic writes, clear errors."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from missionplan.errors import ExportError, MissionFileError
from missionplan.export import (
    home_position,
    load_flight_plan,
    mission_items,
    qgc_plan_dict,
    qgc_plan_text,
    read_qgc_plan,
    waypoints_from_items,
    write_qgc_plan,
)
from missionplan.export.mavsdk import mavsdk_import_plan, mavsdk_import_plan_text, mavsdk_system


def test_top_level_is_qgc_format(mission):
    """The keys and constants QGroundControl requires, with geoFence and rallyPoints present."""
    d = qgc_plan_dict(mission)
    assert list(d) == ["fileType", "geoFence", "groundStation", "mission", "rallyPoints", "version"]
    assert (d["fileType"], d["version"], d["groundStation"]) == ("Plan", 1, "QGroundControl")
    assert d["geoFence"] == {"circles": [], "polygons": [], "version": 2}
    assert d["rallyPoints"] == {"points": [], "version": 2}
    m = d["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"], m["globalPlanAltitudeMode"]) == (2, 12, 2, 1)
    assert m["cruiseSpeed"] == m["hoverSpeed"] == mission.speed
    assert m["plannedHomePosition"] == list(home_position(mission))
    assert qgc_plan_dict(mission, firmware="ardupilot")["mission"]["firmwareType"] == 3


def test_simple_items(camera_mission):
    """SimpleItems with doJumpId 1..n, 7 params, altitude keys only on positional items, NaN as null."""
    items = qgc_plan_dict(camera_mission)["mission"]["items"]
    assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))
    for it in items:
        assert it["type"] == "SimpleItem" and it["autoContinue"] is True and len(it["params"]) == 7
        if it["frame"] == 3:
            assert it["AltitudeMode"] == 1 and it["AMSLAltAboveTerrain"] is None
            assert it["Altitude"] == it["params"][6]
        else:
            assert "Altitude" not in it and "AltitudeMode" not in it and "AMSLAltAboveTerrain" not in it
    gimbal = [it for it in items if it["command"] == 1000]
    assert gimbal and all(it["params"][2] is None and it["params"][3] is None for it in gimbal)
    text = qgc_plan_text(camera_mission)
    assert "NaN" not in text and "null" in text


def test_same_mission_same_bytes(camera_mission, build_mission, tmp_path):
    """Two writes of equal missions (built separately) give identical bytes."""
    a = write_qgc_plan(camera_mission, tmp_path / "a.plan").read_bytes()
    other = build_mission(gimbal=True, camera=camera_mission.camera)
    b = write_qgc_plan(other, tmp_path / "b.plan").read_bytes()
    assert a == b and a.endswith(b"}\n") and b"\r" not in a


def test_no_origin_is_export_error(build_mission, tmp_path):
    """A geodetic export without origin names `origin` and neither writes nor replaces a file."""
    m = build_mission(origin=None)
    with pytest.raises(ExportError, match="origin"):
        write_qgc_plan(m, tmp_path / "x.plan")
    assert not (tmp_path / "x.plan").exists()
    (tmp_path / "old.plan").write_text("previous")
    with pytest.raises(ExportError, match="origin"):
        write_qgc_plan(m, tmp_path / "old.plan")
    assert (tmp_path / "old.plan").read_text() == "previous"


def test_failed_rename_keeps_old_file(mission, tmp_path, monkeypatch):
    """If the final rename fails, the old file stays and the temporary file is removed."""
    import missionplan.atomic

    out = tmp_path / "old.plan"
    out.write_text("previous")

    def refuse(src, dst):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(missionplan.atomic.os, "replace", refuse)
    with pytest.raises(ExportError, match="cannot write"):
        write_qgc_plan(mission, out)
    assert out.read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.plan"]


def test_unwritable_folder_keeps_old_file(mission, tmp_path):
    """A failed write raises ExportError and leaves the previous file and no temp file."""
    out = tmp_path / "old.plan"
    out.write_text("previous")
    os.chmod(tmp_path, 0o500)
    try:
        if os.access(tmp_path, os.W_OK):
            pytest.skip("running as a user who can write read-only folders")
        with pytest.raises(ExportError, match="cannot write"):
            write_qgc_plan(mission, out)
    finally:
        os.chmod(tmp_path, 0o700)
    assert out.read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.plan"]


def test_unwritable_system_folder(mission):
    """A folder nobody may create files in (/proc, even as root) gives ExportError."""
    if not os.path.isdir("/proc"):
        pytest.skip("no /proc here")
    with pytest.raises(ExportError, match="cannot write"):
        write_qgc_plan(mission, "/proc/m.plan")


def test_missing_folder(mission, tmp_path):
    with pytest.raises(ExportError, match="does not exist"):
        write_qgc_plan(mission, tmp_path / "nope" / "m.plan")


def test_bad_firmware(mission):
    with pytest.raises(ExportError, match="firmware"):
        qgc_plan_dict(mission, firmware="inav")


def test_fence_polygon_read_by_mavsdk(mission):
    """An inclusion polygon in QGC's form; MAVSDK's importer turns it into fence vertex items."""
    poly = [[45.478, 9.227], [45.479, 9.227], [45.479, 9.228], [45.478, 9.228]]
    d = qgc_plan_dict(mission, fence={"polygon": poly, "max_altitude": 30.0})
    assert d["geoFence"]["polygons"] == [{"inclusion": True, "polygon": poly, "version": 1}]
    from mavsdk.plugins.mission_raw import MissionRaw

    with mavsdk_system() as system:
        plugin = MissionRaw(system)
        data = plugin.import_qgroundcontrol_mission_from_string(json.dumps(d))
        plugin.destroy()
    fence = data.geofence_items
    assert [f.command for f in fence] == [5001] * 4 and [f.mission_type for f in fence] == [1] * 4
    assert [(f.x, f.y) for f in fence] == [(round(a * 1e7), round(b * 1e7)) for a, b in poly]
    with pytest.raises(ExportError, match="3 vertices"):
        qgc_plan_dict(mission, fence={"polygon": poly[:2]})


def test_read_back_exactly(camera_mission, tmp_path):
    """read_qgc_plan returns home and the very items mission_items made (NaN preserved)."""
    path = write_qgc_plan(camera_mission, tmp_path / "m.plan")
    home, items = read_qgc_plan(path)
    assert home == home_position(camera_mission)
    assert repr(items) == repr(mission_items(camera_mission))


def test_flight_plan_round_trip(mission, tmp_path):
    """waypoints_from_items recovers the local ENU mission to well under a millimetre."""
    path = write_qgc_plan(mission, tmp_path / "m.plan")
    fp = load_flight_plan(path, origin=mission.origin)
    assert np.allclose(fp.start, mission.start, atol=1e-6)
    assert np.allclose(fp.positions, mission.positions, atol=1e-6)
    assert np.allclose(fp.takeoff, mission.takeoff_point, atol=1e-6)
    assert np.allclose(fp.land, mission.start, atol=1e-6)
    assert np.array_equal(fp.yaw, mission.yaw) and np.array_equal(fp.acceptance, mission.acceptance)
    assert np.array_equal(fp.hold, np.where(mission.stop, mission.hold, 0.0))
    assert fp.speed == mission.speed and not fp.rtl and fp.unknown == () and fp.warnings == []
    # Without an origin the frame is centred on home.
    fp0 = waypoints_from_items(fp.items, fp.home)
    assert np.allclose(fp0.positions, mission.positions - mission.start, atol=1e-3)


def test_hand_edited_plan_flags_unknown_and_rtl(mission):
    """Unknown commands are kept and flagged; an RTL is reported."""
    d = qgc_plan_dict(mission)
    items = d["mission"]["items"]
    items.insert(3, {"autoContinue": True, "command": 93, "doJumpId": 99, "frame": 2,
                     "params": [5, -1, -1, -1, 0, 0, 0], "type": "SimpleItem"})
    items[-1] = {"autoContinue": True, "command": 20, "doJumpId": 100, "frame": 2,
                 "params": [0, 0, 0, 0, 0, 0, 0], "type": "SimpleItem"}
    from missionplan.export.qgc_plan import parse_qgc_plan

    home, parsed = parse_qgc_plan(d)
    fp = waypoints_from_items(parsed, home, mission.origin)
    assert fp.rtl and fp.land is None
    assert [k for k, _ in fp.unknown] == [3, len(parsed) - 1]
    assert any("RETURN_TO_LAUNCH" in w for w in fp.warnings) and any("command 93" in w for w in fp.warnings)
    assert len(fp.positions) == len(mission)


@pytest.mark.parametrize("content, match", [
    ("{not json", "not JSON"),
    ('["Plan"]', "not a QGroundControl plan"),
    ('{"fileType": "Mission", "version": 1}', "fileType"),
    ('{"fileType": "Plan", "version": 1}', "mission: missing"),
    ('{"fileType": "Plan", "version": 1, "mission": {"version": 2, "items": []}}', "plannedHomePosition"),
    ('{"fileType": "Plan", "version": 1, "mission": {"version": 2, "plannedHomePosition": [45, 9, 100],'
     ' "items": [{"type": "ComplexItem", "complexItemType": "survey"}]}}', "ComplexItem"),
    ('{"fileType": "Plan", "version": 1, "mission": {"version": 2, "plannedHomePosition": [45, 9, 100],'
     ' "items": [{"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": true}]}}', r"items\[0\]\.params"),
    ('{"fileType": "Plan", "version": 1, "mission": {"version": 2, "plannedHomePosition": [45, 9, 100],'
     ' "items": [{"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": true,'
     ' "params": [0, 0, 0, 0]}]}}', "7 values"),
])
def test_malformed_plans(tmp_path, content, match):
    """Each malformed file gives a MissionFileError naming the problem and the file."""
    path = tmp_path / "bad.plan"
    path.write_text(content)
    with pytest.raises(MissionFileError, match=match) as info:
        read_qgc_plan(path)
    assert "bad.plan" in str(info.value)


def test_mavsdk_refusal_is_mission_file_error():
    """MAVSDK's own refusal (version 0) surfaces as a MissionFileError."""
    with pytest.raises(MissionFileError, match="FAILED_TO_PARSE_QGC_PLAN"):
        mavsdk_import_plan_text('{"fileType": "Plan"}')


def test_mavsdk_reads_our_file_from_path(mission, tmp_path):
    path = write_qgc_plan(mission, tmp_path / "m.plan")
    assert [i.command for i in mavsdk_import_plan(path)] == [i.command for i in mission_items(mission)]
