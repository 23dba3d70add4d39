"""Many obstacles, many queries: the prepared obstacle set and exact bulk clearance checks.

:class:`ObstacleSet` is the prepared form of many polytopes (stacked
bounding boxes), built once per scene, like Shapely's ``prepare``; the bulk
queries :func:`points_clearance_ok` and :func:`segments_clearance_ok` run
over all candidates in numpy: bounding boxes (a k-d tree when there are
many obstacles), then cheap plane bounds, then the exact distances of
:mod:`missionplan.geometry.polytope`. A many-faced polytope is decided by
its :func:`~missionplan.geometry.polytope.shells` first. Metres, local ENU.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .boxclear import BoxFaces, box_faces, boxes_clear
from .polytope import Polytope, clip_blocks, near_point_distance, near_segment_distance, point_distance
from .polytope import in_blocks, segment_distance, shells

__all__ = ["ObstacleSet", "points_clearance_ok", "segments_clearance_ok"]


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

    @functools.cached_property
    def centre_tree(self) -> tuple:
        """(box centres, half-extents, k-d tree of the centres), built once: many small queries share it.

        Built per query before, it was 60 % of ``_overlaps`` with 480
        obstacles and grew with the obstacles times the queries.
        """
        c = 0.5 * (self.lower + self.upper)
        return c, 0.5 * (self.upper - self.lower), cKDTree(c)

    @functools.cached_property
    def largest_half(self) -> float:
        """The largest half-extent of any obstacle's box (the reach of a centre search)."""
        return float(self.centre_tree[1].max()) if len(self.polytopes) else 0.0

    def __len__(self) -> int:
        return len(self.polytopes)

    @functools.cached_property
    def boxes(self) -> tuple[np.ndarray, BoxFaces | None, np.ndarray]:
        """The plain boxes (:mod:`missionplan.geometry.boxclear`): a mask, their stacked faces, obstacle -> box row."""
        plain, faces = box_faces(self.polytopes)
        row = np.full(len(plain), -1)
        row[plain] = np.arange(int(plain.sum()))
        return plain, faces, row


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


#: Above this many obstacles, box overlaps come from a k-d tree, not a scan per obstacle. Long thin
#: obstacles (a truss tower's 36 members) give the tree's centre-distance search a reach as long as
#: the longest member, so nearly every pair comes back and is filtered: the scan was 3.6 times cheaper
#: there (plan 4.32 -> 1.20 CPU s), 10 % cheaper on a grid of 48 pylons, 2 % dearer at 120 (one run each).
_TREE_FROM = 64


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
        yield from _scan(obstacles, range(n_obs), lo_q, hi_q, margin)
        return
    # Queries in a small region (one leg's samples) meet few obstacles: those whose box meets the
    # queries' own box, scanned, without building a tree of the queries (the same pairs, in the same order).
    span_lo, span_hi = lo_q.min(axis=0) - margin, hi_q.max(axis=0) + margin
    few = np.flatnonzero(np.all((obstacles.lower <= span_hi) & (obstacles.upper >= span_lo), axis=1))
    if len(few) <= _TREE_FROM:
        yield from _scan(obstacles, few.tolist(), lo_q, hi_q, margin)
        return
    c_q = 0.5 * (lo_q + hi_q)
    h_q = 0.5 * (hi_q - lo_q)
    c_o, h_o, tree_o = obstacles.centre_tree
    # Queries in buckets of similar size, so one long segment does not
    # widen the search of all the short ones.
    size = h_q.max(axis=1)
    bucket = np.ceil(np.log2(size + 1.0)).astype(np.int64)
    qs_all, os_all = [], []
    for b in np.unique(bucket):
        sel = np.flatnonzero(bucket == b)
        reach = float(size[sel].max() + obstacles.largest_half + margin) + 1e-9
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


def _scan(obstacles: "ObstacleSet", which, lo_q: np.ndarray, hi_q: np.ndarray, margin: float):
    """:func:`_overlaps` by one vectorised scan per obstacle of ``which`` (ascending indices)."""
    lo_cols, hi_cols = np.ascontiguousarray(lo_q.T), np.ascontiguousarray(hi_q.T)
    for i in which:
        near = np.flatnonzero(_near_box(lo_cols, hi_cols, obstacles.lower[i], obstacles.upper[i], margin))
        if len(near):
            yield i, near


def _max_plane(x: np.ndarray, poly: Polytope) -> np.ndarray:
    """Largest signed face-plane distance of each point, in blocks (``A x - b``, max over faces)."""
    return in_blocks(lambda q: (q @ poly.A.T - poly.b).max(axis=1), len(poly.b), x)


