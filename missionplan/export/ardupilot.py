"""The ArduCopter dialect of the mission items: yaw that ArduCopter obeys.

ArduCopter ignores NAV_WAYPOINT's yaw (param 4). Its mission runner
(AP_Mission) starts a NAV command and then runs the DO and CONDITION
commands that follow it while that NAV command is active; a CONDITION
command holds back the commands after it until it is done. Its
``wp_start`` resets the yaw mode at every new waypoint. So, for each stop::

    NAV_WAYPOINT (16)        p1 hold + settle s, p2 acceptance, p4 yaw (for readers; ArduCopter ignores it)
    CONDITION_YAW (115)      p1 yaw, p2 rate deg/s, p3 0 (shortest way), p4 0 (absolute)
    [DO_MOUNT_CONTROL (205)] p1 pitch, p7 2 (MAVLink targeting): runs once the yaw is reached
    [CONDITION_DISTANCE (114) p1 acceptance m]  holds the photo until the vehicle is at the stop
    [DO_DIGICAM_CONTROL (203) p5 1 (shoot)]

CONDITION_YAW runs from the start of the leg to the stop, and the fixed yaw
it sets lasts until the next NAV command starts, i.e. through the hold.
The hold is ``hold_time`` plus the time to turn at ``YAW_RATE`` plus
``SETTLE`` seconds, so the heading is reached before the vehicle leaves
(:func:`missionplan.mission.estimate.settle_times`, which the flight-time
estimate uses too).
Take-off, speed, transit waypoints and landing are the PX4 layout's.
Sources, item by item: ``docs/outputs.md``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ExportError
from ..geometry.geodesy import enu_to_geodetic
from ..mission.estimate import ARDUPILOT_SETTLE as SETTLE, ARDUPILOT_YAW_RATE as YAW_RATE, settle_times
from .items import (
    DO_CHANGE_SPEED,
    DO_MOUNT_CONTROL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    NAV_LAND,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    MavItem,
    _require_origin,
)

__all__ = ["ardupilot_items", "CONDITION_YAW", "CONDITION_DISTANCE", "DO_DIGICAM_CONTROL",
           "YAW_RATE", "SETTLE", "settle_times"]

CONDITION_DISTANCE = 114
CONDITION_YAW = 115
DO_DIGICAM_CONTROL = 203
_YAW_SHORTEST = 0.0
_YAW_ABSOLUTE = 0.0
_MOUNT_MODE_MAVLINK_TARGETING = 2


def ardupilot_items(mission) -> list[MavItem]:
    """The MAVLink items of ``mission`` for ArduCopter (layout in the module docstring).

    Raises
    ------
    ExportError
        The mission has no ``origin``, or no waypoints.
    """
    origin = _require_origin(mission)
    if len(mission) == 0:
        raise ExportError("mission: no waypoints to export")
    start = np.asarray(mission.start, float)
    positions = np.asarray(mission.positions, float)
    lat, lon, _ = enu_to_geodetic(np.vstack([start[None, :], positions]), origin)
    rel = positions[:, 2] - start[2]
    yaw, stop = np.asarray(mission.yaw, float), np.asarray(mission.stop, bool)
    hold, acc = np.asarray(mission.hold, float), np.asarray(mission.acceptance, float)
    pitch = None if mission.gimbal_pitch is None else np.asarray(mission.gimbal_pitch, float)
    trigger = mission.camera is not None and bool(mission.camera.trigger)
    settle = settle_times(yaw, stop)
    items = [
        MavItem(NAV_TAKEOFF, FRAME_GLOBAL_RELATIVE_ALT, (0.0, 0.0, 0.0, yaw[0]), lat[0], lon[0],
                float(mission.takeoff_height)),
        MavItem(DO_CHANGE_SPEED, FRAME_MISSION, (1.0, float(mission.speed), -1.0, 0.0)),
    ]
    for i in range(len(mission)):
        items.append(MavItem(NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT,
                             (hold[i] + settle[i] if stop[i] else 0.0, acc[i], 0.0, yaw[i]),
                             lat[i + 1], lon[i + 1], rel[i]))
        if not stop[i]:
            continue
        items.append(MavItem(CONDITION_YAW, FRAME_MISSION, (yaw[i], YAW_RATE, _YAW_SHORTEST, _YAW_ABSOLUTE)))
        if pitch is not None and math.isfinite(pitch[i]):
            items.append(MavItem(DO_MOUNT_CONTROL, FRAME_MISSION, (pitch[i], 0.0, 0.0, 0.0),
                                 0.0, 0.0, _MOUNT_MODE_MAVLINK_TARGETING))
        if trigger:
            items.append(MavItem(CONDITION_DISTANCE, FRAME_MISSION, (acc[i], 0.0, 0.0, 0.0)))
            items.append(MavItem(DO_DIGICAM_CONTROL, FRAME_MISSION, (0.0, 0.0, 0.0, 0.0), 1.0, 0.0, 0.0))
    items.append(MavItem(NAV_LAND, FRAME_GLOBAL_RELATIVE_ALT, (0.0, 0.0, 0.0, yaw[-1]), lat[0], lon[0], 0.0))
    return items
