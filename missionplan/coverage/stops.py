"""The camera stops of a mission file: where it stops, which way it looks.

A waypoint is a stop when it holds (param 1 > 0: every stop of our
missions carries at least 1 ms) or lies within :data:`MATCH_TOLERANCE` of a
scene inspection point. Its yaw is the waypoint's yaw (param 4; when unset,
the heading of the leg arriving at it, which is where a multicopter in
AUTO faces); its gimbal pitch is the last gimbal item (DO_GIMBAL_MANAGER_PITCHYAW
or DO_MOUNT_CONTROL, param 1) before it, level (0) when there is none.
"""

from __future__ import annotations

import math

import numpy as np

from ..export.items import DO_GIMBAL_MANAGER_PITCHYAW, DO_MOUNT_CONTROL
from ..geometry.surfaces import compass_heading

__all__ = ["camera_stops", "MATCH_TOLERANCE"]

#: Metres: a waypoint this near a scene inspection point is a stop even without a hold.
MATCH_TOLERANCE = 0.5


def camera_stops(flight, scene):
    """``(positions (k, 3), yaw (k,), pitch (k,))`` of the stops of a :class:`~missionplan.export.read.FlightPlan`."""
    pos = np.asarray(flight.positions, float).reshape(-1, 3)
    stop = np.asarray(flight.hold, float) > 0
    if len(scene.points) and len(pos):
        d = np.linalg.norm(pos[:, None, :] - np.asarray(scene.points)[None], axis=2).min(axis=1)
        stop |= d <= MATCH_TOLERANCE
    prev = np.vstack([flight.takeoff if flight.takeoff is not None else flight.start, pos[:-1]]) if len(pos) else pos
    heading = compass_heading(pos - prev) if len(pos) else np.zeros(0)
    yaw = np.where(np.isfinite(flight.yaw), flight.yaw, heading)
    pitch = np.zeros(len(pos))
    current, k = 0.0, 0
    actions = sorted(flight.actions, key=lambda a: a[0])
    for i in range(len(pos)):
        while k < len(actions) and actions[k][0] <= i:
            item = actions[k][1]
            if item.command in (DO_GIMBAL_MANAGER_PITCHYAW, DO_MOUNT_CONTROL) and math.isfinite(item.params[0]):
                current = float(item.params[0])
            k += 1
        pitch[i] = current
    return pos[stop], np.mod(yaw[stop], 360.0), pitch[stop]
