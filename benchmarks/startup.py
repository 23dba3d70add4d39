"""Start-up and small-scene speed: ``missionplan --help``, ``missionplan build`` of the bridge, ``plan(bridge)``.

Each command runs ``--repeat`` times in a fresh interpreter; wall and CPU
seconds (user + system of the child) are reported as medians. The row
"build imports" is ``import missionplan.cli.build`` alone: what the build
command imports before it plans. The commands run with compiled bytecode
cached, as an installed package runs (pip compiles it; here a fresh
``PYTHONPYCACHEPREFIX`` and one untimed run of each command first, even
when the environment sets ``PYTHONDONTWRITEBYTECODE``); the build row is
also timed without it ("no .pyc": every first-party module compiled on
each run, ~0.1 s), as it runs where that variable is set. The
in-process planning of the bridge (180 points), ``plan(scene, workers=W)``
for each W of ``--workers`` (1: every stage in turn in this process; 2:
the zones and the bound in forked processes beside the global roadmap),
runs ``--plans`` plans in each of ``--repeat`` fresh interpreters after one
warm-up plan; its row is the median over all of them, wall and CPU (this
process's ``time.process_time`` plus its finished children's), and the
rows below it are the medians of the plan's own phase timings
(``Plan.timings``: wall seconds of graph, paths, tsp and bound) with the
tour length, which must not change with speed work. A last column names
the heavy stacks each command imported (one more run in a fresh
interpreter, reading ``sys.modules``). Prints a table, the load average
before and after (the machine may be shared: CPU seconds are the better
guide then), and writes ``benchmarks/results/startup.csv``.

Usage::

    python benchmarks/startup.py [--repeat 5] [--plans 5] [--workers 1 2] [--code OTHER_CHECKOUT] [--csv PATH]

``--code`` runs another checkout's missionplan (its scene too), for a
before/after comparison on one machine within minutes.
"""

from __future__ import annotations

import argparse
import csv
import json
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
import json, resource, sys, time
from missionplan import load_scene
from missionplan.planning import plan
def children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime
workers = int(sys.argv[3])
scene = load_scene(sys.argv[1])
plan(scene, workers=workers)  # warm-up: LKH, first imports and first calls
for _ in range(int(sys.argv[2])):
    t0, c0, k0 = time.perf_counter(), time.process_time(), children()
    p = plan(load_scene(sys.argv[1]), workers=workers)
    cpu = time.process_time() - c0 + children() - k0
    print(json.dumps({"wall": time.perf_counter() - t0, "cpu": cpu, "length": p.length,
                      **{k: p.timings.get(k, 0.0) for k in ("graph", "paths", "tsp", "bound")}}))
"""

PHASES = ("graph", "paths", "tsp", "bound")


# Run the CLI in-process, then print the heavy stacks it imported (no --quiet needed: not a terminal).
_IMPORTS = r"""
import sys
from missionplan.cli import main
sys.argv = ["missionplan", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
heavy = ("numba", "scipy", "scipy.optimize", "numpy", "plotly", "matplotlib", "mavsdk", "pyvrp", "trimesh", "coacd", "dask", "pydantic")
print(" ".join(h for h in heavy if h in sys.modules) or "-", file=sys.stderr)
"""


def _env(code: Path, pyc: str | None) -> dict:
    """The children's environment: ``code`` first on the path; bytecode cached under ``pyc``, or never written."""
    env = dict(os.environ, PYTHONPATH=str(code))
    if pyc is None:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    else:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = pyc
    return env


def _heavy(args, code: Path, pyc: str | None) -> str:
    out = subprocess.run([sys.executable, "-c", _IMPORTS, *args], capture_output=True, text=True, cwd=code,
                         env=_env(code, pyc))
    return out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "?"


def _timed(cmd, code: Path, pyc: str | None) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=code, env=_env(code, pyc))
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _in_process(code: Path, bridge: str, repeat: int, n_plans: int, workers: int) -> list[dict]:
    """The rows of ``plan(bridge, workers=...)``: medians of ``repeat`` x ``n_plans`` plans, then its phases."""
    plans = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, "-c", _IN_PROCESS, bridge, str(n_plans), str(workers)], check=True,
                             capture_output=True, text=True, cwd=code, env=dict(os.environ, PYTHONPATH=str(code)))
        plans += [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]
    rows = [{"case": f"plan(bridge) workers={workers}", "wall_s": statistics.median(r["wall"] for r in plans),
             "cpu_s": statistics.median(r["cpu"] for r in plans), "heavy_imports": f"tour {plans[-1]['length']:.4f} m"}]
    for phase in PHASES:
        rows.append({"case": f"  plan phase {phase} (wall)", "wall_s": statistics.median(r[phase] for r in plans),
                     "cpu_s": float("nan"), "heavy_imports": ""})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--plans", type=int, default=5, help="timed in-process plans per fresh interpreter")
    ap.add_argument("--code", type=Path, default=ROOT, help="the checkout whose missionplan runs (default: this one)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                    help="plan(bridge, workers=W) rows (1: in turn in one process; 2: stages beside each other)")
    ap.add_argument("--csv", type=Path, default=RESULTS / "startup.csv")
    args = ap.parse_args(argv)
    code = args.code.resolve()
    bridge = str(code / "missions" / "bridge.yaml")
    rows = []
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as d:
        pyc = str(Path(d) / "pyc")
        build = ["-m", "missionplan", "build", bridge, "-o", str(Path(d) / "b.plan"), "--quiet"]
        cases = [("missionplan --help", ["-m", "missionplan", "--help"], pyc),
                 ("build imports", ["-c", "import missionplan.cli.build"], pyc),
                 ("missionplan build bridge", build, pyc),
                 ("build bridge, no .pyc", build, None)]
        for name, cmd, cache in cases:
            if cache is not None:
                _timed([sys.executable, *cmd], code, cache)  # untimed: writes the bytecode
            runs = [_timed([sys.executable, *cmd], code, cache) for _ in range(args.repeat)]
            heavy = _heavy(cmd[2:], code, cache) if cmd[0] == "-m" else "-"
            rows.append({"case": name, "wall_s": statistics.median(r[0] for r in runs),
                         "cpu_s": statistics.median(r[1] for r in runs), "heavy_imports": heavy})
    for workers in args.workers:
        rows += _in_process(code, bridge, args.repeat, args.plans, workers)
    print(f"{'case':>28}  {'wall s':>7}  {'cpu s':>7}  heavy stacks imported / tour")
    for r in rows:
        print(f"{r['case']:>28}  {r['wall_s']:7.3f}  {r['cpu_s']:7.3f}  {r['heavy_imports']}")
    load_after = os.getloadavg()[0]
    args.csv.parent.mkdir(parents=True, exist_ok=True)
    with open(args.csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=("case", "wall_s", "cpu_s", "heavy_imports", "load_before", "load_after"))
        w.writeheader()
        w.writerows({**r, "load_before": f"{load_before:.2f}", "load_after": f"{load_after:.2f}"} for r in rows)
    print(f"load average {load_before:.1f} before, {load_after:.1f} after (1 min); code {code}; wrote {args.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
