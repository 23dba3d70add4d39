"""What the views draw, as plain arrays: shared by the HTML and PNG renderers.

Nothing here knows plotly or matplotlib. :func:`view_data` gathers, from a
``Scene`` and optionally a ``Plan`` and a ``Mission``, the obstacle meshes
grouped by zone, the flown tour, the visiting order and yaw of each
inspection point, the zone regions and the (decimated) roadmap edges. All
coordinates are metres, local ENU; yaw is compass degrees (0 north, 90 east).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MissionFileError

__all__ = [
    "HOME_TOLERANCE",
    "EXTENT_MARGIN",
    "ROADMAP_EDGE_BUDGET",
    "ZoneMesh",
    "RoadmapLayer",
    "ViewData",
    "view_data",
    "check_mission",
    "decimate_edges",
    "segments_with_gaps",
    "box_edges",
    "yaw_vectors",
]

#: Metres: a mission whose home is farther than this from the scene's
#: ``start`` does not belong to the scene (a mission built from the scene has
#: its home at ``start`` to within the rounding of the file, millimetres).
HOME_TOLERANCE = 50.0

#: Metres: every waypoint of a mission must lie inside the box around the
#: scene's obstacles, inspection points and ``start``, grown by this margin.
EXTENT_MARGIN = 50.0

#: Roadmap edges drawn in all, over every roadmap layer: beyond it, each layer
#: keeps a deterministic random share of its edges, proportional to its size.
ROADMAP_EDGE_BUDGET = 30_000

#: Metres: a mission stop this near a scene inspection point is taken to be it
#: (when the mission does not carry the point indices, e.g. read from a file).
_MATCH_TOLERANCE = 0.5


@dataclass(frozen=True, eq=False)
class ZoneMesh:
    """The obstacles of one zone merged into one triangle mesh.

    Attributes
    ----------
    label : str
    vertices : (v, 3) float, metres
    triangles : (t, 3) int, indices into ``vertices``
    names : tuple of str, the obstacles merged
    """

    label: str
    vertices: np.ndarray
    triangles: np.ndarray
    names: tuple


@dataclass(frozen=True, eq=False)
class RoadmapLayer:
    """The drawn part of one roadmap.

    Attributes
    ----------
    label : str
    nodes : (n, 3) float, metres
    edges : (m, 2) int, the edges drawn (a subset when decimated)
    total_edges : int, edges of the full roadmap
    """

    label: str
    nodes: np.ndarray
    edges: np.ndarray
    total_edges: int

    @property
    def decimated(self) -> bool:
        return len(self.edges) < self.total_edges


@dataclass(frozen=True, eq=False)
class ViewData:
    """Everything a view draws.

    Attributes
    ----------
    title : str
    meshes : tuple of ZoneMesh
    points : (k, 3) inspection points
    point_names : tuple of str
    tour_index : (k,) int
        0-based position of each point in the visiting order, -1 if not visited
        (or no tour known).
    yaw : (k,) float
        Compass degrees flown (or asked for) at each point, NaN if unknown.
    start : (3,)
    tour : (w, 3) or None
        The flown polyline: ``start``, the take-off climb, the waypoints, the
        landing at ``start``; ``None`` without a plan or mission.
    regions : tuple of (label, lower (3,), upper (3,))
        Zone region boxes of the plan.
    roadmaps : tuple of RoadmapLayer
    size : float
        Diagonal of the scene's bounding box, metres (for arrow lengths).
    """

    title: str
    meshes: tuple
    points: np.ndarray
    point_names: tuple
    tour_index: np.ndarray
    yaw: np.ndarray
    start: np.ndarray
    tour: np.ndarray | None
    regions: tuple
    roadmaps: tuple
    size: float


def scene_extent(scene) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of the obstacles, inspection points and start, (3,) each."""
    parts = [np.atleast_2d(scene.start), np.atleast_2d(scene.points)]
    parts += [o.polytope.vertices for o in scene.obstacles]
    allp = np.vstack([p for p in parts if len(p)])
    return allp.min(axis=0), allp.max(axis=0)