def _points_clear(x: np.ndarray, poly: Polytope, clearance: float) -> np.ndarray:
    """Exact: whether each point is at least ``clearance`` from ``poly``.

    The largest face-plane distance is a lower bound on the distance: a
    point at least ``clearance`` beyond some face plane is clear. A
    many-faced polytope takes that bound from its outer
    :func:`~missionplan.geometry.polytope.shells` (which contains it), then
    refuses points nearer than ``clearance`` to the inner one (inside it);
    only the points left are measured, against the triangles near them.
    """
    ok = np.ones(len(x), bool)
    sh = shells(poly)
    todo = np.flatnonzero(_max_plane(x, poly if sh is None else sh[1]) < clearance)
    if sh is None:
        ok[todo] = point_distance(x[todo], poly) >= clearance
        return ok
    inner = sh[0]
    near_inner = near_point_distance(x[todo], inner, clearance) < clearance
    ok[todo[near_inner]] = False
    todo = todo[~near_inner]
    ok[todo] = near_point_distance(x[todo], poly, clearance) >= clearance
    return ok


def _segments_clear(P: np.ndarray, Q: np.ndarray, poly: Polytope, clearance: float) -> np.ndarray:
    """Exact: whether each segment keeps ``clearance`` from ``poly``.

    Clipping against the faces pushed out by ``clearance`` first (a segment
    missing that larger polytope is clear), then clipping against the faces
    (a segment meeting it is not), then exact distances. A many-faced
    polytope runs those steps on its
    :func:`~missionplan.geometry.polytope.shells` (the outer one pushed out,
    the inner one as it is), then refuses segments nearer than
    ``clearance`` to the inner one; only the segments left (a thin band
    around the clearance: on a 10,000-vertex ball about 5 % of those that
    reach this step) are measured, against the triangles near them.
    """
    ok = np.ones(len(P), bool)
    sh = shells(poly)
    inner, outer = (poly, poly) if sh is None else sh
    todo = np.flatnonzero(clip_blocks(P, Q, outer.A, outer.b + clearance))
    hit = clip_blocks(P[todo], Q[todo], inner.A, inner.b)
    ok[todo[hit]] = False
    todo = todo[~hit]
    if sh is None:
        ok[todo] = segment_distance(P[todo], Q[todo], poly) >= clearance
        return ok
    near_inner = near_segment_distance(P[todo], Q[todo], inner, clearance) < clearance
    ok[todo[near_inner]] = False
    todo = todo[~near_inner]
    ok[todo] = near_segment_distance(P[todo], Q[todo], poly, clearance) >= clearance
    return ok


def points_clearance_ok(obstacles: ObstacleSet, points, clearance: float) -> np.ndarray:
    """Whether each point is at least ``clearance`` from every obstacle (exact)."""
    x = np.atleast_2d(np.asarray(points, float))
    ok = np.ones(len(x), bool)
    for i, near in _overlaps(obstacles, x, x, clearance):
        near = near[ok[near]]
        if len(near):
            ok[near] &= _points_clear(x[near], obstacles.polytopes[i], clearance)
    return ok


def segments_clearance_ok(obstacles: ObstacleSet, P, Q, clearance: float) -> np.ndarray:
    """Whether each segment P[i]-Q[i] keeps ``clearance`` from every obstacle (exact).

    Bounding boxes first, then :func:`_segments_clear` for each obstacle
    on the segments near it, except plain boxes, whose (segment, box)
    pairs are decided together (:func:`~missionplan.geometry.boxclear.boxes_clear`,
    the same booleans); every step holds at most about :data:`PAIR_BUDGET`
    pairs in memory.
    """
    P = np.atleast_2d(np.asarray(P, float))
    Q = np.atleast_2d(np.asarray(Q, float))
    ok = np.ones(len(P), bool)
    lo_s = np.minimum(P, Q)
    hi_s = np.maximum(P, Q)
    plain, faces, row = obstacles.boxes if len(obstacles) else (None, None, None)
    seg, box = [], []
    for i, near in _overlaps(obstacles, lo_s, hi_s, clearance):
        if plain[i]:
            seg.append(near)
            box.append(np.full(len(near), row[i]))
            continue
        idx = near[ok[near]]
        if len(idx):
            ok[idx] = _segments_clear(P[idx], Q[idx], obstacles.polytopes[i], clearance)
    if seg:
        seg, box = np.concatenate(seg), np.concatenate(box)
        keep = ok[seg]
        seg, box = seg[keep], box[keep]
        clear = boxes_clear(P, Q, seg, box, faces, clearance)
        ok[seg[~clear]] = False
    return ok
