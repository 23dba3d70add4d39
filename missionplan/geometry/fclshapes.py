"""python-fcl shapes for checks that must not share code with the planner's geometry.

Used by :mod:`missionplan.verify.check` (the field check of any mission) and
:mod:`missionplan.verify.legs` (the tests' independent clearance check). The
planner itself never uses fcl: its exact distances live in
:mod:`missionplan.geometry.polytope`. Metres, local ENU.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fcl_convex", "fcl_segment"]


def fcl_convex(poly):
    """``fcl.CollisionObject`` of a polytope's vertices and surface triangles."""
    import fcl

    tris = np.asarray(poly.triangles, int)
    faces = np.c_[np.full(len(tris), 3), tris].ravel()
    return fcl.CollisionObject(fcl.Convex(np.asarray(poly.vertices, float), len(tris), faces), fcl.Transform())


def _z_to(d: np.ndarray) -> np.ndarray:
    """Rotation matrix taking +z to the unit vector ``d`` (Rodrigues)."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, d)
    s = float(np.linalg.norm(v))
    c = float(d @ z)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K * ((1.0 - c) / s**2)


def fcl_segment(a, b, radius: float):
    """``fcl.CollisionObject`` of the segment a-b as a capsule of ``radius`` (a sphere if a == b).

    fcl's distance to it plus ``radius`` is the segment's distance.
    """
    import fcl

    a = np.asarray(a, float)
    b = np.asarray(b, float)
    d = b - a
    L = float(np.linalg.norm(d))
    if L < 1e-9:
        return fcl.CollisionObject(fcl.Sphere(radius), fcl.Transform(np.eye(3), a))
    return fcl.CollisionObject(fcl.Capsule(radius, L), fcl.Transform(_z_to(d / L), (a + b) / 2))
