"""Simulator speed: a long mission as a multiple of real time, and leg_times throughput.

Cases
-----
* ``mission``: the bridge scene planned and flown when the planner is
  available (``missions/bridge.yaml``), else a seeded synthetic mission of
  150 waypoints (every fifth an inspection stop, ~700 m, ~13 simulated
  minutes). Median wall time of 5 runs after one warm-up (numba compile /
  cache load excluded; reported separately).
* ``plan cost: ...``: the bridge scene planned with ``planner.cost``
  distance, time and simulated, with the default ``refine: true`` and with
  the paper's plain Algorithm 1 (``refine: false``); ``wall_s`` is the
  planning time (one run, after the warm-up), ``simulated_s`` the flight
  time c of the resulting mission flown by :func:`missionplan.simulate.fly_mission`.
* ``leg_times``: 3000 random 2-3 point legs of 2-14 m (about the bridge's
  ``cost: simulated`` workload: 6 zones x 435 point pairs x 3 paths = 7830
  legs), median of 3 runs; the projected bridge time is 7830 / throughput.

Prints a table and writes ``benchmarks/results/sitl.csv``.

Flight time by model (``--models`` prints only this one; issue 14): every
shipped scene planned once and flown by both simulator models (``paper``,
``px4``), with the estimate of ``missionplan.mission.estimate`` for each and
the per-stop overhead (c - L/v - holds) / stops; a synthetic chain of 100
stops 2-7 m apart (4.6 m on average, the paper's spacing), heading held and
with a random heading at each stop; and the paper's own figures (936 s,
820 m, 180 stops: 1.06 s a stop). Writes ``benchmarks/results/sitl_models.csv``.
"""

from __future__ import annotations

import csv
import io
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

# this script is named like the package it measures: keep its folder off the import path
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]
import sitl  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _synthetic():
    rng = np.random.default_rng(1)
    cur = np.array([0.0, 0.0, 3.0])
    wps = [sitl.Waypoint("takeoff", cur.copy(), stop=True)]
    for k in range(150):
        cur = cur + rng.normal(size=3) * [4, 4, 0.5]
        cur[2] = max(cur[2], 1.5)
        wps.append(sitl.Waypoint("waypoint", cur.copy(), yaw_deg=float(rng.uniform(0, 360)), stop=(k % 5 == 4)))
    wps += [sitl.Waypoint("waypoint", [0, 0, 3.0]), sitl.Waypoint("land", [0, 0, 0])]
    return "synthetic-150", np.zeros(3), wps, 1.1


def _bridge():
    try:
        from missionplan.simulate import mission_waypoints
        from missionplan.mission import from_plan
        from missionplan.planning.planner import plan
        from missionplan.scene import load_scene

        scene = load_scene(ROOT / "missions" / "bridge.yaml")
        mission = from_plan(plan(scene))
    except Exception as exc:  # planner not there yet: say so and use the synthetic mission
        print(f"(bridge mission unavailable: {type(exc).__name__}: {exc}; using a synthetic one)", file=sys.stderr)
        return None
    return "bridge", mission.start, mission_waypoints(mission), float(mission.speed)


def _cost_rows(params) -> list:
    """One row per planner.cost (and refine on / off) on the bridge: planning wall time and simulated c."""
    try:
        import dataclasses

        from missionplan.simulate import fly_mission
        from missionplan.mission import from_plan
        from missionplan.planning.planner import plan
        from missionplan.scene import load_scene

        scene = load_scene(ROOT / "missions" / "bridge.yaml")
    except Exception as exc:
        print(f"(cost rows skipped: {type(exc).__name__}: {exc})", file=sys.stderr)
        return []
    rows = []
    for refine in (True, False):
        for cost in ("distance", "time", "simulated"):
            sc = dataclasses.replace(scene, planner=dataclasses.replace(scene.planner, cost=cost, refine=refine))
            t0 = time.perf_counter()
            p = plan(sc)
            wall = time.perf_counter() - t0
            r = fly_mission(from_plan(p), params=params)
            sim = p.timings.get("simulate", 0.0)
            rows.append({"case": f"plan cost: {cost}" + ("" if refine else ", refine: false"),
                         "size": len(sc.points), "simulated_s": round(r.total_time, 2), "wall_s": round(wall, 3),
                         "x_real_time": "", "per_s": "",
                         "note": f"bridge L={p.length:.1f} m, c/(L/v)={r.total_time / r.nominal_time:.3f}"
                         + (f", simulating legs {sim:.1f} s" if sim else "")})
    return rows


def _chain(n=100, seed=2, headings=False):
    """Stops 2-7 m apart in random horizontal directions at 5 m, take-off and landing at the origin."""
    rng = np.random.default_rng(seed)
    cur = np.array([0.0, 0.0, 5.0])
    wps = [sitl.Waypoint("takeoff", cur.copy(), stop=True)]
    for _ in range(n):
        length, th = rng.uniform(2.0, 7.0), rng.uniform(0, 2 * np.pi)
        cur = cur + length * np.array([np.cos(th), np.sin(th), 0.0])
        wps.append(sitl.Waypoint("waypoint", cur.copy(), stop=True,
                                 yaw_deg=float(rng.uniform(0, 360)) if headings else float("nan")))
    return wps + [sitl.Waypoint("waypoint", [0, 0, 5.0]), sitl.Waypoint("land", [0, 0, 0])]


