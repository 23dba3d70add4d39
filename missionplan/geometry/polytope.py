"""Convex polytopes and exact, vectorised clearance queries.

A :class:`Polytope` holds both descriptions of a convex obstacle: the
inequality form ``{x : A x <= b}`` of the paper (eq. in Section 2.1), with
unit-length rows of ``A`` so that ``A x - b`` is a signed distance to each
face plane, and the vertex form (vertices, the edges of a triangulated
surface, and the triangles). All coordinates are metres, local ENU.

Exactness matters here: pushing every face out by the clearance (``b + c``)
is conservative and near edges and corners wrongly refuses points and
segments up to ``c * sqrt(3)`` away. The queries below use it only as a
prefilter and decide the rest with exact Euclidean distances:

* point to polytope: 0 inside; else the smallest of the distance to the face
  planes whose projection falls inside their triangle, and the distances to
  the surface edges;
* segment to polytope: 0 if the segment meets it (parametric clipping);
  else the smallest of its two endpoints' distances and its distances to the
  surface edges. (A closest pair between a disjoint segment and a convex
  polytope is always an endpoint-to-surface pair or a segment-to-edge pair.)

Polytopes with many faces also get :func:`shells`, few-faced inner and
outer approximations that decide most clearance queries cheaply; every
exact query works in blocks of about
:data:`~missionplan.geometry.kernels.PAIR_BUDGET` pairs, so memory
stays bounded whatever the face count. The bulk queries over many
obstacles live in :mod:`missionplan.geometry.obstacles`.
"""

from __future__ import annotations

import functools
import weakref
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError, cKDTree

from ..lp import OPTIMAL, UNBOUNDED, solve_dense
from .kernels import PAIR_BUDGET, clip_hits, cross3, in_blocks, norm3, point_segment, segment_segment_distance, step_for
from .nearsurface import near_point_distance, near_segment_distance

__all__ = [
    "Polytope", "box", "from_vertices", "from_halfspaces", "point_distance", "closest_points", "segment_distance",
    "polytope_distance", "segment_segment_distance", "segments_meet", "shells", "polytopes_within", "PAIR_BUDGET",
    "MANY_FACES", "step_for", "in_blocks", "clip_blocks", "near_point_distance", "near_segment_distance"
]

@dataclass(frozen=True, eq=False)
class Polytope:
    """A bounded convex polytope with volume.

    Attributes
    ----------
    A : (m, 3) float
        Unit outward face normals (duplicates of coplanar facets merged).
    b : (m,) float
        Offsets: the polytope is ``A @ x <= b``.
    vertices : (v, 3) float
        Extreme points.
    edges : (e, 2) int
        Vertex index pairs of the triangulated surface's edges (face
        diagonals included: they lie on the surface, so distances to them
        never undercut the true distance).
    triangles : (t, 3) int
        Vertex indices of the surface triangles, each on one face plane.
    is_box : bool
        Axis-aligned box (made by :func:`box`): nearest points are a clip,
        and only the 12 box edges matter for segment distances.
    """

    @property
    def box_edges(self) -> np.ndarray:
        """The edges distance queries need: the 12 sides of a box, else all surface edges."""
        if not self.is_box:
            return self.edges
        d = self.vertices[self.edges[:, 1]] - self.vertices[self.edges[:, 0]]
        return self.edges[np.count_nonzero(np.abs(d) > 1e-12, axis=1) == 1]

    A: np.ndarray
    b: np.ndarray
    vertices: np.ndarray
    edges: np.ndarray
    triangles: np.ndarray
    is_box: bool = False

    @property
    def lower(self) -> np.ndarray:
        """Bounding box minimum corner, shape (3,)."""
        return self.vertices.min(axis=0)

    @property
    def upper(self) -> np.ndarray:
        """Bounding box maximum corner, shape (3,)."""
        return self.vertices.max(axis=0)

    def contains(self, points: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """Whether each point lies inside or on the surface (within ``tol``)."""
        points = np.atleast_2d(np.asarray(points, float))
        return in_blocks(lambda x: (x @ self.A.T - self.b).max(axis=1) <= tol, len(self.b), points)


def box(lower, upper) -> Polytope:
    """Axis-aligned box between two corners (metres, local ENU).

    Examples
    --------
    >>> p = box([0, 0, 0], [2, 4, 12])
    >>> float(point_distance([[3.0, 2.0, 6.0]], p)[0])
    1.0
    """
    lo = np.asarray(lower, float)
    hi = np.asarray(upper, float)
    if not np.all(lo < hi):
        raise ValueError("min must be below max on every axis")
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    hull = from_vertices(corners)
    return Polytope(A=hull.A, b=hull.b, vertices=hull.vertices, edges=hull.edges, triangles=hull.triangles, is_box=True)


def from_vertices(points) -> Polytope:
    """Convex hull of at least four non-coplanar points."""
    pts = np.asarray(points, float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4:
        raise ValueError("needs at least 4 points of 3 coordinates")
    try:
        hull = ConvexHull(pts)
    except QhullError:
        raise ValueError("points do not span a volume (coplanar or repeated)") from None
    if hull.volume <= 1e-12 * max(1.0, np.ptp(pts, axis=0).max() ** 3):
        raise ValueError("points do not span a volume (coplanar or repeated)")
    used = np.unique(hull.simplices)
    remap = -np.ones(len(pts), int)
    remap[used] = np.arange(len(used))
    verts = pts[used]
    tris = remap[hull.simplices]
    normals = hull.equations[:, :3]
    offsets = -hull.equations[:, 3]
    # Merge coplanar facets into one face plane each.
    key = np.round(np.c_[normals, offsets] / max(1.0, np.abs(offsets).max()) * 1e8).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    first.sort()
    A = normals[first]
    b = offsets[first]
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [0, 2]]]), axis=1)
    edges = np.unique(e, axis=0)
    return Polytope(A=A, b=b, vertices=verts, edges=edges, triangles=tris)


