"""The one flight-time estimate and the one mission item count.

* :func:`estimate_flight_time`: seconds to fly a polyline (take-off climb,
  rest-to-rest trapezoid legs between stops, holds, landing descent). The
  same estimate serves the build report, ``missionplan check``, the sortie
  split and the VRP, so a sortie the split accepts passes the check.
* :func:`mission_item_count`: MAVLink items of a mission.

Units: metres (local ENU), seconds, m/s.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ACCEL",
    "CLIMB_SPEED",
    "DESCENT_SPEED",
    "STOP_OVERHEAD",
    "estimate_flight_time",
    "flight_time_parts",
    "rest_to_rest_time",
    "mission_item_count",
]

#: Horizontal acceleration and braking of the estimate, m/s^2. The
#: simulator's braking (``sitl.QuadrotorParams.brake_accel``, 1.0) and at
#: or below PX4's default ``MPC_ACC_HOR`` (3.0): a cautious figure.
ACCEL = 1.0
#: Vertical take-off speed, m/s (PX4 ``MPC_TKO_SPEED`` default 1.5), capped by ``max_speed``.
CLIMB_SPEED = 1.5
#: Landing descent speed, m/s (PX4 ``MPC_LAND_SPEED`` default 0.7), capped by ``max_speed``.
DESCENT_SPEED = 0.7
#: Seconds each stop costs beyond the rest-to-rest profile: settling below
#: the simulator's stop thresholds and turning to the camera heading (at
#: 30 deg/s) before the hold. Calibrated on the bridge mission against the
#: quadrotor simulator (``missionplan fly --sitl``): 683 s simulated, 554 s
#: estimated without it, over 182 stops -> 0.7 s.
STOP_OVERHEAD = 0.7


def rest_to_rest_time(length, speed: float, accel: float = ACCEL) -> np.ndarray:
    """Seconds to fly ``length`` metres from rest to rest: trapezoid (or triangle) profile.

    Examples
    --------
    >>> float(rest_to_rest_time(11.0, 1.0, 1.0))
    12.0
    """
    L = np.maximum(np.asarray(length, float), 0.0)
    ramp = speed * speed / accel  # metres spent accelerating plus braking
    return np.where(L >= ramp, L / speed + speed / accel, 2.0 * np.sqrt(L / accel))


def flight_time_parts(polyline, stops, vehicle, *, hold=None, takeoff: bool = True, landing: bool = True) -> dict:
    """The terms of :func:`estimate_flight_time`, in seconds: ``takeoff``, ``legs``, ``holds``, ``settle``, ``landing``, ``total``."""
    p = np.asarray(polyline, float).reshape(-1, 3)
    n = len(p)
    if n < 2:
        return {"takeoff": 0.0, "legs": 0.0, "holds": 0.0, "landing": 0.0, "total": 0.0}
    stops = np.zeros(n, bool) if stops is None else np.asarray(stops, bool).copy()
    if stops.shape != (n,):
        raise ValueError(f"stops: one flag per polyline vertex expected ({n}), got {stops.shape}")
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    speed = float(vehicle.max_speed)
    t_up = t_down = 0.0
    lo, hi = 0, n - 1  # vertex range of the horizontal part
    if takeoff:
        t_up = float(rest_to_rest_time(seg[0], min(speed, CLIMB_SPEED)))
        lo = 1
    if landing and hi > lo:
        t_down = float(rest_to_rest_time(seg[-1], min(speed, DESCENT_SPEED)))
        hi = n - 2
    rest = stops.copy()
    rest[lo] = rest[hi] = True
    cuts = np.flatnonzero(rest[lo : hi + 1]) + lo
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    stretch = np.diff(cum[cuts])
    t_legs = float(rest_to_rest_time(stretch, speed).sum()) if len(stretch) else 0.0
    if hold is None:
        t_hold = float(vehicle.hold_time) * int(stops.sum())
    else:
        h = np.asarray(hold, float)
        t_hold = float(np.where(stops, h, 0.0).sum())
    t_settle = STOP_OVERHEAD * int(stops.sum())
    total = t_up + t_legs + t_hold + t_settle + t_down
    return {"takeoff": t_up, "legs": t_legs, "holds": t_hold, "settle": t_settle, "landing": t_down, "total": total}


def estimate_flight_time(polyline, stops, vehicle, *, hold=None, takeoff: bool = True, landing: bool = True) -> float:
    """Estimated seconds to fly ``polyline``.

    The model: a vertical climb (first segment, at ``min(max_speed,
    CLIMB_SPEED)``), then rest-to-rest trapezoid profiles at ``max_speed``
    with acceleration and braking :data:`ACCEL` between consecutive rest
    vertices (the stops, and the vertices at the top of the climb and of
    the descent), passing other vertices at speed, a hold and
    :data:`STOP_OVERHEAD` (settling, yawing to the camera heading) at every
    stop, and a vertical descent (last segment, at ``min(max_speed,
    DESCENT_SPEED)``). Corner slow-downs at pass-through vertices and gimbal
    moves are not modelled: keep a reserve in ``max_flight_time``.

    Parameters
    ----------
    polyline : (n, 3)
        Metres, local ENU: ``start``, the top of the climb, the waypoints,
        ``start`` again (as :attr:`Mission.polyline`).
    stops : (n,) bool
        Vertices where the vehicle stops (inspection points).
    vehicle : Vehicle
        ``max_speed`` and ``hold_time`` are used.
    hold : (n,) float, optional
        Seconds held at each stop; ``vehicle.hold_time`` at every stop when omitted.
    takeoff, landing : bool
        Whether the first / last segment is the vertical climb / descent.

    Returns
    -------
    float
        Seconds.

    Examples
    --------
    >>> from missionplan.scene import Vehicle
    >>> line = [[0, 0, 0], [0, 0, 1.5], [10, 0, 1.5], [0, 0, 1.5], [0, 0, 0]]
    >>> round(estimate_flight_time(line, [0, 0, 1, 0, 0], Vehicle(max_speed=1.0)), 3)
    28.043
    """
    return flight_time_parts(polyline, stops, vehicle, hold=hold, takeoff=takeoff, landing=landing)["total"]


def mission_item_count(n_waypoints: int, n_stops: int, camera=None, gimbal: bool = False) -> int:
    """MAVLink items of a mission (layout of `missionplan.export.items.mission_items`).

    Take-off, speed, landing, one NAV_WAYPOINT per waypoint, plus a gimbal
    item before (``gimbal``) and a photo after (``camera.trigger``) each stop.
    """
    per_stop = int(bool(gimbal)) + int(camera is not None and bool(camera.trigger))
    return 3 + int(n_waypoints) + per_stop * int(n_stops)
