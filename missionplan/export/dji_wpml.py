"""DJI WPML missions (.kmz): ``wpmz/template.kml`` and ``wpmz/waylines.wpml`` in a ZIP.

DJI Pilot 2 and FlightHub 2 import this format (DJI Cloud API, "DJI WPML").
Every waypoint is flown in a straight line and stopped at
(``toPointAndStopWithDiscontinuityCurvature``), so the legs are the planned
ones. Heights are relative to the take-off point. At each stop, on reaching
it: ``rotateYaw`` to the stop's absolute heading, ``gimbalRotate`` to its
pitch, ``hover`` for the hold, ``takePhoto`` when the camera triggers. The
wayline ends at the point above ``start`` and ``finishAction`` is
``autoLand``: the aircraft lands there, never returning home on its own
path. Layout and sources: ``docs/outputs.md``.
"""

from __future__ import annotations

import io
import math
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..atomic import write_atomic
from .dji_limits import DJI_LIMITS, DjiLimits, WaylinePoint, check_dji_limits, dji_drone, security_height, wayline_points

__all__ = ["WPML_NS", "KML_NS", "dji_kmz_bytes", "write_dji_kmz", "template_kml", "waylines_wpml"]

KML_NS = "http://www.opengis.net/kml/2.2"
#: The WPML version DJI publishes now (Cloud API docs, DJI Pilot 2 exports).
WPML_NS = "http://www.dji.com/wpmz/1.0.6"
ET.register_namespace("", KML_NS)
ET.register_namespace("wpml", WPML_NS)

_TURN_MODE = "toPointAndStopWithDiscontinuityCurvature"
#: ZIP entries carry this fixed time so the same mission gives the same bytes.
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def _w(parent, tag: str, text=None):
    """A ``wpml:`` child of ``parent``, with ``text`` when given."""
    el = ET.SubElement(parent, f"{{{WPML_NS}}}{tag}")
    if text is not None:
        el.text = _fmt(text)
    return el


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        text = f"{v:.6f}".rstrip("0").rstrip(".")
        return "0" if text in ("-0", "") else text
    return str(v)


def _mission_config(doc, drone, takeoff_security: float, speed: float) -> None:
    mc = _w(doc, "missionConfig")
    _w(mc, "flyToWaylineMode", "safely")
    _w(mc, "finishAction", "autoLand")
    _w(mc, "exitOnRCLost", "goContinue")
    _w(mc, "executeRCLostAction", "hover")
    _w(mc, "takeOffSecurityHeight", float(takeoff_security))
    _w(mc, "globalTransitionalSpeed", float(speed))
    info = _w(mc, "droneInfo")
    _w(info, "droneEnumValue", drone.drone_enum)
    _w(info, "droneSubEnumValue", drone.drone_sub_enum)
    payload = _w(mc, "payloadInfo")
    _w(payload, "payloadEnumValue", drone.payload_enum)
    _w(payload, "payloadPositionIndex", 0)


def _point(pm, p: WaylinePoint, index: int) -> None:
    pt = ET.SubElement(ET.SubElement(pm, f"{{{KML_NS}}}Point"), f"{{{KML_NS}}}coordinates")
    pt.text = f"{p.lon:.10f},{p.lat:.10f}"
    _w(pm, "index", index)


def _heading_param(pm, p: WaylinePoint) -> None:
    hp = _w(pm, "waypointHeadingParam")
    _w(hp, "waypointHeadingMode", "smoothTransition")
    _w(hp, "waypointHeadingAngle", p.heading)
    _w(hp, "waypointPoiPoint", "0.000000,0.000000,0.000000")
    _w(hp, "waypointHeadingAngleEnable", 1)
    _w(hp, "waypointHeadingPathMode", "followBadArc")
    _w(hp, "waypointHeadingPoiIndex", 0)
    tp = _w(pm, "waypointTurnParam")
    _w(tp, "waypointTurnMode", _TURN_MODE)
    _w(pm, "useStraightLine", 1)


def _action(group, action_id: int, func: str, params: dict) -> None:
    a = _w(group, "action")
    _w(a, "actionId", action_id)
    _w(a, "actionActuatorFunc", func)
    fp = _w(a, "actionActuatorFuncParam")
    for k, v in params.items():
        _w(fp, k, v)


def _gimbal(pitch: float) -> dict:
    return {"gimbalHeadingYawBase": "north", "gimbalRotateMode": "absoluteAngle",
            "gimbalPitchRotateEnable": 1, "gimbalPitchRotateAngle": float(pitch),
            "gimbalRollRotateEnable": 0, "gimbalRollRotateAngle": 0,
            "gimbalYawRotateEnable": 0, "gimbalYawRotateAngle": 0,
            "gimbalRotateTimeEnable": 0, "gimbalRotateTime": 0, "payloadPositionIndex": 0}