def check_mission(scene, mission) -> None:
    """Refuse a mission that does not belong to the scene.

    Raises
    ------
    MissionFileError
        The mission's home is more than :data:`HOME_TOLERANCE` metres from
        the scene's ``start``, or a waypoint lies more than
        :data:`EXTENT_MARGIN` metres outside the scene's bounding box.
    """
    start = np.asarray(scene.start, float)
    home = np.asarray(mission.start, float)
    gap = float(np.linalg.norm(home - start))
    if not np.isfinite(gap) or gap > HOME_TOLERANCE:
        raise MissionFileError(
            f"mission {mission.name!r}: home {_fmt(home)} is {gap:.1f} m from the scene's start "
            f"{_fmt(start)} (more than {HOME_TOLERANCE:g} m): the mission does not belong to scene {scene.name!r}"
        )
    lo, hi = scene_extent(scene)
    pos = np.asarray(mission.positions, float).reshape(-1, 3)
    out = np.flatnonzero(np.any((pos < lo - EXTENT_MARGIN) | (pos > hi + EXTENT_MARGIN), axis=1))
    if len(out):
        i = int(out[0])
        raise MissionFileError(
            f"mission {mission.name!r}: waypoint {i} at {_fmt(pos[i])} is more than {EXTENT_MARGIN:g} m "
            f"outside scene {scene.name!r} (box {_fmt(lo)} to {_fmt(hi)}): the mission does not belong to it"
        )


def _fmt(v) -> str:
    return "[" + ", ".join(f"{float(x):.1f}" for x in np.ravel(v)) + "]"


def decimate_edges(edges: np.ndarray, budget: int, seed: int = 0) -> np.ndarray:
    """At most ``budget`` of the edges: a seeded random subset, in input order.

    Random rather than strided so that no spatial pattern of the edge order
    shows through; seeded so the same roadmap draws the same page.

    Examples
    --------
    >>> e = np.arange(20).reshape(10, 2)
    >>> decimate_edges(e, 3).shape
    (3, 2)
    >>> bool((decimate_edges(e, 3) == decimate_edges(e, 3)).all())
    True
    >>> decimate_edges(e, 50).shape
    (10, 2)
    """
    edges = np.asarray(edges).reshape(-1, 2)
    if len(edges) <= budget:
        return edges
    keep = np.sort(np.random.default_rng(seed).choice(len(edges), size=max(budget, 0), replace=False))
    return edges[keep]