def _chain_row(label, wps) -> dict:
    row = {"scene": label, "stops": len(wps) - 3}
    for model in ("paper", "px4"):
        r = sitl.fly(sitl.QuadrotorParams.preset(model), [0, 0, 0], wps, 1.1)
        t = np.array([tt for _, tt in r.reached])[: len(wps) - 2]
        pos = np.array([w.position for w in wps[: len(wps) - 2]])
        legs = np.linalg.norm(np.diff(pos, axis=0), axis=1)
        row["L_m"] = round(float(legs.sum()), 1)
        row[f"c_{model}_s"] = round(float(t[-1] - t[0]), 1)
        row[f"estimate_{model}_s"] = ""
        row[f"per_stop_{model}_s"] = round(float(np.mean(np.diff(t) - legs / 1.1)), 3)
    row["note"] = "stop legs only (take-off and landing excluded)"
    return row


def _model_rows() -> list:
    """Flight time by model on the shipped scenes, the synthetic chain, and the paper's figures."""
    import dataclasses

    from missionplan.mission import from_plan
    from missionplan.planning.planner import plan
    from missionplan.report import mission_flight_time
    from missionplan.scene import load_scene
    from missionplan.simulate import fly_mission

    rows = [{"scene": "paper (Section 4)", "stops": 180, "L_m": 820.0, "c_paper_s": 936.0, "c_px4_s": "",
             "estimate_paper_s": "", "estimate_px4_s": "", "per_stop_paper_s": round((936 - 820 / 1.1) / 180, 3),
             "per_stop_px4_s": "", "note": "the paper's tour: c = 936 s for 820 m at 1.1 m/s"}]
    for path in sorted((ROOT / "missions").glob("*.yaml")):
        scene = load_scene(path)
        mission = from_plan(plan(scene))
        stops = int(mission.stop.sum())
        holds = float(mission.hold[mission.stop].sum())
        row = {"scene": path.stem, "stops": stops, "L_m": round(mission.length, 1)}
        errs = []
        for model in ("paper", "px4"):
            r = fly_mission(mission, params=sitl.QuadrotorParams.preset(model), obstacles=scene.obstacle_set)
            est = mission_flight_time(mission, dataclasses.replace(scene.vehicle, model=model))
            row[f"c_{model}_s"] = round(r.total_time, 1)
            row[f"estimate_{model}_s"] = round(est, 1)
            row[f"per_stop_{model}_s"] = round((r.total_time - r.nominal_time - holds) / stops, 3)
            errs.append(f"{model} {100 * (est / r.total_time - 1):+.1f} %, clearance {r.min_clearance:.2f} m")
        row["note"] = "estimate error " + "; ".join(errs) + "; per stop incl. climb and landing"
        rows.append(row)
    rows.append(_chain_row("chain 100 stops, heading held", _chain()))
    rows.append(_chain_row("chain 100 stops, random headings", _chain(headings=True)))
    return rows


def _table(rows, name: str) -> None:
    """Print ``rows`` as a table and write them to ``benchmarks/results/<name>``."""
    try:
        commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=False).stdout.strip()
    except OSError:
        commit = ""
    for row in rows:
        row["commit"] = commit
    cols = list(rows[0])
    widths = {c: max(len(c), *(len(str(r[c])) for r in rows)) for c in cols}
    print("  ".join(c.ljust(widths[c]) for c in cols))
    for row in rows:
        print("  ".join(str(row[c]).ljust(widths[c]) for c in cols))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    from missionplan.atomic import write_atomic

    write_atomic(ROOT / "benchmarks" / "results" / name, buf.getvalue())


def main() -> None:
    _table(_model_rows(), "sitl_models.csv")
    print()
    if "--models" in sys.argv[1:]:
        return
    params = sitl.QuadrotorParams()
    rows = []
    t0 = time.perf_counter()
    sitl.fly(params, [0, 0, 0], [sitl.Waypoint("takeoff", [0, 0, 1], stop=True)], 1.1)
    sitl.leg_times(params, [[[0, 0, 1], [1, 0, 1]]], 1.1)
    warm = time.perf_counter() - t0
    name, start, wps, speed = _bridge() or _synthetic()
    walls = []
    for _ in range(5):
        t0 = time.perf_counter()
        r = sitl.fly(params, start, wps, speed)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    rows.append({"case": f"fly {name}", "size": len(wps), "simulated_s": round(r.total_time, 2),
                 "wall_s": round(wall, 4), "x_real_time": round(r.total_time / wall, 1), "per_s": "",
                 "note": f"L={r.path_length:.0f} m, c/(L/v)={r.total_time / r.nominal_time:.3f}"})
    rng = np.random.default_rng(2)
    legs = []
    for _ in range(3000):
        a = rng.uniform(-5, 5, 3)
        k = int(rng.integers(2, 4))
        pts = [a]
        for _ in range(k - 1):
            pts.append(pts[-1] + rng.normal(size=3) * [4, 4, 1])
        legs.append(np.array(pts))
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        lt = sitl.leg_times(params, legs, 1.1)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    rows.append({"case": "leg_times", "size": len(legs), "simulated_s": round(float(np.nansum(lt)), 1),
                 "wall_s": round(wall, 4), "x_real_time": round(float(np.nansum(lt)) / wall, 1),
                 "per_s": round(len(legs) / wall, 1),
                 "note": f"bridge cost: simulated (7830 legs) ~ {7830 / (len(legs) / wall):.1f} s"})
    rows += _cost_rows(params)
    rows.append({"case": "compile/cache load", "size": "", "simulated_s": "", "wall_s": round(warm, 3),
                 "x_real_time": "", "per_s": "", "note": "first calls in a fresh process"})
    _table(rows, "sitl.csv")


if __name__ == "__main__":
    main()
