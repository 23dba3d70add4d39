"""Legs of a plan: roadmap views for display, a zone's smoothed legs, the leg planner.

:class:`LegPlanner` answers "the clear leg from point ``a`` to point ``b``"
for any two of the depot and the inspection points, from the zones' legs
and the global (or flat) roadmap's shortest paths, smoothed. The legs it
has smoothed are kept in an explicit :class:`LegCache`, its only state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .paths import polyline_length, smooth_chains

__all__ = ["RoadmapView", "Legs", "LegCache", "LegPlanner", "join"]


@dataclass(frozen=True, eq=False)
class RoadmapView:
    """A roadmap for display and reports: node coordinates and edges."""

    label: str
    nodes: np.ndarray
    edges: np.ndarray
    n_terminals: int = 0


@dataclass(frozen=True, eq=False)
class Legs:
    """Smoothed shortest legs between the terminals of one roadmap.

    Attributes
    ----------
    length : (t, t)
        Metres along each smoothed leg (0 on the diagonal).
    polylines : dict
        ``(a, b) -> (k, 3)`` for ``a < b``; reverse it for ``b -> a``.
    """

    length: np.ndarray
    polylines: dict

    def leg(self, a: int, b: int) -> np.ndarray:
        """The polyline from terminal ``a`` to terminal ``b``."""
        if a == b:
            return self.polylines.get((a, a), np.zeros((0, 3)))
        return self.polylines[(a, b)] if a < b else self.polylines[(b, a)][::-1]


class LegCache:
    """The smoothed legs a :class:`LegPlanner` has planned: ``(lo, hi) -> (k, 3)`` polyline from ``lo`` to ``hi``.

    Kept apart from the planner's inputs (scene, roadmap, closure), which
    never change, so that the one mutable part is named and visible, as
    Shapely's ``prepare`` makes a geometry's index explicit. It is not a
    pure memo: it also holds the legs :mod:`missionplan.planning.resample`
    shortened, zone legs among them, which take precedence over the zones'
    own. And a leg smoothed in a batch can differ slightly from the same
    leg smoothed alone (``tighten`` stops after rounds counted over the
    batch), so a plan keeps the cache its refinement warmed, and the sortie
    split and VRP read those same legs; a fresh cache could change sortie
    bytes. Indices are point indices, ``-1`` the depot.
    """

    def __init__(self, legs: dict | None = None) -> None:
        self._legs: dict = {}
        for (a, b), pl in (legs or {}).items():
            self.put(a, b, pl)

    def __len__(self) -> int:
        return len(self._legs)

    def items(self):
        """``((lo, hi), polyline from lo to hi)`` for every leg kept."""
        return self._legs.items()

    def get(self, a: int, b: int) -> np.ndarray | None:
        """The leg from ``a`` to ``b`` (reversed if stored the other way), or None."""
        pl = self._legs.get((min(a, b), max(a, b)))
        if pl is None:
            return None
        return pl if a <= b else pl[::-1]

    def put(self, a: int, b: int, polyline: np.ndarray) -> None:
        """Keep ``polyline`` as the leg from ``a`` to ``b``."""
        self._legs[(min(a, b), max(a, b))] = polyline if a <= b else polyline[::-1]


class LegPlanner:
    """Clear legs between any two of the depot (``-1``) and the inspection points.

    A leg in ``cache`` comes from there; otherwise inside a zone a leg is
    the zone's smoothed leg, and anything else is the shortest path on the
    global (or flat) roadmap, whose terminals are the depot and every
    point, smoothed. ``closure`` is a
    :class:`~missionplan.planning.paths.Closure` or a
    :class:`~missionplan.planning.nearpaths.NearClosure`: anything with
    ``chains(pairs)`` giving roadmap node chains between terminals. Legs
    smoothed here are kept in ``cache`` (a :class:`LegCache`; a new one
    unless given, e.g. seeded with legs the planner already has).
    """

    def __init__(self, scene, roadmap, closure, where=None, local=None, zone_legs=(),
                 cache: LegCache | None = None) -> None:
        self.scene = scene
        self.roadmap = roadmap
        self.closure = closure
        self.where = where
        self.local = local
        self.zone_legs = zone_legs
        self.cache = LegCache() if cache is None else cache

    def length(self, a: int, b: int) -> float:
        """Metres along :meth:`leg`."""
        return polyline_length(self.leg(a, b))

    def leg(self, a: int, b: int) -> np.ndarray:
        """Polyline (k, 3) from ``a`` to ``b``, both ends included."""
        return self.legs([(a, b)])[0]

    def legs(self, pairs) -> list:
        """Polylines for many ``(a, b)`` pairs at once (one vectorised smoothing)."""
        out: list = [None] * len(pairs)
        todo = []
        for k, (a, b) in enumerate(pairs):
            a, b = int(a), int(b)
            if a == b:
                out[k] = (self.scene.depot if a < 0 else self.scene.points[a])[None].copy()
            elif (pl := self.cache.get(a, b)) is not None:
                out[k] = pl
            elif a >= 0 and b >= 0 and self.where is not None and self.where[a] == self.where[b]:
                out[k] = self.zone_legs[self.where[a]].leg(self.local[a], self.local[b])
            else:
                todo.append(k)
        if todo:
            fresh = sorted({(min(map(int, pairs[k])), max(map(int, pairs[k]))) for k in todo})
            ids = self.closure.chains([(a + 1, b + 1) for a, b in fresh])
            chains = [self.roadmap.nodes[c] for c in ids]
            for (a, b), pl in zip(fresh, smooth_chains(chains, self.scene.obstacle_set, self.scene.vehicle.clearance)):
                self.cache.put(a, b, pl)
            for k in todo:
                out[k] = self.cache.get(int(pairs[k][0]), int(pairs[k][1]))
        return out


def join(pieces):
    """Concatenate leg polylines into one path with vertex labels.

    Each piece is ``(polyline, first_label, last_label)`` for a leg (its
    interior vertices are transit) or ``(polyline, labels)`` for a ready
    labelled path. Junction vertices shared by consecutive pieces appear once.
    """
    pts, labs = [], []
    for piece in pieces:
        if len(piece) == 3:
            pl, a, b = piece
            lab = np.full(len(pl), -1)
            lab[0], lab[-1] = a, b
        else:
            pl, lab = piece
        if pts:
            pl, lab = pl[1:], lab[1:]
        pts.append(np.asarray(pl, float))
        labs.append(np.asarray(lab, int))
    path = np.vstack(pts)
    labels = np.concatenate(labs)
    # Drop exact repeats of the same transit vertex.
    keep = np.ones(len(path), bool)
    same = np.all(path[1:] == path[:-1], axis=1) & (labels[1:] < 0)
    keep[1:] = ~same
    return path[keep], labels[keep]
