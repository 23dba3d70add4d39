"""DJI WPML .kmz: read back with xml.etree against DJI's element names, and with djikmz (PyPI).

The reference table below is DJI's published list of required children
(Cloud API, "DJI WPML": template.kml, waylines.wpml, common elements), written
out here by hand, not taken from the exporter. Values are compared with the
.plan of the same mission (parsed as plain JSON).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import re
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from typer.testing import CliRunner

from missionplan.cli import app
from missionplan.errors import ExportError
from missionplan.export import write_qgc_plan
from missionplan.export.dji_limits import DjiLimits
from missionplan.export.dji_wpml import dji_kmz_bytes, write_dji_kmz

KML = "{http://www.opengis.net/kml/2.2}"
WPML_URI = "http://www.dji.com/wpmz/1.0.6"
W = "{" + WPML_URI + "}"

MISSION_CONFIG = ("flyToWaylineMode", "finishAction", "exitOnRCLost", "takeOffSecurityHeight",
                  "globalTransitionalSpeed", "droneInfo", "payloadInfo")
REQUIRED = {  # element -> required wpml children
    "missionConfig": MISSION_CONFIG,
    "droneInfo": ("droneEnumValue", "droneSubEnumValue"),
    "payloadInfo": ("payloadEnumValue", "payloadPositionIndex"),
    "waypointHeadingParam": ("waypointHeadingMode", "waypointHeadingAngle", "waypointHeadingPathMode"),
    "waypointTurnParam": ("waypointTurnMode",),
    "actionGroup": ("actionGroupId", "actionGroupStartIndex", "actionGroupEndIndex", "actionGroupMode",
                    "actionTrigger", "action"),
    "actionTrigger": ("actionTriggerType",),
    "action": ("actionId", "actionActuatorFunc", "actionActuatorFuncParam"),
}
FOLDER = {
    "template": ("templateType", "templateId", "waylineCoordinateSysParam", "autoFlightSpeed",
                 "globalWaypointHeadingParam", "globalWaypointTurnMode", "gimbalPitchMode"),
    "waylines": ("templateId", "executeHeightMode", "waylineId", "autoFlightSpeed"),
}
PLACEMARK = {
    "template": ("index", "height", "ellipsoidHeight", "useGlobalHeight", "useGlobalSpeed", "waypointSpeed",
                 "useGlobalHeadingParam", "waypointHeadingParam", "useGlobalTurnParam", "waypointTurnParam"),
    "waylines": ("index", "executeHeight", "waypointSpeed", "waypointHeadingParam", "waypointTurnParam"),
}
ACTION_PARAMS = {
    "rotateYaw": ("aircraftHeading", "aircraftPathMode"),
    "gimbalRotate": ("gimbalRotateMode", "gimbalPitchRotateEnable", "gimbalPitchRotateAngle",
                     "gimbalRollRotateEnable", "gimbalYawRotateEnable", "gimbalRotateTimeEnable",
                     "payloadPositionIndex"),
    "hover": ("hoverTime",),
    "takePhoto": ("payloadPositionIndex", "fileSuffix", "useGlobalPayloadLensIndex"),
}


def missing_required(root, kind: str) -> list[str]:
    """Every required element absent from a parsed template.kml / waylines.wpml, as 'parent/child'."""
    out = []
    doc = root.find(f"{KML}Document")
    if doc is None or root.tag != f"{KML}kml":
        return ["kml/Document"]
    if doc.find(f"{W}missionConfig") is None:
        out.append("Document/missionConfig")
    for el in doc.iter():
        name = el.tag.replace(W, "").replace(KML, "")
        for child in REQUIRED.get(name, ()):
            if el.find(f"{W}{child}") is None:
                out.append(f"{name}/{child}")
        if name == "actionActuatorFuncParam":
            continue
        if name == "action":
            func = el.findtext(f"{W}actionActuatorFunc")
            param = el.find(f"{W}actionActuatorFuncParam")
            for child in ACTION_PARAMS.get(func, ()):
                if param is None or param.find(f"{W}{child}") is None:
                    out.append(f"{func}/{child}")
    folders = doc.findall(f"{KML}Folder")
    if not folders:
        out.append("Document/Folder")
    for f in folders:
        out += [f"Folder/{c}" for c in FOLDER[kind] if f.find(f"{W}{c}") is None]
        pms = f.findall(f"{KML}Placemark")
        if not pms:
            out.append("Folder/Placemark")
        for pm in pms:
            if pm.find(f"{KML}Point/{KML}coordinates") is None:
                out.append("Placemark/Point/coordinates")
            out += [f"Placemark/{c}" for c in PLACEMARK[kind] if pm.find(f"{W}{c}") is None]
    return out


def read_kmz(data: bytes):
    z = zipfile.ZipFile(io.BytesIO(data))
    return {n: ET.fromstring(z.read(n)) for n in z.namelist()}, z


def waylines_rows(root):
    """Per Placemark: lon, lat, height, heading, [(func, params dict)] in order."""
    rows = []
    for pm in root.iter(f"{KML}Placemark"):
        lon, lat = (float(v) for v in pm.findtext(f"{KML}Point/{KML}coordinates").split(","))
        acts = []
        for a in pm.iter(f"{W}action"):
            params = {c.tag.replace(W, ""): c.text for c in a.find(f"{W}actionActuatorFuncParam")}
            acts.append((a.findtext(f"{W}actionActuatorFunc"), params))
        rows.append(dict(lon=lon, lat=lat, height=float(pm.findtext(f"{W}executeHeight")),
                         speed=float(pm.findtext(f"{W}waypointSpeed")),
                         heading=float(pm.findtext(f"{W}waypointHeadingParam/{W}waypointHeadingAngle")),
                         actions=acts))
    return rows


def _angle(a, b):
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.fixture(scope="module")
def gas_station(tmp_path_factory):
    """The gas station with camera on and a hold: every stop action, and its .plan beside the .kmz."""
    from missionplan.mission import from_plan
    from missionplan.planning import plan
    from missionplan.scene import Camera, load_scene

    sc = load_scene("missions/gas_station.yaml")
    sc = dataclasses.replace(sc, camera=Camera(trigger=True, gimbal_pitch=None),
                             vehicle=dataclasses.replace(sc.vehicle, hold_time=2.0))
    m = from_plan(plan(sc))
    d = tmp_path_factory.mktemp("dji")
    write_qgc_plan(m, d / "g.plan")
    data, figures = dji_kmz_bytes(m, drone="M30T", scene=sc)
    return m, sc, json.loads((d / "g.plan").read_text()), data, figures


def test_zip_holds_the_two_wpmz_files_in_the_published_namespace(gas_station):
    *_, data, _ = gas_station
    files, z = read_kmz(data)
    assert sorted(files) == ["wpmz/template.kml", "wpmz/waylines.wpml"]
    for name, root in files.items():
        assert WPML_URI.encode() in z.read(name)
        assert missing_required(root, "template" if name.endswith(".kml") else "waylines") == []


def test_the_validator_fails_on_a_missing_required_element(gas_station):
    *_, data, _ = gas_station
    files, _ = read_kmz(data)
    root = files["wpmz/waylines.wpml"]
    pm = next(root.iter(f"{KML}Placemark"))
    pm.remove(pm.find(f"{W}executeHeight"))
    group = next(root.iter(f"{W}actionGroup"))
    group.remove(group.find(f"{W}actionTrigger"))
    cfg = root.find(f"{KML}Document/{W}missionConfig")
    cfg.remove(cfg.find(f"{W}takeOffSecurityHeight"))
    assert set(missing_required(root, "waylines")) == {
        "Placemark/executeHeight", "actionGroup/actionTrigger", "missionConfig/takeOffSecurityHeight"}


def test_positions_heights_headings_pitches_match_the_plan(gas_station):
    m, _, plan, data, _ = gas_station
    files, _ = read_kmz(data)
    rows = waylines_rows(files["wpmz/waylines.wpml"])
    items = plan["mission"]["items"]
    nav = [it for it in items if it["command"] in (22, 16)]  # take-off, then every waypoint
    assert len(rows) == len(nav) == len(m) + 1
    for row, it in zip(rows, nav):
        lat, lon, alt = it["params"][4:7]
        assert abs(row["lat"] - lat) < 1e-7 and abs(row["lon"] - lon) < 1e-7
        assert abs(row["height"] - alt) < 0.01
        assert _angle(row["heading"], it["params"][3]) < 0.5
    pitches = [it["params"][0] for it in items if it["command"] == 1000]
    got = [float(p["gimbalPitchRotateAngle"]) for r in rows for f, p in r["actions"] if f == "gimbalRotate"]
    assert len(got) == len(pitches) == int(m.stop.sum()) and np.allclose(got, pitches, atol=0.5)


def test_each_stop_turns_aims_hovers_then_shoots_and_transit_does_nothing(gas_station):
    m, _, _, data, _ = gas_station
    rows = waylines_rows(read_kmz(data)[0]["wpmz/waylines.wpml"])
    for row, stop, yaw, hold in zip(rows[1:], m.stop, m.yaw, m.hold):
        if not stop:
            assert row["actions"] == []
            continue
        funcs = [f for f, _ in row["actions"]]
        assert funcs == ["rotateYaw", "gimbalRotate", "hover", "takePhoto"]
        assert _angle(float(row["actions"][0][1]["aircraftHeading"]), yaw) < 0.5
        assert float(row["actions"][2][1]["hoverTime"]) == pytest.approx(hold)


def test_finishes_by_landing_above_start_and_declares_the_drone(gas_station):
    m, _, plan, data, figures = gas_station
    root = read_kmz(data)[0]["wpmz/waylines.wpml"]
    cfg = root.find(f"{KML}Document/{W}missionConfig")
    assert cfg.findtext(f"{W}finishAction") == "autoLand"
    assert (cfg.findtext(f"{W}droneInfo/{W}droneEnumValue"), cfg.findtext(f"{W}droneInfo/{W}droneSubEnumValue"),
            cfg.findtext(f"{W}payloadInfo/{W}payloadEnumValue")) == ("67", "1", "53")
    assert float(cfg.findtext(f"{W}takeOffSecurityHeight")) == figures["takeoff_security_height"] >= 2.0
    last = waylines_rows(root)[-1]
    land = plan["mission"]["items"][-1]
    assert land["command"] == 21 and abs(last["lat"] - land["params"][4]) < 1e-7
    assert abs(last["lon"] - land["params"][5]) < 1e-7


def _djikmz_kml(text: str):
    """djikmz 0.1.0's reader, on template.kml less three elements its model lacks (it raises KeyError on them)."""
    kml = pytest.importorskip("djikmz.model.kml", reason="djikmz (test extra) not installed").KML
    for tag in ("caliFlightEnable", "gimbalPitchMode"):
        text = re.sub(rf"\s*<wpml:{tag}>.*?</wpml:{tag}>", "", text)
    text = re.sub(r"\s*<wpml:payloadParam>.*?</wpml:payloadParam>", "", text, flags=re.S)
    with contextlib.redirect_stdout(io.StringIO()):  # its from_dict prints what it parsed
        return kml.from_xml(text)


