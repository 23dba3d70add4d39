"""Bridge scaling benchmark beside the paper's figures (Section 4).

Bridge layouts from ``missionplan.examples.bridge`` with 2 to 48 pylons (30
points each), planned hierarchically and flat (flat up to 12 pylons unless
``--all``). Each case runs in its own subprocess so its peak memory
(``resource.getrusage`` max RSS) is its own; the median of ``--repeat``
runs is reported. Prints a table and writes ``benchmarks/results/paper.csv``.

With ``--grid`` it plans fields of pylons instead (issue 12's scaling
cases, :func:`missionplan.examples.pylon_grid`: 14 m apart, 30 points
each, 1000 samples per zone, about 33 global samples per pylon): 120
(12 x 10, 3,600 points), 480 (24 x 20, 14,400) and 1,920 (48 x 40,
57,600) pylons, zones in ``--workers`` processes. Peak memory there is the
planner's own peak plus the largest worker's (an upper bound on what was
resident at once); the CPU seconds are the planner's and its workers'
together. It prints the growth exponents of time and memory between the
grids in turn and writes ``benchmarks/results/grid-<pylons>.csv``.

Usage::

    python benchmarks/paper.py [--pylons 2 6 12] [--repeat 3] [--all]
    python benchmarks/paper.py --grid 120 480 [1920] [--workers 2]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
PYLONS = (2, 3, 4, 5, 6, 12, 24, 48)
FLAT_LIMIT = 12
#: The paper's figures (Section 4, six-pylon bridge, 180 points).
PAPER = {"hierarchical_s": 35.4, "flat_s": 4.9 * 3600, "ratio": 1.032, "length_m": 820.0}

_CHILD = r"""
import json, resource, sys
from missionplan import examples
from missionplan.planning.planner import plan
from missionplan.scene import parse_scene
n, method = int(sys.argv[1]), sys.argv[2]
raw = examples.bridge(n, 30)
if method == "paper":  # the paper's plain Algorithm 1: hierarchical without the refinement
    raw.setdefault("planner", {})["refine"] = False
