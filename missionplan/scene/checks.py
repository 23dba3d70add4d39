"""The scene rules across sections: ground, clearance, take-off column, ceiling.

Part of :mod:`missionplan.scene`; each check raises a `SceneError` naming the
field and the value.
"""

from __future__ import annotations

import numpy as np

from ..errors import SceneError
from ..geometry import polytope as poly
from ..geometry.obstacles import points_clearance_ok, segments_clearance_ok
from .model import takeoff_height

__all__ = ["check_ground", "check_clearance", "check_takeoff", "check_ceiling"]


def _fmt(x: np.ndarray) -> list:
    return [float(f"{v:.6g}") for v in x]


def _nearest(obstacles, point: np.ndarray) -> tuple[str, float]:
    d = [float(poly.point_distance(point[None], o.polytope)[0]) for o in obstacles]
    k = int(np.argmin(d))
    return obstacles[k].name, d[k]


def check_ground(start, points, ground, clearance) -> None:
    if ground is None:
        return
    if start[2] < ground:
        raise SceneError("start", f"is below ground (z {ground:g})", _fmt(start))
    low = np.flatnonzero(points[:, 2] < ground + clearance)
    if len(low):
        i = int(low[0])
        raise SceneError(
            f"inspection_points[{i}]",
            f"is {points[i, 2] - ground:.3g} m above ground (z {ground:g}), less than vehicle.clearance {clearance:g}",
            _fmt(points[i]),
        )


def check_clearance(obstacles, obstacle_set, start, points, clearance) -> None:
    if not obstacles:
        return
    for path, x in (("start", start[None]), ("inspection_points", points)):
        ok = points_clearance_ok(obstacle_set, x, clearance)
        bad = np.flatnonzero(~ok)
        if len(bad):
            i = int(bad[0])
            name, d = _nearest(obstacles, x[i])
            where = path if path == "start" else f"{path}[{i}]"
            text = f"is inside obstacle {name!r}" if d == 0 else f"is {d:.3g} m from obstacle {name!r}"
            raise SceneError(where, f"{text}, nearer than vehicle.clearance {clearance:g}", _fmt(x[i]))


def check_takeoff(obstacles, obstacle_set, start, ground, clearance) -> None:
    if not obstacles:
        return
    top = start + np.array([0.0, 0.0, takeoff_height(start, ground, clearance)])
    if not segments_clearance_ok(obstacle_set, start[None], top[None], clearance)[0]:
        d = [float(poly.segment_distance(start[None], top[None], o.polytope)[0]) for o in obstacles]
        k = int(np.argmin(d))
        raise SceneError(
            "start",
            f"the take-off and landing column up to z {top[2]:g} passes {d[k]:.3g} m from obstacle "
            f"{obstacles[k].name!r}, nearer than vehicle.clearance {clearance:g}",
            _fmt(start),
        )


def check_ceiling(start, points, ground, clearance, ceiling) -> None:
    rel = points[:, 2] - start[2]
    high = np.flatnonzero(rel > ceiling)
    if len(high):
        i = int(high[0])
        raise SceneError(
            f"inspection_points[{i}]",
            f"is {rel[i]:.3g} m above start, higher than geofence.max_altitude {ceiling:g}",
            _fmt(points[i]),
        )
    climb = takeoff_height(start, ground, clearance)
    if climb > ceiling:
        raise SceneError("geofence.max_altitude", f"is below the take-off height {climb:g} m above start", ceiling)
