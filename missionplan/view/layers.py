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
from ..export.items import item_stops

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
        Diagonal of the scene's bounding box, metres.
    arrow : float
        Length of the yaw arrows, metres: twice the clearance (at least
        0.5 m), at most 2.5 % of ``size``; marks stay local on large scenes.
    parts : tuple of ZoneMesh
        The convex parts the planner avoids for each mesh obstacle (one
        ZoneMesh per mesh), when asked for (``show --parts``); else empty.
        ``meshes`` always draws a mesh obstacle's original triangles.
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
    arrow: float
    parts: tuple = ()


def scene_extent(scene) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of the obstacles, inspection points and start, (3,) each."""
    parts = [np.atleast_2d(scene.start), np.atleast_2d(scene.points)]
    parts += [o.polytope.vertices for o in scene.obstacles]
    allp = np.vstack([p for p in parts if len(p)])
    return allp.min(axis=0), allp.max(axis=0)


@dataclass(frozen=True, eq=False)
class _Flown:
    """A Mission or a FlightPlan read from a file, reduced to what the views need."""

    name: str
    start: np.ndarray
    polyline: np.ndarray  # start, take-off, waypoints, landing
    positions: np.ndarray  # (n, 3) waypoints
    yaw: np.ndarray  # (n,) compass degrees, NaN = none
    point: np.ndarray  # (n,) scene point index, -1 = transit


def _flown(scene, mission) -> _Flown:
    """Normalise a :class:`~missionplan.mission.Mission` or a ``FlightPlan``."""
    if isinstance(mission, _Flown):
        return mission
    start = np.asarray(mission.start, float).reshape(3)
    pos = np.asarray(mission.positions, float).reshape(-1, 3)
    yaw = np.asarray(mission.yaw, float).reshape(-1)
    if hasattr(mission, "polyline"):  # Mission: knows its stops and their points
        name = str(mission.name)
        line = np.asarray(mission.polyline, float)
        point = np.asarray(mission.point, np.int64).copy()
        stop = np.asarray(mission.stop, bool)
        point[(point < 0) | (point >= len(scene.points)) | ~stop] = -1
        if not (point >= 0).any():  # built without point indices: match the stops
            point = np.where(stop, _match_points(scene.points, pos), -1)
    else:  # FlightPlan from a .plan / .waypoints file
        name = "mission file"
        parts = [start[None]]
        if getattr(mission, "takeoff", None) is not None:
            parts.append(np.asarray(mission.takeoff, float)[None])
        parts.append(pos)
        if getattr(mission, "land", None) is not None:
            parts.append(np.asarray(mission.land, float)[None])
        line = np.vstack(parts)
        # Which waypoints are stops comes from the items alone (a hold in param 1); the scene
        # point a stop inspects is only named here, by the nearest one within 0.5 m.
        stop, _ = item_stops(mission.hold)
        point = np.where(stop, _match_points(scene.points, pos), -1)
    return _Flown(name, start, line, pos, yaw, point)


def _match_points(points: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Index of the scene point within 0.5 m of each waypoint, -1 if none."""
    out = np.full(len(pos), -1, np.int64)
    if not len(points) or not len(pos):
        return out
    from scipy.spatial import cKDTree

    d, i = cKDTree(points).query(pos, distance_upper_bound=_MATCH_TOLERANCE)
    hit = np.isfinite(d)
    out[hit] = i[hit]
    return out


