"""Mesh obstacles end to end: concave places reached, formats agree, open meshes, certification.

Every mission here is checked against the ORIGINAL triangles by a method
that shares nothing with missionplan's: trimesh's closest-point query on
points every 2 cm along every leg, plus trimesh's own inside test.
"""

from __future__ import annotations

import numpy as np
import pytest

from missionplan.errors import SafetyError, SceneError
from missionplan.mission import from_plan
from missionplan.planning import plan
from missionplan.verify.certify import certify_mission
from missionplan.verify.mesh import certify_polyline


def independent_min_distance(mission, scene) -> float:
    """Smallest distance of the flown legs to each mesh, by trimesh (dense samples; inside counts as 0)."""
    import trimesh

    poly = mission.polyline
    pts = [poly[:1]]
    for a, b in zip(poly[:-1], poly[1:]):
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / 0.02)))
        pts.append(a + np.linspace(0, 1, n)[1:, None] * (b - a))
    pts = np.vstack(pts)
    low = np.inf
    for m in scene.meshes:
        tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
        _, d, _ = trimesh.proximity.closest_point(tm, pts)
        if m.watertight:
            d = np.where(tm.contains(pts), 0.0, d)
        low = min(low, float(d.min()))
    return low


def fly(scene):
    p = plan(scene)
    return from_plan(p)


def test_torus_points_through_its_hole(mesh_dir, mesh_scene):
    """Points in the torus' hole and on both sides are visited, every leg clear of the triangles."""
    s = mesh_scene(mesh_dir, "torus.stl", [[0, 0, 3], [0, 0, 5.2], [6.5, 0, 3], [-6.5, 0, 3]])
    m = fly(s)
    assert certify_mission(m, s) >= s.vehicle.clearance
    assert independent_min_distance(m, s) >= s.vehicle.clearance - 1e-3
    stops = np.asarray(m.positions)[np.asarray(m.stop, bool)]
    assert len(stops) == 4 and np.allclose(np.sort(stops[:, 0]), [-6.5, 0, 0, 6.5])


def test_u_building_courtyard_is_reached(mesh_dir, mesh_scene):
    """Points in the courtyard of a U-shaped block are reached through its open side, not refused."""
    court = [[6.0, 6.0, 2.0], [6.0, 8.5, 4.0], [4.5, 7.0, 3.0]]
    s = mesh_scene(mesh_dir, "ubuilding.obj", court + [[6.0, -1.5, 3.0], [13.5, 5.0, 3.0]], start=(6, -6, 0),
                   concavity=0.02)
    m = fly(s)
    assert independent_min_distance(m, s) >= s.vehicle.clearance - 1e-3
    # The convex hull of the U would swallow the courtyard: the parts do not.
    assert all(not o.polytope.contains(np.array(court), tol=0.0).any() for o in s.obstacles)


def test_binary_and_ascii_stl_give_the_same_mission(mesh_dir, mesh_scene):
    """The two STL encodings of one shape are one mesh, one decomposition and one mission."""
    pts = [[0, 0, 3], [6.5, 0, 3], [0, 6.5, 3]]
    a, b = (mesh_scene(mesh_dir, f, pts) for f in ("torus.stl", "torus-bin.stl"))
    assert np.array_equal(a.meshes[0].vertices, b.meshes[0].vertices)
    assert np.array_equal(a.meshes[0].faces, b.meshes[0].faces)
    ma, mb = fly(a), fly(b)
    assert np.array_equal(ma.positions, mb.positions) and np.array_equal(ma.yaw, mb.yaw)


def test_obj_with_two_objects_is_one_obstacle(mesh_dir, mesh_scene):
    """An OBJ holding two boxes is one mesh obstacle of two bodies; a point between them is reached."""
    s = mesh_scene(mesh_dir, "two.obj", [[5.0, 1.0, 2.0], [1.0, -1.5, 2.0], [9.0, 3.5, 2.0]], start=(5, -5, 0))
    assert len(s.meshes) == 1 and s.meshes[0].watertight and len(s.meshes[0].faces) == 24
    assert len(s.obstacles) == 2  # each convex body is its own part
    m = fly(s)
    assert independent_min_distance(m, s) >= s.vehicle.clearance - 1e-3


