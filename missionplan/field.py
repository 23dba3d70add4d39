"""Field-ready missions: flight-time estimate, gimbal aiming, battery sorties.

* :func:`estimate_flight_time`: seconds to fly a polyline (take-off climb,
  rest-to-rest trapezoid legs between stops, holds, landing descent). The
  same estimate serves ``missionplan check`` and the sortie split, so a
  sortie the split accepts passes the check.
* :func:`gimbal_pitch_for` / :func:`apply_camera`: the gimbal pitch at each
  stop (fixed, or ``auto``: aimed at the nearest obstacle point) and the
  camera actions of the scene, set on a :class:`~missionplan.mission.Mission`.
* :func:`split_sorties`: "route first, cluster second". The optimised tour
  is cut into consecutive runs of points, each flown from ``start`` and back
  within ``vehicle.max_flight_time`` and ``vehicle.max_items``; the cut
  points minimise the total estimated flight time (a shortest path over the
  split points, exact for the given tour order).

Units: metres (local ENU), seconds, m/s.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import MissionPlanError

__all__ = [
    "ACCEL",
    "CLIMB_SPEED",
    "DESCENT_SPEED",
    "DEPOT",
    "STOP_OVERHEAD",
    "estimate_flight_time",
    "flight_time_parts",
    "rest_to_rest_time",
    "gimbal_pitch_for",
    "apply_camera",
    "mission_item_count",
    "Sortie",
    "split_sorties",
    "SortieError",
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
#: ``leg`` argument naming the depot (the point above ``start``) in :func:`split_sorties`.
DEPOT = -1


class SortieError(MissionPlanError):
    """A tour cannot be split into sorties that fit the vehicle's limits."""

    exit_code = 1


# ----------------------------------------------------------------------------
# Flight time
# ----------------------------------------------------------------------------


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


# ----------------------------------------------------------------------------
# Camera and gimbal
# ----------------------------------------------------------------------------


def gimbal_pitch_for(mission, scene) -> np.ndarray | None:
    """Gimbal pitch at each waypoint of ``mission``, degrees (0 level, -90 down).

    With ``camera.gimbal_pitch`` a number, that number at every stop; with
    ``auto`` (``None``), the elevation angle from the stop to the nearest
    point of any obstacle, clipped to the scene format's range [-90, 30]
    (0 when the scene has no obstacle). NaN at transit waypoints. ``None``
    when the scene has no ``camera`` section.

    Examples
    --------
    >>> from missionplan.scene import parse_scene
    >>> s = parse_scene({"missionplan": 1, "start": [0, 0, 0], "camera": {"gimbal_pitch": "auto"},
    ...                  "obstacles": [{"box": {"min": [2, -1, 0], "max": [3, 1, 1]}}],
    ...                  "inspection_points": [[0, 0, 3]]})
    >>> class M: positions = np.array([[0.0, 0.0, 3.0]]); stop = np.array([True])
    >>> gimbal_pitch_for(M, s).round(1).tolist()
    [-45.0]
    """
    cam = scene.camera
    if cam is None:
        return None
    x = np.asarray(mission.positions, float).reshape(-1, 3)
    stop = np.asarray(mission.stop, bool)
    out = np.full(len(x), np.nan)
    idx = np.flatnonzero(stop)
    if not len(idx):
        return out
    if cam.gimbal_pitch is not None:
        out[idx] = float(cam.gimbal_pitch)
        return out
    if not scene.obstacles:
        out[idx] = 0.0
        return out
    from .mission import nearest_surface

    target = nearest_surface(scene, x[idx])[0]
    v = target - x[idx]
    horiz = np.hypot(v[:, 0], v[:, 1])
    pitch = np.degrees(np.arctan2(v[:, 2], horiz))
    out[idx] = np.clip(pitch, -90.0, 30.0)
    return out


def apply_camera(mission, scene):
    """``mission`` with the scene's camera and gimbal pitch set (unchanged without ``camera``).

    See `gimbal_pitch_for`; the exporters (`mission_items`) then write the
    gimbal item before each stop and the photo after each hold.
    """
    if scene.camera is None:
        return mission
    return dataclasses.replace(mission, camera=scene.camera, gimbal_pitch=gimbal_pitch_for(mission, scene))


def mission_item_count(n_waypoints: int, n_stops: int, camera=None, gimbal: bool = False) -> int:
    """MAVLink items of a mission (layout of `missionplan.export.items.mission_items`).

    Take-off, speed, landing, one NAV_WAYPOINT per waypoint, plus a gimbal
    item before (``gimbal``) and a photo after (``camera.trigger``) each stop.
    """
    per_stop = int(bool(gimbal)) + int(camera is not None and bool(camera.trigger))
    return 3 + int(n_waypoints) + per_stop * int(n_stops)


