"""Local ENU metres to WGS84 and back, through pymap3d (vectorised).

The local frame is the east-north-up tangent frame at ``origin``; local
(0, 0, 0) is the origin itself. ``origin.alt`` is metres above mean sea
level. pymap3d works with ellipsoidal heights; we hand it the AMSL height
and read its result as AMSL. Over a mission's extent (kilometres) the geoid
is parallel to the ellipsoid to well below a centimetre, so the offset
between the two cancels.

No flat-earth shortcut is written here: over a few kilometres it is off by
metres.
"""

from __future__ import annotations

import numpy as np
import pymap3d

__all__ = ["EXTENT_LIMIT", "enu_to_geodetic", "geodetic_to_enu", "geodetic_to_enu_at_height"]


#: Metres from the local origin that no scene coordinate and no mission waypoint may exceed on
#: any axis: the tangent frame is the mission's only near its origin (a scene 5,000 km out missed
#: its own landing check by 27 km), and a mission's size bounds its simulation.
EXTENT_LIMIT = 10_000.0


def _origin_tuple(origin) -> tuple[float, float, float]:
    if hasattr(origin, "lat"):
        return float(origin.lat), float(origin.lon), float(origin.alt)
    lat, lon, alt = origin
    return float(lat), float(lon), float(alt)


def enu_to_geodetic(points, origin) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Geodetic coordinates of local ENU points.

    Parameters
    ----------
    points : (n, 3) or (3,) array_like
        Metres, local ENU (x east, y north, z up) about ``origin``.
    origin : Origin or (lat, lon, alt)
        WGS84 degrees and metres AMSL of local (0, 0, 0).

    Returns
    -------
    lat, lon, alt : (n,) ndarray
        WGS84 degrees, and metres above mean sea level.

    See Also
    --------
    geodetic_to_enu : the inverse; round trips agree to about 1e-8 m.

    Examples
    --------
    >>> lat, lon, alt = enu_to_geodetic([[1000.0, 0.0, 5.0]], (45.0, 9.0, 100.0))
    >>> round(float(lat[0]), 6), round(float(lon[0]), 6), round(float(alt[0]), 3)
    (44.999999, 9.012683, 105.078)
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {p.shape}")
    lat0, lon0, alt0 = _origin_tuple(origin)
    lat, lon, alt = pymap3d.enu2geodetic(p[:, 0], p[:, 1], p[:, 2], lat0, lon0, alt0, deg=True)
    return np.asarray(lat, float), np.asarray(lon, float), np.asarray(alt, float)


def geodetic_to_enu(lat, lon, alt, origin) -> np.ndarray:
    """Local ENU metres of geodetic points; see `enu_to_geodetic`.

    Parameters
    ----------
    lat, lon : (n,) array_like
        WGS84 degrees.
    alt : (n,) array_like
        Metres above mean sea level.
    origin : Origin or (lat, lon, alt)

    Returns
    -------
    (n, 3) ndarray
        Metres, local ENU about ``origin``.
    """
    lat = np.atleast_1d(np.asarray(lat, dtype=float))
    lon = np.atleast_1d(np.asarray(lon, dtype=float))
    alt = np.atleast_1d(np.asarray(alt, dtype=float))
    lat0, lon0, alt0 = _origin_tuple(origin)
    e, n, u = pymap3d.geodetic2enu(lat, lon, alt, lat0, lon0, alt0, deg=True)
    return np.column_stack([np.asarray(e, float), np.asarray(n, float), np.asarray(u, float)])


def geodetic_to_enu_at_height(lat, lon, up, origin, iterations: int = 4) -> np.ndarray:
    """Local ENU metres of points given by latitude, longitude and local ``z``.

    Mission files store a height above home (MAV_FRAME_GLOBAL_RELATIVE_ALT)
    that our exporters take as local ``z - start z``, not as a difference of
    ellipsoidal heights (the two differ by the Earth's curvature: d^2 / 2R,
    1 mm at 110 m from the origin). This finds the geodetic height whose
    local ``z`` is ``up`` (a few Newton steps, exact to about 1e-9 m), so
    ``enu_to_geodetic`` followed by this returns the original points.

    Parameters
    ----------
    lat, lon : (n,) array_like
        WGS84 degrees.
    up : (n,) array_like
        Local ``z`` wanted, metres.
    origin : Origin or (lat, lon, alt)

    Returns
    -------
    (n, 3) ndarray
        Metres, local ENU; the third column equals ``up``.
    """
    up = np.atleast_1d(np.asarray(up, dtype=float))
    lat0, lon0, alt0 = _origin_tuple(origin)
    h = alt0 + up
    enu = geodetic_to_enu(lat, lon, h, origin)
    for _ in range(iterations):
        h = h + (up - enu[:, 2])
        enu = geodetic_to_enu(lat, lon, h, origin)
    enu[:, 2] = up
    return enu