def test_djikmz_reads_the_template_back(gas_station):
    m, _, plan, data, _ = gas_station
    _, z = read_kmz(data)
    k = _djikmz_kml(z.read("wpmz/template.kml").decode())
    nav = [it for it in plan["mission"]["items"] if it["command"] in (22, 16)]
    assert len(k.waypoints) == len(nav)
    for wp, it in zip(k.waypoints, nav):
        assert abs(wp.latitude - it["params"][4]) < 1e-7 and abs(wp.longitude - it["params"][5]) < 1e-7
        assert abs(wp.height - it["params"][6]) < 0.01
        assert _angle(wp.heading_param.waypoint_heading_angle, it["params"][3]) < 0.5
    stops = [wp for wp in k.waypoints if wp.action_group is not None]
    assert len(stops) == int(m.stop.sum())
    assert {type(a).__name__ for a in stops[0].action_group.actions} >= {"RotateYawAction", "HoverAction"}


def test_same_mission_same_bytes(build_mission):
    m = build_mission(gimbal=True)
    assert dji_kmz_bytes(m, drone="M3E")[0] == dji_kmz_bytes(m, drone="M3E")[0]


@pytest.mark.parametrize("change, limit", [
    (dict(speed=16.0), "waypoint speed range"),
    (dict(positions=np.array([[12.0, 1.0, 4.0], [14.0, 3.0, 600.0], [12.0, 3.0, 6.0], [10.0, -1.0, 3.0]])),
     "height"),
    (dict(takeoff_height=1600.0), "takeOffSecurityHeight maximum"),
])
def test_limits_are_refused_by_name(change, limit, mission):
    m = dataclasses.replace(mission, **change)
    with pytest.raises(ExportError, match=limit):
        dji_kmz_bytes(m)


