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

:class:`ObstacleSet` is the prepared form of many polytopes (stacked face
planes and bounding boxes), built once per scene, like Shapely's
``prepare``; the bulk queries :func:`points_clearance_ok` and
:func:`segments_clearance_ok` run over all candidates in numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError, cKDTree

__all__ = [
    "Polytope",
    "box",
    "from_vertices",
    "from_halfspaces",
    "ObstacleSet",
    "point_distance",
    "closest_points",
    "segment_distance",
    "polytope_distance",
    "points_clearance_ok",
    "segments_clearance_ok",
    "segment_segment_distance",
    "segments_meet",
]

_TOL = 1e-9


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
        return (points @ self.A.T - self.b).max(axis=1) <= tol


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
    res = linprog(c, A_ub=np.c_[An, np.ones(len(An))], b_ub=bn, bounds=[(None, None)] * 3 + [(0, None)])
    if res.status == 3:
        raise ValueError("halfspaces are unbounded")
    if res.status != 0 or res.x[3] <= 1e-9:
        raise ValueError("halfspaces are empty (no volume)")
    # Bounded iff every direction is bounded: check +-x, +-y, +-z.
    for axis in range(3):
        for sign in (1.0, -1.0):
            obj = np.zeros(3)
            obj[axis] = -sign
            r = linprog(obj, A_ub=An, b_ub=bn, bounds=[(None, None)] * 3)
            if r.status == 3:
                raise ValueError("halfspaces are unbounded")
    hs = HalfspaceIntersection(np.c_[An, -bn], res.x[:3])
    return from_vertices(hs.intersections)


# ----------------------------------------------------------------------------
# Exact distances for one polytope
# ----------------------------------------------------------------------------


def _point_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Closest points on segments a-b (broadcast) to points, and distances."""
    ab = b - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.einsum("...i,...i->...", points - a, ab) / np.where(denom > 0, denom, 1.0)
    t = np.clip(t, 0.0, 1.0)
    c = a + t[..., None] * ab
    return c, np.linalg.norm(points - c, axis=-1)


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
        return c, np.linalg.norm(x - c, axis=1)
    V = poly.vertices
    ea, eb = V[poly.edges[:, 0]], V[poly.edges[:, 1]]
    c, d = _point_segment(x[:, None, :], ea[None], eb[None])  # (n, e, 3), (n, e)
    k = d.argmin(axis=1)
    best_d = d[np.arange(len(x)), k]
    best_c = c[np.arange(len(x)), k]
    # Faces: project onto each triangle's plane, keep projections inside it.
    t0, t1, t2 = V[poly.triangles[:, 0]], V[poly.triangles[:, 1]], V[poly.triangles[:, 2]]
    n = np.cross(t1 - t0, t2 - t0)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    h = np.einsum("nti,ti->nt", x[:, None, :] - t0[None], n)  # signed plane distance
    proj = x[:, None, :] - h[..., None] * n[None]
    inside = np.ones(h.shape, bool)
    for a, bb in ((t0, t1), (t1, t2), (t2, t0)):
        inside &= np.einsum("nti,ti->nt", np.cross(bb - a, proj - a[None]), n) >= -1e-12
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
    """Exact Euclidean distance of each point to the polytope (0 inside)."""
    return closest_points(points, poly)[1]


def segment_segment_distance(p1, q1, p2, q2) -> np.ndarray:
    """Distance between segments p1-q1 and p2-q2, broadcast over leading axes.

    The clamped closest-point construction for two segments (Ericson,
    *Real-Time Collision Detection*, 5.1.9), vectorised.
    """
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    f = np.einsum("...i,...i->...", d2, r)
    c = np.einsum("...i,...i->...", d1, r)
    bb = np.einsum("...i,...i->...", d1, d2)
    a, e, f, c, bb = np.broadcast_arrays(a, e, f, c, bb)
    pa = a > _TOL  # segment 1 is not a point
    pe = e > _TOL  # segment 2 is not a point
    safe_a = np.where(pa, a, 1.0)
    safe_e = np.where(pe, e, 1.0)
    denom = a * e - bb * bb
    general = np.where(denom > _TOL * a * e, (bb * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0)
    s = np.clip(general, 0.0, 1.0)
    t = (bb * s + f) / safe_e
    s = np.where(t < 0, np.clip(-c / safe_a, 0.0, 1.0), np.where(t > 1, np.clip((bb - c) / safe_a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    # Degenerate cases: a point against a segment, or two points.
    s = np.where(pe, s, np.clip(-c / safe_a, 0.0, 1.0))
    t = np.where(pe, t, 0.0)
    t = np.where(pa, t, np.clip(f / safe_e, 0.0, 1.0))
    s = np.where(pa, s, 0.0)
    c1 = p1 + s[..., None] * d1
    c2 = p2 + t[..., None] * d2
    return np.linalg.norm(c1 - c2, axis=-1)


def _clip_hits(P: np.ndarray, Q: np.ndarray, A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether each segment P-Q meets ``{x : A x <= b}`` (parametric clipping)."""
    d = Q - P
    num = b[None, :] - P @ A.T  # need  (A d) t <= num
    den = d @ A.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
    lo = np.where(den < -_TOL, t, -np.inf).max(axis=1)
    hi = np.where(den > _TOL, t, np.inf).min(axis=1)
    parallel_out = ((np.abs(den) <= _TOL) & (num < 0)).any(axis=1)
    lo = np.maximum(lo, 0.0)
    hi = np.minimum(hi, 1.0)
    return (lo <= hi) & ~parallel_out


