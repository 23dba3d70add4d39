"""MAVLink mission items of a Mission: the one layout every format shares.

`mission_items` turns a :class:`~missionplan.mission.Mission` into a list
of :class:`MavItem`; the .plan, .waypoints and MAVSDK exporters only
serialise that list, so they cannot disagree. The layout (see
``docs/outputs.md``)::

    NAV_TAKEOFF (22)        frame 3, at start, z = takeoff_height, p4 = yaw of waypoint 0
    DO_CHANGE_SPEED (178)   frame 2, [1 (ground speed), speed, -1, 0], x = y = z = 0
    for each waypoint:
      [gimbal item]         frame 2, before a stop, when the mission sets a pitch
      NAV_WAYPOINT (16)     frame 3, p1 hold s (> 0 at every stop, 0 to fly through), p2 acceptance m,
                            p3 0, p4 yaw (compass deg)
      [IMAGE_START_CAPTURE] frame 2, after a stop, when the camera triggers
    NAV_LAND (21)           frame 3, at start, z = 0, p4 = yaw of the last waypoint

Altitudes are relative to ``start`` (MAV_FRAME_GLOBAL_RELATIVE_ALT): the
item's ``z`` is local ``z - start z``. Return-to-launch is never used.

A stop is stated in its item, never left to a reader to guess: PX4 brakes a
multicopter to a waypoint only when the item's hold exceeds FLT_EPSILON
(navigator ``mission_base.cpp``, ``brake_for_hold``); with hold 0 it flies
through, slowing only for the turn. So every inspection stop carries
``max(hold, STOP_HOLD)`` in param 1 (``hold_time: 0`` means "stop, do not
linger": 1 ms, below one cycle of PX4's navigator), every pass-through 0, and
every reader takes stops from param 1 alone (`item_stops`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ExportError
from ..geometry.geodesy import enu_to_geodetic

__all__ = [
    "MavItem",
    "mission_items",
    "home_position",
    "item_stops",
    "STOP_HOLD",
    "FRAME_GLOBAL",
    "FRAME_MISSION",
    "FRAME_GLOBAL_RELATIVE_ALT",
    "POSITIONAL_FRAMES",
    "NAV_WAYPOINT",
    "NAV_RETURN_TO_LAUNCH",
    "NAV_LAND",
    "NAV_TAKEOFF",
    "DO_CHANGE_SPEED",
    "DO_MOUNT_CONTROL",
    "DO_GIMBAL_MANAGER_PITCHYAW",
    "IMAGE_START_CAPTURE",
]

# MAV_FRAME
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
#: Frames whose x, y are latitude and longitude (PX4 accepts these for NAV_* items).
POSITIONAL_FRAMES = (FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT)

# MAV_CMD
NAV_WAYPOINT = 16
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
DO_CHANGE_SPEED = 178
DO_MOUNT_CONTROL = 205
DO_GIMBAL_MANAGER_PITCHYAW = 1000
IMAGE_START_CAPTURE = 2000

#: Seconds written in param 1 of a stop whose hold is shorter (``hold_time: 0``).
STOP_HOLD = 0.001
#: float32's epsilon: PX4 brakes for a waypoint whose hold exceeds it.
_FLT_EPSILON = 1.1920929e-07

_SPEED_TYPE_GROUNDSPEED = 1
_MOUNT_MODE_MAVLINK_TARGETING = 2
# Pitch relative to the horizon, yaw relative to the vehicle (which yaws itself).
_GIMBAL_FLAGS = 4 | 8  # GIMBAL_MANAGER_FLAGS_ROLL_LOCK | GIMBAL_MANAGER_FLAGS_PITCH_LOCK


@dataclass(frozen=True)
class MavItem:
    """One MAVLink mission item, without its sequence number.

    Attributes
    ----------
    command : int
        MAV_CMD.
    frame : int
        MAV_FRAME: 3 (global, altitude relative to home) for positional items,
        2 (mission) for items without a position.
    params : tuple of 4 float
        param1..param4 (NaN where unset).
    x, y : float
        Positional frames: latitude and longitude, WGS84 degrees. Frame 2:
        param5 and param6 as plain numbers.
    z : float
        Positional frames: metres (relative to home in frame 3, AMSL in
        frame 0). Frame 2: param7.
    autocontinue : bool
    """

    command: int
    frame: int
    params: tuple = (0.0, 0.0, 0.0, 0.0)
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    autocontinue: bool = True

    def __post_init__(self) -> None:
        params = tuple(float(p) for p in self.params)
        if len(params) != 4:
            raise ValueError(f"MavItem.params: 4 values (param1..param4) expected, got {len(params)}")
        object.__setattr__(self, "params", params)
        object.__setattr__(self, "command", int(self.command))
        object.__setattr__(self, "frame", int(self.frame))
        object.__setattr__(self, "x", float(self.x))
        object.__setattr__(self, "y", float(self.y))
        object.__setattr__(self, "z", float(self.z))
        object.__setattr__(self, "autocontinue", bool(self.autocontinue))

    @property
    def positional(self) -> bool:
        """True when x, y are latitude and longitude."""
        return self.frame in POSITIONAL_FRAMES

    @property
    def all_params(self) -> tuple:
        """The seven MAVLink params: param1..param4, x, y, z."""
        return (*self.params, self.x, self.y, self.z)


def _require_origin(mission):
    if mission.origin is None:
        raise ExportError(
            "origin: the scene has no `origin` (lat, lon, alt of local (0, 0, 0)); "
            "geodetic formats (.plan, .waypoints, MAVSDK) need it"
        )
    return mission.origin


def home_position(mission) -> tuple[float, float, float]:
    """``start`` as (lat deg, lon deg, metres AMSL): the planned home position.

    Raises
    ------
    ExportError
        The mission has no ``origin``.
    """
    origin = _require_origin(mission)
    lat, lon, alt = enu_to_geodetic(np.asarray(mission.start, float)[None, :], origin)
    return float(lat[0]), float(lon[0]), float(alt[0])


def item_stops(param1) -> tuple[np.ndarray, np.ndarray]:
    """Stops and hover seconds of waypoints from their param 1 (hold) alone.

    A waypoint is a stop when its hold exceeds float32's epsilon, as PX4
    decides; it lingers its hold, except that holds up to `STOP_HOLD` (what a
    stop with ``hold_time: 0`` carries, float32-rounded) linger 0 s.

    Parameters
    ----------
    param1 : (n,) float
        NAV_WAYPOINT param 1 (NaN counts as 0).

    Returns
    -------
    stop : (n,) bool
    linger : (n,) float
        Seconds to hover once stopped (0 at pass-throughs).
    """
    p1 = np.asarray(param1, float).reshape(-1)
    p1 = np.where(np.isfinite(p1), p1, 0.0)
    stop = p1 > _FLT_EPSILON
    linger = np.where(stop & (p1 > float(np.float32(STOP_HOLD)) * (1 + 1e-6)), p1, 0.0)
    return stop, linger


def mission_items(mission) -> list[MavItem]:
    """The MAVLink items of ``mission`` (layout in the module docstring).

    Parameters
    ----------
    mission : Mission
        Waypoints in local ENU metres; needs ``origin``.

    Returns
    -------
    list of MavItem
        Home is not an item: formats that store it (.waypoints item 0, the
        .plan's ``plannedHomePosition``) take it from `home_position`.

    Raises
    ------
    ExportError
        The mission has no ``origin``, or no waypoints.
    """
    origin = _require_origin(mission)
    n = len(mission)
    if n == 0:
        raise ExportError("mission: no waypoints to export")
    start = np.asarray(mission.start, float)
    positions = np.asarray(mission.positions, float)
    yaw = np.asarray(mission.yaw, float)
    hold = np.asarray(mission.hold, float)
    acceptance = np.asarray(mission.acceptance, float)
    stop = np.asarray(mission.stop, bool)
    lat, lon, _ = enu_to_geodetic(np.vstack([start[None, :], positions]), origin)
    rel = positions[:, 2] - start[2]

    camera = mission.camera
    pitch = None if mission.gimbal_pitch is None else np.asarray(mission.gimbal_pitch, float)
    mount = camera is not None and camera.protocol == "mount"
    trigger = camera is not None and bool(camera.trigger)

    items = [
        MavItem(NAV_TAKEOFF, FRAME_GLOBAL_RELATIVE_ALT, (0.0, 0.0, 0.0, yaw[0]),
                lat[0], lon[0], float(mission.takeoff_height)),
        MavItem(DO_CHANGE_SPEED, FRAME_MISSION, (_SPEED_TYPE_GROUNDSPEED, float(mission.speed), -1.0, 0.0)),
    ]
    photo = 0
    for i in range(n):
        if stop[i] and pitch is not None and math.isfinite(pitch[i]):
            if mount:
                items.append(MavItem(DO_MOUNT_CONTROL, FRAME_MISSION, (pitch[i], 0.0, 0.0, 0.0),
                                     0.0, 0.0, _MOUNT_MODE_MAVLINK_TARGETING))
            else:
                items.append(MavItem(DO_GIMBAL_MANAGER_PITCHYAW, FRAME_MISSION,
                                     (pitch[i], 0.0, math.nan, math.nan), _GIMBAL_FLAGS, 0.0, 0.0))
        items.append(MavItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT,
                             (max(hold[i], STOP_HOLD) if stop[i] else 0.0, acceptance[i], 0.0, yaw[i]),
                             lat[i + 1], lon[i + 1], rel[i]))
        if stop[i] and trigger:
            photo += 1
            items.append(MavItem(IMAGE_START_CAPTURE, FRAME_MISSION, (0.0, 0.0, 1.0, float(photo))))
    items.append(MavItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, (0.0, 0.0, 0.0, yaw[-1]), lat[0], lon[0], 0.0))
    return items
