"""Zones: the partition of obstacles and inspection points (paper eqs. 5-7).

Obstacles sharing a ``zone`` label form one zone, and so do the convex
parts of one mesh obstacle. Unlabelled obstacles nearer each other than
``planner.edge_radius`` (exact polytope-to-polytope distance) cluster into
one zone. Every inspection point goes to the zone of
its nearest obstacle (exact point-to-polytope distance, eq. 7). A zone's
region is the bounding box of its obstacles and points, padded, and never
lower than ``clearance`` above ``ground``: the zone's roadmap samples there.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from dataclasses import dataclass

from ..geometry.polytope import point_distance, polytopes_within

__all__ = ["Zone", "point_obstacle_distances", "obstacle_clusters", "partition", "region_padding"]


@dataclass(frozen=True, eq=False)
class Zone:
    """A zone: indices into the Scene, never copies.

    Attributes
    ----------
    label : str
        The obstacles' ``zone`` label, else the first obstacle's name (a mesh
        obstacle's, not its convex part's ``<name>#<k>``).
    obstacles : (o,) int
        Indices into ``scene.obstacles``.
    points : (k,) int
        Indices into ``scene.points``, in the scene's order.
    lower, upper : (3,)
        The region box the zone's roadmap samples in, metres, local ENU.
    """

    label: str
    obstacles: np.ndarray
    points: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


def point_obstacle_distances(scene, points=None) -> np.ndarray:
    """Exact distances (k, o) of each inspection point to each obstacle, metres."""
    pts = scene.points if points is None else np.asarray(points, float)
    out = np.empty((len(pts), len(scene.obstacles)))
    for j, obs in enumerate(scene.obstacles):
        out[:, j] = point_distance(pts, obs.polytope)
    return out


def obstacle_clusters(scene) -> np.ndarray:
    """Cluster id of each obstacle, numbered in order of first appearance.

    Labelled obstacles group by label; the convex parts of one unlabelled
    mesh are one obstacle, so one group; unlabelled ones join when nearer
    each other than ``edge_radius``. Bounding boxes prune the pairs that
    get an exact distance.
    """
    obs = scene.obstacles
    n = len(obs)
    radius = scene.planner.edge_radius
    rows, cols = [], []
    label_first: dict[str, int] = {}
    for i, o in enumerate(obs):
        if o.zone is not None:
            first = label_first.setdefault(o.zone, i)
            rows.append(first)
            cols.append(i)
    free = [i for i, o in enumerate(obs) if o.zone is None]
    mesh_first: dict[int, int] = {}
    for i in free:  # the parts of one mesh are one obstacle, so one zone: joined without measuring
        if obs[i].mesh is not None:
            rows.append(mesh_first.setdefault(id(obs[i].mesh), i))
            cols.append(i)
    if free:
        ob = scene.obstacle_set
        lo, hi = ob.lower[free], ob.upper[free]
        gap = np.maximum(0.0, np.maximum(lo[:, None] - hi[None], lo[None] - hi[:, None])).max(axis=2)
        cand_a, cand_b = np.nonzero(np.triu(gap < radius, k=1))
        for a, b in zip(cand_a.tolist(), cand_b.tolist()):
            ia, ib = free[a], free[b]
            if obs[ia].mesh is not None and obs[ia].mesh is obs[ib].mesh:
                continue
            if polytopes_within(obs[ia].polytope, obs[ib].polytope, radius):
                rows.append(ia)
                cols.append(ib)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    # Renumber by first appearance so zone order follows the scene's order.
    _, first = np.unique(labels, return_index=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[labels]


def region_padding(scene) -> float:
    """Padding of a zone's region box around its obstacles and points, metres."""
    return max(2.0 * scene.vehicle.clearance, 0.5 * scene.planner.edge_radius)


def partition(scene) -> tuple:
    """Split the scene into zones (eqs. 5-6); zones without points are dropped.

    Returns
    -------
    tuple of Zone
        In order of their first obstacle in the scene. Obstacle and point
        indices refer to ``scene.obstacles`` and ``scene.points``.
    """
    pad = region_padding(scene)
    floor = -np.inf if scene.ground is None else scene.ground + scene.vehicle.clearance
    if not scene.obstacles:
        groups = [(np.zeros(0, int), np.arange(len(scene.points)), "open")]
    else:
        cluster = obstacle_clusters(scene)
        nearest = point_obstacle_distances(scene).argmin(axis=1)
        owner = cluster[nearest]
        groups = []
        for c in range(cluster.max() + 1):
            members = np.flatnonzero(cluster == c)
            first = scene.obstacles[members[0]]
            label = first.zone if first.zone is not None else (first.mesh.name if first.mesh is not None else first.name)
            groups.append((members, np.flatnonzero(owner == c), label))
    zones = []
    for members, pts, label in groups:
        if not len(pts):
            continue
        boxes = [scene.points[pts]]
        boxes += [scene.obstacles[m].polytope.vertices for m in members]
        allp = np.vstack(boxes)
        lower = allp.min(axis=0) - pad
        upper = allp.max(axis=0) + pad
        lower[2] = max(lower[2], floor)
        upper[2] = max(upper[2], lower[2] + pad)
        zones.append(Zone(label=str(label), obstacles=members, points=pts, lower=lower, upper=upper))
    return tuple(zones)