def segments_with_gaps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Segments a[i]-b[i] as one polyline with NaN rows between them, (3m, 3).

    One trace (one draw call) for any number of segments.

    Examples
    --------
    >>> segments_with_gaps(np.zeros((2, 3)), np.ones((2, 3))).shape
    (6, 3)
    """
    a = np.asarray(a, float).reshape(-1, 3)
    b = np.asarray(b, float).reshape(-1, 3)
    out = np.full((len(a), 3, 3), np.nan)
    out[:, 0] = a
    out[:, 1] = b
    return out.reshape(-1, 3)


def box_edges(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """The 12 edges of an axis-aligned box, as (12, 3) start and end points."""
    lo = np.asarray(lower, float)
    hi = np.asarray(upper, float)
    c = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    pairs = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    ia, ib = np.array(pairs).T
    return c[ia], c[ib]


def yaw_vectors(yaw) -> np.ndarray:
    """Horizontal unit ENU vectors of compass headings (degrees), (k, 3); NaN stays NaN.

    Examples
    --------
    >>> yaw_vectors([0.0, 90.0]).round(6).tolist()
    [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
    """
    r = np.radians(np.asarray(yaw, float))
    return np.stack([np.sin(r), np.cos(r), np.zeros_like(r)], axis=1)


def _zone_groups(scene, plan) -> list[tuple[str, list[int]]]:
    """Obstacle indices per zone: the plan's zones, else the scene's labels."""
    n = len(scene.obstacles)
    groups: list[tuple[str, list[int]]] = []
    seen = np.zeros(n, bool)
    if plan is not None and plan.zones:
        for z in plan.zones:
            idx = [int(i) for i in np.asarray(z.obstacles).ravel() if not seen[int(i)]]
            seen[idx] = True
            if idx:
                groups.append((str(z.label), idx))
    else:
        labels: dict[str, list[int]] = {}
        for i, o in enumerate(scene.obstacles):
            if o.zone is not None:
                labels.setdefault(str(o.zone), []).append(i)
                seen[i] = True
        groups = list(labels.items())
    rest = [i for i in range(n) if not seen[i]]
    if rest:
        groups.append(("obstacles" if not groups else "other obstacles", rest))
    return groups


def _merge(scene, label: str, idx: list[int]) -> ZoneMesh:
    verts, tris, off = [], [], 0
    for i in idx:
        p = scene.obstacles[i].polytope
        v = np.asarray(p.vertices, float)
        verts.append(v)
        tris.append(_outward(v, np.asarray(p.triangles, np.int64)) + off)
        off += len(p.vertices)
    return ZoneMesh(label, np.vstack(verts), np.vstack(tris), tuple(scene.obstacles[i].name for i in idx))


def _outward(v: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Triangles wound counter-clockwise seen from outside (normals outward), for shading."""
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    n = np.cross(b - a, c - a)
    flip = np.einsum("ij,ij->i", n, (a + b + c) / 3.0 - v.mean(axis=0)) < 0
    out = tri.copy()
    out[flip, 1], out[flip, 2] = tri[flip, 2], tri[flip, 1]
    return out


def _mission_point_indices(scene, mission) -> np.ndarray:
    """Scene point index of each mission waypoint, -1 for transit.

    Uses ``mission.point`` when it holds indices; otherwise (a mission read
    from a file) matches each stop to the nearest scene point within 0.5 m.
    """
    k = len(scene.points)
    pidx = np.asarray(mission.point, np.int64).copy() if mission.point is not None else np.full(len(mission), -1)
    pidx[(pidx < 0) | (pidx >= k)] = -1
    if (pidx >= 0).any() or not k:
        return pidx
    stops = np.flatnonzero(np.asarray(mission.stop, bool))
    if len(stops):
        d = np.linalg.norm(mission.positions[stops, None, :] - scene.points[None, :, :], axis=2)
        near = d.argmin(axis=1)
        ok = d[np.arange(len(stops)), near] <= _MATCH_TOLERANCE
        pidx[stops[ok]] = near[ok]
    return pidx


def view_data(scene, plan=None, mission=None, *, edge_budget: int = ROADMAP_EDGE_BUDGET) -> ViewData:
    """Gather what the views draw (see :class:`ViewData`).

    The tour, visiting order and yaw come from ``mission`` when given (what
    the vehicle flies), else from ``plan`` (yaw then as the scene asks, NaN
    where unset). Zones and roadmaps come from ``plan`` only. A mission is
    checked against the scene first (:func:`check_mission`).
    """
    if mission is not None:
        check_mission(scene, mission)
    points = np.asarray(scene.points, float).reshape(-1, 3)
    k = len(points)
    tour_index = np.full(k, -1, np.int64)
    yaw = np.asarray(scene.yaw, float).copy() if scene.yaw is not None else np.full(k, np.nan)
    tour = None
    if mission is not None:
        pidx = _mission_point_indices(scene, mission)
        visits = np.flatnonzero(pidx >= 0)
        firsts: dict[int, int] = {}
        for w in visits:  # first visit counts; one entry per stop, k at most
            firsts.setdefault(int(pidx[w]), int(w))
        for n, (p, w) in enumerate(firsts.items()):
            tour_index[p] = n
            yaw[p] = float(mission.yaw[w])
        tour = np.asarray(mission.polyline, float)
    elif plan is not None:
        order = np.asarray(plan.order, np.int64)
        tour_index[order] = np.arange(len(order))
        start = np.asarray(scene.start, float)
        tour = np.vstack([start, np.asarray(plan.path, float).reshape(-1, 3), start])
    regions: tuple = ()
    layers: list[RoadmapLayer] = []
    if plan is not None:
        regions = tuple((str(z.label), np.asarray(z.lower, float), np.asarray(z.upper, float)) for z in plan.zones)
        sizes = [len(np.asarray(r.edges).reshape(-1, 2)) for r in plan.roadmaps]
        total = sum(sizes)
        for r, m in zip(plan.roadmaps, sizes):
            share = m if total <= edge_budget else int(edge_budget * m / total)
            edges = decimate_edges(np.asarray(r.edges, np.int64), share)
            layers.append(RoadmapLayer(str(r.label), np.asarray(r.nodes, float).reshape(-1, 3), edges, m))
    lo, hi = scene_extent(scene)
    return ViewData(
        title=str(scene.name),
        meshes=tuple(_merge(scene, lab, idx) for lab, idx in _zone_groups(scene, plan)),
        points=points,
        point_names=tuple(scene.point_names),
        tour_index=tour_index,
        yaw=yaw,
        start=np.asarray(scene.start, float),
        tour=tour,
        regions=regions,
        roadmaps=tuple(layers),
        size=float(np.linalg.norm(hi - lo)) or 1.0,
    )