def from_halfspaces(A, b) -> Polytope:
    """The set ``{x : A x <= b}``; must be bounded and have volume."""
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    if A.ndim != 2 or A.shape[1] != 3 or b.shape != (A.shape[0],):
        raise ValueError("A must be (m, 3) and b (m,)")
    scale = np.abs(A).max(axis=1)  # rows scaled to 1 first: the norm of [1e200, 0, 0] overflows
    if np.any(scale == 0):
        raise ValueError("a row of A is zero")
    A, b = A / scale[:, None], b / scale
    norms = np.linalg.norm(A, axis=1)
    An, bn = A / norms[:, None], b / norms
    # Chebyshev centre: the largest ball inside; radius > 0 means volume.
    c = np.zeros(4)
    c[3] = -1.0
    free = np.full(3, np.inf)
    status, x = solve_dense(c, np.c_[An, np.ones(len(An))], bn, np.r_[-free, 0.0], np.r_[free, np.inf])
    if status == UNBOUNDED:
        raise ValueError("halfspaces are unbounded")
    if status != OPTIMAL or x[3] <= 1e-9:
        raise ValueError("halfspaces are empty (no volume)")
    # Bounded iff every direction is bounded: check +-x, +-y, +-z.
    for axis in range(3):
        for sign in (1.0, -1.0):
            obj = np.zeros(3)
            obj[axis] = -sign
            if solve_dense(obj, An, bn, -free, free)[0] == UNBOUNDED:
                raise ValueError("halfspaces are unbounded")
    hs = HalfspaceIntersection(np.c_[An, -bn], x[:3])
    return from_vertices(hs.intersections)


# ----------------------------------------------------------------------------
# Exact distances for one polytope
# ----------------------------------------------------------------------------


def closest_points(points, poly: Polytope) -> tuple[np.ndarray, np.ndarray]:
    """Exact nearest surface point of ``poly`` and distance, for each point.

    Points inside get distance 0 and themselves as the nearest point.

    Returns
    -------
    nearest : (n, 3)
    distance : (n,)
    """
    x = np.atleast_2d(np.asarray(points, float))
    if poly.is_box:
        c = np.clip(x, poly.lower, poly.upper)
        return c, norm3(x - c)
    return in_blocks(lambda q: _closest_block(q, poly), len(poly.edges) + len(poly.triangles), x)


