"""Mesh obstacles: loading, the shape of ``Obstacle.mesh``, and the decomposition's containment proof."""

from __future__ import annotations

import numpy as np

from missionplan.geometry.decompose import decompose
from missionplan.geometry.mesh import load_mesh
from missionplan.geometry.meshdist import TriangleIndex, point_triangle_distance, segment_triangle_distance


def test_obstacle_mesh_holds_the_original_triangles(mesh_dir, mesh_scene):
    """Every convex part of a mesh obstacle carries the same MeshSource: vertices (n, 3), faces (m, 3), watertight."""
    import trimesh

    s = mesh_scene(mesh_dir, "torus.stl", [[0, 0, 3], [7, 0, 3]])
    parts = [o for o in s.obstacles if o.mesh is not None]
    assert len(parts) >= 2 and all(o.mesh is parts[0].mesh for o in parts)
    assert [o.name for o in parts] == [f"model#{k}" for k in range(len(parts))]
    m = parts[0].mesh
    assert s.meshes == (m,)
    assert m.vertices.shape[1] == 3 and m.faces.shape[1] == 3 and m.watertight and m.handling == "solid"
    assert not m.vertices.flags.writeable and not m.faces.flags.writeable
    ref = trimesh.load(mesh_dir / "torus.stl")  # trimesh's own reading, processed
    assert len(m.faces) == len(ref.faces) == 480
    assert abs(trimesh.Trimesh(m.vertices, m.faces).volume - ref.volume) < 1e-6 * ref.volume  # STL: float32
    assert trimesh.Trimesh(m.vertices, m.faces).volume > 0  # outward


def test_parts_contain_every_triangle(mesh_dir):
    """The union of the enlarged parts holds the surface: dense surface samples lie in some part (independent of the proof)."""
    import trimesh

    mesh = load_mesh(mesh_dir / "torus.stl", name="t", where="f")
    dec = decompose(mesh, 0.05)
    assert 0 < dec.margin < 0.05
    samples, _ = trimesh.sample.sample_surface_even(trimesh.Trimesh(mesh.vertices, mesh.faces), 20000, seed=1)
    samples = np.vstack([samples, mesh.vertices])
    held = np.zeros(len(samples), bool)
    for q in dec.parts:
        held |= q.contains(samples, tol=1e-9)
    assert held.all(), f"{(~held).sum()} surface samples outside every part"


def test_triangle_distances_against_brute_force(mesh_dir):
    """Exact segment/point-to-triangle distances agree with dense sampling of the segment, and fcl with numpy."""
    mesh = load_mesh(mesh_dir / "torus.stl", name="t", where="f")
    index = TriangleIndex(mesh)
    rng = np.random.default_rng(3)
    p = rng.uniform(-6, 6, (60, 3)) + [0, 0, 3]
    q = p + rng.normal(0, 1.5, (60, 3))
    exact = index.segment_distances(p, q, exact_below=np.inf)
    by_fcl = index.segment_distances(p, q, exact_below=0.0)
    assert np.abs(exact - by_fcl).max() < 1e-4
    t = np.linspace(0, 1, 801)[:, None]
    for i in range(0, 60, 6):
        pts = p[i] + t * (q[i] - p[i])
        dense = point_triangle_distance(pts[:, None], index.tri[None]).min()
        assert exact[i] <= dense + 1e-12 and dense - exact[i] < 0.02 * np.linalg.norm(q[i] - p[i])
    # A segment through the tube crosses the surface: distance 0.
    assert segment_triangle_distance(np.array([4.0, 0, 0]), np.array([4.0, 0, 6]), index.tri).min() == 0.0
    assert index.inside([[4.0, 0, 3], [0, 0, 3], [9, 0, 3]]).tolist() == [True, False, False]
