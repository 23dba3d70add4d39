"""Hand-made scenes, plans and missions for the view tests (no loader, no planner), and a headless Chromium runner."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from missionplan.geometry import polytope
from missionplan.mission import Mission
from missionplan.planning.planner import Plan, RoadmapView, Zone
from missionplan.scene import Obstacle, PlannerParams, Scene, Vehicle


def make_scene(pylons: int = 2, per_pylon: int = 6, name: str = "test-pylons", seed: int = 1, origin=None) -> Scene:
    """``pylons`` boxes 2 x 4 x 12 m in a row (8 m apart), ``per_pylon`` points around each, start [10, -1, 0]."""
    rng = np.random.default_rng(seed)
    obstacles, points = [], []
    for p in range(pylons):
        x0 = 8.0 * p
        obstacles.append(Obstacle(f"pylon-{p + 1}", polytope.box([x0, 0, 0], [x0 + 2, 4, 12]), zone=f"pier-{p + 1}"))
        for _ in range(per_pylon):
            side = rng.integers(4)
            z = rng.uniform(1.0, 11.0)
            t = rng.uniform(0, 1)
            xy = [(x0 - 1.2, 4 * t), (x0 + 3.2, 4 * t), (x0 + 2 * t, -1.2), (x0 + 2 * t, 5.2)][side]
            points.append([xy[0], xy[1], z])
    pts = np.array(points, float)
    k = len(pts)
    yaw = np.full(k, np.nan)
    yaw[::3] = 90.0
    return Scene(
        name=name, origin=origin, start=np.array([10.0, -1.0, 0.0]), ground=0.0, vehicle=Vehicle(),
        planner=PlannerParams(), obstacles=tuple(obstacles), points=pts, yaw=yaw,
        point_names=tuple(f"p{i}" for i in range(k)),
    )


def make_plan(scene: Scene, nodes_per_zone: int = 60, seed: int = 2) -> Plan:
    """A plan-shaped value: zones per pylon, random roadmaps, a path visiting points in a fixed order."""
    rng = np.random.default_rng(seed)
    k = len(scene.points)
    order = np.arange(k)[::-1].copy()
    zones, roadmaps = [], []
    for zi, ob in enumerate(scene.obstacles):
        lo, hi = ob.polytope.lower - 2.0, ob.polytope.upper + 2.0
        mine = np.flatnonzero(np.all((scene.points >= lo) & (scene.points <= hi), axis=1))
        zones.append(Zone(ob.zone, np.array([zi]), mine, lo, hi))
        nodes = rng.uniform(lo, hi, size=(nodes_per_zone, 3))
        edges = cKDTree(nodes).query_pairs(3.0, output_type="ndarray")
        roadmaps.append(RoadmapView(ob.zone, nodes, edges.reshape(-1, 2)))
    gl = rng.uniform(-5, [8.0 * len(scene.obstacles) + 5, 10, 15], size=(nodes_per_zone, 3))
    ge = np.array([(i, (i + 1) % nodes_per_zone) for i in range(nodes_per_zone)])
    roadmaps.append(RoadmapView("global", gl, ge))
    depot = scene.depot
    legs, pp = [depot], [-1]
    for i in order:
        mid = 0.5 * (legs[-1] + scene.points[i]) + np.array([0, -2.0, 0])
        legs += [mid, scene.points[i]]
        pp += [-1, int(i)]
    legs.append(depot)
    pp.append(-1)
    path = np.array(legs)
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    return Plan(scene=scene, method="hierarchical", order=order, path=path, path_point=np.array(pp),
                zones=tuple(zones), roadmaps=tuple(roadmaps), length=length, lower_bound=length * 0.8)


def make_mission(scene: Scene, plan: Plan, shift=(0.0, 0.0, 0.0), with_indices: bool = True) -> Mission:
    """The plan's path as a Mission (waypoints after take-off); ``shift`` moves everything (home included)."""
    s = np.asarray(shift, float)
    pos = plan.path[1:] + s
    pp = plan.path_point[1:]
    stop = pp >= 0
    yaw = np.where(stop, 45.0, 0.0)
    for w in np.flatnonzero(stop):
        if np.isfinite(scene.yaw[pp[w]]):
            yaw[w] = scene.yaw[pp[w]]
    n = len(pos)
    return Mission(
        name=scene.name, origin=scene.origin, start=scene.start + s, takeoff_height=scene.takeoff_height, speed=1.1,
        positions=pos, yaw=yaw, stop=stop, hold=np.zeros(n), acceptance=np.full(n, 0.3),
        point=pp.copy() if with_indices else np.full(n, -1),
        point_names=tuple(scene.point_names[i] if i >= 0 else "" for i in pp),
    )


CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
    "--enable-unsafe-swiftshader",  # software WebGL, which headless uses without a GPU
    "--enable-logging=stderr", "--v=0",
    "--host-resolver-rules=MAP * ~NOTFOUND",  # any host lookup fails: nothing can load from the network
)


def chromium_binary():
    """Path of Debian's chromium (or a Chrome), None when absent."""
    import shutil

    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def render(page, workdir, *, size=(1200, 900), budget_ms: int = 15000) -> dict:
    """Open ``page`` in headless Chromium; screenshot, DOM, console log and page-initiated requests.

    Requests come from Chromium's net log: those whose initiator is a page
    origin (``null`` for file://). Chromium's own background services
    (initiator "not an origin") are not the page's doing and are left out.
    """
    import json
    import subprocess
    from pathlib import Path

    binary = chromium_binary()
    work = Path(workdir)
    profile = work / "profile"
    shot = work / "shot.png"
    netlog = work / "netlog.json"
    cmd = [binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--log-net-log={netlog}",
           f"--window-size={size[0]},{size[1]}", f"--virtual-time-budget={budget_ms}",
           f"--screenshot={shot}", "--dump-dom", Path(page).resolve().as_uri()]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    events = json.loads(netlog.read_text()).get("events", []) if netlog.exists() else []
    requests = sorted({e["params"]["url"] for e in events
                       if "initiator" in e.get("params", {}) and "url" in e["params"]
                       and e["params"]["initiator"] != "not an origin"})
    console = [line for line in run.stderr.splitlines() if ":CONSOLE" in line or "Uncaught" in line]
    return {"returncode": run.returncode, "dom": run.stdout, "console": console, "requests": requests,
            "screenshot": shot if shot.exists() else None, "netlog": netlog.exists(), "stderr": run.stderr}