def _stop_actions(pm, p: WaylinePoint, previous_heading: float, index: int, group_id: int) -> None:
    """The action group of a stop, run in sequence on reaching it."""
    g = _w(pm, "actionGroup")
    _w(g, "actionGroupId", group_id)
    _w(g, "actionGroupStartIndex", index)
    _w(g, "actionGroupEndIndex", index)
    _w(g, "actionGroupMode", "sequence")
    _w(_w(g, "actionTrigger"), "actionTriggerType", "reachPoint")
    turn = (p.heading - previous_heading + 180.0) % 360.0 - 180.0
    actions = [("rotateYaw", {"aircraftHeading": p.heading,
                              "aircraftPathMode": "clockwise" if turn >= 0 else "counterClockwise"})]
    if math.isfinite(p.pitch):
        actions.append(("gimbalRotate", _gimbal(p.pitch)))
    if p.hold > 0:
        actions.append(("hover", {"hoverTime": float(p.hold)}))
    if p.photo:
        actions.append(("takePhoto", {"payloadPositionIndex": 0, "fileSuffix": p.name or f"wp{index}",
                                      "useGlobalPayloadLensIndex": 1}))
    for k, (func, params) in enumerate(actions):
        _action(g, k, func, params)


def _placemarks(folder, points: list[WaylinePoint], template: bool) -> None:
    group = 0
    for i, p in enumerate(points):
        pm = ET.SubElement(folder, f"{{{KML_NS}}}Placemark")
        _point(pm, p, i)
        if template:
            _w(pm, "ellipsoidHeight", round(p.ellipsoid_height, 4))
            _w(pm, "height", round(p.height, 4))
            for k in ("useGlobalHeight", "useGlobalSpeed", "useGlobalHeadingParam", "useGlobalTurnParam"):
                _w(pm, k, 0)
        else:
            _w(pm, "executeHeight", round(p.height, 4))
        _w(pm, "waypointSpeed", p.speed)
        _heading_param(pm, p)
        if template:
            _w(pm, "gimbalPitchAngle", p.pitch if math.isfinite(p.pitch) else 0.0)
        if p.stop:
            _stop_actions(pm, p, points[i - 1].heading if i else p.heading, i, group)
            group += 1


def _document():
    root = ET.Element(f"{{{KML_NS}}}kml")
    doc = ET.SubElement(root, f"{{{KML_NS}}}Document")
    return root, doc


def template_kml(points: list[WaylinePoint], drone, takeoff_security: float) -> bytes:
    """``wpmz/template.kml``: the editable route Pilot 2 shows."""
    root, doc = _document()
    _w(doc, "author", "missionplan")
    _w(doc, "createTime", 0)
    _w(doc, "updateTime", 0)
    _mission_config(doc, drone, takeoff_security, points[0].speed)
    folder = ET.SubElement(doc, f"{{{KML_NS}}}Folder")
    _w(folder, "templateType", "waypoint")
    _w(folder, "templateId", 0)
    cs = _w(folder, "waylineCoordinateSysParam")
    _w(cs, "coordinateMode", "WGS84")
    _w(cs, "heightMode", "relativeToStartPoint")
    _w(folder, "autoFlightSpeed", points[0].speed)
    _w(folder, "globalHeight", round(points[0].height, 4))
    _w(folder, "caliFlightEnable", 0)
    _w(folder, "gimbalPitchMode", "usePointSetting")
    gh = _w(folder, "globalWaypointHeadingParam")
    _w(gh, "waypointHeadingMode", "smoothTransition")
    _w(gh, "waypointHeadingAngle", points[0].heading)
    _w(gh, "waypointPoiPoint", "0.000000,0.000000,0.000000")
    _w(gh, "waypointHeadingPoiIndex", 0)
    _w(folder, "globalWaypointTurnMode", _TURN_MODE)
    _w(folder, "globalUseStraightLine", 1)
    _placemarks(folder, points, template=True)
    pp = _w(folder, "payloadParam")
    _w(pp, "payloadPositionIndex", 0)
    _w(pp, "imageFormat", drone.image_format)
    return _serialise(root)


def waylines_wpml(points: list[WaylinePoint], drone, takeoff_security: float) -> bytes:
    """``wpmz/waylines.wpml``: what the aircraft executes."""
    root, doc = _document()
    _mission_config(doc, drone, takeoff_security, points[0].speed)
    folder = ET.SubElement(doc, f"{{{KML_NS}}}Folder")
    _w(folder, "templateId", 0)
    _w(folder, "executeHeightMode", "relativeToStartPoint")
    _w(folder, "waylineId", 0)
    _w(folder, "autoFlightSpeed", points[0].speed)
    _placemarks(folder, points, template=False)
    return _serialise(root)


def _serialise(root) -> bytes:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def dji_kmz_bytes(mission, *, drone: str = "M3E", scene=None, limits: DjiLimits = DJI_LIMITS) -> tuple[bytes, dict]:
    """The KMZ of ``mission`` and the measured figures (waypoints, spacing, security height).

    Raises
    ------
    ExportError
        No ``origin``, an unknown ``drone``, or a DJI limit broken (named).
    """
    info = dji_drone(drone)
    points = wayline_points(mission)
    hs = security_height(mission, scene, limits)
    figures = check_dji_limits(points, limits)
    figures["takeoff_security_height"] = hs
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name, data in (("wpmz/template.kml", template_kml(points, info, hs)),
                           ("wpmz/waylines.wpml", waylines_wpml(points, info, hs))):
            entry = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            entry.compress_type = zipfile.ZIP_DEFLATED
            entry.external_attr = 0o644 << 16
            z.writestr(entry, data)
    return buf.getvalue(), figures


def write_dji_kmz(mission, path, **kw) -> tuple[Path, dict]:
    """Write ``mission`` as a DJI WPML .kmz, atomically; keywords go to `dji_kmz_bytes`."""
    data, figures = dji_kmz_bytes(mission, **kw)
    return write_atomic(path, data), figures
