"""Occlusion: does the segment from a camera to a surface point meet an obstacle?

Convex obstacles: exact parametric clipping of each segment against the
polytope's half-spaces (:func:`~missionplan.geometry.polytope.segments_meet`),
after a bounding-box prefilter. Mesh obstacles (``obstacle.mesh``): their
triangles, in a bounding volume hierarchy (:class:`TriangleBVH`, median
splits, boxes per node) traversed for all segments at once, then the
Moller-Trumbore segment-triangle test on the leaves' triangles. A mesh's
convex parts are not used for occlusion: its triangles are the surface.

Segments end a hair (:data:`LIFT`) off the surface, on the camera's side, so
the surface point's own face never counts as a blocker.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.polytope import segments_meet

__all__ = ["LIFT", "TriangleBVH", "Occluders", "occluders"]

#: Metres: segments stop this far from the surface point, towards the camera.
LIFT = 1e-4

_LEAF = 8


@dataclass(frozen=True, eq=False)
class TriangleBVH:
    """Axis-aligned box hierarchy over triangles.

    Attributes
    ----------
    tri : (m, 3, 3) triangles, in leaf order
    lo, hi : (N, 3) node boxes
    left, right : (N,) child nodes, -1 at leaves
    start, count : (N,) a leaf's range in ``tri``
    """

    tri: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    left: np.ndarray
    right: np.ndarray
    start: np.ndarray
    count: np.ndarray

    @classmethod
    def build(cls, triangles) -> "TriangleBVH":
        tri = np.asarray(triangles, float).reshape(-1, 3, 3)
        cen = tri.mean(axis=1)
        order = np.arange(len(tri))
        lo, hi, left, right, start, count = [], [], [], [], [], []
        stack = [(0, len(tri), -1, 0)]  # (begin, end, parent, which child)
        while stack:
            b, e, parent, which = stack.pop()
            node = len(lo)
            if parent >= 0:
                (left if which == 0 else right)[parent] = node
            t = tri[order[b:e]]
            lo.append(t.reshape(-1, 3).min(axis=0))
            hi.append(t.reshape(-1, 3).max(axis=0))
            left.append(-1)
            right.append(-1)
            start.append(b)
            count.append(e - b)
            if e - b <= _LEAF:
                continue
            c = cen[order[b:e]]
            axis = int(np.argmax(np.ptp(c, axis=0)))
            mid = (e - b) // 2
            part = np.argpartition(c[:, axis], mid, kind="introselect")
            order[b:e] = order[b:e][part]
            count[node] = 0
            stack.append((b + mid, e, node, 1))
            stack.append((b, b + mid, node, 0))
        return cls(tri=tri[order], lo=np.array(lo), hi=np.array(hi), left=np.array(left),
                   right=np.array(right), start=np.array(start), count=np.array(count))

    def segments_hit(self, P: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Whether each segment P[i]-Q[i] meets a triangle (touching counts)."""
        hit = np.zeros(len(P), bool)
        if not len(self.tri) or not len(P):
            return hit
        D = Q - P
        with np.errstate(divide="ignore"):
            inv = 1.0 / np.where(np.abs(D) > 1e-300, D, 1e-300)
        seg = np.arange(len(P))
        node = np.zeros(len(P), int)
        while len(seg):
            t0 = (self.lo[node] - P[seg]) * inv[seg]
            t1 = (self.hi[node] - P[seg]) * inv[seg]
            tmin = np.minimum(t0, t1).max(axis=1)
            tmax = np.maximum(t0, t1).min(axis=1)
            keep = (tmin <= tmax) & (tmax >= 0.0) & (tmin <= 1.0)
            seg, node = seg[keep], node[keep]
            leaf = self.left[node] < 0
            if leaf.any():
                s, n = seg[leaf], node[leaf]
                reps = self.count[n]
                ss = np.repeat(s, reps)
                tt = np.repeat(self.start[n] - np.cumsum(reps) + reps, reps) + np.arange(reps.sum())
                t0 = self.tri[tt, 0]
                got = _segment_triangle(P[ss], D[ss], t0, self.tri[tt, 1] - t0, self.tri[tt, 2] - t0)
                hit[ss[got]] = True
            seg, node = seg[~leaf], node[~leaf]
            seg = np.r_[seg, seg]
            node = np.r_[self.left[node], self.right[node]]
            alive = ~hit[seg]
            seg, node = seg[alive], node[alive]
        return hit


def _cross(a, b):
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def _dot(a, b):
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _segment_triangle(P: np.ndarray, D: np.ndarray, v0: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """Moller-Trumbore: does P + t D, t in [0, 1], meet each triangle (corner v0, edges e1, e2)?"""
    h = _cross(D, e2)
    a = _dot(e1, h)
    ok = np.abs(a) > 1e-14
    f = np.where(ok, 1.0 / np.where(ok, a, 1.0), 0.0)
    s = P - v0
    u = f * _dot(s, h)
    q = _cross(s, e1)
    v = f * _dot(D, q)
    t = f * _dot(e2, q)
    return ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)


@dataclass(frozen=True, eq=False)
class Occluders:
    """Everything that can hide a surface point: convex polytopes and mesh triangles."""

    polytopes: tuple
    bvh: TriangleBVH | None

    def blocked(self, cameras: np.ndarray, targets: np.ndarray, chunk: int = 400_000) -> np.ndarray:
        """Whether the segment from each camera to its target meets an obstacle (exact)."""
        cameras = np.asarray(cameras, float).reshape(-1, 3)
        targets = np.asarray(targets, float).reshape(-1, 3)
        out = np.zeros(len(cameras), bool)
        for s in range(0, len(cameras), chunk):
            out[s:s + chunk] = self._blocked(cameras[s:s + chunk], targets[s:s + chunk])
        return out

    def _blocked(self, P: np.ndarray, Q: np.ndarray) -> np.ndarray:
        d = P - Q
        L = np.linalg.norm(d, axis=1, keepdims=True)
        Q = Q + d / np.maximum(L, 1e-12) * np.minimum(LIFT, 0.5 * L)
        out = np.zeros(len(P), bool)
        lo, hi = np.minimum(P, Q), np.maximum(P, Q)
        for poly in self.polytopes:
            near = np.flatnonzero(~out & np.all(lo <= poly.upper, axis=1) & np.all(hi >= poly.lower, axis=1))
            if len(near):
                out[near] = segments_meet(P[near], Q[near], poly)
        if self.bvh is not None:
            rest = np.flatnonzero(~out)
            out[rest] = self.bvh.segments_hit(P[rest], Q[rest])
        return out


def occluders(scene) -> Occluders:
    """The scene's occluders: convex obstacles as polytopes, mesh obstacles as one BVH of all their triangles."""
    polys, tris, seen = [], [], set()
    for o in scene.obstacles:
        mesh = getattr(o, "mesh", None)
        if mesh is None:
            polys.append(o.polytope)
        elif id(mesh) not in seen:
            seen.add(id(mesh))
            tris.append(np.asarray(mesh.vertices, float)[np.asarray(mesh.faces, int)])
    bvh = TriangleBVH.build(np.concatenate(tris)) if tris else None
    return Occluders(polytopes=tuple(polys), bvh=bvh)
