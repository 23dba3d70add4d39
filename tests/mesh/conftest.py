"""Mesh obstacle fixtures: small model files written with trimesh, and a private decomposition cache.

Fixtures
--------
mesh_cache (autouse, session)
    Points ``XDG_CACHE_HOME`` at a session temporary folder, so tests never
    read or write the user's cache, and decompositions are shared between
    the tests of one session.
mesh_scene
    ``mesh_scene(folder, file, points, start=..., clearance=..., **mesh)``
    parses a scene of one mesh obstacle named ``model`` (its ``mesh``
    fields from ``**mesh``) and ``points``, with small roadmaps.
mesh_dir (session)
    A folder holding ``torus.stl`` (ASCII), ``torus-bin.stl`` (binary, the
    same shape), ``ubuilding.obj`` (a U-shaped block around a courtyard),
    ``two.obj`` (two boxes as two OBJ objects) and ``open.ply`` (a box with
    its top face removed).
"""

from __future__ import annotations

import os

import numpy as np
import pytest


@pytest.fixture(scope="session")
def mesh_scene():
    from missionplan.scene import parse_scene

    def make(folder, file, points, *, start=(12.0, 0.0, 0.0), clearance=0.5, extra=None, **mesh):
        """A scene mapping with one mesh obstacle ``file`` (in ``folder``) and ``points``; parsed."""
        raw = {
            "missionplan": 1,
            "origin": {"lat": 45.0, "lon": 9.0, "alt": 100.0},
            "start": list(start),
            "vehicle": {"clearance": clearance},
            "obstacles": [{"name": "model", "mesh": {"file": file, **mesh}}] + list(extra or []),
            "inspection_points": [list(p) for p in points],
            "planner": {"intermediate_points": 300, "global_intermediate_points": 200},
        }
        return parse_scene(raw, source=str(folder / "scene.yaml"))

    return make


@pytest.fixture(scope="session", autouse=True)
def mesh_cache(tmp_path_factory):
    folder = tmp_path_factory.mktemp("xdg-cache")
    old = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = old


def u_extrusion():
    """A U-shaped block 12 x 10 x 6 m around a 6 x 6 m courtyard open to +y (x 3..9, y 4..10), one closed mesh."""
    import trimesh

    xy = np.array([(0, 0), (3, 0), (9, 0), (12, 0), (12, 10), (9, 10), (9, 4), (3, 4), (3, 10), (0, 10)], float)
    tri = np.array([(0, 1, 7), (0, 7, 8), (0, 8, 9), (1, 2, 6), (1, 6, 7), (3, 4, 5), (3, 5, 6), (3, 6, 2)])
    return trimesh.creation.extrude_triangulation(xy, tri, 6.0)


@pytest.fixture(scope="session")
def mesh_dir(tmp_path_factory):
    import trimesh

    d = tmp_path_factory.mktemp("meshes")
    torus = trimesh.creation.torus(major_radius=4.0, minor_radius=1.0, major_sections=24, minor_sections=10)
    torus.apply_translation([0.0, 0.0, 3.0])
    torus.export(d / "torus.stl", file_type="stl_ascii")
    torus.export(d / "torus-bin.stl", file_type="stl")
    u_extrusion().export(d / "ubuilding.obj")
    a = trimesh.creation.box(bounds=[[0, 0, 0], [2, 2, 4]])
    b = trimesh.creation.box(bounds=[[8, 0, 0], [10, 2, 4]])
    scene = trimesh.Scene()
    scene.add_geometry(a, geom_name="left")
    scene.add_geometry(b, geom_name="right")
    scene.export(d / "two.obj")
    box = trimesh.creation.box(bounds=[[0, 0, 0], [4, 4, 4]])
    top = np.flatnonzero(box.triangles_center[:, 2] > 3.99)
    keep = np.setdiff1d(np.arange(len(box.faces)), top)
    trimesh.Trimesh(box.vertices, box.faces[keep], process=False).export(d / "open.ply")
    return d
