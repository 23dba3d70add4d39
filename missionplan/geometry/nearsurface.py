"""Exact distances near a surface: only the triangles that can be within a bound of each query.

For a polytope (or any closed triangle surface with a ``contains`` test)
with many faces, :func:`near_point_distance` and
:func:`near_segment_distance` give the exact distance where it is at most a
given upper bound, and some value above the bound elsewhere. The work
follows the surface near each query, not the face count: the triangles sit
in k-d trees of their centroids, by size, built once per polytope. Used by
:mod:`missionplan.geometry.polytope` for polytopes with many faces.
Metres, local ENU.
"""

from __future__ import annotations

import itertools
import weakref

import numpy as np
from scipy.spatial import cKDTree

from . import kernels
from .kernels import point_triangle_distance, segment_triangle_distance

__all__ = ["near_point_distance", "near_segment_distance"]


_TRIANGLE_TREES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _triangle_tree(poly):
    """``(triangles (t, 3, 3), levels)``, built once per polytope.

    Triangles go to levels by their radius (largest centroid-to-corner
    distance) in powers of two above the median, so that a few long
    triangles (a planar cut face of a mesh part is often a fan of slivers)
    do not widen the search of all the small ones. Each level is ``(k-d
    tree of its centroids, their triangle indices, its largest radius)``.
    """
    got = _TRIANGLE_TREES.get(poly)
    if got is None:
        tri = poly.vertices[poly.triangles]
        g = tri.mean(axis=1)
        radius = np.linalg.norm(tri - g[:, None], axis=2).max(axis=1)
        base = max(float(np.median(radius)), 1e-9)
        level = np.maximum(np.ceil(np.log2(np.maximum(radius, base) / base)), 0).astype(np.int64)
        levels = []
        for k in np.unique(level):
            idx = np.flatnonzero(level == k)
            levels.append((cKDTree(g[idx]), idx, float(radius[idx].max())))
        got = _TRIANGLE_TREES[poly] = (tri, levels)
    return got


def _ball_pairs(levels, n_tri: int, centres: np.ndarray, radius: np.ndarray, owner: np.ndarray,
                unique: bool = True) -> np.ndarray:
    """``owner * n_tri + triangle`` keys of the triangles that may come within ``radius`` of a centre.

    Unique unless ``unique`` is False (one centre per owner never repeats a key).

    A triangle is within ``radius`` of a point only if its centroid is
    within ``radius`` plus its own radius: each level is searched with its
    largest triangle radius added.
    """
    keys = []
    for tree, idx, reach in levels:
        hits = tree.query_ball_point(centres, radius + reach + 1e-9, return_sorted=False)
        counts = np.fromiter(map(len, hits), np.int64, len(hits))
        local = np.fromiter(itertools.chain.from_iterable(hits), np.int64, int(counts.sum()))
        keys.append(np.repeat(owner, counts) * n_tri + idx[local])
    keys = np.concatenate(keys)
    return np.unique(keys) if unique else keys


def _pair_min(keys: np.ndarray, n: int, n_tri: int, measure) -> np.ndarray:
    """Least ``measure(query indices, triangle indices)`` per query over the pair keys, in blocks; inf without pairs."""
    out = np.full(n, np.inf)
    step = kernels.PAIR_BUDGET // 8
    for k in range(0, len(keys), step):
        q, t = np.divmod(keys[k : k + step], n_tri)
        np.minimum.at(out, q, measure(q, t))
    return out


def near_point_distance(x, poly, upper) -> np.ndarray:
    """Exact distance of each point to ``poly`` where it is at most ``upper``; above that, some value above it.

    Only the triangles whose centroid lies within ``upper`` plus their
    radius of the point are measured (a nearer surface point lies in one of
    them), so the work follows the surface near the point, not the face count.
    """
    x = np.atleast_2d(np.asarray(x, float))
    tri, levels = _triangle_tree(poly)
    r = np.broadcast_to(np.asarray(upper, float), (len(x),))
    keys = _ball_pairs(levels, len(tri), x, r, np.arange(len(x)), unique=False)
    out = _pair_min(keys, len(x), len(tri), lambda q, t: point_triangle_distance(x[q], tri[t]))
    out[poly.contains(x)] = 0.0
    return out


def near_segment_distance(P, Q, poly, upper) -> np.ndarray:
    """Exact distance of each segment to ``poly`` where it is at most ``upper``; above that, some value above it.

    The segment is covered by balls around sample points at most
    ``max(upper, 0.25 m)`` apart; only triangles that may come within
    ``upper`` plus half that spacing of a sample are measured. A segment
    meeting the polytope is at 0.
    """
    P = np.atleast_2d(np.asarray(P, float))
    Q = np.atleast_2d(np.asarray(Q, float))
    u = np.maximum(np.broadcast_to(np.asarray(upper, float), (len(P),)), 0.0)
    tri, levels = _triangle_tree(poly)
    L = np.linalg.norm(Q - P, axis=1)
    k = (np.ceil(L / np.maximum(u, 0.25)) + 1).astype(np.int64)  # samples per segment
    owner = np.repeat(np.arange(len(P)), k)
    first = np.cumsum(k) - k
    t = (np.arange(int(k.sum())) - first[owner]) / np.maximum(k[owner] - 1, 1)
    pts = P[owner] + t[:, None] * (Q - P)[owner]
    r = (u + 0.5 * L / np.maximum(k - 1, 1))[owner]
    keys = _ball_pairs(levels, len(tri), pts, r, owner)
    out = _pair_min(keys, len(P), len(tri), lambda q, t: segment_triangle_distance(P[q], Q[q], tri[t]))
    # A segment crossing the surface crosses a measured triangle (0 above); one that does not lies
    # wholly inside or wholly outside, as its first end does.
    rest = np.flatnonzero(out > 0)
    out[rest[poly.contains(P[rest])]] = 0.0
    return out