def _closest_block(x: np.ndarray, poly: Polytope) -> tuple[np.ndarray, np.ndarray]:
    """:func:`closest_points` of one block of points (all pairs with the edges and triangles)."""
    V = poly.vertices
    ea, eb = V[poly.edges[:, 0]], V[poly.edges[:, 1]]
    c, d = point_segment(x[:, None, :], ea[None], eb[None])  # (n, e, 3), (n, e)
    k = d.argmin(axis=1)
    best_d = d[np.arange(len(x)), k]
    best_c = c[np.arange(len(x)), k]
    # Faces: project onto each triangle's plane, keep projections inside it.
    t0, t1, t2 = V[poly.triangles[:, 0]], V[poly.triangles[:, 1]], V[poly.triangles[:, 2]]
    n = cross3(t1 - t0, t2 - t0)
    n /= norm3(n, keepdims=True)
    h = np.einsum("nti,ti->nt", x[:, None, :] - t0[None], n)  # signed plane distance
    proj = x[:, None, :] - h[..., None] * n[None]
    inside = np.ones(h.shape, bool)
    for a, bb in ((t0, t1), (t1, t2), (t2, t0)):
        inside &= np.einsum("nti,ti->nt", cross3(bb - a, proj - a[None]), n) >= -1e-12
    fd = np.where(inside, np.abs(h), np.inf)
    kf = fd.argmin(axis=1)
    fdk = fd[np.arange(len(x)), kf]
    use_face = fdk < best_d
    best_d = np.where(use_face, fdk, best_d)
    best_c = np.where(use_face[:, None], proj[np.arange(len(x)), kf], best_c)
    ins = poly.contains(x)
    best_d[ins] = 0.0
    best_c[ins] = x[ins]
    return best_c, best_d


def point_distance(points, poly: Polytope) -> np.ndarray:
    """Exact Euclidean distance of each point to the polytope (0 inside).

    A many-faced polytope measures each point against the triangles within
    its distance to the inner :func:`shells` (an upper bound) only.
    """
    sh = shells(poly)
    if sh is None:
        return closest_points(points, poly)[1]
    x = np.atleast_2d(np.asarray(points, float))
    return near_point_distance(x, poly, closest_points(x, sh[0])[1])


def segments_meet(P, Q, poly: Polytope) -> np.ndarray:
    """Whether each segment P[i]-Q[i] meets the polytope (touching counts), by exact clipping."""
    return clip_blocks(np.atleast_2d(np.asarray(P, float)), np.atleast_2d(np.asarray(Q, float)), poly.A, poly.b)


