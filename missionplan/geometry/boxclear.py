"""Segment clearance against many axis-aligned boxes at once: the cheap steps of the exact test, over all pairs.

:func:`missionplan.geometry.obstacles.segments_clearance_ok` decides a
segment against one polytope in three steps: clipping against the faces
pushed out by the clearance (a miss is clear), against the faces (a hit is
not), then exact distances. On scenes of boxes (pylons) most of the time
went into running those steps one obstacle at a time and into the exact
distances. Here the first two steps run over every (segment, box) pair in
one pass, with the very same arithmetic as
:func:`~missionplan.geometry.kernels.clip_hits` (a box's face normals are
exactly the axis vectors, so every product is exact and the booleans are
bit for bit those of the per-obstacle loop), and one more sound step comes
before the exact distances: a segment meeting the box grown along a single
axis by ``clearance - SURE`` has a point within that distance of the box,
so it is not clear. Only the pairs left (those passing through the rounded
edges and corners of the grown box) get the exact distance, computed as
:func:`~missionplan.geometry.polytope.segment_distance` computes it for a
box (the endpoints' clipped distances, the 12 sides), for all boxes at once.
"""

from __future__ import annotations

import numpy as np

from .kernels import TOL, in_blocks, segment_segment_distance

__all__ = ["BoxFaces", "box_faces", "boxes_clear", "SURE"]

#: Metres kept from the clearance by the one-axis step, far above rounding (about 1e-10 m at 1e6 m), so the
#: step never refuses a segment the exact distance would accept.
SURE = 1e-6


class BoxFaces:
    """Face offsets of the plain boxes of an obstacle set, by axis: ``up`` and ``down`` (o, 3).

    Box ``o`` is ``x[k] <= up[o, k]`` and ``-x[k] <= down[o, k]`` (its own
    ``b`` entries of the faces with normals ``+e_k`` and ``-e_k``).
    """

    def __init__(self, A: np.ndarray, b: np.ndarray, boxes=()) -> None:
        axis = np.abs(A).argmax(axis=2)
        sign = np.take_along_axis(A, axis[..., None], axis=2)[..., 0]
        self.up = np.zeros((len(A), 3))
        self.down = np.zeros((len(A), 3))
        rows = np.repeat(np.arange(len(A)), 6).reshape(len(A), 6)
        self.up[rows[sign > 0], axis[sign > 0]] = b[sign > 0]
        self.down[rows[sign < 0], axis[sign < 0]] = b[sign < 0]
        self.up_axes, self.down_axes = np.ascontiguousarray(self.up.T), np.ascontiguousarray(self.down.T)
        # For the exact distances: corners and the 12 sides, in the polytopes' own order.
        self.lower = np.array([p.lower for p in boxes]).reshape(-1, 3)
        self.upper = np.array([p.upper for p in boxes]).reshape(-1, 3)
        sides = [p.box_edges for p in boxes]
        self.side_a = np.array([p.vertices[e[:, 0]] for p, e in zip(boxes, sides)]).reshape(-1, 12, 3)
        self.side_b = np.array([p.vertices[e[:, 1]] for p, e in zip(boxes, sides)]).reshape(-1, 12, 3)
        self.side_lo = np.minimum(self.side_a, self.side_b)
        self.side_hi = np.maximum(self.side_a, self.side_b)


def plain_box(poly) -> bool:
    """A box whose six face normals are exactly the six axis vectors (every box :func:`~polytope.box` makes)."""
    A = poly.A
    if not poly.is_box or A.shape != (6, 3) or not np.all(np.isin(A, (-1.0, 0.0, 1.0))):
        return False
    return sorted(map(tuple, A.tolist())) == sorted(map(tuple, np.r_[np.eye(3), -np.eye(3)].tolist()))


def box_faces(polytopes) -> tuple[np.ndarray, BoxFaces | None]:
    """Which polytopes are plain boxes (bool per polytope), and their faces (None if there is none)."""
    plain = np.array([plain_box(p) for p in polytopes], bool)
    if not plain.any():
        return plain, None
    boxes = [polytopes[i] for i in np.flatnonzero(plain)]
    return plain, BoxFaces(np.stack([p.A for p in boxes]), np.stack([p.b for p in boxes]), boxes)


