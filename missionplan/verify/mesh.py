"""Certification of flown legs against the ORIGINAL triangles of each mesh obstacle.

The planner avoids the convex parts of a mesh (enlarged to contain it, see
:mod:`missionplan.geometry.decompose`); this module does not trust them.
:func:`mesh_leg_distances` measures every leg (start, take-off climb,
waypoints, landing) against every triangle of every mesh through a BVH
(:class:`~missionplan.geometry.meshdist.TriangleIndex`: python-fcl, then
exact segment-triangle distances in numpy for every leg fcl finds within
``clearance`` + :data:`EXACT_MARGIN`). Inside-ness of a solid (closed) mesh:
a leg that crosses no triangle lies wholly inside or wholly outside; the
polyline is connected and every leg is required to keep a positive
clearance, so the whole flight is outside as soon as its first point is,
which the winding number decides. A thin shell (open mesh) has no inside.

:func:`mesh_measure` is the mesh measure of
:mod:`missionplan.verify.certify`, which ``missionplan build`` runs on every
mission before writing any file and ``missionplan check`` reports.
:func:`certify_polyline` is the same certificate for meshes alone, with the
nearest leg per mesh (the build report's ``meshes`` rows).
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import SafetyError
from ..geometry.meshdist import triangle_index

__all__ = ["MeshCertificate", "mesh_leg_distances", "mesh_measure", "certify_polyline", "certify_missions",
           "mesh_report", "EXACT_MARGIN"]

#: Metres beyond ``clearance`` within which a leg's distance is computed exactly (not only by fcl's GJK).
EXACT_MARGIN = 0.05


@dataclass(frozen=True)
class MeshCertificate:
    """What the certification found for one mesh: the nearest leg and how near, metres."""

    name: str
    legs: int
    min_distance: float
    nearest_leg: int
    seconds: float


def _indexes(scene) -> list:

    return [triangle_index(m) for m in scene.meshes]


#: scene -> {polyline bytes: (distances, seconds)}: the build's certificate and its report's mesh rows
#: measure the same polylines; the second asks here instead of measuring the triangles again.
_MEASURED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _measured(p: np.ndarray, scene) -> tuple[np.ndarray, float]:
    """:func:`mesh_leg_distances` of ``p`` and the seconds it took, measured once per scene and polyline."""
    memo = _MEASURED.setdefault(scene, {})
    key = p.tobytes()
    if key in memo:
        return memo[key]
    t0 = time.perf_counter()
    out = np.full((max(len(p) - 1, 0), len(scene.meshes)), np.inf)
    c = float(scene.vehicle.clearance)
    for j, index in enumerate(_indexes(scene)):
        if not len(out):
            break
        out[:, j] = index.segment_distances(p[:-1], p[1:], exact_below=c + EXACT_MARGIN)
        if index.inside(p[:1])[0]:
            out[:, j] = 0.0
    out.setflags(write=False)
    if len(memo) >= 64:  # sorties of one build: a few; never grows without bound
        memo.clear()
    memo[key] = (out, time.perf_counter() - t0)
    return memo[key]


def mesh_leg_distances(polyline, scene) -> np.ndarray:
    """(legs, meshes) distance of each leg ``polyline[i] -> polyline[i + 1]`` to each mesh of ``scene``.

    0 where a leg crosses a triangle; every leg of a polyline whose first
    point is inside a solid mesh also gets 0 for that mesh. Measured once
    per scene and polyline (read-only result).
    """
    return _measured(np.ascontiguousarray(np.asarray(polyline, float).reshape(-1, 3)), scene)[0]


def mesh_measure(polyline, scene) -> tuple[np.ndarray, list]:
    """Per leg: metres to the nearest mesh obstacle's triangles and its name (``inf`` / None without meshes).

    The measure :mod:`missionplan.verify.certify` runs for mesh obstacles.
    """
    d = mesh_leg_distances(polyline, scene)
    if not d.shape[1]:
        return np.full(len(d), np.inf), [None] * len(d)
    k = d.argmin(axis=1)
    return d[np.arange(len(d)), k], [scene.meshes[j].name for j in k.tolist()]


def _where(p: np.ndarray, i: int, labels) -> str:
    def at(k):
        name = labels[k] if labels is not None else f"point {k}"
        return f"{name} (" + ", ".join(f"{v:.2f}" for v in p[k]) + ")"

    return f"leg {i + 1} of {len(p) - 1}: {at(i)} -> {at(i + 1)}"


def certify_polyline(polyline, scene, *, labels=None, tolerance: float = 0.0, what: str = "mission") -> list:
    """Certify every leg of ``polyline`` against the original triangles of every mesh.

    Parameters
    ----------
    polyline : (n, 3)
        Everything flown, metres, local ENU.
    scene : Scene
    labels : sequence of str, optional
        A name per vertex, for the message.
    tolerance : float
        Metres a leg may come nearer than ``vehicle.clearance``.
    what : str
        What is certified, for the message ("mission", "sortie 2").

    Returns
    -------
    list of MeshCertificate
        One per mesh (empty without mesh obstacles).

    Raises
    ------
    SafetyError
        A leg nearer a mesh than ``clearance - tolerance`` (or inside a solid).
    """
    p = np.asarray(polyline, float).reshape(-1, 3)
    if not scene.meshes or len(p) < 2:
        return []
    d, seconds = _measured(np.ascontiguousarray(p), scene)  # the build's certificate measured it already
    seconds /= len(scene.meshes)
    c = float(scene.vehicle.clearance)
    bad = np.argwhere(d < c - tolerance)
    if len(bad):
        i, j = (int(v) for v in bad[0])
        how = "enters" if d[i, j] == 0 else f"passes {d[i, j]:.4f} m from"
        raise SafetyError(f"{what}: {_where(p, i, labels)} {how} mesh obstacle {scene.meshes[j].name!r} "
                          f"(its original triangles), nearer than vehicle.clearance {c:g}; "
                          f"{len(bad)} leg(s) fail; nothing was written")
    low = d.argmin(axis=0)
    return [MeshCertificate(m.name, len(d), float(d[low[j], j]), int(low[j]), seconds)
            for j, m in enumerate(scene.meshes)]


def certify_missions(missions, scene) -> list:
    """Certify each mission's flown polyline; one dict per mesh (the smallest distance over all missions).

    Raises
    ------
    SafetyError
        See :func:`certify_polyline`.
    """
    best: dict = {}
    for k, m in enumerate(missions):
        n = len(m.positions)
        labels = ["start", "take-off"] + [f"waypoint {i + 1}" for i in range(n)] + ["landing"]
        what = "mission" if len(missions) == 1 else f"sortie {k + 1}"
        for cert in certify_polyline(m.polyline, scene, labels=labels, what=what):
            old = best.get(cert.name)
            seconds = cert.seconds + (old["seconds"] if old else 0.0)
            if old is None or cert.min_distance < old["min_distance"]:
                best[cert.name] = {"min_distance": cert.min_distance, "legs": cert.legs, "seconds": seconds}
            else:
                old["seconds"] = seconds
    return [dict(name=name, **v) for name, v in best.items()]


def mesh_report(scene, certified: list) -> tuple[list, dict]:
    """Report rows of each mesh obstacle, and this run's measurements.

    Returns
    -------
    rows : list of dict
        ``name``, ``file`` (its name), ``faces``, ``handling`` ("solid" or
        "thin shell"), ``parts``, ``margin`` (metres the parts were pushed
        out), ``concavity`` and ``min_distance`` (the certified nearest leg, metres).
    run : dict
        ``decompose`` seconds (when the parts were made), ``cached`` (read
        from the cache this run) and ``certify`` seconds, per mesh name.
    """
    from pathlib import Path

    by_name = {c["name"]: c for c in certified}
    rows, run = [], {}
    for f in scene.mesh_fields:
        m, dec = f.source, f.decomposition
        cert = by_name.get(m.name, {})
        rows.append({"name": m.name, "file": Path(m.file).name, "faces": int(len(m.faces)), "handling": m.handling,
                     "parts": len(dec.parts), "margin": round(float(dec.margin), 6), "concavity": f.concavity,
                     "min_distance": round(float(cert["min_distance"]), 6) if cert else None})
        run[m.name] = {"decompose": round(dec.seconds, 3), "cached": dec.cached,
                       "certify": round(float(cert.get("seconds", 0.0)), 4)}
    return rows, run