def segments_meet(P, Q, poly: Polytope) -> np.ndarray:
    """Whether each segment P[i]-Q[i] meets the polytope (touching counts), by exact clipping."""
    P = np.atleast_2d(np.asarray(P, float))
    Q = np.atleast_2d(np.asarray(Q, float))
    return _clip_hits(P, Q, poly.A, poly.b)


def segment_distance(P, Q, poly: Polytope) -> np.ndarray:
    """Exact distance of each segment P[i]-Q[i] to the polytope (0 if it meets it)."""
    P = np.atleast_2d(np.asarray(P, float))
    Q = np.atleast_2d(np.asarray(Q, float))
    V = poly.vertices
    edges = poly.box_edges
    ea, eb = V[edges[:, 0]], V[edges[:, 1]]
    de = segment_segment_distance(P[:, None], Q[:, None], ea[None], eb[None]).min(axis=1)
    d = np.minimum(np.minimum(point_distance(P, poly), point_distance(Q, poly)), de)
    return np.where(_clip_hits(P, Q, poly.A, poly.b), 0.0, d)


def polytope_distance(p1: Polytope, p2: Polytope) -> float:
    """Exact distance between two convex polytopes (0 if they meet)."""
    V1, V2 = p1.vertices, p2.vertices
    d = min(point_distance(V1, p2).min(), point_distance(V2, p1).min())
    d = min(d, segment_distance(V1[p1.edges[:, 0]], V1[p1.edges[:, 1]], p2).min())
    return float(d)