def check_mission(scene, mission, *, label: str | None = None) -> None:
    """Refuse a mission that does not belong to the scene.

    Parameters
    ----------
    scene : Scene
    mission : Mission or FlightPlan
        A FlightPlan must be read in the scene's frame (``origin=scene.origin``).
    label : str, optional
        How messages name the mission (e.g. its file); default its name.

    Raises
    ------
    MissionFileError
        The mission's home is more than :data:`HOME_TOLERANCE` metres from
        the scene's ``start``, or a waypoint lies more than
        :data:`EXTENT_MARGIN` metres outside the scene's bounding box.
    """
    f = _flown(scene, mission)
    name = label if label is not None else f.name
    start = np.asarray(scene.start, float)
    gap = float(np.linalg.norm(f.start - start))
    if not np.isfinite(gap) or gap > HOME_TOLERANCE:
        raise MissionFileError(
            f"{name}: home {_fmt(f.start)} is {gap:.1f} m from the scene's start "
            f"{_fmt(start)} (more than {HOME_TOLERANCE:g} m): the mission does not belong to scene {scene.name!r}"
        )
    lo, hi = scene_extent(scene)
    out = np.flatnonzero(np.any((f.polyline < lo - EXTENT_MARGIN) | (f.polyline > hi + EXTENT_MARGIN), axis=1))
    if len(out):
        p = f.polyline[int(out[0])]
        raise MissionFileError(
            f"{name}: waypoint at {_fmt(p)} is more than {EXTENT_MARGIN:g} m outside scene "
            f"{scene.name!r} (box {_fmt(lo)} to {_fmt(hi)}): the mission does not belong to it"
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


def _merge(scene, label: str, idx: list[int], *, as_parts: bool = False) -> ZoneMesh:
    """One mesh of obstacles ``idx``: a mesh obstacle by its original triangles (once), unless ``as_parts``."""
    verts, tris, names, off, seen = [], [], [], 0, set()
    for i in idx:
        o = scene.obstacles[i]
        if o.mesh is not None and not as_parts:
            if id(o.mesh) in seen:
                continue
            seen.add(id(o.mesh))
            v, t, name = np.asarray(o.mesh.vertices, float), np.asarray(o.mesh.faces, np.int64), o.mesh.name
        else:
            v, name = np.asarray(o.polytope.vertices, float), o.name
            t = _outward(v, np.asarray(o.polytope.triangles, np.int64))
        verts.append(v)
        tris.append(t + off)
        names.append(name)
        off += len(v)
    return ZoneMesh(label, np.vstack(verts), np.vstack(tris), tuple(names))


def _parts(scene) -> tuple:
    """A ZoneMesh of the convex parts of each mesh obstacle."""
    out = []
    for m in scene.meshes:
        idx = [i for i, o in enumerate(scene.obstacles) if o.mesh is m]
        out.append(_merge(scene, f"{m.name} parts", idx, as_parts=True))
    return tuple(out)


def _outward(v: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Triangles wound counter-clockwise seen from outside (normals outward), for shading."""
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    n = np.cross(b - a, c - a)
    flip = np.einsum("ij,ij->i", n, (a + b + c) / 3.0 - v.mean(axis=0)) < 0
    out = tri.copy()
    out[flip, 1], out[flip, 2] = tri[flip, 2], tri[flip, 1]
    return out


def view_data(scene, plan=None, mission=None, *, edge_budget: int = ROADMAP_EDGE_BUDGET,
              parts: bool = False) -> ViewData:
    """Gather what the views draw (see :class:`ViewData`).

    The tour, visiting order and yaw come from ``mission`` when given (what
    the vehicle flies), else from ``plan`` (yaw then as the scene asks, NaN
    where unset). Zones and roadmaps come from ``plan`` only. A mission is
    checked against the scene first (:func:`check_mission`).
    """
    if mission is not None:
        check_mission(scene, mission)
        mission = _flown(scene, mission)
    points = np.asarray(scene.points, float).reshape(-1, 3)
    k = len(points)
    tour_index = np.full(k, -1, np.int64)
    yaw = np.asarray(scene.yaw, float).copy() if scene.yaw is not None else np.full(k, np.nan)
    tour = None
    if mission is not None:
        visits = np.flatnonzero(mission.point >= 0)
        pts, first = np.unique(mission.point[visits], return_index=True)  # a point's first visit counts
        by_time = np.argsort(first)
        w = visits[first[by_time]]  # waypoint of each visited point, in flying order
        p = pts[by_time]
        tour_index[p] = np.arange(len(p))
        known = np.isfinite(mission.yaw[w])
        yaw[p[known]] = mission.yaw[w[known]]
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
    size = float(np.linalg.norm(hi - lo)) or 1.0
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
        size=size,
        arrow=min(0.025 * size, max(0.5, 2.0 * float(scene.vehicle.clearance))),
        parts=_parts(scene) if parts else (),
    )