# ----------------------------------------------------------------------------
# Sorties
# ----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Sortie:
    """One battery: from ``start`` through some points and back.

    Attributes
    ----------
    order : (m,) int
        Inspection point indices in visiting order.
    path : (w, 3)
        Metres, local ENU, from ``scene.depot`` through the points back to
        ``scene.depot`` (as :attr:`Plan.path`).
    path_point : (w,) int
        Inspection point index per path vertex, -1 for transit.
    time : float
        Estimated seconds, take-off to landing (:func:`estimate_flight_time`).
    length : float
        Metres along ``path`` plus climb and descent.
    items : int
        MAVLink items of its mission file.
    reason : str
        Why the sortie ends where it does: ``"max_flight_time"``,
        ``"max_items"``, both joined by ``" and "``, ``"shorter total"``
        (adding the next point would fit, but the split is cheaper), or
        ``"last"``.
    """

    order: np.ndarray
    path: np.ndarray
    path_point: np.ndarray
    time: float
    length: float
    items: int
    reason: str


def _stretches(path: np.ndarray, path_point: np.ndarray):
    """Vertex index of each stop on the path, in order, with its point index."""
    idx = np.flatnonzero(path_point >= 0)
    return idx, path_point[idx]


def split_sorties(path, path_point, scene, leg: Callable | None = None, *, gimbal: bool | None = None) -> list[Sortie]:
    """Split a tour into battery- and item-feasible sorties of least total time.

    Route first, cluster second: the points keep the tour's order and the
    sorties are consecutive runs of it. Sortie ``i..j`` flies the re-entry
    leg ``leg(DEPOT, o_i)``, the tour's own legs ``o_i -> ... -> o_j`` and
    the return leg ``leg(o_j, DEPOT)`` (the tour's own first and last legs
    where the run starts or ends the tour). The cut points minimise the sum
    of estimated flight times, a shortest path over the ``k + 1`` split
    points (O(k^2) with the runs that exceed the battery pruned).

    Parameters
    ----------
    path : (w, 3)
        The tour, from ``scene.depot`` through every point back to
        ``scene.depot`` (:attr:`Plan.path`); metres, local ENU.
    path_point : (w,) int
        Inspection point per vertex, -1 for transit (:attr:`Plan.path_point`).
        Every point appears once.
    scene : Scene
        ``vehicle.max_flight_time`` (s) and ``vehicle.max_items`` bound each
        sortie; ``None`` means unlimited. ``camera`` counts photo items.
    leg : callable, optional
        ``leg(a, b) -> (m, 3)`` polyline from ``a`` to ``b`` (both included),
        each an inspection point index or :data:`DEPOT`, planned on the
        roadmap like any other leg. Needed only when the tour must be split.
    gimbal : bool, optional
        Whether each stop carries a gimbal item; by default when the scene
        has a ``camera``.

    Returns
    -------
    list of Sortie
        One sortie (the tour itself) when it fits.

    Raises
    ------
    SortieError
        A point cannot be reached and returned from within one battery (or
        one mission's ``max_items``): names the point, its time and the limit.
    """
    path = np.asarray(path, float).reshape(-1, 3)
    path_point = np.asarray(path_point, int)
    v = scene.vehicle
    depot = np.asarray(scene.depot, float)
    start = np.asarray(scene.start, float)
    max_t = math.inf if v.max_flight_time is None else float(v.max_flight_time)
    max_n = math.inf if v.max_items is None else int(v.max_items)
    if gimbal is None:
        gimbal = scene.camera is not None
    per_stop = int(bool(gimbal)) + int(scene.camera is not None and bool(scene.camera.trigger))
    speed = float(v.max_speed)
    hold = float(v.hold_time) + STOP_OVERHEAD  # per stop: the hold and the settling (see estimate_flight_time)

    vidx, order = _stretches(path, path_point)
    k = len(order)
    if k == 0:
        raise SortieError("tour: no inspection point to split")
    climb = float(rest_to_rest_time(depot[2] - start[2], min(speed, CLIMB_SPEED)))
    descent = float(rest_to_rest_time(depot[2] - start[2], min(speed, DESCENT_SPEED)))
    def length(pl):
        return float(np.linalg.norm(np.diff(pl, axis=0), axis=1).sum()) if len(pl) > 1 else 0.0

    # The tour's own legs between consecutive points: time and waypoints they add.
    mid_t = np.array([float(rest_to_rest_time(length(path[vidx[t] : vidx[t + 1] + 1]), speed)) for t in range(k - 1)])
    mid_w = np.diff(vidx).astype(float)  # waypoints added (transit + the next point)
    S_t = np.concatenate([[0.0], np.cumsum(mid_t)])
    S_w = np.concatenate([[0.0], np.cumsum(mid_w)])

    own_in = path[: vidx[0] + 1]
    own_out = path[vidx[-1] :]
    whole_t = climb + float(rest_to_rest_time(length(own_in), speed)) + S_t[-1] + hold * k \
        + float(rest_to_rest_time(length(own_out), speed)) + descent
    whole_items = 3 + (len(path) - 1) + per_stop * k
    if whole_t <= max_t and whole_items <= max_n:
        return [_sortie(path, path_point, scene, per_stop, "last")]
    if leg is None:
        raise SortieError("tour: exceeds the vehicle's limits and no leg planner was given to split it")

    legs_in, legs_out = [], []
    for t in range(k):
        a = own_in if t == 0 else np.asarray(leg(DEPOT, int(order[t])), float).reshape(-1, 3)
        b = own_out if t == k - 1 else np.asarray(leg(int(order[t]), DEPOT), float).reshape(-1, 3)
        legs_in.append(a)
        legs_out.append(b)
    in_t = np.array([float(rest_to_rest_time(length(a), speed)) for a in legs_in])
    out_t = np.array([float(rest_to_rest_time(length(b), speed)) for b in legs_out])
    in_w = np.array([len(a) - 1 for a in legs_in], float)  # depot excluded, the point included
    out_w = np.array([len(b) - 1 for b in legs_out], float)  # the point excluded, depot included

    def run_time(i, j):  # points i..j inclusive (vectorised over i)
        return climb + in_t[i] + (S_t[j] - S_t[i]) + hold * (j - i + 1) + out_t[j] + descent

    def run_items(i, j):
        return 3 + in_w[i] + (S_w[j] - S_w[i]) + out_w[j] + per_stop * (j - i + 1)

    for t in range(k):
        tt, nn = run_time(t, t), run_items(t, t)
        if tt > max_t or nn > max_n:
            name = scene.point_names[int(order[t])]
            what = (f"needs {tt:.0f} s there and back, more than vehicle.max_flight_time {max_t:g} s"
                    if tt > max_t else f"needs {nn:.0f} mission items, more than vehicle.max_items {max_n:g}")
            raise SortieError(f"inspection point {name!r} cannot be inspected within one battery: {what}")

    best = np.full(k + 1, np.inf)
    best[0] = 0.0
    prev = np.zeros(k + 1, int)
    lo = 0
    for j in range(k):  # the sortie ending at point j (inclusive), starting at i
        # inner time only grows as i decreases: the feasible starts are i >= lo
        while climb + (S_t[j] - S_t[lo]) + hold * (j - lo + 1) + descent > max_t or \
                3 + (S_w[j] - S_w[lo]) + per_stop * (j - lo + 1) > max_n:
            lo += 1
        i = np.arange(lo, j + 1)
        t = run_time(i, j)
        ok = (t <= max_t) & (run_items(i, j) <= max_n)
        cand = np.where(ok, best[i] + t, np.inf)
        m = int(np.argmin(cand))  # first minimum: deterministic
        best[j + 1] = cand[m]
        prev[j + 1] = i[m]
    cuts = [k]
    while cuts[-1] > 0:
        cuts.append(int(prev[cuts[-1]]))
    cuts.reverse()

    sorties = []
    for s in range(len(cuts) - 1):
        i, j = cuts[s], cuts[s + 1] - 1
        pieces = [legs_in[i][:-1], path[vidx[i] : vidx[j] + 1], legs_out[j][1:]]
        sp = np.vstack([p for p in pieces if len(p)])
        spp = np.full(len(sp), -1)
        n_in = len(legs_in[i]) - 1
        spp[n_in : n_in + vidx[j] - vidx[i] + 1] = path_point[vidx[i] : vidx[j] + 1]
        if j == k - 1:
            reason = "last"
        else:
            why = []
            if run_time(i, j + 1) > max_t:
                why.append("max_flight_time")
            if run_items(i, j + 1) > max_n:
                why.append("max_items")
            reason = " and ".join(why) if why else "shorter total"
        sorties.append(_sortie(sp, spp, scene, per_stop, reason))
    return sorties


def _sortie(path, path_point, scene, per_stop, reason) -> Sortie:
    start = np.asarray(scene.start, float)
    poly = np.vstack([start, path, start])
    stops = np.concatenate([[False], path_point >= 0, [False]])
    t = estimate_flight_time(poly, stops, scene.vehicle)
    k = int((path_point >= 0).sum())
    return Sortie(
        order=path_point[path_point >= 0].copy(),
        path=path,
        path_point=path_point,
        time=t,
        length=float(np.linalg.norm(np.diff(poly, axis=0), axis=1).sum()),
        items=3 + (len(path) - 1) + per_stop * k,
        reason=reason,
    )
