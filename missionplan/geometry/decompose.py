"""Convex parts of a mesh obstacle: CoACD, a containment proof, and a cache.

:func:`decompose` splits a :class:`~missionplan.geometry.mesh.MeshSource`
into convex parts with CoACD (``coacd.run_coacd``; its ``threshold`` is the
scene's ``concavity``, its ``seed`` fixed, so the parts are deterministic).
The planner sees those parts exactly as it sees convex obstacles. A closed
mesh is first split into its connected bodies: a convex body (its volume
equals its hull's) is one part as it is, and only the others go to CoACD.

An open mesh (a thin shell) does not go to CoACD: see
:mod:`missionplan.geometry.shell`.

Safety does not rest on CoACD. Its parts can sit a little inside the true
surface, so they are **enlarged until their union provably contains every
original triangle**: a triangle lies inside the convex set
``{x : A x <= b + delta}`` (unit rows) as soon as its three corners do, so
for each triangle the smallest ``delta`` over the parts that would hold it
whole is exact. Triangles no single part holds within
:data:`TARGET` (those a cut plane crosses) are split into four, again and
again up to :data:`MAX_DEPTH` levels; the largest ``delta`` over the final
pieces, plus :data:`SLACK`, pushes every face plane of every part out. All
in numpy over all pieces at once. (The union then contains the surface;
a path from outside cannot reach the inside of a solid without crossing it.)

Results are cached by content: sha256 of the mesh arrays, the settings, the
CoACD version and :data:`VERSION`, under ``$XDG_CACHE_HOME/missionplan/mesh``
(``~/.cache/missionplan/mesh`` without it). A cached result holds the
enlarged parts' arrays themselves, so a cached build gives the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import HalfspaceIntersection, QhullError

from .polytope import Polytope, from_vertices
from .shell import shell_parts

__all__ = ["Decomposition", "decompose", "cache_folder", "containment_margin", "enlarge", "VERSION",
           "TARGET", "MAX_DEPTH", "SLACK", "REMESH_FACES"]

#: Bump when the decomposition or the proof changes (old cache entries are then ignored).
VERSION = 3
#: Metres of enlargement accepted without splitting a triangle further.
TARGET = 0.01
#: Most times a triangle is split into four by the containment proof.
MAX_DEPTH = 10
#: Metres added to the proven enlargement (rounding of the re-hulled parts).
SLACK = 1e-6
#: A closed body with more faces than this is remeshed by CoACD first (``preprocess_mode="on"``):
#: its time then depends on the remesh resolution, not on the face count (on this machine a
#: clean 50,000-face mesh took minutes with the remesh off); smaller bodies are used as they are.
REMESH_FACES = 5000
#: CoACD settings beside ``threshold`` (fixed: they are part of the cache key).
COACD_SETTINGS = {"max_convex_hull": -1, "resolution": 2000, "mcts_nodes": 20, "mcts_iterations": 150,
                  "mcts_max_depth": 3, "max_ch_vertex": 256, "seed": 0}
#: The search settings for a remeshed body (above :data:`REMESH_FACES`): a shallower, shorter tree
#: search on fewer Hausdorff samples. On a 50,000-face torus (one run, this machine): CoACD 23.6 s
#: and 11 parts, against 56.0 s with :data:`COACD_SETTINGS`; load with the containment proof 46.7 s.
#: Safety does not depend on it: the parts
#: are enlarged until they provably hold every triangle, whatever CoACD returns.
REMESH_SETTINGS = dict(COACD_SETTINGS, resolution=1000, mcts_nodes=10, mcts_iterations=60, mcts_max_depth=2)


@dataclass(frozen=True, eq=False)
class Decomposition:
    """Convex parts of one mesh, enlarged to contain it.

    Attributes
    ----------
    parts : tuple of Polytope
        Metres, local ENU; their union contains every triangle of the mesh.
    margin : float
        Metres every face plane of CoACD's parts was pushed out.
    seconds : float
        Time CoACD and the proof took when the parts were made (also when
        read back from the cache).
    cached : bool
        Read from the cache this time.
    """

    parts: tuple
    margin: float
    seconds: float
    cached: bool


def cache_folder() -> Path:
    """``$XDG_CACHE_HOME/missionplan/mesh``, or ``~/.cache/missionplan/mesh``."""
    base = os.environ.get("XDG_CACHE_HOME") or ""
    root = Path(base) if base and os.path.isabs(base) else Path.home() / ".cache"
    return root / "missionplan" / "mesh"


def _key(mesh, concavity: float, preprocess: str) -> str:
    import coacd  # heavy optional stack: only scenes with mesh obstacles need it

    settings = dict(COACD_SETTINGS, threshold=concavity, preprocess=preprocess, remesh=REMESH_FACES,
                    remesh_settings=REMESH_SETTINGS,
                    coacd=getattr(coacd, "__version__", "?"), version=VERSION, target=TARGET, depth=MAX_DEPTH)
    text = mesh.digest + json.dumps(settings, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _run_coacd(mesh, concavity: float, preprocess: str) -> list:
    """CoACD's convex hulls, as vertex arrays."""
    import coacd  # heavy optional stack: only scenes with mesh obstacles need it

    coacd.set_log_level("error")
    m = coacd.Mesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32))
    kw = dict(REMESH_SETTINGS if preprocess == "on" else COACD_SETTINGS)
    kw["preprocess_mode"] = preprocess
    hulls = coacd.run_coacd(m, threshold=concavity, **kw)
    return [np.asarray(v, float) for v, _ in hulls]


