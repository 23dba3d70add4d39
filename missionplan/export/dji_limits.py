"""DJI aircraft for WPML missions: enum values, limits, and the waypoints a wayline flies.

The enum values and limits are DJI's own (sources in ``docs/outputs.md``,
section "DJI WPML"). `wayline_points` turns a Mission into the rows a
wayline is made of, and `check_dji_limits` refuses, naming the limit, a
wayline that breaks one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ExportError
from ..geometry.geodesy import enu_to_geodetic
from ..verify.legs import fcl_leg_distances
from ..geometry.geodesy import geodetic_to_enu

__all__ = ["DjiDrone", "DJI_DRONES", "DjiLimits", "DJI_LIMITS", "WaylinePoint", "dji_drone",
           "wayline_points", "check_dji_limits", "security_height"]


@dataclass(frozen=True)
class DjiDrone:
    """``droneInfo`` and ``payloadInfo`` of one aircraft, and its camera's image formats."""

    name: str
    drone_enum: int
    drone_sub_enum: int
    payload_enum: int
    payload: str
    image_format: str


#: DJI Cloud API "Product Support" enumeration values (drone type/sub_type, camera type).
#: M300 and M350 carry interchangeable payloads: we declare the Zenmuse H20 (42).
DJI_DRONES = {
    "M30": DjiDrone("M30", 67, 0, 52, "M30 camera", "wide,zoom"),
    "M30T": DjiDrone("M30T", 67, 1, 53, "M30T camera", "wide,zoom,ir"),
    "M3E": DjiDrone("M3E", 77, 0, 66, "M3E camera", "visable"),
    "M3T": DjiDrone("M3T", 77, 1, 67, "M3T camera", "visable,ir"),
    "M350": DjiDrone("M350", 89, 0, 42, "Zenmuse H20", "wide,zoom"),
    "M300": DjiDrone("M300", 60, 0, 42, "Zenmuse H20", "wide,zoom"),
}


def dji_drone(name: str) -> DjiDrone:
    """The aircraft called ``name`` (case-insensitive); ExportError naming the accepted values."""
    key = str(name).upper()
    if key not in DJI_DRONES:
        raise ExportError(f"--dji-drone: unknown aircraft {name!r}; accepted: {', '.join(DJI_DRONES)}")
    return DJI_DRONES[key]


@dataclass(frozen=True)
class DjiLimits:
    """What a wayline may hold (metres, m/s). Sources in ``docs/outputs.md``."""

    max_waypoints: int = 65535       # MSDK WaypointV2 MISSION_COUNT_OVER_RANGE
    min_waypoints: int = 2           # MSDK WaypointV2 MISSION_COUNT_TOO_FEW
    max_speed: float = 15.0          # MSDK waypoint speed range [0, 15] m/s
    min_height: float = -200.0       # MSDK waypoint altitude range [-200, 500] m above take-off
    max_height: float = 500.0
    min_security_height: float = 2.0     # WPML takeOffSecurityHeight range
    max_security_height: float = 1500.0
    max_spacing: float = 2000.0      # MSDK waypoint missions: adjacent waypoints [0.5, 2000] m apart
    min_spacing: float = 0.5         # reported, not refused (see docs)


DJI_LIMITS = DjiLimits()


@dataclass(frozen=True)
class WaylinePoint:
    """One wayline waypoint: WGS84 degrees, metres above take-off, compass-free heading."""

    lon: float
    lat: float
    height: float
    ellipsoid_height: float
    speed: float
    heading: float           # -180..180, 0 north, 90 east (DJI's convention)
    stop: bool
    pitch: float             # NaN: no gimbal rotation
    hold: float
    photo: bool
    name: str


def _heading(compass_deg: float) -> float:
    """Compass degrees (0..360) as DJI's -180..180."""
    a = (float(compass_deg) + 180.0) % 360.0 - 180.0
    return 0.0 if a == -0.0 else a


