"""The independent fcl leg checks: for ``check``, the build's certificate, tests, simulators and benchmarks.

:func:`leg_clearances` gives each leg's nearest convex obstacle (``missionplan
check`` and :mod:`missionplan.verify.certify` use it); :func:`fcl_leg_distances`
every leg against every polytope; both measure with the one capsule of
:data:`CAPSULE_RADIUS`.

:func:`assert_mission_clear` measures every leg a :class:`~missionplan.mission.Mission`
flies (start, take-off climb, waypoints, landing) against every obstacle with
python-fcl (GJK on ``fcl.Convex``), sharing no code with the planner's own
exact distances in :mod:`missionplan.geometry.polytope`. Distances in metres, local ENU.
"""

from __future__ import annotations

import fcl
import numpy as np

from ..geometry.fclshapes import fcl_convex, fcl_segment

__all__ = ["fcl_convex", "fcl_leg_distances", "leg_clearances", "assert_mission_clear", "assert_visits_once",
           "CAPSULE_RADIUS"]

#: Radius of the thin capsule standing for a leg, metres (added back to fcl's distance).
CAPSULE_RADIUS = 1e-5


def _distance(leg, convex, req) -> float:
    """fcl's distance between a leg's capsule and a convex obstacle, the radius added back; 0 on contact."""
    d = fcl.distance(leg, convex, req, fcl.DistanceResult())
    return 0.0 if d < 0 else d + CAPSULE_RADIUS


def fcl_leg_distances(polyline, polytopes) -> np.ndarray:
    """Distance (l, o) of each leg ``polyline[i] -> polyline[i + 1]`` to each polytope, by fcl.

    0 where a leg touches or enters a polytope.
    """
    p = np.asarray(polyline, float).reshape(-1, 3)
    objs = [fcl_convex(q) for q in polytopes]
    out = np.zeros((max(len(p) - 1, 0), len(objs)))
    req = fcl.DistanceRequest(enable_nearest_points=False)
    for i in range(len(out)):
        leg = fcl_segment(p[i], p[i + 1], CAPSULE_RADIUS)
        for j, ob in enumerate(objs):
            out[i, j] = _distance(leg, ob, req)
    return out


def leg_clearances(polyline, scene, *, horizon: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Distance of every leg ``polyline[i] -> polyline[i + 1]`` to the nearest convex obstacle, by python-fcl.

    The convex parts of mesh obstacles are skipped: a mesh is measured on its
    original triangles (:func:`missionplan.verify.mesh.mesh_measure`).

    Parameters
    ----------
    polyline : (n, 3)
        Metres, local ENU.
    scene : Scene
    horizon : float, optional
        Obstacles whose bounding box is farther than this from a leg's
        bounding box are skipped (their distance is at least that much);
        default ``10 * clearance + 10`` metres.

    Returns
    -------
    distance : (n - 1,)
        Metres (0 when the leg touches or enters an obstacle; ``inf`` when no
        obstacle is within ``horizon``).
    obstacle : (n - 1,) int
        Index of the nearest obstacle, -1 when none within ``horizon``.
    """
    p = np.asarray(polyline, float).reshape(-1, 3)
    m = max(len(p) - 1, 0)
    dist = np.full(m, np.inf)
    which = np.full(m, -1)
    obs = scene.obstacles
    if not obs or not m:
        return dist, which
    if horizon is None:
        horizon = 10.0 * float(scene.vehicle.clearance) + 10.0
    lo_o = np.array([o.polytope.lower for o in obs])
    hi_o = np.array([o.polytope.upper for o in obs])
    a, b = p[:-1], p[1:]
    lo_s, hi_s = np.minimum(a, b), np.maximum(a, b)
    gap = np.maximum(lo_o[None] - hi_s[:, None], 0) + np.maximum(lo_s[:, None] - hi_o[None], 0)
    box_d = np.linalg.norm(gap, axis=2)  # (m, o) lower bounds
    convex = {}
    req = fcl.DistanceRequest()
    box_d[:, [j for j, o in enumerate(obs) if o.mesh is not None]] = np.inf  # meshes: on their triangles
    for i in range(m):
        cand = np.flatnonzero(box_d[i] <= horizon)
        if not len(cand):
            continue
        seg = fcl_segment(a[i], b[i], CAPSULE_RADIUS)
        for j in cand[np.argsort(box_d[i, cand], kind="stable")]:
            if box_d[i, j] >= dist[i]:
                break
            if j not in convex:
                convex[j] = fcl_convex(obs[j].polytope)
            d = _distance(seg, convex[j], req)
            if d < dist[i]:
                dist[i], which[i] = d, j
    return dist, which


def assert_mission_clear(mission, scene, tol: float = 1e-6) -> float:
    """Fail (AssertionError) unless every flown leg keeps ``vehicle.clearance``.

    Parameters
    ----------
    mission : Mission
    scene : Scene
    tol : float
        Metres a leg may come nearer than the clearance (numerical slack).

    Returns
    -------
    float
        The smallest leg-to-obstacle distance, metres (``inf`` without obstacles).
    """
    if not scene.obstacles:
        return float("inf")
    poly = mission.polyline
    d = fcl_leg_distances(poly, [o.polytope for o in scene.obstacles])
    c = float(scene.vehicle.clearance)
    bad = np.argwhere(d < c - tol)
    if len(bad):
        i, j = (int(v) for v in bad[0])
        raise AssertionError(
            f"leg {i} of {len(d)} {poly[i].tolist()} -> {poly[i + 1].tolist()} is {d[i, j]:.9f} m from "
            f"obstacle {scene.obstacles[j].name!r} (clearance {c} m, tol {tol} m); {len(bad)} leg/obstacle pairs fail")
    return float(d.min())


def assert_visits_once(mission, scene) -> None:
    """Fail unless each inspection point is a stop of ``mission`` exactly once, at its position."""
    stops = np.asarray(mission.point)[np.asarray(mission.stop, bool)]
    counts = np.bincount(stops, minlength=len(scene.points))
    assert len(counts) == len(scene.points) and np.all(counts == 1), (
        f"visit counts {counts.tolist()}")
    pos = np.asarray(mission.positions)[np.asarray(mission.stop, bool)]
    err = np.abs(pos - scene.points[stops]).max() if len(stops) else 0.0
    assert err < 1e-9, f"stop positions differ from their points by {err} m"
