"""Start-up and small-scene speed: ``missionplan --help``, ``missionplan build`` of the bridge, ``plan(bridge)``.

Each command runs ``--repeat`` times in a fresh interpreter; wall and CPU
seconds (user + system of the child) are reported as medians, beside the
in-process planning time of the bridge (180 points, after one warm-up
plan). Prints a table and writes ``benchmarks/results/startup.csv``.

Usage::

    python benchmarks/startup.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import csv
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "results"

_IN_PROCESS = r"""
import sys, time
from missionplan import load_scene
from missionplan.planning import plan
scene = load_scene(sys.argv[1])
plan(scene)  # warm-up: numba caches, LKH, first imports
t0, c0 = time.perf_counter(), time.process_time()
plan(load_scene(sys.argv[1]))
print(time.perf_counter() - t0, time.process_time() - c0)
"""


def _timed(cmd) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    bridge = str(ROOT / "missions" / "bridge.yaml")
    rows = []
    with tempfile.TemporaryDirectory() as d:
        cases = {
            "missionplan --help": [sys.executable, "-m", "missionplan", "--help"],
            "missionplan build bridge": [sys.executable, "-m", "missionplan", "build", bridge, "-o",
                                         str(Path(d) / "b.plan"), "--quiet"],
        }
        for name, cmd in cases.items():
            runs = [_timed(cmd) for _ in range(args.repeat)]
            rows.append({"case": name, "wall_s": statistics.median(r[0] for r in runs),
                         "cpu_s": statistics.median(r[1] for r in runs)})
    runs = []
    for _ in range(args.repeat):
        out = subprocess.run([sys.executable, "-c", _IN_PROCESS, bridge], check=True, capture_output=True, text=True,
                             env=dict(os.environ, PYTHONPATH=str(ROOT)))
        runs.append([float(v) for v in out.stdout.split()[-2:]])
    rows.append({"case": "plan(bridge) in-process", "wall_s": statistics.median(r[0] for r in runs),
                 "cpu_s": statistics.median(r[1] for r in runs)})
    print(f"{'case':>28}  {'wall s':>7}  {'cpu s':>7}")
    for r in rows:
        print(f"{r['case']:>28}  {r['wall_s']:7.3f}  {r['cpu_s']:7.3f}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / "startup.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=("case", "wall_s", "cpu_s"))
        w.writeheader()
        w.writerows(rows)
    print(f"load average {os.getloadavg()[0]:.1f}; wrote {RESULTS / 'startup.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
