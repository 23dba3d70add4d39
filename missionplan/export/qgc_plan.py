"""QGroundControl .plan (JSON): `qgc_plan_dict` builds it, `write_qgc_plan` writes it.

The file is what QGroundControl itself writes: ``fileType "Plan"``,
``version 1``, a mission of version 2 made of flat ``SimpleItem``s (never
ComplexItems, which MAVSDK and other tools refuse), an empty or
single-polygon ``geoFence`` and empty ``rallyPoints`` (both always present:
MAVSDK refuses a .plan without them). Items come from
`~missionplan.export.items.mission_items`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..atomic import write_atomic
from ..errors import ExportError, MissionFileError, _short
from .dialects import dialect_items
from .items import MavItem, home_position

__all__ = ["qgc_plan_dict", "qgc_plan_text", "write_qgc_plan", "read_qgc_plan", "parse_qgc_plan"]

_FIRMWARE = {"px4": 12, "ardupilot": 3}
_VEHICLE_MULTIROTOR = 2
_ALTITUDE_MODE_RELATIVE = 1


def _json_number(v: float):
    """NaN and infinities become null (QGC writes NaN as null)."""
    v = float(v)
    return v if math.isfinite(v) else None


def _simple_item(item: MavItem, jump_id: int) -> dict:
    # Keys in the order QGroundControl writes them (alphabetical).
    d: dict = {}
    if item.positional:
        d["AMSLAltAboveTerrain"] = None
        d["Altitude"] = _json_number(item.z)
        d["AltitudeMode"] = _ALTITUDE_MODE_RELATIVE if item.frame in (3, 6) else 2
    d["autoContinue"] = bool(item.autocontinue)
    d["command"] = item.command
    d["doJumpId"] = jump_id
    d["frame"] = item.frame
    d["params"] = [_json_number(p) for p in item.all_params]
    d["type"] = "SimpleItem"
    return d


def _fence_dict(fence) -> dict:
    polygons = []
    circles = []
    if fence:
        unknown = set(fence) - {"polygon", "inclusion", "max_altitude", "circles"}
        if unknown:
            raise ExportError(f"fence: unknown keys {sorted(unknown)}")
        poly = fence.get("polygon")
        if poly is not None:
            pts = [[float(p[0]), float(p[1])] for p in poly]
            if len(pts) < 3:
                raise ExportError(f"fence.polygon: at least 3 vertices needed (got {len(pts)})")
            for lat, lon in pts:
                if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
                    raise ExportError(f"fence.polygon: vertex ({lat}, {lon}) is not a WGS84 lat, lon")
            polygons.append({"inclusion": bool(fence.get("inclusion", True)), "polygon": pts, "version": 1})
        for c in fence.get("circles", ()):
            circles.append({
                "circle": {"center": [float(c["center"][0]), float(c["center"][1])], "radius": float(c["radius"])},
                "inclusion": bool(c.get("inclusion", True)),
                "version": 1,
            })
    return {"circles": circles, "polygons": polygons, "version": 2}


def qgc_plan_dict(mission, *, firmware: str = "px4", fence: dict | None = None) -> dict:
    """The .plan of ``mission`` as a JSON-ready dict (NaN already null).

    Parameters
    ----------
    mission : Mission
        Needs ``origin``.
    firmware : {"px4", "ardupilot"}
        Sets ``firmwareType`` (12 or 3) and the item layout
        (`~missionplan.export.dialects.dialect_items`).
    fence : dict, optional
        ``{"polygon": [[lat, lon], ...], "inclusion": True}`` (WGS84 degrees)
        becomes one QGC fence polygon. ``max_altitude`` is accepted but the
        .plan format has no field for it: PX4 takes it from the parameter
        ``GF_MAX_VER_DIST``. ``circles``: ``[{"center": [lat, lon], "radius": m}]``.

    Returns
    -------
    dict
        Keys in QGroundControl's order; see `write_qgc_plan`.

    Raises
    ------
    ExportError
        No ``origin``, an unknown ``firmware`` or a malformed ``fence``.
    """
    if firmware not in _FIRMWARE:
        raise ExportError(f"firmware: must be one of {sorted(_FIRMWARE)} (got {firmware!r})")
    items = dialect_items(mission, firmware)
    home = home_position(mission)
    speed = float(mission.speed)
    return {
        "fileType": "Plan",
        "geoFence": _fence_dict(fence),
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": speed,
            "firmwareType": _FIRMWARE[firmware],
            "globalPlanAltitudeMode": _ALTITUDE_MODE_RELATIVE,
            "hoverSpeed": speed,
            "items": [_simple_item(it, k + 1) for k, it in enumerate(items)],
            "plannedHomePosition": [home[0], home[1], home[2]],
            "vehicleType": _VEHICLE_MULTIROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def qgc_plan_text(mission, **kw) -> str:
    """`qgc_plan_dict` serialised: indent 4, fixed key order, LF, final newline."""
    return json.dumps(qgc_plan_dict(mission, **kw), indent=4, sort_keys=False, allow_nan=False) + "\n"


def write_qgc_plan(mission, path, **kw) -> Path:
    """Write ``mission`` as a QGroundControl .plan, atomically.

    Keyword arguments go to `qgc_plan_dict`. The same mission always gives
    the same bytes. On any error no file is written or replaced.

    Raises
    ------
    ExportError
        No ``origin``, or the path cannot be written.
    """
    return write_atomic(path, qgc_plan_text(mission, **kw))


def _fail(where: str, msg: str):
    raise MissionFileError(f"{where}: {msg}")


def parse_qgc_plan(doc, where: str = "plan") -> tuple[tuple[float, float, float], list[MavItem]]:
    """Home and items of a parsed .plan document; see `read_qgc_plan`."""
    if not isinstance(doc, dict):
        _fail(where, "not a QGroundControl plan (top level is not a JSON object)")
    if doc.get("fileType") != "Plan":
        _fail(where, f"not a QGroundControl plan (fileType is {doc.get('fileType')!r}, expected 'Plan')")
    if doc.get("version") != 1:
        _fail(where, f"version: only 1 is supported (got {doc.get('version')!r})")
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        _fail(where, "mission: missing or not an object")
    if mission.get("version") != 2:
        _fail(where, f"mission.version: only 2 is supported (got {mission.get('version')!r})")
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) == 3 and all(isinstance(v, (int, float)) for v in home)):
        _fail(where, f"mission.plannedHomePosition: [lat, lon, alt] expected (got {_short(home)})")
    home = [_finite_float(v, where, "mission.plannedHomePosition") for v in home]
    raw_items = mission.get("items")
    if not isinstance(raw_items, list):
        _fail(where, "mission.items: missing or not a list")
    items = []
    for k, it in enumerate(raw_items):
        field = f"mission.items[{k}]"
        if not isinstance(it, dict):
            _fail(where, f"{field}: not an object")
        kind = it.get("type")
        if kind == "ComplexItem":
            _fail(where, f"{field}: ComplexItem ({it.get('complexItemType', '?')}) is not supported; "
                         "export flat SimpleItems from QGroundControl")
        if kind != "SimpleItem":
            _fail(where, f"{field}.type: 'SimpleItem' expected (got {kind!r})")
        for key in ("command", "frame", "params", "autoContinue"):
            if key not in it:
                _fail(where, f"{field}.{key}: missing")
        params = it["params"]
        if not (isinstance(params, list) and len(params) == 7):
            _fail(where, f"{field}.params: a list of 7 values expected (got {_short(params)})")
        if not all(p is None or (isinstance(p, (int, float)) and not isinstance(p, bool)) for p in params):
            _fail(where, f"{field}.params: numbers or null expected (got {_short(params)})")
        if not isinstance(it["command"], int) or not isinstance(it["frame"], int):
            _fail(where, f"{field}: command and frame must be integers")
        vals = [math.nan if p is None else _finite_float(p, where, f"{field}.params", allow_inf=True) for p in params]
        items.append(MavItem(it["command"], it["frame"], tuple(vals[:4]), vals[4], vals[5], vals[6],
                             bool(it["autoContinue"])))
    return (float(home[0]), float(home[1]), float(home[2])), items


def _finite_float(v, where: str, field: str, *, allow_inf: bool = False) -> float:
    """``float(v)``, refusing an integer too large for a float (a 400-digit number) and, unless allowed, inf/NaN."""
    try:
        x = float(v)
    except OverflowError:
        _fail(where, f"{field}: a number too large ({_short(v)})")
    if not allow_inf and not math.isfinite(x):
        _fail(where, f"{field}: must be finite (got {x})")
    return x


def read_qgc_plan(path) -> tuple[tuple[float, float, float], list[MavItem]]:
    """Read a .plan (ours or QGroundControl's): home and items.

    Returns
    -------
    home : (lat deg, lon deg, alt m AMSL)
        ``plannedHomePosition``.
    items : list of MavItem
        In file order; NaN where the file has null.

    Raises
    ------
    MissionFileError
        Unreadable, not JSON, not a Plan, a key missing, or a ComplexItem.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionFileError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionFileError(f"{path}: not JSON (line {exc.lineno}: {exc.msg})") from None
    except RecursionError:
        raise MissionFileError(f"{path}: JSON nested too deeply") from None
    except ValueError as exc:  # an integer of more than 4300 digits
        raise MissionFileError(f"{path}: not readable JSON ({str(exc)[:80]})") from None
    return parse_qgc_plan(doc, where=str(path))
