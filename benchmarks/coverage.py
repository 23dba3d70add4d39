"""Coverage: generated viewpoints against a QGroundControl-style layered structure scan.

Scenes: the shipped bridge (six pylons) and gas station
(``missionplan.examples``), their inspection points dropped, with
``camera: {hfov: 70, vfov: 52}`` (gimbal ``auto``) and ``coverage`` at its
defaults (targets all, distance [2, 4] m, max_incidence 60, goal 0.99,
resolution 0.25) for ``min_views`` 1 and 2.

Ours: ``missionplan.coverage.generate_viewpoints`` then the planner (the
same ``plan()`` as ``missionplan build``); the tour is the planned
mission's length.

Baseline, a layered structure scan after QGroundControl's Structure Scan:
for every obstacle, its footprint (the convex hull of its vertices seen
from above) offset outward by the scan distance (the middle of
``distance``, 3 m; straight edges, mitred corners); layers from the
obstacle's bottom (never below ``clearance`` above ground) to its top,
``layer spacing = footprint height x (1 - overlap)``; photos along each
ring every ``footprint width x (1 - overlap)``, camera level (pitch 0),
facing the structure square to the ring's edge. Photos at positions that
are not free (nearer than clearance to another obstacle, below the floor)
are dropped, as a pilot would. Footprints are those of the camera at the
scan distance. Its coverage is measured with the same rules
(``missionplan.coverage.measure``: the same samples and coverable area);
its tour is planned by the same planner through its photo positions.

Times: viewpoint generation of the bridge (samples, coverability,
candidates, selection) median of 3; the coverage evaluation of a 200-stop
mission (samples and coverability included: ``measure`` from scratch) median
of 3. One run, this machine (2 cores shared with other work).

Usage: ``python benchmarks/coverage.py [OVERLAP ...]`` (default 0.3 0.7).
Prints a table and writes ``benchmarks/results/coverage.csv``.
"""

from __future__ import annotations

import csv
import copy
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

ROOT = Path(__file__).resolve().parent.parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import missionplan.coverage.generate as G  # noqa: E402
from missionplan.coverage import generate_viewpoints, measure  # noqa: E402
from missionplan.coverage.visibility import free_positions  # noqa: E402
from missionplan.examples import bridge, gas_station  # noqa: E402
from missionplan.planning.planner import plan  # noqa: E402
from missionplan.scene import parse_scene  # noqa: E402

SCENES = {"bridge": bridge, "gas-station": gas_station}


def coverage_scene(raw: dict, min_views: int, points=None, yaw=None):
    """The shipped scene with a camera and coverage section; ``points`` (with ``yaw``) replace its own."""
    data = copy.deepcopy(raw)
    data["camera"] = {"hfov": 70.0, "vfov": 52.0}
    data["coverage"] = {"min_views": min_views}
    data.pop("inspection_points", None)
    if points is not None:
        data["inspection_points"] = [{"position": [float(v) for v in p], "yaw": float(y)} for p, y in zip(points, yaw)]
    return parse_scene(data)


def _offset_ring(xy: np.ndarray, d: float) -> np.ndarray:
    """Vertices of a convex polygon (counter-clockwise) moved out by ``d`` with mitred corners."""
    n = len(xy)
    edges = np.roll(xy, -1, axis=0) - xy
    normals = np.c_[edges[:, 1], -edges[:, 0]] / np.linalg.norm(edges, axis=1, keepdims=True)
    out = []
    for i in range(n):
        n0, n1 = normals[i - 1], normals[i]
        bis = n0 + n1
        out.append(xy[i] + bis * d / (1.0 + float(n0 @ n1)))
    return np.array(out)


def structure_scan(scene, overlap: float):
    """Photo positions (k, 3), yaw (k,) and pitch (k,) of the layered scan; see the module docstring."""
    spec = scene.coverage
    d = 0.5 * (spec.distance[0] + spec.distance[1])
    w = 2 * d * math.tan(math.radians(scene.camera.hfov / 2))
    h = 2 * d * math.tan(math.radians(scene.camera.vfov / 2))
    step, layer = w * (1 - overlap), h * (1 - overlap)
    floor = (scene.ground or 0.0) + scene.vehicle.clearance + 0.05  # just above the lowest free height
    pos, yaw = [], []
    for o in scene.obstacles:
        v = o.polytope.vertices
        hull = v[:, :2][ConvexHull(v[:, :2]).vertices]
        ring = _offset_ring(hull, d)
        z0, z1 = v[:, 2].min(), v[:, 2].max()
        n_layers = max(1, math.ceil((z1 - z0) / layer))
        heights = np.maximum(z0 + (np.arange(n_layers) + 0.5) * (z1 - z0) / n_layers, floor)
        for z in heights:
            for a, b in zip(ring, np.roll(ring, -1, axis=0)):
                e = b - a
                length = float(np.linalg.norm(e))
                k = max(1, math.ceil(length / step))
                inward = np.array([-e[1], e[0]]) / length  # counter-clockwise ring: the structure is on the left
                heading = math.degrees(math.atan2(inward[0], inward[1])) % 360.0
                for t in np.arange(k) / k:
                    p = a + t * e
                    pos.append([p[0], p[1], z])
                    yaw.append(heading)
    pos, yaw = np.array(pos), np.array(yaw)
    from missionplan.coverage.visibility import view_model

    ok = free_positions(view_model(scene, spec), pos)
    return pos[ok], yaw[ok], np.zeros(ok.sum()), int((~ok).sum())


