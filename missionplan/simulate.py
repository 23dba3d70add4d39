"""Between missionplan and the simulator: Missions and mission files to ``sitl`` waypoints.

``sitl`` knows nothing about planning; this module turns what missionplan
produces (a :class:`~missionplan.mission.Mission`, or a mission file read
back by :mod:`missionplan.export.read`) into :class:`sitl.Waypoint` lists,
measures clearance with the exact polytope distances of
:mod:`missionplan.geometry.polytope`, and gives the planner's simulated edge
weights (:func:`simulated_leg_times`).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import MissionFileError, SafetyError
from .export.items import item_stops
from .geometry.polytope import point_distance
from .geometry.obstacles import ObstacleSet

__all__ = [
    "SAFETY_FRACTION",
    "PAD_RADIUS",
    "model_params",
    "sim_ground",
    "check_above_ground",
    "mission_waypoints",
    "flightplan_waypoints",
    "obstacle_distance",
    "fly_mission",
    "check_clearance",
    "simulated_leg_times",
]

#: A flown trajectory nearer an obstacle than this fraction of the scene's
#: ``clearance`` fails ``missionplan fly`` (the planned legs keep the full
#: clearance; corner cutting inside r-bar and overshoot eat into it).
SAFETY_FRACTION = 0.5
#: Metres: the smallest platform a start above the scene's ground stands on (docs/sitl.md, "Ground").
PAD_RADIUS = 1.0


def sim_ground(scene):
    """The simulator's :class:`sitl.Ground` for ``scene`` (None without a scene: the plane through the start).

    The ground plane is the scene's ``ground``. A start above it (on a roof)
    stands on a platform there, of radius ``max(PAD_RADIUS,
    vehicle.acceptance_radius)`` (a landing descends once within the
    acceptance radius of the start, so it touches down on the platform): the
    take-off leaves it and the landing comes back to it, as the planner's
    take-off and landing column does, and every other waypoint may be
    anywhere above the ground plane, as the planner and ``check`` allow.
    """
    import sitl  # noqa: PLC0415 - the numba-compiled simulator, loaded only when something is flown or timed

    if scene is None or scene.ground is None:
        return None
    start = np.asarray(scene.start, float)
    if scene.ground >= start[2]:
        return sitl.Ground(float(scene.ground))
    return sitl.Ground(float(scene.ground), pad=tuple(start),
                       pad_radius=max(PAD_RADIUS, float(scene.vehicle.acceptance_radius)))


def check_above_ground(start, waypoints, ground=None) -> None:
    """Refuse a mission that goes below the simulator's ground before flying it (it would never get there).

    Raises
    ------
    MissionFileError
        Naming the first such waypoint; without a scene the ground is the
        plane through the mission's home.
    """
    z = float(start[2]) if ground is None else ground.z
    for k, w in enumerate(waypoints):
        if w.kind != "land" and w.position[2] < z - 1e-6:
            where = "the scene's ground" if ground is not None else "home's plane, the ground without --scene"
            raise MissionFileError(f"waypoint {k} (z {w.position[2]:.3g}) is below {where} (z {z:.3g}): the "
                                   "simulated vehicle cannot fly there" + ("" if ground is not None else
                                                                          "; give --scene for the scene's ground"))

def model_params(model: str | None = None, scene=None):
    """The simulator's parameters for ``model``: ``"paper"``, ``"px4"``, or a YAML file of overrides.

    ``None`` takes the scene's ``vehicle.model`` (``"paper"`` without a scene).

    Raises
    ------
    MissionFileError
        An unreadable or invalid parameter file (the message names the key).
    """
    import sitl  # noqa: PLC0415 - the numba-compiled simulator, loaded only when something is flown or timed

    if model is None:
        model = scene.vehicle.model if scene is not None else "paper"
    if str(model) in sitl.MODELS:
        return sitl.QuadrotorParams.preset(str(model))
    try:
        return sitl.QuadrotorParams.from_yaml(model)
    except sitl.ParamsError as exc:
        raise MissionFileError(f"--model {model}: {exc} (or name a model: {', '.join(sitl.MODELS)})") from None


def mission_waypoints(mission) -> list:
    """The simulator's waypoints for ``mission``: take-off, its waypoints, landing.

    The take-off is a stop at ``mission.takeoff_point`` (the vertical climb
    ends before any horizontal motion, so the climb column stays the one the
    planner checked), facing the first waypoint's yaw; the landing flies
    level to above ``start`` (the last waypoint already is) and descends.
    """
    import sitl  # noqa: PLC0415 - the numba-compiled simulator, loaded only when something is flown or timed

    n = len(mission)
    yaw = np.asarray(mission.yaw, float)
    acc = np.asarray(mission.acceptance, float)
    first_acc = float(acc[0]) if n else 0.3
    out = [sitl.Waypoint("takeoff", mission.takeoff_point, yaw_deg=float(yaw[0]) if n else math.nan,
                         stop=True, acceptance=first_acc)]
    for i in range(n):
        out.append(sitl.Waypoint("waypoint", mission.positions[i], yaw_deg=float(yaw[i]),
                                 stop=bool(mission.stop[i]), hold=float(mission.hold[i]) if mission.stop[i] else 0.0,
                                 acceptance=float(acc[i])))
    out.append(sitl.Waypoint("land", mission.start, acceptance=first_acc))
    return out


def flightplan_waypoints(fp, scene=None, acceptance: float = 0.3):
    """``(start, waypoints, speed)`` of a mission file read by :func:`missionplan.export.read.load_flight_plan`.

    Stops come from the items alone (:func:`missionplan.export.items.item_stops`:
    a hold in param 1), with or without ``scene``; nothing is matched by
    distance. Waypoints without an acceptance radius take the scene's
    ``acceptance_radius`` (else ``acceptance``).

    Raises
    ------
    MissionFileError
        No waypoints, or no speed anywhere (neither DO_CHANGE_SPEED nor a scene).
    """
    import sitl  # noqa: PLC0415 - the numba-compiled simulator, loaded only when something is flown or timed

    if len(fp.positions) == 0:
        raise MissionFileError("mission file: no NAV_WAYPOINT items to fly")
    default_acc = scene.vehicle.acceptance_radius if scene is not None else acceptance
    speed = fp.speed if fp.speed is not None else (scene.vehicle.max_speed if scene is not None else None)
    if speed is None:
        raise MissionFileError("mission file: no DO_CHANGE_SPEED item; give --scene for the vehicle's max_speed")
    stop, linger = item_stops(fp.hold)
    start = np.asarray(fp.start, float)
    wps = []
    if fp.takeoff is not None:
        top = np.array([start[0], start[1], fp.takeoff[2]])
        wps.append(sitl.Waypoint("takeoff", top, yaw_deg=fp.takeoff_yaw, stop=True, acceptance=default_acc))
    for i, pos in enumerate(fp.positions):
        acc = fp.acceptance[i] if math.isfinite(fp.acceptance[i]) else default_acc
        wps.append(sitl.Waypoint("waypoint", pos, yaw_deg=float(fp.yaw[i]), stop=bool(stop[i]),
                                 hold=float(linger[i]), acceptance=float(acc)))
    if fp.land is not None:
        wps.append(sitl.Waypoint("land", fp.land, acceptance=default_acc))
    return start, wps, float(speed)


def obstacle_distance(obstacles: ObstacleSet):
    """A ``distance(points (m, 3)) -> (m,)`` callable: metres to the nearest obstacle (0 inside).

    Exact (:func:`missionplan.geometry.polytope.point_distance`), with bounding boxes
    skipping polytopes that cannot be nearer than the best found so far.
    """

    def distance(points) -> np.ndarray:
        x = np.atleast_2d(np.asarray(points, float))
        best = np.full(len(x), np.inf)
        if not len(obstacles):
            return best
        # lower bound of each point's distance to each box, nearest boxes first
        gap = np.maximum(obstacles.lower[None, :, :] - x[:, None, :], 0) + np.maximum(
            x[:, None, :] - obstacles.upper[None, :, :], 0)
        lower = np.linalg.norm(gap, axis=2)  # (m, o)
        for j in np.argsort(lower.min(axis=0), kind="stable"):
            need = np.flatnonzero(lower[:, j] < best)
            if len(need):
                best[need] = np.minimum(best[need], point_distance(x[need], obstacles.polytopes[j]))
        return best

    return distance


def fly_mission(mission, *, params=None, obstacles: ObstacleSet | None = None, progress=None, **kw):
    """Fly ``mission`` in the simulator; see :func:`sitl.fly` (``kw`` goes there).

    Returns
    -------
    sitl.FlightResult
        With the smallest clearance to ``obstacles`` when given.
    """
    import sitl  # noqa: PLC0415 - the numba-compiled simulator, loaded only when something is flown or timed

    params = params or sitl.QuadrotorParams()
    wps = mission_waypoints(mission)
    dist = obstacle_distance(obstacles) if obstacles is not None else None
    return sitl.fly(params, mission.start, wps, float(mission.speed), obstacles=dist, progress=progress, **kw)


def check_clearance(result, clearance: float, fraction: float = SAFETY_FRACTION) -> None:
    """Raise :class:`SafetyError` when the flown trajectory came nearer than ``fraction * clearance``."""
    if result.min_clearance is None:
        return
    limit = fraction * clearance
    if result.min_clearance < limit:
        x, y, z = (float(v) for v in result.clearance_at)
        raise SafetyError(
            f"flown trajectory comes {result.min_clearance:.3f} m from an obstacle at t = "
            f"{result.clearance_time:.2f} s, position ({x:.2f}, {y:.2f}, {z:.2f}); limit is "
            f"{fraction:g} x clearance = {limit:.3f} m (lower acceptance_radius or raise clearance)")


def simulated_leg_times(legs, speed: float, acceptance: float, params=None) -> np.ndarray:
    """Simulated seconds of each polyline leg (``cost: simulated``): see :func:`sitl.leg_times`."""
    import sitl  # noqa: PLC0415 - the numba-compiled simulator, loaded only when something is flown or timed

    return sitl.leg_times(params or sitl.QuadrotorParams(), legs, speed, True, acceptance=acceptance)
