"""The shipped mesh scenes: an arch bridge and a lattice tower, with their model files.

:func:`arch_bridge` and :func:`truss_tower` each return ``(scene, mesh)``:
a scene mapping whose one obstacle is a ``mesh`` naming a model file, and
that file's bytes (a binary STL for the bridge, an OBJ for the tower).
``python -m missionplan.examples`` writes both beside the other examples.
The models are built from closed pieces (boxes, an arch ring swept along
y) that may overlap, so each is a closed, outward mesh: a solid.

Coordinates are local ENU metres (x east, y north, z up).
"""

from __future__ import annotations

import numpy as np

__all__ = ["arch_bridge", "truss_tower", "box_mesh", "mesh_bytes"]

_ORIGIN = {"lat": 47.3769, "lon": 8.5417, "alt": 408.0}


def box_mesh(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (8, 3) and outward faces (12, 3) of the box lo-hi."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)])
    f = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                  [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
    return v, f


def _bar(a, b, width: float) -> tuple[np.ndarray, np.ndarray]:
    """A square bar ``width`` thick from point a to point b (a box turned onto the segment)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    L = float(np.linalg.norm(d))
    u = d / L
    side = np.cross(u, [0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.cross(u, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    up = np.cross(side, u)
    v, f = box_mesh([0.0, -width / 2, -width / 2], [L, width / 2, width / 2])
    return a + v @ np.array([u, side, up]), f


def _ring(cx: float, cz: float, r_in: float, r_out: float, a0: float, a1: float, y0: float, y1: float, n: int):
    """An arch ring in the x-z plane (angles a0..a1 in degrees from +x), swept from y0 to y1: closed, outward."""
    t = np.radians(np.linspace(a0, a1, n + 1))
    pts = []
    for r in (r_in, r_out):
        for y in (y0, y1):
            pts.append(np.c_[cx + r * np.cos(t), np.full(n + 1, y), cz + r * np.sin(t)])
    v = np.vstack(pts)  # blocks: inner-y0, inner-y1, outer-y0, outer-y1, each n + 1
    ii0, ii1, oo0, oo1 = (np.arange(n + 1) + k * (n + 1) for k in range(4))
    f = []
    for a, b in ((ii0, ii1), (oo1, oo0), (oo0, ii0), (ii1, oo1)):  # inner, outer, y0 side, y1 side
        for k in range(n):
            f += [[a[k], a[k + 1], b[k]], [b[k], a[k + 1], b[k + 1]]]
    for k in (0, n):  # end caps
        q = [ii0[k], oo0[k], oo1[k], ii1[k]]
        f += [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] if k == n else [[q[0], q[2], q[1]], [q[0], q[3], q[2]]]
    return v, np.array(f)


def _join(pieces) -> tuple[np.ndarray, np.ndarray]:
    vs, fs, n = [], [], 0
    for v, f in pieces:
        vs.append(v)
        fs.append(f + n)
        n += len(v)
    return np.vstack(vs), np.vstack(fs)


def _outward(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each closed piece's faces turned outward (trimesh decides per body)."""
    import trimesh  # heavy optional stack: only the mesh examples need it

    bodies = trimesh.Trimesh(v, f, process=False).split(only_watertight=False)
    out = []
    for b in bodies:
        if b.volume < 0:
            b.invert()
        out.append((np.asarray(b.vertices), np.asarray(b.faces)))
    return _join(out)


def mesh_bytes(v: np.ndarray, f: np.ndarray, file_type: str) -> bytes:
    """The mesh as a file: ``"stl"`` (binary) or ``"obj"``."""
    import trimesh  # heavy optional stack: only the mesh examples need it

    data = trimesh.Trimesh(v, f, process=False).export(file_type=file_type)
    return data if isinstance(data, bytes) else data.encode()


def _scene(name: str, start, speed_clearance, file: str, points, roadmap) -> dict:
    """A scene mapping around one mesh obstacle ``file`` named ``name``."""
    return {
        "missionplan": 1,
        "name": name,
        "origin": dict(_ORIGIN),
        "start": start,
        "ground": 0.0,
        "vehicle": {"max_speed": speed_clearance[0], "clearance": speed_clearance[1], "acceptance_radius": 0.3,
                    "hold_time": 1.0},
        "obstacles": [{"name": name, "mesh": {"file": file, "concavity": 0.05}}],
        "inspection_points": points,
        "planner": {"intermediate_points": roadmap[0], "edge_radius": roadmap[1], "global_intermediate_points": 600,
                    "global_edge_radius": 10.0, "seed": 0},
    }


def arch_bridge() -> tuple[dict, bytes]:
    """A 40 m deck on two piers and a stone arch between them (binary STL ``arch_bridge.stl``).

    Deck 40 x 6 x 1 m at z 8-9; piers 3 m wide at both ends; an arch ring
    (inner radius 26.5 m, 1.2 m thick, 5 m wide) springing from the piers
    near the ground, its crown under the deck. Inspection points: under the deck in the two
    spandrel gaps between arch and deck, inside the arch (under the ring),
    along the deck's sides and above it, and on the piers' outer faces.
    """
    deck = box_mesh([0.0, 0.0, 8.0], [40.0, 6.0, 9.0])
    piers = [box_mesh([0.2, 0.3, 0.0], [3.1, 5.7, 8.4]), box_mesh([36.9, 0.3, 0.0], [39.8, 5.7, 8.4])]
    cx, r_in, r_out = 20.0, 26.5, 27.7
    cz = 8.3 - r_out  # the crown's back just inside the deck
    ring = _ring(cx, cz, r_in, r_out, 48.0, 132.0, 0.5, 5.5, 28)  # its ends buried in the piers
    v, f = _outward(*_join([deck, *piers, ring]))
    points = []
    for x in (6.5, 33.5):  # spandrels: between the arch's back and the deck's underside
        points += [[x, 3.0, 6.3], [x, -1.2, 6.3], [x, 7.2, 6.3]]
    for x in (10.0, 20.0, 30.0):  # inside the arch, under the ring
        points += [[x, 3.0, 1.5 if x != 20.0 else 4.0]]
    for x in (5.0, 15.0, 25.0, 35.0):  # deck sides and top
        points += [[x, -1.2, 8.5], [x, 7.2, 8.5], [x, 3.0, 10.5]]
    points += [[-1.2, 3.0, 4.0], [41.2, 3.0, 4.0]]
    scene = _scene("arch-bridge", [20.0, -8.0, 0.0], (2.0, 0.6), "arch_bridge.stl", points, (1500, 3.0))
    return scene, mesh_bytes(v, f, "stl")


def truss_tower() -> tuple[dict, bytes]:
    """A 4 x 4 x 16 m lattice tower of 0.25 m bars (OBJ ``truss_tower.obj``).

    Four corner legs, a ring of horizontal bars every 4 m and one diagonal
    per 4 x 4 m panel (alternating), 36 bars. Inspection points: on the
    tower's axis between the rings (reached through the panels' triangular
    openings) and outside each face.
    """
    w, h, step, bar = 4.0, 16.0, 4.0, 0.25
    c = [(0.0, 0.0), (w, 0.0), (w, w), (0.0, w)]
    pieces = [_bar([x, y, 0.0], [x, y, h], bar) for x, y in c]
    for k in range(1, int(h / step) + 1):
        z = k * step
        for i in range(4):
            (x0, y0), (x1, y1) = c[i], c[(i + 1) % 4]
            pieces.append(_bar([x0, y0, z], [x1, y1, z], bar))
            lo, hi = (z - step, z) if (i + k) % 2 else (z, z - step)
            pieces.append(_bar([x0, y0, lo], [x1, y1, hi], bar))
    v, f = _outward(*_join(pieces))
    points = [[w / 2, w / 2, z] for z in (2.0, 6.0, 10.0, 14.0)]
    points += [[w / 2, -1.5, z] for z in (3.0, 11.0)] + [[w + 1.5, w / 2, 7.0], [-1.5, w / 2, 13.0]]
    scene = _scene("truss-tower", [2.0, -6.0, 0.0], (1.5, 0.5), "truss_tower.obj", points, (2500, 2.5))
    return scene, mesh_bytes(v, f, "obj")
