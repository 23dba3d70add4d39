"""Safety campaign: random valid scenes, every planned leg measured with python-fcl.

Draws scenes with :func:`missionplan.verify.random_scenes.random_scene`
(boxes, hulls, rotated slabs, half-space sets, thin walls, narrow gaps,
points at clearance + 1 cm; 2-6 obstacles, 6-20 points), plans each with
several planner seeds, hierarchically and flat, and counts:

* legs nearer an obstacle than ``vehicle.clearance`` by python-fcl
  (independent of the planner's geometry): the violation count, which
  must be 0;
* plans whose tour is shorter than the reported lower bound (must be 0);
* plans the planner refused (unreachable points; not a safety defect).

Usage: ``python benchmarks/campaign.py [SCENES [SEEDS]]`` (default 60 scenes, 3 seeds).
Prints a table and writes ``benchmarks/results/campaign.csv``.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from missionplan.errors import MissionPlanError  # noqa: E402
from missionplan.mission import from_plan  # noqa: E402
from missionplan.planning import plan  # noqa: E402
from missionplan.scene import parse_scene  # noqa: E402
from missionplan.verify.random_scenes import leg_violations, random_scene  # noqa: E402

FIELDS = ("scene", "seed", "method", "points", "obstacles", "legs", "violations", "min_margin", "below_bound",
          "refused", "seconds")


def run(n_scenes: int, n_seeds: int) -> list[dict]:
    rng = np.random.default_rng(15)
    rows = []
    for i in range(n_scenes):
        d = random_scene(rng, n_obstacles=int(rng.integers(2, 7)), n_points=int(rng.integers(6, 21)),
                         name=f"campaign-{i:03d}")
        for s in range(n_seeds):
            d["planner"]["seed"] = 1000 * i + s
            sc = parse_scene(d)
            for method in ("hierarchical", "flat"):
                rows.append(_one(sc, d, s, method))
    return rows


def _one(sc, d, seed, method) -> dict:
    row = {"scene": d["name"], "seed": seed, "method": method, "points": len(sc.points),
           "obstacles": len(sc.obstacles), "legs": 0, "violations": 0, "min_margin": "", "below_bound": 0,
           "refused": 0}
    t = time.perf_counter()
    try:
        p = plan(sc, method=method)
    except MissionPlanError:
        row.update(refused=1, seconds=round(time.perf_counter() - t, 3))
        return row
    m = from_plan(p)
    v = leg_violations(m, sc)
    from missionplan.verify.legs import fcl_leg_distances

    dist = fcl_leg_distances(m.polyline, [o.polytope for o in sc.obstacles]).min(axis=1)
    row.update(legs=len(dist), violations=len(v), min_margin=round(float(dist.min() - sc.vehicle.clearance), 6),
               below_bound=int(p.length < p.lower_bound), seconds=round(time.perf_counter() - t, 3))
    return row


def main() -> None:
    args = [int(a) for a in sys.argv[1:]]
    n_scenes = args[0] if args else 60
    n_seeds = args[1] if len(args) > 1 else 3
    t = time.perf_counter()
    rows = run(n_scenes, n_seeds)
    out = ROOT / "benchmarks" / "results" / "campaign.csv"
    with out.open("w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        w.writerows(rows)
    planned = [r for r in rows if not r["refused"]]
    print(f"{'method':<13} {'plans':>6} {'refused':>8} {'legs':>7} {'violations':>11} {'below bound':>12} "
          f"{'min margin (m)':>15} {'median s':>9}")
    for method in ("hierarchical", "flat"):
        rs = [r for r in rows if r["method"] == method]
        ok = [r for r in rs if not r["refused"]]
        margin = min((r["min_margin"] for r in ok), default=float("nan"))
        print(f"{method:<13} {len(rs):>6} {len(rs) - len(ok):>8} {sum(r['legs'] for r in ok):>7} "
              f"{sum(r['violations'] for r in ok):>11} {sum(r['below_bound'] for r in ok):>12} {margin:>15.6f} "
              f"{float(np.median([r['seconds'] for r in ok])) if ok else float('nan'):>9.3f}")
    print(f"violations: {sum(r['violations'] for r in planned)} legs in {len(planned)} plans "
          f"({n_scenes} scenes x {n_seeds} seeds x 2 methods, {time.perf_counter() - t:.0f} s); wrote {out}")


if __name__ == "__main__":
    main()