def wayline_points(mission) -> list[WaylinePoint]:
    """The waypoints of ``mission``'s wayline: the top of the take-off climb, then every waypoint.

    Raises
    ------
    ExportError
        No ``origin`` or no waypoints.
    """
    if mission.origin is None:
        raise ExportError("origin: the scene has no `origin`; DJI WPML (.kmz) needs geodetic coordinates")
    if len(mission) == 0:
        raise ExportError("mission: no waypoints to export")
    start = np.asarray(mission.start, float)
    pos = np.vstack([mission.takeoff_point[None, :], np.asarray(mission.positions, float)])
    lat, lon, alt = enu_to_geodetic(pos, mission.origin)
    yaw = np.r_[mission.yaw[0], mission.yaw]
    stop = np.r_[False, np.asarray(mission.stop, bool)]
    hold = np.r_[0.0, np.asarray(mission.hold, float)]
    pitch = (np.full(len(pos), math.nan) if mission.gimbal_pitch is None
             else np.r_[math.nan, np.asarray(mission.gimbal_pitch, float)])
    names = ("take-off", *mission.point_names)
    trigger = mission.camera is not None and bool(mission.camera.trigger)
    return [WaylinePoint(float(lon[i]), float(lat[i]), float(pos[i, 2] - start[2]), float(alt[i]),
                         float(mission.speed), _heading(yaw[i]), bool(stop[i]),
                         float(pitch[i]) if stop[i] else math.nan, float(hold[i]) if stop[i] else 0.0,
                         bool(stop[i] and trigger), str(names[i]))
            for i in range(len(pos))]


def security_height(mission, scene=None, limits: DjiLimits = DJI_LIMITS) -> float:
    """``takeOffSecurityHeight``: ``takeoff_height``, raised to DJI's minimum when below it.

    A raised climb goes higher above ``start`` than the plan's; it is checked
    against the scene's obstacles (clearance kept), and refused when it is
    not clear or when no scene is given to check it.
    """
    h = float(mission.takeoff_height)
    if h > limits.max_security_height:
        raise ExportError(f"takeoff_height: {h:g} m exceeds DJI takeOffSecurityHeight maximum "
                          f"{limits.max_security_height:g} m")
    if h >= limits.min_security_height:
        return h
    lo = limits.min_security_height
    if scene is None:
        raise ExportError(f"takeoff_height: {h:g} m is below DJI takeOffSecurityHeight minimum {lo:g} m "
                          "and no scene was given to check the higher climb")
    if scene.obstacles:

        start = np.asarray(mission.start, float)
        climb = np.vstack([start, start + [0.0, 0.0, lo]])
        d = float(fcl_leg_distances(climb, [o.polytope for o in scene.obstacles]).min())
        if d < scene.vehicle.clearance:
            raise ExportError(f"takeoff_height: {h:g} m is below DJI takeOffSecurityHeight minimum {lo:g} m, "
                              f"and the climb to {lo:g} m passes {d:.2f} m from an obstacle "
                              f"(clearance {scene.vehicle.clearance:g} m)")
    return lo


def check_dji_limits(points: list[WaylinePoint], limits: DjiLimits = DJI_LIMITS) -> dict:
    """Refuse (ExportError naming the limit) a wayline DJI cannot fly; returns measured figures."""
    n = len(points)
    if n > limits.max_waypoints:
        raise ExportError(f"mission: {n} waypoints exceed DJI's wayline limit of {limits.max_waypoints}; "
                          "set vehicle.max_items to split it into sorties")
    if n < limits.min_waypoints:
        raise ExportError(f"mission: {n} waypoints, DJI needs at least {limits.min_waypoints}")
    speed = max(p.speed for p in points)
    if not 0.0 < speed <= limits.max_speed:
        raise ExportError(f"vehicle.max_speed: {speed:g} m/s is outside DJI's waypoint speed range "
                          f"(0, {limits.max_speed:g}] m/s")
    h = np.array([p.height for p in points])
    if h.min() < limits.min_height or h.max() > limits.max_height:
        bad = float(h.min() if h.min() < limits.min_height else h.max())
        raise ExportError(f"waypoint height: {bad:g} m above take-off is outside DJI's range "
                          f"[{limits.min_height:g}, {limits.max_height:g}] m")

    ref = (points[0].lat, points[0].lon, points[0].ellipsoid_height)
    xyz = geodetic_to_enu([p.lat for p in points], [p.lon for p in points],
                          [p.ellipsoid_height for p in points], ref)
    gaps = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
    if len(gaps) and gaps.max() > limits.max_spacing:
        k = int(np.argmax(gaps))
        raise ExportError(f"waypoints {k} and {k + 1}: {gaps[k]:.1f} m apart, more than DJI's "
                          f"{limits.max_spacing:g} m between adjacent waypoints")
    close = int((gaps < limits.min_spacing).sum())
    return {"waypoints": n, "min_spacing": round(float(gaps.min()), 3) if len(gaps) else None,
            "closer_than_min_spacing": close}
