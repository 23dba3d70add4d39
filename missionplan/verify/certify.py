"""The build's certificate: every leg it is about to write keeps the clearance.

`missionplan build` calls :func:`certify_mission` on each mission (each
sortie) before it writes anything. The distances come from
:data:`MEASURES`, independent of the planner's own geometry
(:mod:`missionplan.geometry.polytope`): python-fcl on the scene's convex
obstacles (:func:`missionplan.verify.legs.leg_clearances`), and the
original triangles of each mesh obstacle, never its convex parts
(:func:`missionplan.verify.mesh.mesh_measure`). A new kind of obstacle adds
its own measure to :data:`MEASURES`; certification takes the nearest of all.

A leg nearer than ``vehicle.clearance - CERTIFY_TOLERANCE`` raises
:class:`~missionplan.errors.SafetyError` naming the leg, its ends and the
obstacle, and the CLI exits 1 with no file written.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import SafetyError
from .legs import leg_clearances
from .mesh import mesh_measure

__all__ = ["CERTIFY_TOLERANCE", "MEASURES", "Measure", "leg_distances", "certify_polyline", "certify_mission"]

#: Metres a leg may come nearer than ``clearance``: the slack of fcl's GJK,
#: far below anything physical (the planner itself keeps the clearance exactly).
CERTIFY_TOLERANCE = 1e-4

#: ``measure(polyline, scene) -> (distance (m,), name (m,) of str or None)``: per leg, metres to
#: the nearest obstacle of one kind and its name (``inf`` / None when there is none near).
Measure = Callable[[np.ndarray, object], tuple[np.ndarray, list]]


def _convex_obstacles(polyline: np.ndarray, scene) -> tuple[np.ndarray, list]:
    """python-fcl distances to the scene's convex obstacles (boxes, hulls, half-space sets)."""
    dist, which = leg_clearances(polyline, scene)
    names = [scene.obstacles[int(j)].name if j >= 0 else None for j in which]
    return dist, names


def _mesh_obstacles(polyline: np.ndarray, scene) -> tuple[np.ndarray, list]:
    """Distances to the original triangles of the scene's mesh obstacles (:mod:`missionplan.verify.mesh`)."""

    return mesh_measure(polyline, scene)


#: Every measure certification runs; append one per new obstacle kind.
MEASURES: list[Measure] = [_convex_obstacles, _mesh_obstacles]


def leg_distances(polyline, scene) -> tuple[np.ndarray, list]:
    """Nearest obstacle of any kind to each leg ``polyline[i] -> polyline[i + 1]``: (metres, name)."""
    p = np.asarray(polyline, float).reshape(-1, 3)
    dist = np.full(max(len(p) - 1, 0), np.inf)
    names: list = [None] * len(dist)
    for measure in MEASURES:
        d, n = measure(p, scene)
        closer = np.flatnonzero(d < dist)
        dist[closer] = d[closer]
        for i in closer.tolist():
            names[i] = n[i]
    return dist, names


def certify_polyline(polyline, labels, scene, *, what: str = "mission") -> float:
    """Raise SafetyError unless every leg of ``polyline`` is finite and keeps ``vehicle.clearance``.

    Parameters
    ----------
    polyline : (n, 3)
        Every vertex flown, in order; metres, local ENU.
    labels : sequence of n str
        A name per vertex for the message ("take-off", "waypoint 3").
    what : str
        The mission's name in the message ("mission", "sortie 2").

    Returns
    -------
    float
        The smallest leg-to-obstacle distance, metres (inf without obstacles).
    """
    p = np.asarray(polyline, float).reshape(-1, 3)
    if not np.isfinite(p).all():
        k = int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])
        raise SafetyError(f"{what}: {labels[k]} is not a finite position; nothing written")
    dist, names = leg_distances(p, scene)
    c = float(scene.vehicle.clearance)
    bad = np.flatnonzero(dist < c - CERTIFY_TOLERANCE)
    if len(bad):
        i = int(bad[0])
        ends = f"{labels[i]} {_fmt(p[i])} -> {labels[i + 1]} {_fmt(p[i + 1])}"
        how = "enters" if dist[i] == 0 else f"passes {dist[i]:.4f} m from"
        more = f"; {len(bad)} legs fail" if len(bad) > 1 else ""
        raise SafetyError(f"{what}: leg {i + 1} of {len(dist)} ({ends}) {how} obstacle {names[i]!r}, "
                          f"clearance is {c:g} m{more}; nothing written")
    return float(dist.min()) if len(dist) else float("inf")


def certify_mission(mission, scene, *, what: str = "mission") -> float:
    """:func:`certify_polyline` of everything a Mission flies: start, take-off, waypoints, landing."""
    labels = ["start", "take-off"] + [f"waypoint {i + 1}" for i in range(len(mission))] + ["landing"]
    return certify_polyline(mission.polyline, labels, scene, what=what)


def _fmt(x) -> str:
    return "(" + ", ".join(f"{float(v):.2f}" for v in x) + ")"
