"""Geodesy: pymap3d round trips, and a check against the WGS84 radius of curvature."""

from __future__ import annotations

import math

import numpy as np
import pytest

from missionplan.geometry.geodesy import enu_to_geodetic, geodetic_to_enu, geodetic_to_enu_at_height
from missionplan.scene import Origin

ORIGIN = Origin(lat=45.4785, lon=9.2272, alt=122.0)
A = 6378137.0  # WGS84 semi-major axis, m
F = 1 / 298.257223563
E2 = F * (2 - F)


def test_round_trip_below_micrometre():
    """ENU -> geodetic -> ENU over a 10 km cube returns the points within 1e-6 m."""
    rng = np.random.default_rng(0)
    pts = rng.uniform([-5000, -5000, -50], [5000, 5000, 500], size=(2000, 3))
    lat, lon, alt = enu_to_geodetic(pts, ORIGIN)
    back = geodetic_to_enu(lat, lon, alt, ORIGIN)
    assert np.abs(back - pts).max() < 1e-6


def test_round_trip_at_local_height():
    """geodetic_to_enu_at_height inverts enu_to_geodetic given the local z (as mission files store it)."""
    pts = np.array([[10.0, -1.0, 0.0], [800.0, 600.0, 30.0], [-2500.0, 40.0, 5.0]])
    lat, lon, _ = enu_to_geodetic(pts, ORIGIN)
    back = geodetic_to_enu_at_height(lat, lon, pts[:, 2], (ORIGIN.lat, ORIGIN.lon, ORIGIN.alt))
    assert np.abs(back - pts).max() < 1e-6


def test_one_kilometre_east_matches_radius_of_curvature():
    """1 km east along the tangent plane moves longitude by atan(1000 / ((N + h) cos phi)).

    The east unit vector is horizontal and perpendicular to the radius from
    the Earth's axis, so this is exact; N is the prime-vertical radius of
    curvature of WGS84.
    """
    phi = math.radians(ORIGIN.lat)
    n = A / math.sqrt(1 - E2 * math.sin(phi) ** 2)
    r = (n + ORIGIN.alt) * math.cos(phi)
    want = math.degrees(math.atan(1000.0 / r))
    lat, lon, _ = enu_to_geodetic([[1000.0, 0.0, 0.0]], ORIGIN)
    # 1e-3 m of arc at this radius, in degrees
    assert abs((lon[0] - ORIGIN.lon) - want) < math.degrees(1e-3 / r)
    assert 78.0e3 < 1000.0 / want < 78.4e3  # metres per degree of longitude at 45.5 deg N


def test_one_kilometre_north_matches_meridian_radius():
    """1 km north moves latitude by about 1000 / (M + h) (M: meridian radius), within 1e-3 m."""
    phi = math.radians(ORIGIN.lat)
    m = A * (1 - E2) / (1 - E2 * math.sin(phi) ** 2) ** 1.5
    lat, lon, _ = enu_to_geodetic([[0.0, 1000.0, 0.0]], ORIGIN)
    arc = math.radians(lat[0] - ORIGIN.lat) * (m + ORIGIN.alt)
    assert abs(arc - 1000.0) < 1e-3
    assert abs(lon[0] - ORIGIN.lon) < 1e-12


def test_shapes_and_origin_forms():
    lat, lon, alt = enu_to_geodetic([0.0, 0.0, 0.0], (45.0, 9.0, 10.0))
    assert lat.shape == (1,) and alt[0] == pytest.approx(10.0)
    with pytest.raises(ValueError, match="shape"):
        enu_to_geodetic(np.zeros((2, 2)), ORIGIN)
