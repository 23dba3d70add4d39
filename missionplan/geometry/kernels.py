"""Vectorised distance kernels shared by the polytope and mesh queries.

Pure numpy, broadcast over leading axes, no state: the closest point on a
segment, the distance between two segments, the parametric clipping of
segments against an intersection of half-spaces, and the exact distances of
points and segments to triangles; and :func:`in_blocks`, which keeps any of
them within :data:`PAIR_BUDGET` pairs in memory. Metres, local ENU.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cross3", "norm3", "point_segment", "segment_segment_distance", "clip_hits", "point_triangle_distance",
           "segment_triangle_distance", "TOL", "PAIR_BUDGET", "step_for", "in_blocks"]

#: Degeneracy tolerance of the kernels (squared lengths, determinants).
TOL = 1e-9


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of 3-vectors (broadcast over leading axes), bit for bit, without its axis handling.

    The same products and differences in the same order as numpy's own
    (``a1 b2 - a2 b1``, ...); ``np.cross`` spends most of its time on small
    arrays moving and checking axes (measured: 3,361 calls, 0.3 s of one
    mesh-scene plan).
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)  # each: one a and one b part


def norm3(x: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """``np.linalg.norm(x, axis=-1)`` of real vectors, bit for bit: its own ``sqrt(add.reduce(x * x))``, without
    its dispatch."""
    return np.sqrt(np.add.reduce(x * x, axis=-1, keepdims=keepdims))


def point_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Closest points on segments a-b (broadcast) to points, and distances."""
    ab = b - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.einsum("...i,...i->...", points - a, ab) / np.where(denom > 0, denom, 1.0)
    t = np.clip(t, 0.0, 1.0)
    c = a + t[..., None] * ab
    return c, norm3(points - c)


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
    pa = a > TOL  # segment 1 is not a point
    pe = e > TOL  # segment 2 is not a point
    safe_a = np.where(pa, a, 1.0)
    safe_e = np.where(pe, e, 1.0)
    denom = a * e - bb * bb
    general = np.where(denom > TOL * a * e, (bb * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0)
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
    return norm3(c1 - c2)


def clip_hits(P: np.ndarray, Q: np.ndarray, A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether each segment P-Q meets ``{x : A x <= b}`` (parametric clipping)."""
    d = Q - P
    num = b[None, :] - P @ A.T  # need  (A d) t <= num
    den = d @ A.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
    lo = np.where(den < -TOL, t, -np.inf).max(axis=1)
    hi = np.where(den > TOL, t, np.inf).min(axis=1)
    parallel_out = ((np.abs(den) <= TOL) & (num < 0)).any(axis=1)
    lo = np.maximum(lo, 0.0)
    hi = np.minimum(hi, 1.0)
    return (lo <= hi) & ~parallel_out


def point_triangle_distance(x: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Exact distance of points ``x`` (..., 3) to triangles ``tri`` (..., 3, 3), broadcast."""
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    n = cross3(b - a, c - a)
    nn = norm3(n, keepdims=True)
    unit = n / np.where(nn > 0, nn, 1.0)
    h = np.einsum("...i,...i->...", x - a, unit)
    proj = x - h[..., None] * unit
    inside = nn[..., 0] > 0
    for p, q in ((a, b), (b, c), (c, a)):
        inside = inside & (np.einsum("...i,...i->...", cross3(q - p, proj - p), unit) >= 0)
    edge = np.minimum.reduce([point_segment(x, p, q)[1] for p, q in ((a, b), (b, c), (c, a))])
    return np.where(inside, np.minimum(np.abs(h), edge), edge)


def _crosses(p: np.ndarray, q: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Whether segments p-q meet triangles ``tri`` (Moller-Trumbore on the segment's parameter)."""
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    d = q - p
    e1, e2 = b - a, c - a
    h = cross3(d, e2)
    det = np.einsum("...i,...i->...", e1, h)
    ok = np.abs(det) > 1e-15
    inv = 1.0 / np.where(ok, det, 1.0)
    s = p - a
    u = inv * np.einsum("...i,...i->...", s, h)
    qv = cross3(s, e1)
    v = inv * np.einsum("...i,...i->...", d, qv)
    t = inv * np.einsum("...i,...i->...", e2, qv)
    return ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)


def segment_triangle_distance(p: np.ndarray, q: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Exact distance of segments p-q (..., 3) to triangles ``tri`` (..., 3, 3), broadcast."""
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    d = np.minimum(point_triangle_distance(p, tri), point_triangle_distance(q, tri))
    for e0, e1 in ((a, b), (b, c), (c, a)):
        d = np.minimum(d, segment_segment_distance(p, q, e0, e1))
    return np.where(_crosses(p, q, tri), 0.0, d)


#: Pairwise evaluations (queries x features) held in memory at once by the exact queries.
PAIR_BUDGET = 1 << 20


def step_for(features: int) -> int:
    """Queries per block so that a block holds about :data:`PAIR_BUDGET` pairs."""
    return max(1, PAIR_BUDGET // max(features, 1))


def in_blocks(fn, features: int, *queries):
    """``fn(*queries)`` run on blocks of about :data:`PAIR_BUDGET` pairs (``features`` per query), joined.

    ``queries`` are arrays of one length, cut alike; ``fn`` returns an
    array or a tuple of arrays, joined along the first axis.
    """
    n, step = len(queries[0]), step_for(features)
    if n <= step:
        return fn(*queries)
    parts = [fn(*(q[i : i + step] for q in queries)) for i in range(0, n, step)]
    if isinstance(parts[0], tuple):
        return tuple(np.concatenate(p) for p in zip(*parts))
    return np.concatenate(parts)