def _slab_hits(P, d, up, down, grow_up, grow_down) -> np.ndarray:
    """:func:`~missionplan.geometry.kernels.clip_hits` against the boxes ``up + grow_up``, ``down + grow_down``.

    Arrays by axis, (3, m). The same numbers as the face form: for the face
    ``+e_k``, ``P . a = P_k`` and ``d . a = d_k``, so its ``num`` is ``b``
    below; for ``-e_k`` they are ``-P_k`` and ``-d_k``, so its ``num`` is
    ``-a`` and its ``t`` is ``a / d_k`` (negation is exact and rounding is
    symmetric, so every value and comparison is bit for bit the same).
    """
    lo = np.zeros(P.shape[1])
    hi = np.ones(P.shape[1])
    out = np.zeros(P.shape[1], bool)
    for k in range(3):
        pk, dk = P[k], d[k]
        b = (up[k] + grow_up[k]) - pk
        a = -(down[k] + grow_down[k]) - pk
        with np.errstate(divide="ignore", invalid="ignore"):
            t_down, t_up = a / dk, b / dk
        pos = dk > TOL
        flat = np.abs(dk) <= TOL
        lo = np.maximum(lo, np.where(flat, -np.inf, np.where(pos, t_down, t_up)))
        hi = np.minimum(hi, np.where(flat, np.inf, np.where(pos, t_up, t_down)))
        out |= flat & ((b < 0) | (a > 0))
    return (lo <= hi) & ~out


def _pairs_undecided(P, d, faces: BoxFaces, k, clearance: float):
    """For pairs (segment from P[:, i] along d[:, i], by axis, and box k[i]): not clear for sure, still to measure."""
    up, down = faces.up_axes[:, k], faces.down_axes[:, k]
    c3, zero = (clearance,) * 3, (0.0,) * 3
    todo = np.flatnonzero(_slab_hits(P, d, up, down, c3, c3))
    P, d, up, down = P[:, todo], d[:, todo], up[:, todo], down[:, todo]
    hit = _slab_hits(P, d, up, down, zero, zero)
    grown = clearance - SURE
    if grown > 0:
        for ax in range(3):
            g = tuple(grown if j == ax else 0.0 for j in range(3))
            left = np.flatnonzero(~hit)
            hit[left] = _slab_hits(P[:, left], d[:, left], up[:, left], down[:, left], g, g)
    blocked = np.zeros(len(k), bool)
    blocked[todo[hit]] = True
    undecided = np.zeros(len(k), bool)
    undecided[todo[~hit]] = True
    return blocked, undecided


def _distance(P: np.ndarray, Q: np.ndarray, faces: BoxFaces, k: np.ndarray, reach: float) -> np.ndarray:
    """Exact distance of segments P-Q to boxes ``k`` they do not meet, where it is below ``reach``.

    Computed as :func:`~missionplan.geometry.polytope.segment_distance`
    computes it for a box (the endpoints' clipped distances, the 12 sides),
    all boxes at once; a side whose bounding box lies farther than
    ``reach + SURE`` from the segment's is not measured (its distance is
    larger still), so the result is exact below ``reach`` and above it
    only known to be above it.
    """
    lo_s, hi_s = np.minimum(P, Q)[:, None], np.maximum(P, Q)[:, None]
    gap = np.maximum(np.maximum(lo_s - faces.side_hi[k], faces.side_lo[k] - hi_s), 0.0)
    near = np.einsum("mei,mei->me", gap, gap) <= (reach + SURE) ** 2
    de = np.full(near.shape, np.inf)
    rows, sides = np.nonzero(near)
    ks = k[rows]
    de[rows, sides] = segment_segment_distance(P[rows], Q[rows], faces.side_a[ks, sides], faces.side_b[ks, sides])
    lo, hi = faces.lower[k], faces.upper[k]
    dp = np.linalg.norm(P - np.clip(P, lo, hi), axis=1)
    dq = np.linalg.norm(Q - np.clip(Q, lo, hi), axis=1)
    return np.minimum(np.minimum(dp, dq), de.min(axis=1))


def boxes_clear(P: np.ndarray, Q: np.ndarray, seg: np.ndarray, box: np.ndarray, faces: BoxFaces,
                clearance: float) -> np.ndarray:
    """Whether each pair (segment ``seg[i]``, plain box ``box[i]``) keeps ``clearance`` (exact), in blocks."""
    P_axes, d_axes = np.ascontiguousarray(P.T), np.ascontiguousarray((Q - P).T)
    blocked, undecided = in_blocks(lambda s, k: _pairs_undecided(P_axes[:, s], d_axes[:, s], faces, k, clearance), 16,
                                   seg, box)
    ok = ~blocked
    rest = np.flatnonzero(undecided)
    if len(rest):
        s, k = seg[rest], box[rest]
        ok[rest] = in_blocks(lambda s, k: _distance(P[s], Q[s], faces, k, clearance), 48, s, k) >= clearance
    return ok