def _violation(points: np.ndarray, parts) -> np.ndarray:
    """(p, k) largest ``A x - b`` of each point over each part's rows (unit rows: metres outside)."""
    A = np.concatenate([q.A for q in parts])
    b = np.concatenate([q.b for q in parts])
    starts = np.cumsum([0] + [len(q.b) for q in parts[:-1]])
    out = np.empty((len(points), len(parts)))
    step = max(1, 4_000_000 // max(len(b), 1))
    for i in range(0, len(points), step):
        s = points[i : i + step] @ A.T - b
        out[i : i + step] = np.maximum.reduceat(s, starts, axis=1)
    return out


def _split(tri: np.ndarray) -> np.ndarray:
    """Each triangle (k, 3, 3) into its four midpoint triangles (4k, 3, 3)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
    return np.concatenate([np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])


def containment_margin(triangles: np.ndarray, parts) -> float:
    """Smallest push-out (metres) of every part's face planes that makes their union hold every triangle.

    Exact for the pieces it ends with (see the module docstring): each
    triangle, or piece of one, lies whole inside one part pushed out by the
    returned margin.
    """
    pieces = np.asarray(triangles, float)
    worst = 0.0
    for depth in range(MAX_DEPTH + 1):
        if not len(pieces):
            break
        v = _violation(pieces.reshape(-1, 3), parts).reshape(len(pieces), 3, len(parts))
        need = v.max(axis=1).min(axis=1)  # per piece: the part that holds it with the least push-out
        open_ = need > TARGET
        if depth == MAX_DEPTH or not open_.any():
            worst = max(worst, float(need.max(initial=0.0)))
            break
        worst = max(worst, float(need[~open_].max(initial=0.0)))
        pieces = _split(pieces[open_])
    return max(worst, 0.0)


def enlarge(part: Polytope, margin: float) -> Polytope:
    """``part`` with every face plane pushed out by ``margin`` metres."""
    centre = part.vertices.mean(axis=0)
    hs = HalfspaceIntersection(np.c_[part.A, -(part.b + margin)], centre)
    return from_vertices(hs.intersections)


def _bodies(mesh) -> list:
    """The closed mesh's connected bodies as ``(vertices, faces, convex)``."""
    import trimesh  # heavy optional stack: only scenes with mesh obstacles need it

    out = []
    for b in trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).split(only_watertight=False):
        v, f = np.asarray(b.vertices, float), np.asarray(b.faces, np.int64)
        try:
            hull = from_vertices(v)
            vol = abs(float(b.volume))
            convex = abs(_hull_volume(hull) - vol) <= 1e-6 * max(vol, 1e-12)
        except (ValueError, QhullError):
            convex = False
        out.append((v, f, convex))
    return out


