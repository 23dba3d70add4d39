"""Surface samples: points on the faces of the target obstacles, each with a normal and an area.

Convex obstacles: each face plane (its coplanar surface triangles together)
gets a grid of cells at most ``resolution`` wide tiling the face's box in
the plane; the cell centres inside the face are samples, and the face's area is shared equally among
them, so the sample areas add up to the face area exactly. A face too small
for a grid point gets one sample at its centroid. Mesh obstacles
(``obstacle.mesh`` with ``vertices``, ``faces``): the same per triangle,
normals from the winding (flipped outward when the mesh is watertight and
wound inward).

Not targets: faces lying on ``ground`` (normal down, on the ground plane),
and samples inside or on another obstacle (a column's top under the canopy).
Coordinates are metres, local ENU.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spec import target_name

__all__ = ["SurfaceSamples", "sample_surfaces", "side_label", "target_surfaces"]

_ON_GROUND = 1e-6
_INSIDE_TOL = 1e-6


@dataclass(frozen=True, eq=False)
class SurfaceSamples:
    """Samples of the target surfaces.

    Attributes
    ----------
    points : (n, 3) float, metres, local ENU
    normals : (n, 3) float, unit, outward
    area : (n,) float, m^2 each sample stands for
    surface : (n,) int
        Index into ``labels`` of the surface (obstacle and side) of each sample.
    face : (n,) int
        Planar face of each sample, numbered over the scene (a convex face,
        or a mesh triangle).
    labels : tuple of str
        ``"<obstacle>:<side>"``, side one of east, west, north, south, top, bottom
        (the dominant axis of the outward normal).
    """

    points: np.ndarray
    normals: np.ndarray
    area: np.ndarray
    surface: np.ndarray
    labels: tuple
    face: np.ndarray

    def __len__(self) -> int:
        return len(self.points)

    @property
    def total_area(self) -> float:
        return float(self.area.sum())


def side_label(normal) -> str:
    """The compass side (or top / bottom) an outward normal faces.

    Examples
    --------
    >>> side_label([0.0, -1.0, 0.0]), side_label([0.1, 0.2, -0.9])
    ('south', 'bottom')
    """
    n = np.asarray(normal, float)
    k = int(np.argmax(np.abs(n)))
    return (("west", "east"), ("south", "north"), ("bottom", "top"))[k][int(n[k] > 0)]


def target_surfaces(obstacle):
    """``(vertices, triangles, groups, normals)`` of one obstacle's surface.

    ``groups`` gives each triangle's face index: coplanar triangles of a
    convex polytope share one, mesh triangles have their own. ``normals``
    are unit outward, one per triangle.
    """
    mesh = getattr(obstacle, "mesh", None)
    if mesh is not None:
        v = np.asarray(mesh.vertices, float)
        f = np.asarray(mesh.faces, int)
        n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        if getattr(mesh, "watertight", False):
            if np.einsum("ij,ij->", v[f[:, 0]], n) < 0:
                f, n = f[:, ::-1], -n  # wound inward: the signed volume is negative
        else:  # an open shell: both sides are surfaces
            f, n = np.vstack([f, f[:, ::-1]]), np.vstack([n, -n])
        n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
        return v, f, np.arange(len(f)), n
    p = obstacle.polytope
    v, f = p.vertices, p.triangles
    # Each triangle lies on one face plane of A x <= b: the row its vertices fit best.
    resid = np.abs(np.einsum("tki,fi->tfk", v[f], p.A) - p.b[None, :, None]).max(axis=2)
    groups = np.argmin(resid, axis=1)
    return v, f, groups, p.A[groups]


def _grid_in_face(tri: np.ndarray, normal: np.ndarray, res: float) -> np.ndarray:
    """Grid points of spacing ``res`` inside the union of triangles ``tri`` (t, 3, 3) on one plane."""
    u = tri[0, 1] - tri[0, 0]
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    origin = tri[0, 0]
    uv = np.stack([(tri - origin) @ u, (tri - origin) @ w], axis=-1)  # (t, 3, 2)
    lo, hi = uv.reshape(-1, 2).min(axis=0), uv.reshape(-1, 2).max(axis=0)
    # Cells of at most ``res`` tiling the face's box exactly; their centres inside the face are samples.
    nu = max(1, int(np.ceil((hi[0] - lo[0]) / res - 1e-9)))
    nw = max(1, int(np.ceil((hi[1] - lo[1]) / res - 1e-9)))
    gu = lo[0] + (np.arange(nu) + 0.5) * (hi[0] - lo[0]) / nu
    gw = lo[1] + (np.arange(nw) + 0.5) * (hi[1] - lo[1]) / nw
    g = np.stack(np.meshgrid(gu, gw, indexing="ij"), axis=-1).reshape(-1, 2)
    inside = np.zeros(len(g), bool)
    for a, b, c in uv:
        d = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1])
        if abs(d) < 1e-15:
            continue
        l1 = ((b[1] - c[1]) * (g[:, 0] - c[0]) + (c[0] - b[0]) * (g[:, 1] - c[1])) / d
        l2 = ((c[1] - a[1]) * (g[:, 0] - c[0]) + (a[0] - c[0]) * (g[:, 1] - c[1])) / d
        inside |= (l1 >= -1e-12) & (l2 >= -1e-12) & (1.0 - l1 - l2 >= -1e-12)
    g = g[inside]
    return origin + g[:, :1] * u + g[:, 1:] * w


def _obstacle_samples(obstacle, res: float, ground):
    v, f, groups, normals = target_surfaces(obstacle)
    tri = v[f]
    tri_area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    pts, nrm, area, side, face = [], [], [], [], []
    for g in np.unique(groups):
        members = np.flatnonzero((groups == g) & (tri_area > 0))
        if not len(members):
            continue
        n = normals[members[0]]
        t = tri[members]
        if ground is not None and n[2] < -0.999 and np.all(np.abs(t[..., 2] - ground) < _ON_GROUND):
            continue  # lies on the ground
        a = float(tri_area[members].sum())
        x = _grid_in_face(t, n, res) if a > 0.25 * res * res else np.zeros((0, 3))
        if not len(x):
            k = members[np.argmax(tri_area[members])]
            x = tri[k].mean(axis=0)[None]
        pts.append(x)
        nrm.append(np.repeat(n[None], len(x), axis=0))
        area.append(np.full(len(x), a / len(x)))
        side.append(np.full(len(x), side_label(n), dtype=object))
        face.append(np.full(len(x), len(face)))
    if not pts:
        return None
    return np.vstack(pts), np.vstack(nrm), np.concatenate(area), np.concatenate(side), np.concatenate(face)


def sample_surfaces(scene, spec) -> SurfaceSamples:
    """Samples of the surfaces of ``spec.targets`` at ``spec.resolution`` (see the module docstring)."""
    res = float(spec.resolution)
    wanted = set(spec.targets)

    pts, nrm, area, lab, faces = [], [], [], [], []
    seen_meshes: set = set()
    offset = 0
    for k, obs in enumerate(scene.obstacles):
        if target_name(obs) not in wanted:
            continue
        mesh = getattr(obs, "mesh", None)
        if mesh is not None:  # convex parts of one mesh share it: sample the triangles once
            if id(mesh) in seen_meshes:
                continue
            seen_meshes.add(id(mesh))
        got = _obstacle_samples(obs, res, scene.ground)
        if got is None:
            continue
        x, n, a, side, f = got
        keep = ~_inside_others(scene, k, x)
        faces.append(f[keep] + offset)
        offset += int(f.max()) + 1
        pts.append(x[keep])
        nrm.append(n[keep])
        area.append(a[keep])
        lab.extend(f"{target_name(obs)}:{s}" for s in side[keep])
    if not pts:
        z = np.zeros((0, 3))
        return SurfaceSamples(z, z.copy(), np.zeros(0), np.zeros(0, int), (), np.zeros(0, int))
    labels, surface = np.unique(np.array(lab, dtype=object), return_inverse=True)
    return SurfaceSamples(points=np.vstack(pts), normals=np.vstack(nrm), area=np.concatenate(area),
                          surface=surface.astype(int), labels=tuple(str(s) for s in labels),
                          face=np.concatenate(faces))


def _inside_others(scene, own: int, x: np.ndarray) -> np.ndarray:
    """Samples lying inside or on an obstacle other than ``own`` (its convex parts excluded)."""
    out = np.zeros(len(x), bool)
    own_mesh = getattr(scene.obstacles[own], "mesh", None)
    for j, o in enumerate(scene.obstacles):
        if j == own or (own_mesh is not None and getattr(o, "mesh", None) is own_mesh):
            continue
        p = o.polytope
        near = np.all((x >= p.lower - _INSIDE_TOL) & (x <= p.upper + _INSIDE_TOL), axis=1)
        if near.any():
            out[near] |= p.contains(x[near], tol=_INSIDE_TOL)
    return out
