"""Random valid scenes for the planner's safety campaign (tests and benchmarks).

:func:`random_scene` draws a small scene from one numpy generator: a few
obstacles of the kinds that broke the planner before (axis boxes, hulls of
random points, rotated slabs and general half-space sets, thin walls, two
walls with a gap just wider than ``2 * clearance``) and inspection points,
some exactly ``clearance + 1 cm`` from an obstacle's surface. Every scene
obeys the scene format (``parse_scene`` accepts it); points that break a
rule while drawing are drawn again. The same generator state gives the
same scene.

:func:`leg_violations` then measures every leg of a planned mission with
python-fcl (:mod:`missionplan.verify.legs`), independently of the planner.
"""

from __future__ import annotations

import numpy as np
from ..scene import parse_scene
from ..geometry.polytope import closest_points
from .legs import fcl_leg_distances

__all__ = ["KINDS", "random_scene", "leg_violations"]

#: Obstacle kinds drawn.
KINDS = ("box", "hull", "slab", "halfspaces", "wall", "gap")


def _rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def _halfspace_box(center, half, R) -> dict:
    """A rotated box as half-spaces ``A x <= b``."""
    A = np.vstack([R.T, -R.T])
    b = A @ center + np.r_[half, half]
    return {"halfspaces": {"A": A.round(6).tolist(), "b": b.round(6).tolist()}}


def _obstacle(kind: str, rng, c: float, center: np.ndarray) -> list[dict]:
    if kind == "box":
        half = rng.uniform(0.3, 2.0, 3)
        return [{"box": {"min": (center - half).round(4).tolist(), "max": (center + half).round(4).tolist()}}]
    if kind == "hull":
        pts = center + rng.normal(size=(int(rng.integers(6, 16)), 3)) * rng.uniform(0.5, 1.5, 3)
        return [{"vertices": pts.round(4).tolist()}]
    if kind == "slab":
        return [_halfspace_box(center, np.r_[rng.uniform(1, 3, 2), rng.uniform(0.05, 0.3)], _rotation(rng))]
    if kind == "halfspaces":
        d = rng.normal(size=(int(rng.integers(5, 10)), 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        A = np.vstack([d, np.eye(3), -np.eye(3)])  # the axis rows keep it bounded
        b = A @ center + np.r_[rng.uniform(0.5, 1.5, len(d)), rng.uniform(1, 2, 6)]
        return [{"halfspaces": {"A": A.round(6).tolist(), "b": b.round(6).tolist()}}]
    if kind == "wall":
        half = np.r_[rng.uniform(1, 3), rng.uniform(0.02, 0.1), rng.uniform(1, 3)]
        R = _rotation(rng) if rng.random() < 0.5 else np.eye(3)
        return [_halfspace_box(center, half, R)]
    # gap: two walls side by side, a slot a little wider than 2 * clearance between them
    gap = 2 * c + rng.uniform(0.01, 0.3)
    half = np.r_[rng.uniform(1, 2), 0.1, rng.uniform(1, 2.5)]
    off = np.array([half[0] + gap / 2, 0, 0])
    return [_halfspace_box(center - off, half, np.eye(3)), _halfspace_box(center + off, half, np.eye(3))]


def random_scene(rng: np.random.Generator, *, n_obstacles: int = 3, n_points: int = 8, name: str = "random") -> dict:
    """A scene mapping (``parse_scene`` input) drawn from ``rng``.

    Obstacles float at least ``clearance`` above the ground (z = 0); half of
    the points sit ``clearance + 0.01`` m from an obstacle's nearest surface
    point, the rest are free. Planner counts are small (a test scene).
    """

    c = float(rng.uniform(0.3, 0.9))
    obstacles = []
    for k in range(n_obstacles):
        kind = KINDS[int(rng.integers(len(KINDS)))]
        center = np.r_[rng.uniform(-8, 8, 2), rng.uniform(3.5, 6)]
        for j, ob in enumerate(_obstacle(kind, rng, c, center)):
            obstacles.append({"name": f"o{k}-{kind}-{j}", **ob})
    base = {"missionplan": 1, "name": name, "origin": {"lat": 45.0, "lon": 9.0, "alt": 100.0},
            "start": [0.0, -14.0, 0.0], "ground": 0.0,
            "vehicle": {"clearance": round(c, 4), "max_speed": 2.0},
            "obstacles": obstacles, "inspection_points": [[0.0, -12.0, 2.0]],
            "planner": {"intermediate_points": 250, "edge_radius": 3.0, "global_intermediate_points": 300,
                        "global_edge_radius": 10.0, "seed": int(rng.integers(2**31))}}
    sc = parse_scene(base)  # refuses a drawn obstacle that breaks a rule (none should)
    points = []
    tries = 0
    while len(points) < n_points and tries < 200 * n_points:
        tries += 1
        p = np.r_[rng.uniform(-11, 11, 2), rng.uniform(c + 0.05, 9)]
        if len(points) % 2 == 0 and obstacles:  # project onto clearance + 1 cm of the nearest obstacle
            d, near = _nearest(sc, p)
            if d <= 1e-9:
                continue
            p = near + (p - near) * ((c + 0.01) / d)
        if p[2] < c + 0.01 or _nearest(sc, p)[0] < c + 0.005 or (points and np.min(
                np.linalg.norm(np.asarray(points) - p, axis=1)) < 0.05):
            continue
        points.append(p.round(6).tolist())
    base["inspection_points"] = points
    return base


def _nearest(sc, p) -> tuple[float, np.ndarray]:
    """Distance from ``p`` to the nearest obstacle and the nearest point on it (planner geometry)."""

    best, where = np.inf, p
    for o in sc.obstacles:
        q, d = closest_points(p, o.polytope)
        if float(d[0]) < best:
            best, where = float(d[0]), q[0]
    return best, where


def leg_violations(mission, scene, tol: float = 1e-6) -> list[tuple[int, float, str]]:
    """Legs of ``mission`` nearer an obstacle than ``clearance - tol``, by python-fcl: ``(leg, metres, name)``."""

    if not scene.obstacles:
        return []
    d = fcl_leg_distances(mission.polyline, [o.polytope for o in scene.obstacles])
    c = float(scene.vehicle.clearance)
    out = []
    for i, j in np.argwhere(d < c - tol).tolist():
        out.append((int(i), float(d[i, j]), scene.obstacles[j].name))
    return out