def clip_blocks(P: np.ndarray, Q: np.ndarray, A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`~missionplan.geometry.kernels.clip_hits` in blocks of about :data:`PAIR_BUDGET` pairs."""
    return in_blocks(lambda p, q: clip_hits(p, q, A, b), len(b), P, Q)


def segment_distance(P, Q, poly: Polytope) -> np.ndarray:
    """Exact distance of each segment P[i]-Q[i] to the polytope (0 if it meets it)."""
    P = np.atleast_2d(np.asarray(P, float))
    Q = np.atleast_2d(np.asarray(Q, float))
    return in_blocks(lambda p, q: _segment_block(p, q, poly), len(poly.box_edges) + len(poly.b), P, Q)


def _segment_block(P: np.ndarray, Q: np.ndarray, poly: Polytope) -> np.ndarray:
    """:func:`segment_distance` of one block of segments."""
    V = poly.vertices
    edges = poly.box_edges
    ea, eb = V[edges[:, 0]], V[edges[:, 1]]
    de = segment_segment_distance(P[:, None], Q[:, None], ea[None], eb[None]).min(axis=1)
    d = np.minimum(np.minimum(point_distance(P, poly), point_distance(Q, poly)), de)
    return np.where(clip_hits(P, Q, poly.A, poly.b), 0.0, d)


def polytope_distance(p1: Polytope, p2: Polytope) -> float:
    """Exact distance between two convex polytopes (0 if they meet).

    The nearest pair is a vertex and a face, or two edges, or (when they
    meet) an edge of one crossing the other. Beyond a few dozen vertices
    only the features that can be within an upper bound ``u`` are
    measured: ``u`` is the nearest pair of vertices, or the distance of the
    inner :func:`shells` when they exist; for any unit ``n``, a point of
    ``p1`` within ``u`` of ``p2`` has ``n . x >= min(n . p2) - u``, and with
    ``n`` the fixed direction that best separates the two that leaves a
    thin slab of each.
    """
    return _polytope_distance(p1, p2, True)


def _polytope_distance(p1: Polytope, p2: Polytope, use_shells: bool) -> float:
    """:func:`polytope_distance`; the shells' own distance is measured without shells."""
    if len(p1.vertices) + len(p2.vertices) <= SMALL_PAIR:
        return _dense_polytope_distance(p1, p2)
    upper = float(cKDTree(p2.vertices).query(p1.vertices)[0].min())
    s1, s2 = (shells(p1), shells(p2)) if use_shells else (None, None)
    if s1 is not None or s2 is not None:
        upper = min(upper, _polytope_distance(p1 if s1 is None else s1[0], p2 if s2 is None else s2[0], False))
    if upper == 0.0:
        return 0.0
    D = _sphere_directions(SHELL_DIRECTIONS)
    n = D[np.argmax((p2.vertices @ D.T).min(axis=0) - (p1.vertices @ D.T).max(axis=0))]
    a1, a2 = p1.vertices @ n, p2.vertices @ n
    lo, hi = a2.min() - upper, a1.max() + upper
    e = p1.edges[np.maximum(a1[p1.edges[:, 0]], a1[p1.edges[:, 1]]) >= lo]
    d = min(upper, near_point_distance(p1.vertices[a1 >= lo], p2, upper).min(initial=np.inf),
            near_point_distance(p2.vertices[a2 <= hi], p1, upper).min(initial=np.inf),
            near_segment_distance(p1.vertices[e[:, 0]], p1.vertices[e[:, 1]], p2, upper).min(initial=np.inf))
    return float(d)


#: Vertices of a pair of polytopes up to which :func:`polytope_distance` measures every feature.
SMALL_PAIR = 48


def _dense_polytope_distance(p1: Polytope, p2: Polytope) -> float:
    """:func:`polytope_distance` over every vertex and edge."""
    V1, V2 = p1.vertices, p2.vertices
    d = min(point_distance(V1, p2).min(), point_distance(V2, p1).min())
    d = min(d, segment_distance(V1[p1.edges[:, 0]], V1[p1.edges[:, 1]], p2).min())
    return float(d)


#: Surface triangles above which a polytope is first decided by its :func:`shells`.
MANY_FACES = 1000
#: Directions of the shells: a Fibonacci lattice on the sphere, plus the six axes.
SHELL_DIRECTIONS = 250
_SHELLS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


@functools.lru_cache(maxsize=4)
def _sphere_directions(k: int) -> np.ndarray:
    """The six axis directions and ``k`` near-uniform unit vectors (a Fibonacci lattice); read-only, cached."""
    i = np.arange(k) + 0.5
    z = 1.0 - 2.0 * i / k
    r = np.sqrt(1.0 - z * z)
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    D = np.vstack([np.eye(3), -np.eye(3), np.c_[r * np.cos(phi), r * np.sin(phi), z]])
    D.flags.writeable = False  # cached: shared by every caller
    return D


def shells(poly: Polytope):
    """``(inner, outer)`` few-faced polytopes around a many-faced one, or None.

    ``inner`` is the hull of the vertices extreme in :data:`SHELL_DIRECTIONS`
    fixed directions (some of ``poly``'s own vertices, so it lies inside
    ``poly``); ``outer`` is the intersection of the half-spaces ``d . x <=
    max_v d . v`` for the same directions, pushed out by a rounding margin
    (it contains ``poly``; checked on every vertex). A point or segment
    clear of ``outer`` is clear of ``poly``; one nearer than the clearance
    to ``inner`` is nearer to ``poly``; only those between are measured
    exactly. None for polytopes with at most :data:`MANY_FACES` triangles,
    where that would not pay. Built once per polytope.
    """
    if poly.is_box or len(poly.triangles) <= MANY_FACES:
        return None
    if poly not in _SHELLS:
        D = _sphere_directions(SHELL_DIRECTIONS)
        h = poly.vertices @ D.T
        margin = 1e-9 * max(1.0, float(np.abs(h).max()))
        try:
            inner = from_vertices(poly.vertices[np.unique(h.argmax(axis=0))])
            outer = from_halfspaces(D, h.max(axis=0) + margin)
        except ValueError:  # too flat for the fixed directions to span a volume: exact queries only
            _SHELLS[poly] = None
        else:
            contained = bool(np.all(poly.vertices @ outer.A.T <= outer.b))
            _SHELLS[poly] = (inner, outer) if contained else None
    return _SHELLS[poly]


def polytopes_within(p1: Polytope, p2: Polytope, radius: float) -> bool:
    """Whether two polytopes are nearer each other than ``radius`` (exact; :func:`shells` decide most pairs)."""
    s1, s2 = shells(p1), shells(p2)
    if s1 is not None or s2 is not None:
        i1, o1 = s1 or (p1, p1)
        i2, o2 = s2 or (p2, p2)
        if polytope_distance(o1, o2) >= radius:
            return False
        if polytope_distance(i1, i2) < radius:
            return True
    return polytope_distance(p1, p2) < radius
