"""Surfaces: the nearest obstacle point of any point, and the headings that face it.

One helper (:func:`nearest_surface`) serves the stop yaw, the gimbal pitch and
any later camera aiming, so they agree.
"""

from __future__ import annotations

import numpy as np

from .polytope import closest_points

__all__ = ["compass_heading", "nearest_surface", "facing_yaw"]


def compass_heading(vectors) -> np.ndarray:
    """Compass degrees [0, 360) of ENU direction vectors (0 north, 90 east).

    Examples
    --------
    >>> compass_heading([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]).tolist()
    [90.0, 180.0]
    """
    v = np.atleast_2d(np.asarray(vectors, float))
    return np.mod(np.degrees(np.arctan2(v[:, 0], v[:, 1])), 360.0)


def nearest_surface(scene, points) -> tuple[np.ndarray, np.ndarray]:
    """Nearest point on any obstacle, and its distance, for each point (metres, local ENU).

    NaN points and inf distances where the scene has no obstacles.
    """
    pts = np.atleast_2d(np.asarray(points, float))
    best = np.full(len(pts), np.inf)
    nearest = np.full_like(pts, np.nan)
    for obs in scene.obstacles:
        c, d = closest_points(pts, obs.polytope)
        better = d < best
        best[better] = d[better]
        nearest[better] = c[better]
    return nearest, best


def facing_yaw(scene, indices=None) -> np.ndarray:
    """Compass degrees from each inspection point towards its nearest obstacle surface point.

    NaN where the scene has no obstacles.
    """
    pts = scene.points if indices is None else scene.points[np.asarray(indices)]
    if not scene.obstacles:
        return np.full(len(pts), np.nan)
    return compass_heading(nearest_surface(scene, pts)[0] - pts)