p = plan(parse_scene(raw), method="flat" if method == "flat" else "hierarchical")
t = p.timings
print(json.dumps({"t_graph": t["graph"], "t_paths": t["paths"], "t_tsp": t["tsp"], "t_bound": t["bound"],
                  "t_total": t["total"],
                  "length": p.length, "lower_bound": p.lower_bound, "ratio": p.ratio,
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""

_GRID_CHILD = r"""
import json, resource, sys, time
from missionplan import examples
from missionplan.planning.planner import plan
from missionplan.scene import parse_scene
columns, rows, workers = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
scene = parse_scene(examples.pylon_grid(columns, rows))
t0 = time.perf_counter()
p = plan(scene, workers=workers)
wall = time.perf_counter() - t0
me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
t = p.timings
print(json.dumps({"t_graph": t["graph"], "t_paths": t["paths"], "t_tsp": t["tsp"], "t_bound": t["bound"],
                  "t_total": wall, "cpu_s": me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime,
                  "length": p.length, "lower_bound": p.lower_bound, "ratio": p.ratio,
                  "euclidean_tour": p.euclidean_tour, "ratio_euclidean": p.length / p.euclidean_tour,
                  "peak_mb": (me.ru_maxrss + kids.ru_maxrss) / 1024.0, "planner_mb": me.ru_maxrss / 1024.0}))
"""

#: Grid shapes (columns, rows) by pylon count.
GRIDS = {120: (12, 10), 480: (24, 20), 1920: (48, 40)}
GRID_FIELDS = ("pylons", "points", "workers", "t_graph", "t_paths", "t_tsp", "t_bound", "t_total", "cpu_s", "length",
               "lower_bound", "ratio", "euclidean_tour", "ratio_euclidean", "peak_mb", "planner_mb")

FIELDS = ("pylons", "points", "method", "t_graph", "t_paths", "t_tsp", "t_bound", "t_total", "length", "lower_bound",
          "ratio", "peak_mb", "paper_t_total", "paper_ratio", "paper_length")


def run_case(n: int, method: str) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, str(n), method], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def median_case(n: int, method: str, repeat: int) -> dict:
    runs = [run_case(n, method) for _ in range(repeat)]
    row = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    row.update(pylons=n, points=30 * n, method=method)
    six = n == 6
    row["paper_t_total"] = (PAPER["hierarchical_s"] if method == "hierarchical" else PAPER["flat_s"]) if six else ""
    row["paper_ratio"] = PAPER["ratio"] if six else ""
    row["paper_length"] = PAPER["length_m"] if six else ""
    return row


def _fmt(v) -> str:
    if v == "":
        return "-"
    return f"{v:.3f}" if isinstance(v, float) else str(v)


def run_grids(pylons, workers: int, out: Path) -> list:
    """Plan each grid once in its own process; print the table, the growth exponents and write ``out``."""
    import math

    print("  ".join(f"{f:>15}" for f in GRID_FIELDS))
    rows = []
    for n in pylons:
        c, r = GRIDS[n]
        res = subprocess.run([sys.executable, "-c", _GRID_CHILD, str(c), str(r), str(workers)], capture_output=True,
                             text=True, check=False)
        if res.returncode != 0:
            print(f"{n} pylons: exit {res.returncode}: {(res.stderr.strip().splitlines() or [''])[-1]}", flush=True)
            continue
        row = json.loads(res.stdout.strip().splitlines()[-1])
        row.update(pylons=n, points=30 * n, workers=workers)
        rows.append(row)
        print("  ".join(f"{_fmt(row[f]):>15}" for f in GRID_FIELDS), flush=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=GRID_FIELDS)
        w.writeheader()
        w.writerows(rows)
    for a, b in zip(rows, rows[1:]):
        k = math.log(b["points"] / a["points"])
        print(f"growth {a['points']} -> {b['points']} points: time n^{math.log(b['t_total'] / a['t_total']) / k:.2f}, "
              f"cpu n^{math.log(b['cpu_s'] / a['cpu_s']) / k:.2f}, memory n^{math.log(b['peak_mb'] / a['peak_mb']) / k:.2f}"
              f" (n log n between these sizes: n^{1 + math.log(math.log(b['points']) / math.log(a['points'])) / k:.2f})")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pylons", type=int, nargs="+", default=list(PYLONS))
    ap.add_argument("--repeat", type=int, default=1, help="runs per case; the median is reported")
    ap.add_argument("--all", action="store_true", help=f"also run flat above {FLAT_LIMIT} pylons")
    ap.add_argument("--out", type=Path, default=RESULTS / "paper.csv")
    ap.add_argument("--grid", type=int, nargs="+", choices=sorted(GRIDS), help="plan pylon fields instead")
    ap.add_argument("--workers", type=int, default=2, help="processes for the zones (--grid)")
    args = ap.parse_args(argv)
    if args.grid:
        out = RESULTS / f"grid-{'-'.join(map(str, args.grid))}.csv"
        run_grids(args.grid, args.workers, out)
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
        print(f"commit {commit or 'unknown'}; load average {os.getloadavg()[0]:.1f}; wrote {out}")
        return 0
    rows = []
    head = "  ".join(f"{f:>13}" for f in FIELDS)
    print(head)
    for n in args.pylons:
        for method in ("hierarchical", "paper", "flat"):
            if method == "flat" and n > FLAT_LIMIT and not args.all:
                continue
            row = median_case(n, method, max(1, args.repeat))
            rows.append(row)
            print("  ".join(f"{_fmt(row[f]):>13}" for f in FIELDS), flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    by = {(r["pylons"], r["method"]): r for r in rows}
    for n in args.pylons:
        if (n, "hierarchical") in by and (n, "flat") in by:
            h, f = by[(n, "hierarchical")], by[(n, "flat")]
            print(f"{n} pylons: hierarchical / flat tour {h['length'] / f['length']:.4f}, "
                  f"planning time flat / hierarchical {f['t_total'] / h['t_total']:.1f}x")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"commit {commit or 'unknown'}")
    print(f"paper (6 pylons, 180 points): hierarchical {PAPER['hierarchical_s']} s, flat {PAPER['flat_s'] / 3600:.1f} h, "
          f"ratio {PAPER['ratio']}, length {PAPER['length_m']:.0f} m; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
