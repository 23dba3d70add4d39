"""Proven lower bounds on the length of a path that keeps a clearance from convex obstacles.

A path from ``a`` to ``b`` that stays at least ``c`` from a convex polytope
``P`` never enters the open set ``K = {x : dist(x, P) < c}``. Where the
straight segment crosses ``K`` the path must go round, and this module
bounds how far, in closed form:

* ``Q``, the convex hull of ``P``'s vertices each pushed ``c`` along
  :data:`DIRECTIONS` (26 unit vectors: the faces, edges and corners of a
  cube), lies in ``K``'s closure (the distance to a convex set is a convex
  function, so a hull of points at distance ``c`` stays within ``c``), and
  its interior lies in ``K``.
* Take a point ``q0`` where the segment runs inside ``Q`` and the plane
  ``H`` through ``q0`` square to the segment. ``a`` and ``b`` lie on either
  side of ``H``, so every path between them crosses ``H``, at a point ``q``
  outside the interior of ``Q``. In ``H``, ``|a - q|`` and ``|q - b|``
  depend only on ``rho = |q - q0|`` (``a - q0`` is square to ``H``), and the
  polygon ``H ∩ Q`` keeps every such ``q`` at least ``r`` from ``q0``, ``r``
  the distance from ``q0`` to the nearest of its edges: the smallest
  ``(h_i - A_i q0) / |A_i - (A_i n) n|`` over ``Q``'s facets ``A_i x <= h_i``.
  So the path is at least ``sqrt(s_a^2 + r^2) + sqrt(s_b^2 + r^2)``, with
  ``s_a``, ``s_b`` the distances from ``a`` and ``b`` to ``H``.

Each of a few points ``q0`` along the chord gives a bound; the largest is
kept, and over several obstacles the largest of theirs (not their sum: one
detour may serve two). Mesh parts are skipped (a clearance is kept from the
mesh's own triangles, which the parts only enclose), and so are polytopes
of more than :data:`MAX_VERTICES` vertices, whose hulls would cost more
than they give. Metres, local ENU.
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np
from scipy.spatial import ConvexHull

from .obstacles import ObstacleSet, _overlaps

__all__ = ["DIRECTIONS", "MAX_VERTICES", "TOLERANCE", "ClearanceDetours", "clearance_detours"]

#: Polytopes with more vertices keep the straight-line length (their inflated hull is not built).
MAX_VERTICES = 200
#: Points along the segment's run inside the inflated hull where the crossing plane is tried.
_SAMPLES = (0.2, 0.35, 0.5, 0.65, 0.8)


@lru_cache(maxsize=1)
def _directions() -> np.ndarray:
    d = np.array([v for v in itertools.product((-1.0, 0.0, 1.0), repeat=3) if any(v)])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d.setflags(write=False)
    return d


DIRECTIONS = _directions()


def _inflated_hull(vertices: np.ndarray, clearance: float):
    """Facets ``(A, h)`` of the hull of ``vertices`` pushed ``clearance`` along :data:`DIRECTIONS`, or None."""
    pts = (vertices[:, None, :] + clearance * DIRECTIONS[None]).reshape(-1, 3)
    try:
        hull = ConvexHull(pts)
    except Exception:  # noqa: BLE001 - a degenerate hull (qhull's own error type): no bound from it
        return None
    eq = hull.equations
    return np.ascontiguousarray(eq[:, :3]), -eq[:, 3]


class ClearanceDetours:
    """Lower bounds on clearance-keeping path lengths between points of one scene.

    Parameters
    ----------
    points : (n, 3)
        The points the pairs index.
    polytopes : sequence of Polytope, or None entries to skip
        The obstacles to go round (mesh parts given as None).
    clearance : float
        Metres every path keeps from every obstacle.
    """

    def __init__(self, points, polytopes, clearance: float):
        self.points = np.ascontiguousarray(points, dtype=float)
        self.hulls, kept = [], []
        if clearance > 0:
            for poly in polytopes:
                if poly is None or len(poly.vertices) > MAX_VERTICES:
                    continue
                facets = _inflated_hull(np.asarray(poly.vertices, float), clearance)
                if facets is not None:
                    self.hulls.append(facets)
                    kept.append(poly)
        self.obstacles = ObstacleSet.of(kept)
        self.margin = float(clearance)  # the hull lies within clearance of the polytope, so of its box

    def lengths(self, i, j) -> np.ndarray:
        """For pairs ``(i[k], j[k])`` of point indices: a length no clearance-keeping path between them undercuts."""
        a = self.points[np.asarray(i, np.int64)]
        b = self.points[np.asarray(j, np.int64)]
        out = np.linalg.norm(b - a, axis=1)
        if not len(out) or not self.hulls:
            return out
        for k, near in _overlaps(self.obstacles, np.minimum(a, b), np.maximum(a, b), self.margin):
            A, h = self.hulls[k]
            out[near] = np.maximum(out[near], _round_hull(a[near], b[near], A, h))
        return out


def _round_hull(a: np.ndarray, b: np.ndarray, A: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The plane bound (module docstring) of each segment ``a -> b`` round the hull ``A x <= h``."""
    d = b - a
    length = np.linalg.norm(d, axis=1)
    out = length.copy()
    num = h[None, :] - a @ A.T  # (m, f): facet slack at a
    den = d @ A.T  # its change along the segment
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
    t_in = np.where(den < 0, t, -np.inf).max(axis=1, initial=-np.inf)
    t_out = np.where(den > 0, t, np.inf).min(axis=1, initial=np.inf)
    parallel_out = ((np.abs(den) <= 0) & (num < 0)).any(axis=1)
    t0, t1 = np.maximum(t_in, 0.0), np.minimum(t_out, 1.0)
    hit = np.flatnonzero((t1 - t0 > 1e-9) & ~parallel_out & (length > 0))
    if not len(hit):
        return out
    n = d[hit] / length[hit, None]
    An = n @ A.T  # (k, f)
    across = np.sqrt(np.maximum(1.0 - An * An, 0.0))  # |A_i - (A_i . n) n| for unit A_i
    for s in _SAMPLES:
        t = t0[hit] + s * (t1[hit] - t0[hit])
        q0 = a[hit] + t[:, None] * d[hit]
        slack = h[None, :] - q0 @ A.T
        with np.errstate(divide="ignore", invalid="ignore"):
            reach = np.where(across > 1e-12, np.maximum(slack, 0.0) / across, np.inf)
        r = reach.min(axis=1)
        r = np.where(np.isfinite(r), r, 0.0)
        sa, sb = t * length[hit], (1.0 - t) * length[hit]
        out[hit] = np.maximum(out[hit], np.sqrt(sa * sa + r * r) + np.sqrt(sb * sb + r * r))
    return out


#: Metres of clearance the bound gives up: the certifier's slack (a written leg may pass this much nearer).
TOLERANCE = 1e-4


def clearance_detours(scene) -> ClearanceDetours:
    """The detours of ``scene``'s convex obstacles (mesh parts skipped) between its depot (index 0) and points."""
    pts = np.vstack([scene.depot[None], scene.points])
    polys = [o.polytope if o.mesh is None else None for o in scene.obstacles]
    return ClearanceDetours(pts, polys, max(0.0, float(scene.vehicle.clearance) - TOLERANCE))