def _median_time(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def run_case(name: str, overlaps) -> list[dict]:
    """Ours at min_views 1 and 2, and the layered scan at each overlap (planned once, measured at both)."""
    raw = SCENES[name]()
    rows = []
    scans = {}
    for min_views in (1, 2):
        first = len(rows)
        scene = coverage_scene(raw, min_views)
        t = time.perf_counter()
        p = plan(scene)
        t_plan = time.perf_counter() - t
        c = p.coverage
        rows.append({"scene": name, "min_views": min_views, "method": "ours", "viewpoints": c.viewpoints,
                     "fraction": round(c.fraction, 4), "covered_m2": round(c.covered_m2, 1),
                     "coverable_m2": round(c.coverable_m2, 1), "tour_m": round(p.length, 1),
                     "seconds": round(p.timings.get("coverage", 0.0), 2), "plan_seconds": round(t_plan, 2),
                     "dropped": 0})
        if min_views == 1:  # the tour-aware relocation off: what does it buy?
            G.relocate, real = (lambda M, sel, *a, **k: sel), G.relocate
            try:
                p0 = plan(coverage_scene(raw, min_views))
            finally:
                G.relocate = real
            rows.append({"scene": name, "min_views": min_views, "method": "ours, no tour-aware relocation",
                         "viewpoints": p0.coverage.viewpoints, "fraction": round(p0.coverage.fraction, 4),
                         "covered_m2": round(p0.coverage.covered_m2, 1), "coverable_m2": round(p0.coverage.coverable_m2, 1),
                         "tour_m": round(p0.length, 1), "seconds": round(p0.timings.get("coverage", 0.0), 2),
                         "plan_seconds": 0.0, "dropped": 0})
        for overlap in overlaps:
            if overlap not in scans:
                pos, yaw, pitch, dropped = structure_scan(scene, overlap)
                q = plan(coverage_scene(raw, min_views, pos, yaw)) if len(pos) else None
                scans[overlap] = (pos, yaw, pitch, dropped, q.length if q else 0.0)
            pos, yaw, pitch, dropped, tour = scans[overlap]
            r = measure(scene, pos, yaw, pitch)
            rows.append({"scene": name, "min_views": min_views, "method": f"layered scan, overlap {overlap:g}",
                         "viewpoints": len(pos), "fraction": round(r.fraction, 4),
                         "covered_m2": round(r.covered_m2, 1), "coverable_m2": round(r.coverable_m2, 1),
                         "tour_m": round(tour, 1), "seconds": round(r.seconds, 2), "plan_seconds": 0.0,
                         "dropped": dropped})
        for r in rows[first:]:
            print(*(f"{k}={v}" for k, v in r.items()), flush=True, file=sys.stderr)
    return rows


def timings() -> list[dict]:
    scene = coverage_scene(bridge(), 2)
    gen = _median_time(lambda: generate_viewpoints(scene))
    vp = generate_viewpoints(scene)
    k = min(200, len(vp.positions))
    ev = _median_time(lambda: measure(scene, vp.positions[:k], vp.yaw[:k], vp.pitch[:k]))
    one = coverage_scene(bridge(), 1)
    gen1 = _median_time(lambda: generate_viewpoints(one))
    return [{"what": "viewpoint generation, bridge, resolution 0.25, min_views 1", "seconds": round(gen1, 2),
             "target": 5.0},
            {"what": "viewpoint generation, bridge, resolution 0.25, min_views 2", "seconds": round(gen, 2),
             "target": 5.0},
            {"what": f"coverage evaluation of a {k}-stop mission, bridge (from scratch)", "seconds": round(ev, 2),
             "target": 2.0}]


def main(argv=None) -> int:
    overlaps = [float(a) for a in (sys.argv[1:] if argv is None else argv)] or [0.3, 0.7]
    rows = []
    for name in SCENES:
        rows += run_case(name, overlaps)
    keys = list(rows[0])
    print("| scene | min_views | method | viewpoints | covered / coverable m2 | fraction | tour m |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['scene']} | {r['min_views']} | {r['method']} | {r['viewpoints']} | {r['covered_m2']} / "
              f"{r['coverable_m2']} | {100 * r['fraction']:.2f} % | {r['tour_m']} |")
    times = timings()
    print()
    print("| timing | median s | target s |")
    print("|---|---|---|")
    for t in times:
        print(f"| {t['what']} | {t['seconds']} | {t['target']} |")
    out = ROOT / "benchmarks" / "results" / "coverage.csv"
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys + ["what", "target"])
        w.writeheader()
        for r in rows:
            w.writerow(r)
        for t in times:
            w.writerow({"what": t["what"], "seconds": t["seconds"], "target": t["target"]})
    print(f"\nwrote {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