def test_waypoint_count_limit_is_named(mission):
    with pytest.raises(ExportError, match="wayline limit of 4"):
        dji_kmz_bytes(mission, limits=DjiLimits(max_waypoints=4))


def test_low_takeoff_needs_a_scene_to_check_the_higher_climb(tmp_path, mission):
    m = dataclasses.replace(mission, takeoff_height=1.0)
    with pytest.raises(ExportError, match="takeOffSecurityHeight minimum 2"):
        write_dji_kmz(m, tmp_path / "x.kmz")
    assert not (tmp_path / "x.kmz").exists()


runner = CliRunner()


def test_cli_refuses_unknown_drone_and_a_scene_without_origin(tmp_path):
    out = tmp_path / "x.kmz"
    r = runner.invoke(app, ["build", "tests/data/scenes/tiny.yaml", "-o", str(out), "--dji-drone", "M4"])
    assert r.exit_code == 2 and "M30, M30T, M3E, M3T, M350, M300" in r.stderr and not out.exists()
    text = open("tests/data/scenes/tiny.yaml").read()
    no_origin = tmp_path / "no-origin.yaml"
    no_origin.write_text(re.sub(r"^origin:.*\n", "", text, flags=re.M))
    r = runner.invoke(app, ["build", str(no_origin), "-o", str(out)])
    assert r.exit_code == 2 and "origin" in r.stderr and not out.exists()
    assert list(tmp_path.iterdir()) == [no_origin]


