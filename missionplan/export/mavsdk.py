"""MAVSDK 4 edge: our items as MAVSDK objects, and MAVSDK's own file importers.

``mavsdk`` is imported inside each function, so the rest of missionplan
works without it.

* `mavsdk_mission_raw_items`: `MissionRaw.MissionItem`s (MISSION_ITEM_INT:
  x, y as int degrees * 1e7), the same items as the .plan and .waypoints.
* `mavsdk_mission_items` / `mavsdk_mission_plan`: the higher-level
  `Mission` plugin's items (take-off, waypoints, landing). That plugin
  appends a return-to-launch only if asked; call
  `disable_return_to_launch` on it before uploading.
* `mavsdk_import_plan` / `mavsdk_import_wpl`: parse a file with MAVSDK's
  own importer, without a vehicle (used by tests and ``check``).
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..errors import MissionFileError
from ..geometry.geodesy import enu_to_geodetic
from .items import _require_origin, mission_items

__all__ = [
    "mavsdk_mission_raw_items",
    "mavsdk_mission_items",
    "mavsdk_mission_plan",
    "disable_return_to_launch",
    "mavsdk_import_plan",
    "mavsdk_import_plan_text",
    "mavsdk_import_wpl",
    "mavsdk_system",
]


def _int_deg(v: float) -> int:
    return int(round(float(v) * 1e7))


def mavsdk_mission_raw_items(mission) -> list:
    """``mission`` as a list of ``mavsdk.plugins.mission_raw.MissionItem``.

    Sequence numbers from 0, ``current`` 1 on the first item, mission_type 0.
    Positional items carry x, y = round(degrees * 1e7); frame-2 items carry
    param5 and param6 as plain integers, as MAVSDK's own importer does.

    Raises
    ------
    ExportError
        The mission has no ``origin``.
    """
    from mavsdk.plugins.mission_raw import MissionItem

    out = []
    for seq, it in enumerate(mission_items(mission)):
        if it.positional:
            x, y = _int_deg(it.x), _int_deg(it.y)
        else:
            x = int(it.x) if math.isfinite(it.x) else 0
            y = int(it.y) if math.isfinite(it.y) else 0
        p1, p2, p3, p4 = it.params
        out.append(MissionItem(
            seq=seq, frame=it.frame, command=it.command, current=1 if seq == 0 else 0,
            autocontinue=1 if it.autocontinue else 0,
            param1=p1, param2=p2, param3=p3, param4=p4, x=x, y=y, z=it.z, mission_type=0,
        ))
    return out


def mavsdk_mission_items(mission) -> list:
    """``mission`` as ``mavsdk.plugins.mission.MissionItem``s (keywords only).

    One take-off item at ``start`` (``vehicle_action=TAKEOFF``, relative
    altitude ``takeoff_height``), one item per waypoint (``yaw_deg``,
    ``acceptance_radius_m``, ``speed_m_s``; ``is_fly_through`` for
    pass-through waypoints, ``loiter_time_s`` = hold at stops; gimbal pitch
    and a photo at stops when the mission asks), and a landing item at
    ``start`` (``vehicle_action=LAND``). MAVSDK expands these into MAVLink
    items itself (its layout differs in detail from `mission_items`: e.g. a
    hold becomes a separate NAV_DELAY). Return-to-launch is not an item:
    switch it off on the plugin with `disable_return_to_launch`.
    """
    from mavsdk.plugins.mission import MissionItem

    origin = _require_origin(mission)
    start = np.asarray(mission.start, float)
    pos = np.asarray(mission.positions, float)
    lat, lon, _ = enu_to_geodetic(np.vstack([start[None, :], pos]), origin)
    rel = pos[:, 2] - start[2]
    speed = float(mission.speed)
    pitch = None if mission.gimbal_pitch is None else np.asarray(mission.gimbal_pitch, float)
    trigger = mission.camera is not None and bool(mission.camera.trigger)
    yaw = np.asarray(mission.yaw, float)
    items = [MissionItem(
        latitude_deg=float(lat[0]), longitude_deg=float(lon[0]),
        relative_altitude_m=float(mission.takeoff_height), speed_m_s=speed,
        is_fly_through=False, yaw_deg=float(yaw[0]),
        vehicle_action=MissionItem.VehicleAction.TAKEOFF,
    )]
    for i in range(len(pos)):
        stop = bool(mission.stop[i])
        gp = float(pitch[i]) if (stop and pitch is not None and math.isfinite(pitch[i])) else math.nan
        items.append(MissionItem(
            latitude_deg=float(lat[i + 1]), longitude_deg=float(lon[i + 1]),
            relative_altitude_m=float(rel[i]), speed_m_s=speed,
            is_fly_through=not stop,
            gimbal_pitch_deg=gp,
            gimbal_yaw_deg=0.0 if math.isfinite(gp) else math.nan,
            camera_action=(MissionItem.CameraAction.TAKE_PHOTO if (stop and trigger)
                           else MissionItem.CameraAction.NONE),
            loiter_time_s=float(mission.hold[i]) if stop and mission.hold[i] > 0 else math.nan,
            acceptance_radius_m=float(mission.acceptance[i]),
            yaw_deg=float(yaw[i]),
            vehicle_action=MissionItem.VehicleAction.NONE,
        ))
    items.append(MissionItem(
        latitude_deg=float(lat[0]), longitude_deg=float(lon[0]), relative_altitude_m=0.0,
        speed_m_s=speed, is_fly_through=False, yaw_deg=float(yaw[-1]),
        vehicle_action=MissionItem.VehicleAction.LAND,
    ))
    return items


def mavsdk_mission_plan(mission):
    """``mavsdk.plugins.mission.MissionPlan`` of `mavsdk_mission_items`."""
    from mavsdk.plugins.mission import MissionPlan

    return MissionPlan(mission_items=mavsdk_mission_items(mission))


def disable_return_to_launch(mission_plugin) -> None:
    """Switch the Mission plugin's return-to-launch-after-mission off.

    Our missions end with their own landing at ``start``; MAVSDK's RTL would
    climb and fly straight home, ignoring the structure.
    """
    mission_plugin.set_return_to_launch_after_mission(False)


@contextmanager
def mavsdk_system():
    """A MAVSDK ``System`` with no vehicle behind it (for the file importers).

    A ``raw://`` connection is fed three PX4 HEARTBEATs built with pymavlink
    through ``pass_received_raw_bytes``; nothing touches a socket. Outgoing
    bytes are dropped. The Mavsdk instance is destroyed on exit.
    """
    from mavsdk import ComponentType, Configuration, Mavsdk
    from pymavlink.dialects.v20 import common as mavlink2

    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    sdk = Mavsdk(cfg)
    try:
        sdk.add_any_connection("raw://")
        sdk.subscribe_raw_bytes_to_be_sent(lambda data: None)
        encoder = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        for _ in range(3):
            msg = encoder.heartbeat_encode(mavlink2.MAV_TYPE_QUADROTOR, mavlink2.MAV_AUTOPILOT_PX4,
                                           0, 0, mavlink2.MAV_STATE_STANDBY)
            sdk.pass_received_raw_bytes(bytes(msg.pack(encoder)))
        system = sdk.first_autopilot(3.0)
        if system is None:
            raise RuntimeError("MAVSDK found no system on the raw connection")
        yield system
    finally:
        sdk.destroy()
        cfg.destroy()


def _import(kind: str, arg) -> list:
    from mavsdk.plugins.mission_raw import MissionRaw, MissionRawError

    with mavsdk_system() as system:
        plugin = MissionRaw(system)
        try:
            method = getattr(plugin, kind)
            data = method(str(arg) if isinstance(arg, Path) else arg)
        except MissionRawError as exc:
            where = arg if isinstance(arg, (str, Path)) and kind.endswith("mission") else "text"
            raise MissionFileError(f"{where}: MAVSDK refused the mission ({exc.result.name})") from None
        finally:
            plugin.destroy()
        return list(data.mission_items)


def mavsdk_import_plan(path) -> list:
    """Items of a .plan as MAVSDK's ``MissionRaw.import_qgroundcontrol_mission`` reads it.

    Returns
    -------
    list of mavsdk.plugins.mission_raw.MissionItem
        x, y int degrees * 1e7 (positional frames), seq from 0.

    Raises
    ------
    MissionFileError
        MAVSDK refuses the file.
    """
    return _import("import_qgroundcontrol_mission", Path(path))


def mavsdk_import_plan_text(text: str) -> list:
    """As `mavsdk_import_plan`, from the .plan's text."""
    return _import("import_qgroundcontrol_mission_from_string", text)


def mavsdk_import_wpl(path) -> list:
    """Items of a QGC WPL file as MAVSDK's ``import_mission_planner_mission`` reads it.

    MAVSDK keeps the home line as item 0.

    Raises
    ------
    MissionFileError
        MAVSDK refuses the file.
    """
    return _import("import_mission_planner_mission", Path(path))
