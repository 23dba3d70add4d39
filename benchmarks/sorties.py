"""Cost of splitting a tour into battery sorties (route first, cluster second).

The bridge scene with 6, 24 and 48 pylons (``missionplan.examples.bridge``)
is planned once each; its estimated flight time ``T`` is split for
batteries of ``T / 2``, ``T / 3`` and ``T / 5`` (the tour itself for the
unlimited case). Reported per case: sorties, total estimated time, its
excess over the unsplit tour, the split's wall time (the stand-in
legs below included) and the leg calls.

Return and re-entry legs: until the build command supplies its roadmap leg
planner, this script uses the straight segment when it keeps clearance
(exact check), else the shorter way along the tour's own path (clear by
construction, longer). That is an upper bound on what roadmap legs give.

Usage: ``python benchmarks/sorties.py [PYLONS ...]`` (default 6 24 48).
Prints a table and writes ``benchmarks/results/sorties.csv``.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from missionplan.examples import bridge  # noqa: E402
from missionplan.field import DEPOT, SortieError, estimate_flight_time, split_sorties  # noqa: E402
from missionplan.plan import plan  # noqa: E402
from missionplan.polytope import segments_clearance_ok  # noqa: E402
from missionplan.scene import parse_scene  # noqa: E402


def fallback_leg(p):
    """Straight when clear, else along the tour (see the module docstring)."""
    scene = p.scene
    path, pp = np.asarray(p.path), np.asarray(p.path_point)
    where = {int(k): int(i) for i, k in enumerate(pp) if k >= 0}
    calls = [0]

    def pos(x):
        return np.asarray(scene.depot if x == DEPOT else scene.points[x], float)

    def leg(a, b):
        calls[0] += 1
        pa, pb = pos(a), pos(b)
        if segments_clearance_ok(scene.obstacle_set, pa[None], pb[None], scene.vehicle.clearance)[0]:
            return np.array([pa, pb])
        x = where[b] if a == DEPOT else where[a]
        forward, backward = path[: x + 1], path[x:][::-1]  # depot -> x along the tour, either way round
        best = min((forward, backward), key=lambda q: float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum()))
        return best if a == DEPOT else best[::-1]

    return leg, calls


def main(argv=None) -> int:
    counts = [int(a) for a in (sys.argv[1:] if argv is None else argv)] or [6, 24, 48]
    rows = []
    for pylons in counts:
        scene = parse_scene(bridge(n_pylons=pylons))
        t0 = time.perf_counter()
        p = plan(scene)
        t_plan = time.perf_counter() - t0
        poly = np.vstack([scene.start, p.path, scene.start])
        stops = np.r_[False, np.asarray(p.path_point) >= 0, False]
        T = estimate_flight_time(poly, stops, scene.vehicle)
        for parts in (1, 2, 3, 5):
            import dataclasses

            v = dataclasses.replace(scene.vehicle, max_flight_time=None if parts == 1 else T / parts)
            s = dataclasses.replace(scene, vehicle=v, _prepared=scene._prepared)
            leg, calls = fallback_leg(dataclasses.replace(p, scene=s))
            t1 = time.perf_counter()
            try:
                sorties = split_sorties(p.path, p.path_point, s, leg)
            except SortieError as exc:
                print(f"{pylons} pylons, battery T/{parts}: {exc}", flush=True)
                continue
            wall = time.perf_counter() - t1
            total = sum(x.time for x in sorties)
            rows.append({
                "pylons": pylons, "points": len(scene.points), "plan_s": round(t_plan, 2),
                "battery_s": "inf" if parts == 1 else round(T / parts, 1), "sorties": len(sorties),
                "total_time_s": round(total, 1), "excess_pct": round(100 * (total / T - 1), 2),
                "split_wall_s": round(wall, 4), "leg_calls": calls[0],
            })
            print(rows[-1], flush=True)
    out = ROOT / "benchmarks" / "results" / "sorties.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"\nwrote {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
