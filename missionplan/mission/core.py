"""The Mission: what the vehicle flies, in local ENU, before any file format.

A :class:`Mission` is take-off at ``start`` (a vertical climb of
``takeoff_height``), then its waypoints in order, then a vertical landing at
``start``. The last waypoint is the point above ``start`` the landing
descends from. Exporters (``missionplan.export``) and the simulator
(``sitl``) consume this and nothing of the planner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.surfaces import compass_heading, facing_yaw
from ..scene import Camera, Origin
from .camera import apply_camera

__all__ = ["Mission", "from_plan", "path_yaw"]


@dataclass(frozen=True, eq=False)
class Mission:
    """Waypoints in local ENU metres.

    Attributes
    ----------
    name : str
    origin : Origin or None
        Geodetic position of local (0, 0, 0); needed by geodetic exports.
    start : (3,)
        Take-off and landing position.
    takeoff_height : float
        Metres climbed vertically above ``start`` before the first waypoint.
    speed : float
        Cruise speed, m/s (the DO_CHANGE_SPEED after take-off).
    positions : (n, 3)
        Waypoints after take-off. The last one is ``start + [0, 0, takeoff_height]``.
    yaw : (n,)
        Compass degrees at each waypoint (0 north, 90 east), never NaN.
    stop : (n,) bool
        True at inspection points: the vehicle stops there (hold ``hold``).
    hold : (n,)
        Seconds hovering at each stop (0 for pass-through waypoints).
    acceptance : (n,)
        Acceptance radius, metres (``acceptance_radius`` at pass-through waypoints).
    point : (n,) int
        Index of the scene inspection point a waypoint is, -1 for transit.
    point_names : tuple of str
        Name of each waypoint's inspection point, "" for transit.
    gimbal_pitch : (n,) or None
        Degrees (0 level, -90 down) to set before each stop; NaN for transit.
    camera : Camera or None
        Camera actions (photo after each hold), when the scene asks for them.
    """

    name: str
    origin: Origin | None
    start: np.ndarray
    takeoff_height: float
    speed: float
    positions: np.ndarray
    yaw: np.ndarray
    stop: np.ndarray
    hold: np.ndarray
    acceptance: np.ndarray
    point: np.ndarray
    point_names: tuple
    gimbal_pitch: np.ndarray | None = None
    camera: Camera | None = None

    def __len__(self) -> int:
        return len(self.positions)

    @property
    def takeoff_point(self) -> np.ndarray:
        """Top of the take-off climb, (3,)."""
        return self.start + np.array([0.0, 0.0, self.takeoff_height])

    @property
    def polyline(self) -> np.ndarray:
        """Everything the vehicle flies: start, climb, waypoints, landing; (n + 3, 3)."""
        return np.vstack([self.start, self.takeoff_point, self.positions, self.start])

    @property
    def length(self) -> float:
        """Metres along :attr:`polyline`."""
        return float(np.linalg.norm(np.diff(self.polyline, axis=0), axis=1).sum())


def path_yaw(scene, path, path_point) -> np.ndarray:
    """Compass heading (degrees) at each vertex of ``path[1:]``, as :func:`from_plan` flies it.

    An inspection point's own ``yaw`` if the scene gives one, else facing the
    nearest obstacle surface; in transit, the heading of the leg arriving at
    the vertex (the previous heading on vertical legs).
    """
    point = np.asarray(path_point[1:], int)
    stop = point >= 0
    legs = np.diff(np.asarray(path, float).reshape(-1, 3), axis=0)
    yaw = compass_heading(legs)
    flat = np.linalg.norm(legs[:, :2], axis=1) < 1e-6
    for i in np.flatnonzero(flat):  # vertical legs keep the heading before them
        yaw[i] = yaw[i - 1] if i else 0.0
    yaw[stop] = point_yaw(scene, point[stop], yaw[stop])
    return yaw


def point_yaw(scene, idx, fallback) -> np.ndarray:
    """Compass heading at inspection points ``idx``: their own ``yaw``, else facing the nearest surface, else ``fallback``."""
    idx = np.asarray(idx, int)
    wanted = scene.yaw[idx]
    facing = facing_yaw(scene, idx)
    return np.mod(np.where(np.isfinite(wanted), wanted, np.where(np.isfinite(facing), facing, fallback)), 360.0)


def from_plan(plan) -> Mission:
    """The mission that flies a plan: take-off, its path, landing at ``start``.

    Yaw: an inspection point's own ``yaw`` if the scene gives one, else
    facing the nearest obstacle surface; in transit, the heading of the leg
    arriving at the waypoint (the previous heading on vertical legs).
    """
    scene = plan.scene
    positions = np.asarray(plan.path[1:], float)
    point = np.asarray(plan.path_point[1:], int)
    stop = point >= 0
    yaw = path_yaw(scene, plan.path, plan.path_point)
    v = scene.vehicle
    names = tuple(scene.point_names[p] if p >= 0 else "" for p in point)
    mission = Mission(
        name=scene.name,
        origin=scene.origin,
        start=np.asarray(scene.start, float),
        takeoff_height=float(scene.takeoff_height),
        speed=float(v.max_speed),
        positions=positions,
        yaw=np.round(yaw, 6),
        stop=stop,
        hold=np.where(stop, v.hold_time, 0.0),
        acceptance=np.full(len(positions), v.acceptance_radius),
        point=point,
        point_names=names,
    )
    return apply_camera(mission, scene)
