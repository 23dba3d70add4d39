"""Mesh obstacles: decomposition time, cached builds against convex parts, certification share.

Cases (all in a private ``XDG_CACHE_HOME``, so the user's cache is untouched):

1. ``torus-50k``: a closed torus of 50,000 faces (R 10 m, r 3 m; binary
   STL), 8 inspection points through and around its hole. Decomposition
   from scratch (a cold cache, as ``build --no-cache``): seconds, parts, margin. Then the
   build (load, plan, mission, certification; no file written) with the
   cache warm, against the same scene given as its convex parts
   (plain polytope obstacles built in memory, no mesh; their load is free):
   the issue's target is cached <= parts + 1 s.
2. The shipped mesh scenes ``missions/arch_bridge.yaml`` and
   ``missions/truss_tower.yaml``: faces, parts, decomposition time (no
   cache), cached build time, certified minimum distance, and the share of
   the cached build spent certifying every leg against the original
   triangles (target: at most 10 %).

Builds are repeated ``--repeat`` times (default 3); medians are reported.
Usage: ``python benchmarks/mesh.py [--repeat N] [--skip-50k]``.
Prints a table and writes ``benchmarks/results/mesh.csv``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]
os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="missionplan-bench-cache-")

from missionplan.mission import from_plan  # noqa: E402
from missionplan.planning import plan  # noqa: E402
from missionplan.scene import load_scene, parse_scene  # noqa: E402
from missionplan.scene.model import Obstacle  # noqa: E402
from missionplan.verify.certify import certify_mission  # noqa: E402


def build(load):
    """One build without writing: (seconds total, seconds certifying, certified distance, scene)."""
    t0 = time.perf_counter()
    scene = load()
    m = from_plan(plan(scene))
    t1 = time.perf_counter()
    low = certify_mission(m, scene)
    t2 = time.perf_counter()
    return t2 - t0, t2 - t1, low, scene


def torus_scene(folder: Path) -> dict:
    import trimesh

    t = trimesh.creation.torus(major_radius=10.0, minor_radius=3.0, major_sections=250, minor_sections=100)
    t.apply_translation([0.0, 0.0, 4.0])
    t.export(folder / "torus50k.stl")
    pts = [[0, 0, 4], [0, 0, 8], [14.5, 0, 4], [-14.5, 0, 4], [0, 14.5, 4], [0, -14.5, 4], [10, 0, 8.2], [-10, 0, 8.2]]
    return {"missionplan": 1, "start": [20.0, 0.0, 0.0], "ground": 0.0, "vehicle": {"clearance": 0.6},
            "obstacles": [{"name": "torus", "mesh": {"file": "torus50k.stl"}}], "inspection_points": pts,
            "planner": {"intermediate_points": 1000, "global_intermediate_points": 500}}


def as_parts(scene):
    """The same scene with the mesh replaced by its (enlarged) convex parts as plain polytope obstacles.

    Built in memory: a part of the 50,000-face torus has up to about 12,000
    vertices, beyond the 10,000 a ``vertices`` obstacle may list in a scene
    file. Each part is a fresh Polytope (nothing cached from the mesh build).
    """
    parts = tuple(Obstacle(o.name, dataclasses.replace(o.polytope), zone="torus") for o in scene.obstacles)
    return dataclasses.replace(scene, obstacles=parts, mesh_fields=())


def median(rows, k):
    return statistics.median(r[k] for r in rows)


def torus_case(repeat: int) -> list[dict]:
    folder = Path(tempfile.mkdtemp(prefix="missionplan-bench-"))
    raw = torus_scene(folder)
    src = str(folder / "scene.yaml")
    t0 = time.perf_counter()
    first = parse_scene(raw, source=src)  # the private cache is cold: decomposes, then fills it
    decompose = time.perf_counter() - t0
    f = first.mesh_fields[0]
    cached = [build(lambda: parse_scene(raw, source=src)) for _ in range(repeat)]
    parts = [build(lambda: as_parts(cached[0][3])) for _ in range(repeat)]
    return [{"case": "torus-50k", "faces": len(f.source.faces), "parts": len(f.decomposition.parts),
             "margin_mm": round(1000 * f.decomposition.margin, 2), "decompose_s": round(decompose, 2),
             "cached_build_s": round(median(cached, 0), 2), "parts_build_s": round(median(parts, 0), 2),
             "certify_s": round(median(cached, 1), 3),
             "certify_share_pct": round(100 * median(cached, 1) / median(cached, 0), 2),
             "min_distance_m": round(cached[0][2], 4)}]


def shipped_case(name: str, repeat: int) -> dict:
    path = ROOT / "missions" / f"{name}.yaml"
    t0 = time.perf_counter()
    first = load_scene(path)  # the private cache is cold: decomposes, then fills it
    decompose = time.perf_counter() - t0
    f = first.mesh_fields[0]
    runs = [build(lambda: load_scene(path)) for _ in range(repeat)]
    return {"case": name, "faces": len(f.source.faces), "parts": len(f.decomposition.parts),
            "margin_mm": round(1000 * f.decomposition.margin, 2), "decompose_s": round(decompose, 2),
            "cached_build_s": round(median(runs, 0), 2), "parts_build_s": "",
            "certify_s": round(median(runs, 1), 3), "certify_share_pct": round(100 * median(runs, 1) / median(runs, 0), 2),
            "min_distance_m": round(runs[0][2], 4)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-50k", action="store_true")
    args = ap.parse_args()
    rows = [shipped_case(n, args.repeat) for n in ("arch_bridge", "truss_tower")]
    if not args.skip_50k:
        rows += torus_case(args.repeat)
    keys = list(rows[0])
    print(" | ".join(keys))
    for r in rows:
        print(" | ".join(str(r[k]) for k in keys))
    out = ROOT / "benchmarks" / "results" / "mesh.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join([",".join(keys)] + [",".join(str(r[k]) for k in keys) for r in rows]) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
