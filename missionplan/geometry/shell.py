"""Convex parts of an open mesh (a thin shell): its flat convex patches, as thin slabs.

CoACD needs a closed, manifold input; its remeshing of an open mesh into one
is slow (minutes for a few faces on this machine) and thickens the shell.
An open mesh is instead covered exactly: its faces are grouped into
connected patches lying in one plane; a patch that is convex (its area
equals its convex hull's) becomes one slab, the hull pushed
:data:`THICKNESS` metres out on both sides of the plane; the faces of a
non-convex patch become one slab each, so no opening in a wall is filled.
A curved open mesh thus gives one part per face: :data:`MAX_PARTS` bounds
that (close the mesh, or decimate it).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .polytope import from_vertices

__all__ = ["shell_parts", "THICKNESS", "MAX_PARTS"]

#: Metres each slab extends on both sides of its patch's plane.
THICKNESS = 1e-3
#: Most parts a thin shell may decompose into.
MAX_PARTS = 5000


def _patches(v: np.ndarray, f: np.ndarray, normals: np.ndarray) -> list:
    """Connected groups of faces sharing one plane (normal within 1e-9, offset within 1e-9 m)."""
    import trimesh  # heavy optional stack: only scenes with mesh obstacles need it

    m = trimesh.Trimesh(v, f, process=False)
    pairs = m.face_adjacency
    same = (np.abs(normals[pairs[:, 0]] - normals[pairs[:, 1]]).max(axis=1) < 1e-9)
    off = np.einsum("ij,ij->i", normals, v[f[:, 0]])
    same &= np.abs(off[pairs[:, 0]] - off[pairs[:, 1]]) < 1e-9
    groups = trimesh.graph.connected_components(pairs[same], nodes=np.arange(len(f)), min_len=1)
    return sorted((np.sort(g) for g in groups), key=lambda g: int(g[0]))


def _is_convex(v: np.ndarray, f: np.ndarray, n: np.ndarray, areas: np.ndarray) -> bool:
    """Whether a planar patch is convex: its area equals its 2-D hull's."""
    if len(f) == 1:
        return True
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(n, u)
    pts = v[np.unique(f)]
    try:
        hull = ConvexHull(np.c_[pts @ u, pts @ w])
    except QhullError:
        return False
    return abs(hull.volume - areas.sum()) <= 1e-9 * max(hull.volume, 1e-12)


def shell_parts(mesh) -> list:
    """Thin convex slabs whose union holds every face of the open ``mesh``.

    Raises
    ------
    ValueError
        More than :data:`MAX_PARTS` parts would be needed.
    """
    v = np.asarray(mesh.vertices, float)
    f = np.asarray(mesh.faces, np.int64)
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    areas = np.linalg.norm(cross, axis=1) / 2
    ok = areas > 1e-12
    normals = np.zeros_like(cross)
    normals[ok] = cross[ok] / (2 * areas[ok, None])
    pieces = []
    for g in _patches(v, f, normals):
        g = g[ok[g]]  # a zero-area face lies on its neighbours' edges, which hold it
        if not len(g):
            continue
        n = normals[g[0]]
        pieces += [g] if _is_convex(v, f[g], n, areas[g]) else [g[k : k + 1] for k in range(len(g))]
        if len(pieces) > MAX_PARTS:
            raise ValueError(f"an open mesh this curved needs more than {MAX_PARTS} parts; close it or decimate it")
    out = []
    for g in pieces:
        pts = v[np.unique(f[g])]
        n = normals[g[0]]
        out.append(from_vertices(np.vstack([pts + THICKNESS * n, pts - THICKNESS * n])))
    return out
