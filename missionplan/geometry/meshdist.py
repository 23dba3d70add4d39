"""Distances to the original triangles of a mesh, and inside-ness of a closed one.

:class:`TriangleIndex` is the prepared form of one
:class:`~missionplan.geometry.mesh.MeshSource` (a python-fcl ``BVHModel`` of
its triangles, and their bounding boxes), built once per mesh like Shapely's
``prepare``. Its queries:

* :meth:`TriangleIndex.segment_distances` and :meth:`TriangleIndex.point_distances`:
  fcl's BVH distance for every query (one fcl call per query, never a
  Python loop per triangle); queries fcl finds nearer than a threshold are
  then measured exactly in numpy against every triangle whose bounding box
  is near enough (segment-triangle: 0 if the segment crosses the triangle,
  else the least of its endpoints' distances to the triangle and its
  distances to the three edges; point-triangle: the plane distance when the
  projection falls inside, else the edges);
* :meth:`TriangleIndex.winding` : the generalized winding number
  (van Oosterom and Strackee's solid angle, summed over the faces), about 1
  inside a closed outward mesh and 0 outside.

Metres, local ENU.
"""

from __future__ import annotations

import weakref

import numpy as np

from .kernels import cross3, point_triangle_distance, segment_triangle_distance
from .fclshapes import fcl_segment

__all__ = ["TriangleIndex", "triangle_index", "point_triangle_distance", "segment_triangle_distance"]

_INDEXES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def triangle_index(mesh) -> "TriangleIndex":
    """The :class:`TriangleIndex` of ``mesh``, built once per MeshSource (kept while the mesh lives)."""
    index = _INDEXES.get(mesh)
    if index is None:
        index = _INDEXES[mesh] = TriangleIndex(mesh)
    return index

#: Radius of the capsule / sphere standing for a query in fcl, metres (added back).
_RADIUS = 1e-5


class TriangleIndex:
    """A mesh's triangles prepared for distance queries (see the module docstring).

    Parameters
    ----------
    mesh : MeshSource
    """

    def __init__(self, mesh) -> None:
        import fcl  # the BVH of the triangles

        self.mesh = mesh
        self.tri = np.asarray(mesh.triangles, float)
        self.lo = self.tri.min(axis=1)
        self.hi = self.tri.max(axis=1)
        model = fcl.BVHModel()
        model.beginModel(len(mesh.vertices), len(mesh.faces))
        model.addSubModel(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32))
        model.endModel()
        self._obj = fcl.CollisionObject(model, fcl.Transform())

    def _fcl(self, shapes) -> np.ndarray:
        import fcl

        req = fcl.DistanceRequest()
        out = np.empty(len(shapes))
        for i, s in enumerate(shapes):
            d = fcl.distance(s, self._obj, req, fcl.DistanceResult())
            out[i] = 0.0 if d <= 0 else d + _RADIUS
        return out

    def _near(self, lo: np.ndarray, hi: np.ndarray, reach: float) -> np.ndarray:
        """Indices of triangles whose bounding box is within ``reach`` of the box lo-hi."""
        gap = np.maximum(self.lo - hi, 0) + np.maximum(lo - self.hi, 0)
        return np.flatnonzero(np.einsum("ti,ti->t", gap, gap) <= reach * reach)

    def segment_distances(self, p, q, *, exact_below: float = np.inf) -> np.ndarray:
        """Distance of each segment p[i]-q[i] to the triangles (0 when it crosses one).

        Segments fcl finds nearer than ``exact_below`` metres are measured
        exactly against the triangles near them.
        """

        p = np.asarray(p, float).reshape(-1, 3)
        q = np.asarray(q, float).reshape(-1, 3)
        d = self._fcl([fcl_segment(a, b, _RADIUS) for a, b in zip(p, q)])
        for i in np.flatnonzero(d < exact_below):
            reach = d[i] + 2 * _RADIUS + 1e-9
            k = self._near(np.minimum(p[i], q[i]), np.maximum(p[i], q[i]), reach)
            if len(k):
                d[i] = float(segment_triangle_distance(p[i], q[i], self.tri[k]).min())
        return d

    def point_distances(self, x, *, exact_below: float = np.inf) -> np.ndarray:
        """Distance of each point to the triangles; exact below ``exact_below`` metres."""
        import fcl

        x = np.asarray(x, float).reshape(-1, 3)
        d = self._fcl([fcl.CollisionObject(fcl.Sphere(_RADIUS), fcl.Transform(np.eye(3), v)) for v in x])
        for i in np.flatnonzero(d < exact_below):
            k = self._near(x[i], x[i], d[i] + 2 * _RADIUS + 1e-9)
            if len(k):
                d[i] = float(point_triangle_distance(x[i], self.tri[k]).min())
        return d

    def winding(self, x, chunk: int = 2_000_000) -> np.ndarray:
        """Generalized winding number of each point: about 1 inside a closed outward mesh, 0 outside."""
        x = np.asarray(x, float).reshape(-1, 3)
        out = np.zeros(len(x))
        step = max(1, chunk // max(len(self.tri), 1))
        for i in range(0, len(x), step):
            r = self.tri[None] - x[i : i + step, None, None, :]  # (p, t, 3, 3)
            ln = np.linalg.norm(r, axis=-1)
            a, b, c = r[..., 0, :], r[..., 1, :], r[..., 2, :]
            det = np.einsum("...i,...i->...", a, cross3(b, c))
            dots = (ln[..., 0] * ln[..., 1] * ln[..., 2] + np.einsum("...i,...i->...", a, b) * ln[..., 2]
                    + np.einsum("...i,...i->...", b, c) * ln[..., 0] + np.einsum("...i,...i->...", c, a) * ln[..., 1])
            out[i : i + step] = np.arctan2(det, dots).sum(axis=1) / (2 * np.pi)
        return out

    def inside(self, x) -> np.ndarray:
        """Whether each point is inside the solid (always False for an open mesh, a thin shell)."""
        x = np.asarray(x, float).reshape(-1, 3)
        if not self.mesh.watertight:
            return np.zeros(len(x), bool)
        return self.winding(x) > 0.5
