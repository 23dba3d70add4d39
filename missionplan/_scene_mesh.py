"""The ``mesh`` obstacle form of the scene loader (private; see ``docs/scene-format.md``).

``obstacles[i].mesh`` names a model file (relative to the scene file's
folder) and how to place it. :func:`mesh_obstacle` reads it
(:func:`missionplan.geometry.mesh.load_mesh`), decomposes it
(:func:`missionplan.geometry.decompose.decompose`) and returns the pieces
the loader turns into obstacles: the original triangles and the convex
parts. :func:`check_mesh_clearance` validates ``start``, its take-off
column and the inspection points against the original triangles (inside a
solid, or nearer than ``clearance``), then against the parts: a point clear
of the mesh but not of its parts is one the decomposition is too coarse to
reach, and the message names ``concavity``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _scene_parse as P
from .errors import SceneError
from .geometry.decompose import decompose
from .geometry.mesh import load_mesh
from .geometry.polytope import point_distance
from .geometry.obstacles import ObstacleSet, points_clearance_ok
from .geometry.meshdist import triangle_index
from .geometry.obstacles import segments_clearance_ok

__all__ = ["MeshField", "mesh_obstacle", "check_mesh_clearance", "MESH_KEYS"]

MESH_KEYS = ("file", "scale", "translate", "rotate_z", "concavity")
#: CoACD's threshold range.
CONCAVITY = (0.01, 1.0)


@dataclass(frozen=True, eq=False)
class MeshField:
    """One parsed mesh obstacle: its triangles, its parts, and where it was given."""

    source: object  # MeshSource
    decomposition: object  # Decomposition
    concavity: float
    path: str  # the scene field, e.g. obstacles[arch].mesh


def _folder(source: str) -> Path:
    return Path(source).resolve().parent if source and not source.startswith("<") else Path.cwd()


def mesh_obstacle(raw, name: str, path: str, *, source: str, cache: bool = True) -> MeshField:
    """Parse ``obstacles[...].mesh``, read the file and decompose it.

    Raises
    ------
    SceneError
        A bad field, or a file :func:`~missionplan.geometry.mesh.load_mesh` refuses.
    """

    m = P.mapping(raw, path)
    P.check_keys(m, MESH_KEYS, path)
    file = P.string(P.require(m, "file", path), f"{path}.file")
    scale = P.number(m["scale"], f"{path}.scale", positive=True) if "scale" in m else 1.0
    move = P.coordinate(m["translate"], f"{path}.translate") if "translate" in m else np.zeros(3)
    turn = P.number(m["rotate_z"], f"{path}.rotate_z") if "rotate_z" in m else 0.0
    lo, hi = CONCAVITY
    concavity = P.number(m["concavity"], f"{path}.concavity", lo=lo, hi=hi) if "concavity" in m else 0.05
    target = Path(file)
    if not target.is_absolute():
        target = _folder(source) / target
    mesh = load_mesh(target, name=name, where=f"{path}.file", scale=scale, rotate_z=turn, translate=move)
    try:
        dec = decompose(mesh, concavity, cache=cache)
    except ValueError as exc:
        raise SceneError(f"{path}.file", f"{str(target)!r} cannot be decomposed: {exc}") from None
    return MeshField(source=mesh, decomposition=dec, concavity=concavity, path=path)


def _fmt(x) -> list:
    return [float(f"{v:.6g}") for v in x]


def _against_mesh(index, field: MeshField, label: str, x: np.ndarray, clearance: float) -> None:
    """Refuse the first point of ``x`` inside the solid or nearer than ``clearance`` to its triangles."""
    d = index.point_distances(x, exact_below=clearance + 0.05)
    ins = index.inside(x)
    bad = np.flatnonzero(ins | (d < clearance))
    if len(bad):
        i = int(bad[0])
        where = label if label == "start" else f"{label}[{i}]"
        name = field.source.name
        text = (f"is inside mesh obstacle {name!r} ({d[i]:.3g} m from its surface)" if ins[i]
                else f"is {d[i]:.3g} m from mesh obstacle {name!r}")
        raise SceneError(where, f"{text}, nearer than vehicle.clearance {clearance:g}", _fmt(x[i]))


def _against_parts(field: MeshField, label: str, x: np.ndarray, clearance: float) -> None:
    """Refuse the first point clear of the mesh but not of its convex parts (the decomposition is too coarse)."""

    parts = field.decomposition.parts
    ok = points_clearance_ok(ObstacleSet.of(list(parts)), x, clearance)
    bad = np.flatnonzero(~ok)
    if len(bad):
        i = int(bad[0])
        near = min(float(point_distance(x[i][None], q)[0]) for q in parts)
        where = label if label == "start" else f"{label}[{i}]"
        raise SceneError(
            f"{field.path}.concavity",
            f"{where} {_fmt(x[i])} is clear of mesh obstacle {field.source.name!r} but {near:.3g} m from its "
            f"convex parts, nearer than vehicle.clearance {clearance:g}: the decomposition is too coarse to reach "
            f"it; lower concavity (now {field.concavity:g})",
        )


def check_mesh_clearance(fields, start: np.ndarray, column_top: np.ndarray, points: np.ndarray,
                         clearance: float) -> None:
    """Validate ``start``, the take-off column start-``column_top`` and the points against each mesh.

    Raises
    ------
    SceneError
        Naming the point (``start``, ``inspection_points[i]``), the mesh
        obstacle and the distance; or ``...mesh.concavity`` when only the
        convex parts are in the way.
    """

    for f in fields:
        index = triangle_index(f.source)
        _against_mesh(index, f, "start", start[None], clearance)
        _against_mesh(index, f, "inspection_points", points, clearance)
        col = float(index.segment_distances(start[None], column_top[None], exact_below=clearance + 0.05)[0])
        if col < clearance:
            raise SceneError("start", f"the take-off and landing column up to z {column_top[2]:g} passes {col:.3g} m "
                                      f"from mesh obstacle {f.source.name!r}, nearer than vehicle.clearance "
                                      f"{clearance:g}", _fmt(start))
        _against_parts(f, "start", start[None], clearance)
        _against_parts(f, "inspection_points", points, clearance)
        if not segments_clearance_ok(ObstacleSet.of(list(f.decomposition.parts)), start[None], column_top[None],
                                     clearance)[0]:
            raise SceneError(f"{f.path}.concavity", f"the take-off column above start is clear of mesh obstacle "
                                                    f"{f.source.name!r} but not of its convex parts: lower concavity "
                                                    f"(now {f.concavity:g})")
