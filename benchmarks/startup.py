"""Start-up and small-scene speed: ``missionplan --help``, ``missionplan build`` of the bridge, ``plan(bridge)``.

Each command runs ``--repeat`` times in a fresh interpreter; wall and CPU
seconds (user + system of the child) are reported as medians, beside the
in-process planning time of the bridge (180 points, after one warm-up
plan). A last column names the heavy stacks each command imported (one
more run in a fresh interpreter, reading ``sys.modules``). Prints a table,
the load average before and after, and writes ``benchmarks/results/startup.csv``.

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


# Run the CLI in-process, then print the heavy stacks it imported (no --quiet needed: not a terminal).
_IMPORTS = r"""
import sys
from missionplan.cli import main
sys.argv = ["missionplan", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
heavy = ("numba", "scipy", "numpy", "plotly", "matplotlib", "mavsdk", "pyvrp", "trimesh", "coacd", "dask", "pydantic")
print(" ".join(h for h in heavy if h in sys.modules) or "-", file=sys.stderr)
"""


def _heavy(args) -> str:
    out = subprocess.run([sys.executable, "-c", _IMPORTS, *args], capture_output=True, text=True, cwd=ROOT,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    return out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "?"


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
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as d:
        cases = {
            "missionplan --help": ["--help"],
            "missionplan build bridge": ["build", bridge, "-o", str(Path(d) / "b.plan"), "--quiet"],
        }
        for name, cli in cases.items():
            runs = [_timed([sys.executable, "-m", "missionplan", *cli]) for _ in range(args.repeat)]
            rows.append({"case": name, "wall_s": statistics.median(r[0] for r in runs),
                         "cpu_s": statistics.median(r[1] for r in runs), "heavy_imports": _heavy(cli)})
    runs = []
    for _ in range(args.repeat):
        out = subprocess.run([sys.executable, "-c", _IN_PROCESS, bridge], check=True, capture_output=True, text=True,
                             env=dict(os.environ, PYTHONPATH=str(ROOT)))
        runs.append([float(v) for v in out.stdout.split()[-2:]])
    rows.append({"case": "plan(bridge) in-process", "wall_s": statistics.median(r[0] for r in runs),
                 "cpu_s": statistics.median(r[1] for r in runs), "heavy_imports": ""})
    print(f"{'case':>28}  {'wall s':>7}  {'cpu s':>7}  heavy stacks imported")
    for r in rows:
        print(f"{r['case']:>28}  {r['wall_s']:7.3f}  {r['cpu_s']:7.3f}  {r['heavy_imports']}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / "startup.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=("case", "wall_s", "cpu_s", "heavy_imports"))
        w.writeheader()
        w.writerows(rows)
    print(f"load average {load_before:.1f} before, {os.getloadavg()[0]:.1f} after (1 min); "
          f"wrote {RESULTS / 'startup.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
