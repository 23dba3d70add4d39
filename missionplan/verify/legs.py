"""Independent checks for tests, simulators and benchmarks.

:func:`assert_mission_clear` measures every leg a :class:`~missionplan.mission.Mission`
flies (start, take-off climb, waypoints, landing) against every obstacle with
python-fcl (GJK on ``fcl.Convex``), sharing no code with the planner's own
exact distances in :mod:`missionplan.geometry.polytope`. Distances in metres, local ENU.
"""

from __future__ import annotations

import numpy as np

from ..geometry.fclshapes import fcl_convex, fcl_segment

__all__ = ["fcl_convex", "fcl_leg_distances", "assert_mission_clear", "assert_visits_once"]

#: Radius of the thin capsule standing for a leg, metres (added back to fcl's distance).
CAPSULE_RADIUS = 1e-5


def fcl_leg_distances(polyline, polytopes) -> np.ndarray:
    """Distance (l, o) of each leg ``polyline[i] -> polyline[i + 1]`` to each polytope, by fcl.

    0 where a leg touches or enters a polytope.
    """
    import fcl

    p = np.asarray(polyline, float).reshape(-1, 3)
    objs = [fcl_convex(q) for q in polytopes]
    out = np.zeros((max(len(p) - 1, 0), len(objs)))
    req = fcl.DistanceRequest(enable_nearest_points=False)
    for i in range(len(out)):
        leg = fcl_segment(p[i], p[i + 1], CAPSULE_RADIUS)
        for j, ob in enumerate(objs):
            d = fcl.distance(leg, ob, req, fcl.DistanceResult())
            out[i, j] = 0.0 if d < 0 else d + CAPSULE_RADIUS
    return out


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