# ----------------------------------------------------------------------------
# Many obstacles, many queries
# ----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """Prepared obstacles: the polytopes plus their bounding boxes.

    Attributes
    ----------
    polytopes : tuple of Polytope
    lower, upper : (o, 3)
        Bounding box corners of each polytope.
    """

    polytopes: tuple
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def of(cls, polytopes) -> "ObstacleSet":
        polys = tuple(polytopes)
        if polys:
            lo = np.array([p.lower for p in polys])
            hi = np.array([p.upper for p in polys])
        else:
            lo = hi = np.zeros((0, 3))
        return cls(polytopes=polys, lower=lo, upper=hi)

    def subset(self, indices) -> "ObstacleSet":
        """The prepared set of some of the obstacles, by index."""
        return ObstacleSet.of([self.polytopes[i] for i in indices])

    def __len__(self) -> int:
        return len(self.polytopes)


def _near_box(lo_cols: np.ndarray, hi_cols: np.ndarray, lo: np.ndarray, hi: np.ndarray, margin: float) -> np.ndarray:
    """Which query boxes overlap the box lo..hi grown by margin; the query corners by axis, (3, m) each.

    Six comparisons of contiguous columns: several times faster than
    ``np.all(..., axis=1)`` over (m, 3) rows, the same booleans.
    """
    top, bottom = hi + margin, lo - margin
    out = lo_cols[0] <= top[0]
    for k in range(3):
        if k:
            out &= lo_cols[k] <= top[k]
        out &= hi_cols[k] >= bottom[k]
    return out


#: Above this many obstacles, box overlaps come from a k-d tree, not a scan per obstacle.
_TREE_FROM = 8


def _overlaps(obstacles: "ObstacleSet", lo_q: np.ndarray, hi_q: np.ndarray, margin: float):
    """Yield ``(obstacle index, query indices)`` for query boxes overlapping each obstacle's box.

    Few obstacles: one vectorised scan per obstacle. Many: one k-d tree
    query in the Chebyshev metric between box centres (a superset: the
    largest half-extents bound the reach), filtered exactly, grouped by
    obstacle; the work no longer grows with obstacles times queries.
    """
    n_obs = len(obstacles.polytopes)
    if not len(lo_q) or not n_obs:
        return
    if n_obs <= _TREE_FROM:
        lo_cols, hi_cols = np.ascontiguousarray(lo_q.T), np.ascontiguousarray(hi_q.T)
        for i in range(n_obs):
            near = np.flatnonzero(_near_box(lo_cols, hi_cols, obstacles.lower[i], obstacles.upper[i], margin))
            if len(near):
                yield i, near
        return
    c_q = 0.5 * (lo_q + hi_q)
    h_q = 0.5 * (hi_q - lo_q)
    c_o = 0.5 * (obstacles.lower + obstacles.upper)
    h_o = 0.5 * (obstacles.upper - obstacles.lower)
    tree_o = cKDTree(c_o)
    # Queries in buckets of similar size, so one long segment does not
    # widen the search of all the short ones.
    size = h_q.max(axis=1)
    bucket = np.ceil(np.log2(size + 1.0)).astype(np.int64)
    qs_all, os_all = [], []
    for b in np.unique(bucket):
        sel = np.flatnonzero(bucket == b)
        reach = float(size[sel].max() + h_o.max() + margin) + 1e-9
        pairs = cKDTree(c_q[sel]).sparse_distance_matrix(tree_o, reach, p=np.inf, output_type="ndarray")
        qs_all.append(sel[pairs["i"].astype(np.int64)])
        os_all.append(pairs["j"].astype(np.int64))
    q = np.concatenate(qs_all)
    o = np.concatenate(os_all)
    keep = np.all(np.abs(c_q[q] - c_o[o]) <= h_q[q] + h_o[o] + margin, axis=1)
    q, o = q[keep], o[keep]
    order = np.lexsort((q, o))
    q, o = q[order], o[order]
    cuts = np.flatnonzero(np.diff(o)) + 1
    for qs, os_ in zip(np.split(q, cuts), np.split(o, cuts)):
        if len(qs):
            yield int(os_[0]), qs


def points_clearance_ok(obstacles: ObstacleSet, points, clearance: float) -> np.ndarray:
    """Whether each point is at least ``clearance`` from every obstacle (exact)."""
    x = np.atleast_2d(np.asarray(points, float))
    ok = np.ones(len(x), bool)
    for i, near in _overlaps(obstacles, x, x, clearance):
        poly = obstacles.polytopes[i]
        near = near[ok[near]]
        if not len(near):
            continue
        plane = (x[near] @ poly.A.T - poly.b).max(axis=1)
        unsure = near[plane < clearance]  # plane distance never exceeds true distance
        if len(unsure):
            ok[unsure] &= point_distance(x[unsure], poly) >= clearance
    return ok


def segments_clearance_ok(obstacles: ObstacleSet, P, Q, clearance: float, chunk: int = 200_000) -> np.ndarray:
    """Whether each segment P[i]-Q[i] keeps ``clearance`` from every obstacle (exact).

    Bounding boxes first, then clipping against the faces pushed out by
    ``clearance`` (a segment missing that larger polytope is clear), then
    exact distances for the segments left undecided.
    """
    P = np.atleast_2d(np.asarray(P, float))
    Q = np.atleast_2d(np.asarray(Q, float))
    ok = np.ones(len(P), bool)
    lo_s = np.minimum(P, Q)
    hi_s = np.maximum(P, Q)
    for i, near in _overlaps(obstacles, lo_s, hi_s, clearance):
        poly = obstacles.polytopes[i]
        for start in range(0, len(near), chunk):
            idx = near[start : start + chunk]
            idx = idx[ok[idx]]
            if not len(idx):
                continue
            grown = _clip_hits(P[idx], Q[idx], poly.A, poly.b + clearance)
            unsure = idx[grown]
            if not len(unsure):
                continue
            hit = _clip_hits(P[unsure], Q[unsure], poly.A, poly.b)
            ok[unsure[hit]] = False
            unsure = unsure[~hit]
            if len(unsure):
                ok[unsure] = segment_distance(P[unsure], Q[unsure], poly) >= clearance
    return ok
