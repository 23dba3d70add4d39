"""Cost of battery sorties: the optimal split of the tour against PyVRP.

The bridge scene (``missionplan.examples.bridge``, 30 points per pylon;
default 48 pylons, 1,440 points; other counts on the command line) is
planned once; its unsplit estimated flight time ``T`` is then split for
batteries of ``T / 2``, ``T / 3`` and ``T / 5``, exactly as ``missionplan
build`` does: `split_sorties` with the plan's roadmap legs (every return
and re-entry leg planned in one batch first), then `vrp_sorties` warm-started
from the split (default budget: 1,000 iterations or 5 s, seed 0).

Reported per case: sorties and total estimated time of each method, the
excess of the kept one over the unsplit tour, the wall time of the split
(legs included) and of the VRP (matrix, solve), its iterations, the pairs
measured straight / planned on the roadmap / estimated, and the winner.

Usage: ``python benchmarks/sorties.py [PYLONS ...]`` (default 48).
Prints a table and writes ``benchmarks/results/sorties.csv``.
"""

from __future__ import annotations

import csv
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from missionplan.examples import bridge  # noqa: E402
from missionplan.sorties.split import DEPOT, SortieError, split_sorties  # noqa: E402
from missionplan.mission.estimate import estimate_flight_time  # noqa: E402
from missionplan.planning.planner import plan  # noqa: E402
from missionplan.scene import parse_scene  # noqa: E402
from missionplan.sorties.vrp import vrp_sorties  # noqa: E402

PARTS = (2, 3, 5)


def main(argv=None) -> int:
    counts = [int(a) for a in (sys.argv[1:] if argv is None else argv)] or [48]
    rows = []
    for pylons in counts:
        scene = parse_scene(bridge(n_pylons=pylons))
        t0 = time.perf_counter()
        p = plan(scene)
        t_plan = time.perf_counter() - t0
        poly = np.vstack([scene.start, p.path, scene.start])
        T = estimate_flight_time(poly, np.r_[False, np.asarray(p.path_point) >= 0, False], scene.vehicle)
        t0 = time.perf_counter()
        p.legs.legs([(DEPOT, int(i)) for i in p.order])  # the return legs, as build does (cached after)
        t_return = time.perf_counter() - t0
        for parts in PARTS:
            v = dataclasses.replace(scene.vehicle, max_flight_time=T / parts)
            s = dataclasses.replace(scene, vehicle=v)
            q = dataclasses.replace(p, scene=s)
            t1 = time.perf_counter()
            try:
                split = split_sorties(q.path, q.path_point, s, q.legs.leg)
            except SortieError as exc:
                print(f"{pylons} pylons, battery T/{parts}: {exc}", flush=True)
                continue
            t_split = time.perf_counter() - t1
            vrp = vrp_sorties(q, split, seed=0)
            st = sum(x.time for x in split)
            won = "vrp" if vrp.feasible and vrp.total < st else "split"
            kept = vrp.total if won == "vrp" else st
            rows.append({
                "pylons": pylons, "points": len(scene.points), "plan_s": round(t_plan, 1),
                "unsplit_s": round(T, 1), "battery_s": round(T / parts, 1),
                "split_sorties": len(split), "split_total_s": round(st, 1),
                "split_wall_s": round(t_split + t_return, 2),
                "vrp_sorties": len(vrp.sorties), "vrp_total_s": round(vrp.total, 1), "vrp_feasible": vrp.feasible,
                "vrp_matrix_s": round(vrp.timings["matrix"], 2), "vrp_solve_s": round(vrp.timings["solve"], 2),
                "vrp_iterations": vrp.iterations,
                "pairs_clear": vrp.pairs["clear"], "pairs_legs": vrp.pairs["legs"], "pairs_estimated": vrp.pairs["estimated"],
                "winner": won, "vrp_saving_pct": round(100 * (st - vrp.total) / st, 2),
                "kept_excess_pct": round(100 * (kept / T - 1), 2),
            })
            print(rows[-1], flush=True)
    if not rows:
        return 1
    keys = ["pylons", "battery_s", "split_sorties", "split_total_s", "split_wall_s", "vrp_sorties", "vrp_total_s",
            "vrp_matrix_s", "vrp_solve_s", "vrp_iterations", "winner", "vrp_saving_pct", "kept_excess_pct"]
    print()
    print("  ".join(f"{k:>14}" for k in keys))
    for r in rows:
        print("  ".join(f"{str(r[k]):>14}" for k in keys))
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
