"""What a camera sees, checked against a closed form and a brute-force fine grid of our own."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from missionplan.coverage import measure
from missionplan.coverage.occlusion import TriangleBVH
from missionplan.geometry.polytope import box, from_vertices, segments_meet


def _face_grid(lo, hi, h):
    """Fine-grid points (cell centres, spacing h) and outward normals on the 5 faces of a box standing on z = lo[2]."""
    pts, nrm = [], []
    for axis in range(3):
        for side, bound in ((-1.0, lo), (1.0, hi)):
            if axis == 2 and side < 0:
                continue  # the bottom lies on the ground
            a, b = [k for k in range(3) if k != axis]
            ua = np.arange(lo[a] + h / 2, hi[a], h)
            ub = np.arange(lo[b] + h / 2, hi[b], h)
            g = np.stack(np.meshgrid(ua, ub, indexing="ij"), axis=-1).reshape(-1, 2)
            x = np.empty((len(g), 3))
            x[:, axis] = bound[axis]
            x[:, a], x[:, b] = g[:, 0], g[:, 1]
            n = np.zeros(3)
            n[axis] = side
            pts.append(x)
            nrm.append(np.repeat(n[None], len(x), axis=0))
    return np.vstack(pts), np.vstack(nrm)


def _brute_seen(points, normals, cam, yaw, pitch, hfov, vfov, dist, max_inc, occluder=None):
    """Independent visibility: scipy rotation into the camera frame, angles by arccos, occlusion by dense sampling."""
    R = Rotation.from_euler("ZY", [90.0 - yaw, -pitch], degrees=True).as_matrix()  # columns: forward, left, up
    d = points - cam
    local = d @ R  # (forward, left, up)
    rng = np.linalg.norm(d, axis=1)
    ok = (rng >= dist[0]) & (rng <= dist[1]) & (local[:, 0] > 0)
    ok &= np.abs(local[:, 1]) <= math.tan(math.radians(hfov / 2)) * local[:, 0]
    ok &= np.abs(local[:, 2]) <= math.tan(math.radians(vfov / 2)) * local[:, 0]
    cosang = np.einsum("ij,ij->i", -d, normals) / rng
    ok &= np.degrees(np.arccos(np.clip(cosang, -1, 1))) <= max_inc
    if occluder is not None:
        lo, hi = occluder
        idx = np.flatnonzero(ok)
        t = np.linspace(0.0, 1.0, 160)[None, :, None]  # 2.5 cm steps at most: the post is 0.6 m thick
        along = cam + t * (points[idx][:, None, :] - cam)
        inside = np.all((along >= lo) & (along <= hi), axis=2).any(axis=1)
        ok[idx[inside]] = False
    return ok


def test_square_view_of_a_wall_covers_the_footprint(make_scene):
    """A camera 3 m square in front of a big wall covers 2 d tan(hfov/2) x 2 d tan(vfov/2) of it (closed form)."""
    s = make_scene(obstacles=[{"name": "wall", "box": {"min": [-5, 0, 0], "max": [5, 0.5, 10]}}],
                   coverage={"distance": [1.0, 6.0], "max_incidence": 89.0, "resolution": 0.05})
    r = measure(s, [[0.0, -3.0, 5.0]], [0.0], [0.0])
    expected = (2 * 3 * math.tan(math.radians(35))) * (2 * 3 * math.tan(math.radians(26)))
    assert r.covered_m2 == pytest.approx(expected, rel=0.02)
    assert r.covered_m2 < r.coverable_m2


@pytest.mark.parametrize("cam, yaw, pitch", [
    ([-1.0, -4.0, 2.0], 20.0, 10.0),     # oblique onto the south face and the west edge
    ([-4.0, -3.0, 6.5], 50.0, -35.0),    # from above the south-west corner: three faces
    ([3.5, 0.0, 7.5], 270.0, -60.0),     # from above the east side, looking down
])
def test_covered_area_matches_a_brute_force_grid(make_scene, cam, yaw, pitch):
    """Covered m^2 of one hand-placed camera on a single box equals an independent 1 cm grid count within 2 %."""
    s = make_scene(coverage={"distance": [2.0, 4.0], "max_incidence": 60.0, "resolution": 0.05})
    r = measure(s, [cam], [yaw], [pitch])
    pts, nrm = _face_grid(np.array([-2.0, -1.0, 0.0]), np.array([2.0, 1.0, 5.0]), 0.01)
    seen = _brute_seen(pts, nrm, np.asarray(cam, float), yaw, pitch, 70.0, 52.0, (2.0, 4.0), 60.0)
    brute = seen.sum() * 0.01**2
    assert brute > 1.0  # the camera sees a good part of the box
    assert r.covered_m2 == pytest.approx(brute, rel=0.02)


def test_occluded_part_matches_brute_force(make_scene):
    """A post between the camera and the box hides what dense sampling of each sight line says it hides."""
    post = {"name": "post", "box": {"min": [-0.3, -2.6, 0.0], "max": [0.3, -2.0, 6.0]}}
    s = make_scene(obstacles=BOX_AND(post), coverage={"targets": ["block"], "resolution": 0.05})
    cam, yaw, pitch = np.array([0.0, -4.5, 2.5]), 0.0, 0.0
    r = measure(s, [cam], [yaw], [pitch])
    open_ = measure(make_scene(coverage={"resolution": 0.05}), [cam], [yaw], [pitch])
    pts, nrm = _face_grid(np.array([-2.0, -1.0, 0.0]), np.array([2.0, 1.0, 5.0]), 0.03)
    seen = _brute_seen(pts, nrm, cam, yaw, pitch, 70.0, 52.0, (2.0, 4.0), 60.0,
                       occluder=(np.array([-0.3, -2.6, 0.0]), np.array([0.3, -2.0, 6.0])))
    brute = seen.sum() * 0.03**2
    assert r.covered_m2 < open_.covered_m2 - 1.0  # the post hides over a square metre
    assert r.covered_m2 == pytest.approx(brute, rel=0.03)


def BOX_AND(*more):
    return [{"name": "block", "box": {"min": [-2, -1, 0], "max": [2, 1, 5]}}, *more]


@pytest.mark.parametrize("poly", [box([0, 0, 0], [2, 1, 3]),
                                  from_vertices(np.random.default_rng(4).normal(size=(40, 3)))])
def test_bvh_agrees_with_polytope_clipping(poly):
    """Segments hit a convex body's triangles (BVH) exactly when they meet its half-spaces (clipping)."""
    rng = np.random.default_rng(7)
    P = rng.uniform(-3, 4, size=(4000, 3))
    Q = rng.uniform(-3, 4, size=(4000, 3))
    bvh = TriangleBVH.build(poly.vertices[poly.triangles])
    via_bvh = bvh.segments_hit(P, Q)
    via_clip = segments_meet(P, Q, poly)
    # A segment wholly inside meets the solid but not its surface.
    inside = poly.contains(P) & poly.contains(Q)
    assert via_bvh.sum() > 500 and (~via_bvh).sum() > 500
    assert np.array_equal(via_bvh, via_clip & ~inside)
