"""An independent check of any mission against its scene (``missionplan check``).

`check_mission` takes a mission file read back (:class:`FlightPlan`, ours or
hand-edited in QGroundControl) or a :class:`~missionplan.mission.Mission`,
and the scene, and answers a field team's questions one row each:

``clearance``
    Every leg flown (take-off climb, the legs between waypoints, the landing
    descent) keeps ``vehicle.clearance`` from every obstacle. Distances come
    from python-fcl (a thin capsule along the leg against ``fcl.Convex`` of
    each obstacle), not from the planner's own clearance code; the first
    failing leg is named (index, from, to, distance, obstacle). PX4 checks
    waypoints only, not the legs between them. A mesh obstacle is measured
    against its original triangles (:mod:`missionplan.verify.mesh`), never
    against the convex parts the planner used.
``fence``
    Every point flown lies inside an inclusion polygon of the fence and
    outside every exclusion polygon (legs sampled every
    :data:`FENCE_STEP` metres).
``altitude``
    No waypoint above ``geofence.max_altitude`` (metres above start), none
    below ``ground + clearance``.
``items``
    The mission's item count is at most ``vehicle.max_items``.
``flight time``
    The estimate of :func:`missionplan.mission.estimate.estimate_flight_time` is at
    most ``vehicle.max_flight_time``.
``landing``
    The mission ends with a NAV_LAND at the scene's ``start``, and the
    file's home is there too (a mission of another scene fails here); ``no RTL``: it has no
    return-to-launch (whose straight return ignores obstacles).

Rows whose limit the scene does not set pass with a note saying so.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


from ..errors import MissionFileError
from ..export.items import item_stops
from .certify import leg_distances  # every measure build certifies with: convex obstacles, mesh triangles
from .legs import leg_clearances
from ..mission.estimate import estimate_flight_time, mission_item_count, polyline_yaw
from ..export.ardupilot import CONDITION_YAW
from ..export.dialects import dialect_items
from ..scene import Origin
from ..geometry.geodesy import geodetic_to_enu
from ..mission import Mission
from ..export.fence import mission_fence

__all__ = ["CheckRow", "CheckReport", "check_mission", "read_plan_fence", "leg_clearances", "TOLERANCE", "FENCE_STEP"]

#: Metres a leg may come nearer than ``clearance`` and still pass: the
#: 1e-7 degree quantisation of MAVLink's INT items is about 1 cm.
TOLERANCE = 0.01
#: Metres between fence samples along each leg.
FENCE_STEP = 0.25


@dataclass(frozen=True)
class CheckRow:
    """One check: its ``name``, whether it ``passed``, and a one-line ``detail``."""

    name: str
    passed: bool
    detail: str


@dataclass(frozen=True)
class CheckReport:
    """The rows of :func:`check_mission`, in a fixed order, plus facts about the mission.

    Attributes
    ----------
    rows : tuple of CheckRow
    legs : int
        Legs checked for clearance.
    min_clearance : float
        Smallest leg-to-obstacle distance, metres (inf without obstacles).
    flight_time : float
        Estimated seconds.
    items : int
        Mission items.
    """

    rows: tuple
    legs: int = 0
    min_clearance: float = math.inf
    flight_time: float = 0.0
    items: int = 0

    @property
    def passed(self) -> bool:
        """True when every row passed."""
        return all(r.passed for r in self.rows)

    @property
    def failed(self) -> list:
        """The rows that failed."""
        return [r for r in self.rows if not r.passed]

    def to_dict(self) -> dict:
        """JSON-ready form (``--json``)."""
        return {
            "passed": self.passed,
            "checks": [dataclasses.asdict(r) for r in self.rows],
            "legs": self.legs,
            "min_clearance": None if not math.isfinite(self.min_clearance) else round(self.min_clearance, 6),
            "flight_time": round(self.flight_time, 3),
            "items": self.items,
        }


# ----------------------------------------------------------------------------
# What is flown
# ----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Flown:
    start: np.ndarray
    polyline: np.ndarray  # every vertex flown, in order
    labels: tuple  # a name per vertex, for messages
    stops: np.ndarray
    hold: np.ndarray
    waypoints: np.ndarray  # NAV_WAYPOINT positions
    items: int
    has_takeoff: bool
    land: np.ndarray | None
    rtl: bool
    yaw: np.ndarray | None = None  # compass heading per polyline vertex (NaN: none), for the estimate
    autopilot: str = "px4"  # the item dialect flown, for the estimate
    holds_written: bool = False  # hold already lengthened as the dialect writes it (read from a file)


def _from_mission(m, scene) -> _Flown:

    start = np.asarray(m.start, float)
    top = np.asarray(m.takeoff_point, float)
    pos = np.asarray(m.positions, float).reshape(-1, 3)
    poly = np.vstack([start, top, pos, start])
    labels = ("start", "take-off") + tuple(f"waypoint {i + 1}" for i in range(len(pos))) + ("landing",)
    stops = np.concatenate([[False, False], np.asarray(m.stop, bool), [False]])
    hold = np.concatenate([[0.0, 0.0], np.asarray(m.hold, float), [0.0]])
    probe = m if m.origin is not None else dataclasses.replace(m, origin=Origin(0.0, 0.0, 0.0))
    autopilot = scene.vehicle.autopilot
    n_items = len(dialect_items(probe, autopilot)) if len(pos) else mission_item_count(0, 0)
    return _Flown(start, poly, labels, stops, hold, pos, n_items, True, start, False, polyline_yaw(m), autopilot)


def _from_flight_plan(fp, scene) -> _Flown:
    start = np.asarray(fp.start, float)
    pos = np.asarray(fp.positions, float).reshape(-1, 3)
    verts, labels = [start], ["start"]
    if fp.takeoff is not None:
        verts.append(np.asarray(fp.takeoff, float))
        labels.append("take-off")
    verts.extend(pos)
    labels.extend(f"waypoint {i + 1}" for i in range(len(pos)))
    if fp.land is not None:
        verts.append(np.asarray(fp.land, float))
        labels.append("landing")
    poly = np.vstack(verts)
    wp_stop, linger = item_stops(fp.hold)  # stops from the items alone, never by distance
    head = int(fp.takeoff is not None)
    stops = np.zeros(len(poly), bool)
    hold = np.zeros(len(poly))
    stops[1 + head : 1 + head + len(pos)] = wp_stop
    hold[1 + head : 1 + head + len(pos)] = linger
    yaw = np.full(len(poly), np.nan)
    yaw[1 + head : 1 + head + len(pos)] = np.asarray(fp.yaw, float)
    if head and len(pos):
        yaw[1] = yaw[2]  # the take-off faces the first waypoint's heading (missionplan.simulate)
    # a file with CONDITION_YAW is the ArduPilot dialect (missionplan.export.ardupilot), whatever the scene says
    ardupilot = any(it.command == CONDITION_YAW for _, it in (*fp.actions, *fp.unknown))
    return _Flown(start, poly, tuple(labels), stops, hold, pos, len(fp.items), fp.takeoff is not None,
                  None if fp.land is None else np.asarray(fp.land, float), bool(fp.rtl), yaw,
                  "ardupilot" if ardupilot else scene.vehicle.autopilot, True)


# ----------------------------------------------------------------------------
# Clearance through python-fcl
# ----------------------------------------------------------------------------


def _fmt(x) -> str:
    return "(" + ", ".join(f"{float(v):.2f}" for v in x) + ")"


def _clearance_row(f: _Flown, scene, tol: float) -> tuple[CheckRow, float]:
    c = float(scene.vehicle.clearance)
    dist, names = leg_distances(f.polyline, scene)
    if not scene.obstacles:
        return CheckRow("clearance", True, "the scene has no obstacles"), math.inf
    m = len(dist)
    bad = np.flatnonzero(dist < c - tol)
    low = float(dist.min()) if m else math.inf
    if len(bad):
        i = int(bad[0])
        name = names[i]
        detail = (f"leg {i + 1} of {m} ({f.labels[i]} {_fmt(f.polyline[i])} -> {f.labels[i + 1]} "
                  f"{_fmt(f.polyline[i + 1])}) "
                  + ("enters" if dist[i] == 0 else f"passes {dist[i]:.3f} m from")
                  + f" obstacle {name!r}, clearance is {c:g} m"
                  + (f"; {len(bad)} legs fail" if len(bad) > 1 else ""))
        return CheckRow("clearance", False, detail), low
    where = int(np.argmin(dist)) if m else 0
    near = f"nearest {low:.3f} m (leg {where + 1})" if math.isfinite(low) else "no obstacle nearby"
    return CheckRow("clearance", True, f"{m} legs keep {c:g} m from every obstacle; {near}"), low


# ----------------------------------------------------------------------------
# Fence
# ----------------------------------------------------------------------------


def read_plan_fence(path) -> dict | None:
    """The ``geoFence`` polygons of a .plan as ``{"polygons": [(inclusion, [[lat, lon], ...]), ...]}``.

    ``None`` when the file is not a .plan or has no polygon.

    Raises
    ------
    MissionFileError
        A fence polygon is malformed.
    """
    path = Path(path)
    if path.suffix.lower() != ".plan":
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:  # ValueError: JSONDecodeError, huge ints
        raise MissionFileError(f"{path}: {str(exc)[:120] or 'JSON nested too deeply'}") from None
    gf = doc.get("geoFence") if isinstance(doc, dict) else None
    polys = gf.get("polygons", []) if isinstance(gf, dict) else []
    out = []
    for k, p in enumerate(polys if isinstance(polys, list) else []):
        pts = p.get("polygon") if isinstance(p, dict) else None
        ok = isinstance(pts, list) and len(pts) >= 3 and all(
            isinstance(q, list) and len(q) == 2 and all(isinstance(v, (int, float)) for v in q) for q in pts)
        if not ok:
            raise MissionFileError(f"{path}: geoFence.polygons[{k}]: at least 3 [lat, lon] vertices expected")
        out.append((bool(p.get("inclusion", True)), [[float(a), float(b)] for a, b in pts]))
    return {"polygons": out} if out else None


def _fence_polygons(fence, scene) -> list:
    """``[(inclusion, (v, 2) local ENU metres)]`` of a fence dict (ours or `read_plan_fence`'s)."""

    if fence is None:
        return []
    raw = list(fence.get("polygons", []))
    if fence.get("polygon") is not None:
        raw.append((bool(fence.get("inclusion", True)), fence["polygon"]))
    out = []
    for inclusion, pts in raw:
        ll = np.asarray(pts, float)
        if scene.origin is None:
            raise MissionFileError("fence: the scene has no origin to place the fence's latitudes and longitudes")
        local = geodetic_to_enu(ll[:, 0], ll[:, 1], np.full(len(ll), scene.origin.alt), scene.origin)
        out.append((inclusion, local[:, :2]))
    return out


def _inside(poly: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test for points ``x`` (m, 2)."""
    inside = np.zeros(len(x), bool)
    px, py = x[:, 0], x[:, 1]
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0)):
        crosses = (y1 > py) != (y2 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (px < xc)
    return inside


def _edge_distance(poly: np.ndarray, x: np.ndarray) -> np.ndarray:
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("mei,ei->me", x[:, None] - a[None], ab) / np.maximum((ab * ab).sum(1), 1e-18), 0, 1)
    c = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(x[:, None] - c, axis=2).min(axis=1)


def _samples(poly: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``step`` metres along a polyline, and the leg index of each."""
    pts, leg = [poly[:1]], [np.array([0])]
    for i in range(len(poly) - 1):
        n = max(1, int(math.ceil(np.linalg.norm(poly[i + 1] - poly[i]) / step)))
        t = np.arange(1, n + 1)[:, None] / n
        pts.append(poly[i] + t * (poly[i + 1] - poly[i]))
        leg.append(np.full(n, i))
    return np.vstack(pts), np.concatenate(leg)


def _fence_row(f: _Flown, scene, fence, fence_given: bool, tol: float) -> CheckRow:
    if not fence_given:
        if scene.geofence is not None:
            return CheckRow("fence", False, "the scene asks for a geofence; the mission has none")
        return CheckRow("fence", True, "no fence (the scene sets no geofence)")
    polys = _fence_polygons(fence, scene)
    incl = [p for inc, p in polys if inc]
    excl = [p for inc, p in polys if not inc]
    x, leg = _samples(f.polyline, FENCE_STEP)
    xy = x[:, :2]
    ok = np.ones(len(xy), bool)
    if incl:
        ins = np.zeros(len(xy), bool)
        for p in incl:
            ins |= _inside(p, xy) | (_edge_distance(p, xy) <= tol)
        ok &= ins
    for p in excl:
        ok &= ~_inside(p, xy) | (_edge_distance(p, xy) <= tol)
    if not ok.all():
        k = int(np.flatnonzero(~ok)[0])
        i = int(leg[k])
        return CheckRow("fence", False, f"leg {i + 1} ({f.labels[i]} -> {f.labels[i + 1]}) leaves the fence at "
                                        f"{_fmt(x[k])}")
    what = f"{len(incl)} inclusion" + (f", {len(excl)} exclusion" if excl else "")
    return CheckRow("fence", True, f"everything flown stays inside the fence ({what} polygon)")


# ----------------------------------------------------------------------------
# The check
# ----------------------------------------------------------------------------


def check_mission(mission, scene, *, fence: dict | None = None, tolerance: float = TOLERANCE) -> CheckReport:
    """Check a mission against its scene, independently of the planner.

    Parameters
    ----------
    mission : FlightPlan or Mission
        A mission file read back with
        ``missionplan.export.read.load_flight_plan(path, scene.origin)``, or a
        Mission.
    scene : Scene
        Obstacles, ``vehicle`` (clearance, max_speed, hold_time,
        max_flight_time, max_items) and ``geofence``.
    fence : dict, optional
        The mission's fence: `read_plan_fence` of its file, or what
        `missionplan.export.fence.mission_fence` gives (``{"polygon": [[lat, lon],
        ...]}``). When omitted for a Mission of a scene with a ``geofence``,
        the fence `mission_fence` would write is checked.
    tolerance : float
        Metres a leg may come nearer than ``clearance`` (default :data:`TOLERANCE`).

    Returns
    -------
    CheckReport
        Rows ``clearance``, ``fence``, ``altitude``, ``items``,
        ``flight time``, ``landing``, ``no RTL``.
    """

    is_mission = isinstance(mission, Mission)
    f = _from_mission(mission, scene) if is_mission else _from_flight_plan(mission, scene)
    if is_mission and fence is None and scene.geofence is not None and scene.origin is not None:

        fence = mission_fence(mission, scene)
    rows = []
    clear, low = _clearance_row(f, scene, tolerance)
    rows.append(clear)
    rows.append(_fence_row(f, scene, fence, fence is not None, tolerance))
    rows.append(_altitude_row(f, scene, tolerance))

    rows.append(_items_row(f, scene))
    t = estimate_flight_time(f.polyline, f.stops, scene.vehicle, hold=f.hold, takeoff=f.has_takeoff,
                             landing=f.land is not None, yaw=f.yaw, autopilot=f.autopilot,
                             holds_written=f.holds_written)
    rows.append(_time_row(t, scene))
    rows.append(_landing_row(f, scene))
    rows.append(CheckRow("no RTL", not f.rtl,
                         "uses NAV_RETURN_TO_LAUNCH (its straight return ignores obstacles)" if f.rtl
                         else "no return-to-launch item"))
    return CheckReport(rows=tuple(rows), legs=len(f.polyline) - 1, min_clearance=low, flight_time=t, items=f.items)


def _items_row(f: _Flown, scene) -> CheckRow:
    max_items = scene.vehicle.max_items
    if max_items is None:
        return CheckRow("items", True, f"{f.items} items (the scene sets no vehicle.max_items)")
    return CheckRow("items", f.items <= max_items, f"{f.items} items, limit vehicle.max_items {max_items}")


def _time_row(t: float, scene) -> CheckRow:
    limit = scene.vehicle.max_flight_time
    if limit is None:
        return CheckRow("flight time", True, f"about {t:.0f} s (the scene sets no vehicle.max_flight_time)")
    return CheckRow("flight time", t <= limit, f"about {t:.0f} s, limit vehicle.max_flight_time {limit:g} s")


def _landing_row(f: _Flown, scene) -> CheckRow:
    """NAV_LAND at the scene's start, and the file's home there too (not the file's own home: D10)."""
    if f.land is None:
        return CheckRow("landing", False, "no NAV_LAND item")
    start = np.asarray(scene.start, float)
    off = float(np.linalg.norm((f.land - start)[:2]))
    home = float(np.linalg.norm((f.start - start)[:2]))
    if home > 0.5:
        return CheckRow("landing", False, f"the file's home is {home:.2f} m from the scene's start "
                                          f"(a mission of another scene?); lands {off:.2f} m from start")
    return CheckRow("landing", off <= 0.5, f"lands {off:.2f} m from start" if off > 0.01 else "lands at start")


def _altitude_row(f: _Flown, scene, tol: float) -> CheckRow:
    w = f.waypoints
    if not len(w):
        return CheckRow("altitude", False, "no waypoints")
    rel = w[:, 2] - float(scene.start[2])
    notes = []
    ok = True
    ceiling = scene.geofence.max_altitude if scene.geofence is not None else None
    top = int(np.argmax(rel))
    if ceiling is not None:
        if rel[top] > ceiling + tol:
            ok = False
            notes.append(f"waypoint {top + 1} is {rel[top]:.2f} m above start, above geofence.max_altitude {ceiling:g} m")
        else:
            notes.append(f"highest {rel[top]:.2f} m above start, limit geofence.max_altitude {ceiling:g} m")
        if f.has_takeoff:
            climb = float(f.polyline[1, 2] - scene.start[2])
            if climb > ceiling + tol:
                ok = False
                notes.append(f"the take-off climbs to {climb:.2f} m, above geofence.max_altitude {ceiling:g} m")
    else:
        notes.append(f"highest {rel[top]:.2f} m above start (the scene sets no geofence.max_altitude)")
    if scene.ground is not None:
        floor = float(scene.ground) + float(scene.vehicle.clearance)
        low = int(np.argmin(w[:, 2]))
        if w[low, 2] < floor - tol:
            ok = False
            notes.append(f"waypoint {low + 1} is at z {w[low, 2]:.2f}, below ground + clearance {floor:g}")
    return CheckRow("altitude", ok, "; ".join(notes))
