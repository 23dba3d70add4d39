"""The geofence of a mission: an inclusion polygon around everything it flies.

`mission_fence` gives the ``fence=`` argument of
`missionplan.export.qgc_plan.qgc_plan_dict` / ``write_qgc_plan``: the 2-D
convex hull of every point the mission flies (``start``, the take-off
climb, the waypoints, the landing), grown by ``geofence.margin`` metres, as
WGS84 latitudes and longitudes. The growth is the hull's Minkowski sum
with a regular :data:`SIDES`-gon *circumscribing* the margin circle, so
every point within ``margin`` of the flown path is inside the fence
(never less than ``margin``, at most ``margin / cos(pi / SIDES)``, 1.6 %
more at 32 sides).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..errors import ExportError
from ..geometry.geodesy import enu_to_geodetic

__all__ = ["SIDES", "fence_polygon", "mission_fence"]

#: Sides of the polygon standing for the margin circle.
SIDES = 32


def fence_polygon(points, margin: float) -> np.ndarray:
    """Convex polygon containing every point within ``margin`` of ``points`` (horizontally).

    Parameters
    ----------
    points : (n, 2) or (n, 3)
        Metres, local ENU (z ignored).
    margin : float
        Metres, > 0.

    Returns
    -------
    (v, 2)
        Vertices counter-clockwise, metres, local ENU.

    Examples
    --------
    >>> p = fence_polygon([[0, 0], [10, 0]], 1.0)
    >>> bool(p[:, 0].min() <= -1.0 and p[:, 0].max() >= 11.0 and p[:, 1].min() <= -1.0)
    True
    """
    xy = np.asarray(points, float).reshape(len(points), -1)[:, :2]
    if not (margin > 0):
        raise ValueError(f"margin must be positive (got {margin!r})")
    try:
        xy = xy[ConvexHull(xy).vertices]
    except (QhullError, ValueError):  # fewer than 3 points, or all collinear: grow them all
        xy = np.unique(xy, axis=0)
    r = margin / math.cos(math.pi / SIDES)
    ang = (np.arange(SIDES) + 0.5) * (2 * math.pi / SIDES)
    ring = r * np.c_[np.cos(ang), np.sin(ang)]
    grown = (xy[:, None, :] + ring[None]).reshape(-1, 2)
    hull = ConvexHull(grown)
    return grown[hull.vertices]


def mission_fence(mission, scene) -> dict | None:
    """The inclusion fence of ``mission`` for ``qgc_plan_dict(..., fence=...)``.

    Parameters
    ----------
    mission : Mission
        Its :attr:`~missionplan.mission.Mission.polyline` is what is fenced.
    scene : Scene
        ``geofence.margin`` (metres) and ``geofence.max_altitude`` (metres
        above start); ``None`` is returned when the scene has no ``geofence``.

    Returns
    -------
    dict or None
        ``{"polygon": [[lat, lon], ...], "inclusion": True, "max_altitude": m or None}``.

    Raises
    ------
    ExportError
        The mission has no ``origin``.
    """
    gf = scene.geofence
    if gf is None:
        return None
    if mission.origin is None:
        raise ExportError("origin: the scene has no `origin`; a geofence needs latitudes and longitudes")
    poly = fence_polygon(mission.polyline, float(gf.margin))
    z = float(np.asarray(mission.start, float)[2])
    lat, lon, _ = enu_to_geodetic(np.c_[poly, np.full(len(poly), z)], mission.origin)
    return {
        "polygon": [[float(a), float(b)] for a, b in zip(lat, lon)],
        "inclusion": True,
        "max_altitude": None if gf.max_altitude is None else float(gf.max_altitude),
    }
