"""Many-faced obstacles (issue 15, D7): a hull of N vertices, every one on the hull, built from the command line.

Each case is the reproducer's scene (``D7_1000_vertices.yaml``: a ball of
radius about 2 m, four points around it, clearance 0.6 m) with N random
points on the sphere (about 2N triangles), written to a temporary folder and
built by ``missionplan build`` in a fresh process under ``/usr/bin/time``:
wall and CPU seconds and peak resident memory (interpreter and imports
included), then ``missionplan check`` of the written mission (python-fcl,
independent of the planner). The documented vertex limit is 10,000.

Usage: ``python benchmarks/many_faces.py [--vertices 1000 3000 10000]``.
Prints a table and writes ``benchmarks/results/many_faces.csv``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from missionplan.scene import load_scene  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).resolve().parent / "results"
FIELDS = ("vertices", "triangles", "exit", "wall_s", "cpu_s", "peak_mb", "check_exit", "tour_m")


def ball_scene(n: int) -> dict:
    """The D7 scene with ``n`` vertices on a 2.06 m sphere (seed 7)."""
    u = np.random.default_rng(7).normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    verts = np.round(np.array([1.023, 1.012, 2.944]) + 2.0613 * u, 6)
    return {"missionplan": 1, "name": f"ball-{n}", "origin": {"lat": 45.0, "lon": 9.0, "alt": 100.0},
            "start": [0.0, -5.0, 0.0], "ground": 0.0,
            "vehicle": {"max_speed": 1.1, "clearance": 0.6, "acceptance_radius": 0.3, "hold_time": 0.0},
            "obstacles": [{"name": "ball", "vertices": verts.tolist()}],
            "inspection_points": [[4.0, 1.0, 3.0], [-2.0, 1.0, 3.0], [1.0, 4.0, 3.0], [1.0, 1.0, 5.8]],
            "planner": {"intermediate_points": 300, "edge_radius": 3.0, "global_intermediate_points": 300,
                        "global_edge_radius": 12.0, "seed": 0}}


def timed(args: list[str]) -> tuple[int, float, float, float, str]:
    """(exit, wall s, CPU s, peak MB, stdout) of ``missionplan ARGS`` in a fresh process."""
    cmd = ["/usr/bin/time", "-f", "%e %U %S %M", sys.executable, "-m", "missionplan", *args]
    r = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    wall, user, system, kb = r.stderr.strip().splitlines()[-1].split()
    return r.returncode, float(wall), float(user) + float(system), int(kb) / 1024.0, r.stdout


def case(n: int, tmp: Path) -> dict:
    scene = tmp / f"ball{n}.yaml"
    scene.write_text(yaml.safe_dump(ball_scene(n), default_flow_style=None))
    out = tmp / f"ball{n}.plan"
    code, wall, cpu, mb, stdout = timed(["build", str(scene), "-o", str(out), "--json", "--quiet"])
    tour = json.loads(stdout)["tour_length"] if code == 0 else float("nan")
    check = subprocess.run([sys.executable, "-m", "missionplan", "check", str(out), "--scene", str(scene)],
                           capture_output=True, env={**os.environ, "PYTHONPATH": str(ROOT)}).returncode
    tris = len(load_scene(scene).obstacles[0].polytope.triangles)
    return {"vertices": n, "triangles": tris, "exit": code, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
            "peak_mb": round(mb), "check_exit": check, "tour_m": round(tour, 3)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vertices", type=int, nargs="+", default=[1000, 3000, 10000])
    ap.add_argument("--out", type=Path, default=RESULTS / "many_faces.csv")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rows = [case(n, Path(tmp)) for n in args.vertices]
    print(" ".join(f"{k:>10}" for k in FIELDS))
    for r in rows:
        print(" ".join(f"{r[k]!s:>10}" for k in FIELDS))
    print(f"load average {os.getloadavg()[0]:.1f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
