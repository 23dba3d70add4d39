"""Coverage of a mesh obstacle: samples on its triangles, occlusion through its BVH, viewpoints clear of it.

Checked against trimesh: its even surface sampling and its own ray casting
(first hit along the sight line) give an independent covered area.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from missionplan.coverage import generate_viewpoints, measure
from missionplan.scene import parse_scene


def _u_scene(mesh_dir, **coverage):
    raw = {
        "missionplan": 1, "start": [6.0, 16.0, 0.0], "ground": 0.0,
        "vehicle": {"clearance": 0.5},
        "camera": {"hfov": 70.0, "vfov": 52.0},
        "coverage": {"distance": [2.0, 5.0], "resolution": 0.25, **coverage},
        "obstacles": [{"name": "ubuilding", "mesh": {"file": "ubuilding.obj"}}],
        "planner": {"intermediate_points": 300, "global_intermediate_points": 300},
    }
    return parse_scene(raw, source=str(mesh_dir / "scene.yaml"))


def test_courtyard_view_matches_trimesh_ray_casting(mesh_dir):
    """A camera outside the courtyard looking in past the west arm: covered m^2 within 4 % of trimesh's count."""
    import trimesh

    s = _u_scene(mesh_dir, resolution=0.1, distance=[2.0, 9.0])
    cam, yaw, pitch = np.array([2.0, 12.5, 4.0]), 150.0, -10.0
    r = measure(s, [cam], [yaw], [pitch])
    mesh = trimesh.load(mesh_dir / "ubuilding.obj", force="mesh")
    pts, tri = trimesh.sample.sample_surface_even(mesh, 150_000, seed=3)
    nrm = mesh.face_normals[tri]
    keep = ~((nrm[:, 2] < -0.99) & (pts[:, 2] < 1e-6))  # the ground face is not a target
    pts, nrm = pts[keep], nrm[keep]
    per_point = (mesh.area - 12 * 10 + 6 * 6) / len(pts)  # the ground face removed: 12 x 10 less the courtyard
    R = Rotation.from_euler("ZY", [90.0 - yaw, -pitch], degrees=True).as_matrix()
    d = pts - cam
    loc = d @ R
    dist = np.linalg.norm(d, axis=1)
    ok = (dist >= 2.0) & (dist <= 9.0) & (loc[:, 0] > 0)
    ok &= np.abs(loc[:, 1]) <= math.tan(math.radians(35)) * loc[:, 0]
    ok &= np.abs(loc[:, 2]) <= math.tan(math.radians(26)) * loc[:, 0]
    ok &= np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", -d, nrm) / dist, -1, 1))) <= 60.0
    idx = np.flatnonzero(ok)
    hit, ray, _ = mesh.ray.intersects_location(np.repeat(cam[None], len(idx), axis=0), d[idx] / dist[idx, None],
                                              multiple_hits=False)
    first = np.full(len(idx), np.inf)
    first[ray] = np.linalg.norm(hit - cam, axis=1)
    visible = first >= dist[idx] - 1e-3
    brute = visible.sum() * per_point
    assert brute > 3.0 and (~visible).sum() > 100  # a real view, with a real occluded part
    assert r.covered_m2 == pytest.approx(brute, rel=0.04)


def test_generated_viewpoints_cover_the_building_and_keep_clear(mesh_dir):
    """Viewpoints reach the goal and stand at least clearance from every triangle (trimesh's closest point)."""
    import trimesh

    s = _u_scene(mesh_dir, resolution=0.5)
    vp = generate_viewpoints(s)
    assert vp.coverage.fraction >= 0.99
    assert vp.coverage.coverable_m2 > 0.9 * vp.coverage.targets_m2
    assert {lab.split(":")[0] for lab in vp.coverage.prepared.samples.labels} == {"ubuilding"}
    mesh = trimesh.load(mesh_dir / "ubuilding.obj", force="mesh")
    _, dist, _ = trimesh.proximity.closest_point(mesh, vp.positions)
    assert dist.min() >= 0.5
    assert not mesh.contains(vp.positions).any()
    assert vp.positions[:, 2].min() >= 0.5
