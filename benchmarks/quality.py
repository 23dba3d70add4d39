"""Tour quality on obstacle-rich scenes: hierarchical against the best flat tour with four times the samples.

Issue 12's quality target: on the shipped gas station the hierarchical tour
(the scene as shipped, its seed) is within 0.5 % of the best ``--flat``
tour found with four times the roadmap samples (``intermediate_points`` and
``global_intermediate_points`` x4) over ``--seeds`` seeds; the shipped
bridge (a pylon scene) is measured the same way. The hierarchical plan is
also run without the local re-planning of flown legs
(:mod:`missionplan.planning.resample`; its rounds set to 0) to show what
that pass gives. Each plan runs in its own subprocess; CPU seconds are its
own. Prints a table and writes ``benchmarks/results/quality.csv``.

Usage::

    python benchmarks/quality.py [--scenes gas_station bridge] [--seeds 4]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "results"

_CHILD = r"""
import json, sys, time
import yaml
import missionplan.planning.resample as resample
from missionplan.planning import plan
from missionplan.scene import parse_scene
path, method, factor, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
raw = yaml.safe_load(open(path))
p = raw.setdefault("planner", {})
p["intermediate_points"] = factor * p.get("intermediate_points", 1000)
p["global_intermediate_points"] = factor * p.get("global_intermediate_points", 1000)
if seed >= 0:
    p["seed"] = seed
if method == "no-resample":
    resample.ROUNDS = 0  # the hierarchical plan as it was before the local re-planning of flown legs
t0 = time.process_time()
plan_ = plan(parse_scene(raw), method="flat" if method == "flat" else "hierarchical")
print(json.dumps({"length": plan_.length, "cpu_s": time.process_time() - t0}))
"""

FIELDS = ("scene", "method", "samples", "seed", "length", "cpu_s", "gap_to_best_flat_pct")


def run(path: Path, method: str, factor: int, seed: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", _CHILD, str(path), method, str(factor), str(seed)],
                         capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def scene_rows(name: str, seeds: int) -> list[dict]:
    """The hierarchical plans (with and without the pass) and the flat 4x plans of one shipped scene."""
    path = ROOT / "missions" / f"{name}.yaml"
    rows = []
    for method in ("hierarchical", "no-resample"):
        rows.append(dict(scene=name, method=method, samples="x1", seed="shipped", **run(path, method, 1, -1)))
    flats = [dict(scene=name, method="flat", samples="x4", seed=s, **run(path, "flat", 4, s)) for s in range(seeds)]
    best = min(r["length"] for r in flats)
    for r in rows + flats:
        r["gap_to_best_flat_pct"] = 100.0 * (r["length"] / best - 1.0)
    return rows + flats


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=["gas_station", "bridge"])
    ap.add_argument("--seeds", type=int, default=4, help="flat 4x plans, seeds 0 .. N-1; the best is the reference")
    ap.add_argument("--out", type=Path, default=RESULTS / "quality.csv")
    args = ap.parse_args(argv)
    print(f"{'scene':>12} {'method':>13} {'samples':>7} {'seed':>7} {'length m':>9} {'cpu s':>7} {'gap %':>7}")
    rows = []
    for name in args.scenes:
        for r in scene_rows(name, args.seeds):
            rows.append(r)
            print(f"{r['scene']:>12} {r['method']:>13} {r['samples']:>7} {r['seed']!s:>7} {r['length']:9.3f} "
                  f"{r['cpu_s']:7.2f} {r['gap_to_best_flat_pct']:+7.2f}", flush=True)
    _write_csv(rows, args.out)
    print(f"wrote {args.out}; load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    return 0


def _write_csv(rows: list[dict], out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        table = csv.writer(fh)
        table.writerow(FIELDS)
        table.writerows([[r[f] for f in FIELDS] for r in rows])


if __name__ == "__main__":
    sys.exit(main())
