"""The simulated vehicle's ways down: LAND where it is, and RTL (PX4's return to launch).

Part of :mod:`missionplan.mavlink.vehicle`. Pure functions building the
simulator waypoints the vehicle flies for NAV_LAND / AUTO.LAND and
NAV_RETURN_TO_LAUNCH / AUTO.RTL, and the feasibility rule PX4 applies to a
stored mission before flying it.

PX4's RTL (navigator ``rtl``, docs "Return Mode"): climb to ``RTL_RETURN_ALT``
above home (or stay higher), fly level to above home, land. Here the return
altitude is also at least the top of the scene's structure plus its
``clearance``, so the straight return cannot cross the structure; the
vertical climb itself is not checked (PX4 does not check it either) and the
crash detector still watches every step.
"""

from __future__ import annotations

import numpy as np

__all__ = ["RTL_RETURN_ALT_DEFAULT", "land_waypoints", "rtl_altitude", "rtl_waypoints", "takeoff_not_first",
           "feasibility_refusal"]

#: PX4's default RTL_RETURN_ALT, metres above home.
RTL_RETURN_ALT_DEFAULT = 60.0

# Commands PX4's feasibility check does not count as "an item with a position"
# (FeasibilityChecker::checkTakeoff): DO_*, camera, speed, delay, jump, ... A
# take-off after any other item is refused.
_NAV_TAKEOFF = 22
_NAV_VTOL_TAKEOFF = 84
_NAV_DELAY = 93
_NAV_LAST = 95  # MAV_CMD_NAV_* commands are numbered below this


def takeoff_not_first(commands) -> bool:
    """True when a take-off follows an item with a position, which PX4 refuses
    ("Mission rejected: takeoff not first waypoint item").

    Examples
    --------
    >>> takeoff_not_first([22, 178, 16, 21]), takeoff_not_first([16, 22, 16, 21])
    (False, True)
    """
    positioned = False
    for cmd in commands:
        cmd = int(cmd)
        if cmd in (_NAV_TAKEOFF, _NAV_VTOL_TAKEOFF):
            if positioned:
                return True
        elif cmd < _NAV_LAST and cmd != _NAV_DELAY:
            positioned = True
    return False


def feasibility_refusal(items) -> str | None:
    """PX4's refusal of stored item tuples (frame, command, ...) it will not fly, or None."""
    if takeoff_not_first([it[1] for it in items]):
        return "Mission rejected: takeoff not first waypoint item"
    return None


def rtl_altitude(position, start, return_alt: float, scene=None) -> float:
    """Local z (metres) RTL flies home at: the highest of where it is, ``return_alt``
    above ``start``, and the scene's highest obstacle plus its clearance."""
    z = max(float(position[2]), float(start[2]) + float(return_alt))
    if scene is not None and scene.obstacles:
        top = max(float(np.asarray(o.polytope.vertices, float)[:, 2].max()) for o in scene.obstacles)
        z = max(z, top + float(scene.vehicle.clearance))
    return z


def land_waypoints(sim, position, start, acceptance: float) -> list:
    """Descend where the vehicle is, to the ground plane through ``start``."""
    p = np.asarray(position, float)
    ground = np.array([p[0], p[1], float(start[2])])
    return [sim.Waypoint("land", ground, acceptance=acceptance)]


def rtl_waypoints(sim, position, start, altitude: float, acceptance: float) -> list:
    """Climb vertically to ``altitude``, fly level to above ``start``, land there."""
    p = np.asarray(position, float)
    s = np.asarray(start, float)
    climb = np.array([p[0], p[1], altitude])
    above = np.array([s[0], s[1], altitude])
    return [sim.Waypoint("waypoint", climb, stop=True, acceptance=acceptance),
            sim.Waypoint("waypoint", above, stop=True, acceptance=acceptance),
            sim.Waypoint("land", s.copy(), acceptance=acceptance)]