def _hull_volume(p: Polytope) -> float:
    t = p.vertices[p.triangles]
    c = p.vertices.mean(axis=0)
    return float(abs(np.einsum("ti,ti->t", t[:, 0] - c, np.cross(t[:, 1] - c, t[:, 2] - c))).sum() / 6.0)


def _make(mesh, concavity: float, preprocess: str) -> tuple[tuple, float]:
    """Parts (CoACD's, or a shell's slabs), enlarged by the proven margin."""
    if not mesh.watertight:

        hulls = shell_parts(mesh)
    else:
        hulls = _closed_parts(mesh, concavity, preprocess)
    if not hulls:
        raise ValueError("CoACD gave no part with volume")
    margin = containment_margin(mesh.triangles, hulls) + SLACK
    return tuple(enlarge(h, margin) for h in hulls), margin


def _closed_parts(mesh, concavity: float, preprocess: str) -> list:
    """CoACD's parts of each non-convex body; a convex body is its own part."""
    from types import SimpleNamespace

    hulls = []
    for v, f, convex in _bodies(mesh):
        mode = "on" if len(f) > REMESH_FACES else preprocess
        vertex_sets = [v] if convex else _run_coacd(SimpleNamespace(vertices=v, faces=f), concavity, mode)
        for pts in vertex_sets:
            try:
                hulls.append(from_vertices(pts))
            except (ValueError, QhullError):
                continue  # a flat sliver: the proof covers its triangles with the other parts
    return hulls


_FIELDS = ("A", "b", "vertices", "edges", "triangles")


def _save(path: Path, parts, margin: float, seconds: float) -> None:
    arrays = {"margin": np.array(margin), "seconds": np.array(seconds)}
    for f in _FIELDS:
        rows = [getattr(p, f) for p in parts]
        arrays[f] = np.concatenate(rows)
        arrays[f + "_n"] = np.array([len(r) for r in rows])
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".part.", suffix=".npz", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    except OSError:
        return  # an unwritable cache only costs time


def _load(path: Path):
    try:
        with np.load(path) as z:
            cut = {f: np.split(z[f], np.cumsum(z[f + "_n"])[:-1]) for f in _FIELDS}
            parts = tuple(Polytope(**{f: cut[f][i] for f in _FIELDS}) for i in range(len(z["b_n"])))
            return parts, float(z["margin"]), float(z["seconds"])
    except (OSError, KeyError, ValueError):
        return None


def decompose(mesh, concavity: float = 0.05, *, cache: bool = True) -> Decomposition:
    """Convex parts of ``mesh`` whose union contains it (see the module docstring).

    Parameters
    ----------
    mesh : MeshSource
    concavity : float
        CoACD's ``threshold``: the largest concavity a part may keep (smaller
        gives more, tighter parts and keeps narrow concave places reachable).
    cache : bool
        Read and write the cache (``build --no-cache`` passes False).

    Raises
    ------
    ValueError
        CoACD gave no part with volume.
    """
    preprocess = "off" if mesh.watertight else "shell"  # an open mesh: its flat patches (geometry/shell.py)
    path = cache_folder() / f"{_key(mesh, concavity, preprocess)}.npz"
    if cache and path.is_file():
        hit = _load(path)
        if hit is not None:
            return Decomposition(parts=hit[0], margin=hit[1], seconds=hit[2], cached=True)
    t0 = time.perf_counter()
    parts, margin = _make(mesh, concavity, preprocess)
    seconds = time.perf_counter() - t0
    if cache:
        _save(path, parts, margin, seconds)
    return Decomposition(parts=parts, margin=margin, seconds=seconds, cached=False)