def test_open_mesh_is_a_thin_shell(mesh_dir, mesh_scene):
    """A box without its top is an open mesh: a thin shell, clearance measured from its surface, reported so."""
    inside = [2.0, 2.0, 2.5]  # in the open box, 2 m from its walls: reached through the missing top
    s = mesh_scene(mesh_dir, "open.ply", [[-1.0, 2.0, 2.0], [5.0, 2.0, 3.0], inside], start=(2, -4, 0))
    mesh = s.meshes[0]
    assert not mesh.watertight and mesh.handling == "thin shell" and len(mesh.faces) == 10
    m = fly(s)
    assert independent_min_distance(m, s) >= s.vehicle.clearance - 1e-3
    from missionplan.verify.mesh import certify_missions, mesh_report

    assert np.allclose(np.asarray(m.positions)[np.asarray(m.stop, bool)], s.points[np.asarray(m.point)[
        np.asarray(m.stop, bool)]])
    rows, _ = mesh_report(s, certify_missions([m], s))
    assert rows[0]["handling"] == "thin shell" and rows[0]["min_distance"] >= s.vehicle.clearance


def test_a_leg_through_the_mesh_is_refused(mesh_dir, mesh_scene):
    """Certification fails, naming the leg and the mesh, for legs through, inside or too near the triangles."""
    s = mesh_scene(mesh_dir, "torus.stl", [[0, 0, 3]])
    through = np.array([[0.0, 0, 3], [8.0, 0, 3]])  # crosses the tube
    with pytest.raises(SafetyError, match=r"leg 1 of 1.*enters mesh obstacle 'model'"):
        certify_polyline(through, s)
    inside = np.array([[4.0, 0, 3], [4.0, 0.1, 3]])  # wholly inside the tube, touching no triangle
    with pytest.raises(SafetyError, match="enters mesh obstacle 'model'"):
        certify_polyline(inside, s)
    near = np.array([[5.3, -3, 3], [5.3, 3, 3]])  # 0.3 m outside the tube
    with pytest.raises(SafetyError, match=r"passes 0\.\d+ m from mesh obstacle 'model'"):
        certify_polyline(near, s)
    ok = np.array([[5.6, -1, 3], [5.6, 1, 3]])
    assert certify_polyline(ok, s)[0].min_distance == pytest.approx(0.6, abs=0.02)


def test_points_are_validated_against_the_triangles(mesh_dir, mesh_scene):
    """A point inside the solid, or nearer than clearance, is refused naming the point, the mesh and the distance."""
    with pytest.raises(SceneError, match=r"inspection_points\[1\]: is inside mesh obstacle 'model'"):
        mesh_scene(mesh_dir, "torus.stl", [[0, 0, 3], [4.0, 0, 3]])
    with pytest.raises(SceneError, match=r"inspection_points\[0\]: is 0\.2 m from mesh obstacle 'model'"):
        mesh_scene(mesh_dir, "torus.stl", [[5.2, 0, 3]])
    with pytest.raises(SceneError, match=r"^start: is inside mesh obstacle 'model'"):
        mesh_scene(mesh_dir, "torus.stl", [[0, 0, 4]], start=(4.0, 0, 3))  # the point above the start: no ground is the start's plane


def test_too_coarse_a_decomposition_names_concavity(mesh_dir, mesh_scene):
    """A courtyard point the convex parts swallow is refused naming concavity, not as an obstacle hit."""
    with pytest.raises(SceneError, match=r"obstacles\[model\]\.mesh\.concavity: .*too coarse.*lower concavity"):
        mesh_scene(mesh_dir, "ubuilding.obj", [[6.0, 6.0, 2.0]], start=(6, -6, 0), concavity=1.0)


def test_zone_named_after_the_mesh_and_triangles_measured_once(mesh_dir, mesh_scene, monkeypatch):
    """Issue 10 minors: an unlabelled mesh's zone is 'model' (not its part 'model#0'); the build's certificate
    and the report's mesh rows share one measurement of the triangles."""
    from missionplan.geometry import meshdist
    from missionplan.verify.mesh import certify_missions, mesh_report

    s = mesh_scene(mesh_dir, "two.obj", [[5.0, 1.0, 2.0], [1.0, -1.5, 2.0], [9.0, 3.5, 2.0]], start=(5, -5, 0))
    p = plan(s)
    assert p.zones and {z.label for z in p.zones} == {"model"}
    calls = []
    measure = meshdist.TriangleIndex.segment_distances

    def counted(self, *a, **kw):
        calls.append(1)
        return measure(self, *a, **kw)

    monkeypatch.setattr(meshdist.TriangleIndex, "segment_distances", counted)
    m = from_plan(p)
    assert certify_mission(m, s) >= s.vehicle.clearance  # the build's gate
    rows, run = mesh_report(s, certify_missions([m], s))  # the report's rows
    assert len(calls) == 1 and rows[0]["min_distance"] >= s.vehicle.clearance and "certify" in run["model"]