def test_cli_writes_a_kmz_for_each_drone(tmp_path):
    for drone in ("m30", "M3T", "M350"):
        out = tmp_path / f"{drone}.kmz"
        r = runner.invoke(app, ["build", "tests/data/scenes/tiny.yaml", "-o", str(out), "--dji-drone", drone])
        assert r.exit_code == 0, r.stderr
        assert zipfile.ZipFile(out).namelist() == ["wpmz/template.kml", "wpmz/waylines.wpml"]
    assert math.isfinite(out.stat().st_size)


def test_sorties_are_written_as_one_kmz_each(tmp_path):
    text = open("tests/data/scenes/tiny.yaml").read()
    scene = tmp_path / "short.yaml"
    scene.write_text(text.replace("vehicle:\n", "vehicle:\n  max_flight_time: 28\n", 1))
    r = runner.invoke(app, ["build", str(scene), "-o", str(tmp_path / "s.kmz"), "--json"])
    assert r.exit_code == 0, r.stderr
    files = sorted(p.name for p in tmp_path.glob("s-*.kmz"))
    assert len(files) >= 2 and not (tmp_path / "s.kmz").exists()
    for name in files:
        files_, _ = read_kmz((tmp_path / name).read_bytes())
        assert missing_required(files_["wpmz/waylines.wpml"], "waylines") == []
