"""Mesh obstacles: the original triangles of a 3-D model, loaded and validated.

A scene obstacle may be a triangle mesh file (STL ASCII or binary, OBJ, PLY,
OFF, GLB/glTF), read with trimesh. :func:`load_mesh` turns it into a frozen
:class:`MeshSource` in scene metres (local ENU): ``vertices (n, 3)``,
``faces (m, 3)`` and whether it is ``watertight``. Those triangles are the
truth every safety check measures against (:mod:`missionplan.verify.mesh`);
the convex parts the planner sees come from
:mod:`missionplan.geometry.decompose`.

How a mesh is read, and why:

* ``trimesh.load(..., force="mesh", process=False)``: a multi-object file
  (an OBJ with two objects, a GLB scene) becomes one mesh; ``process=False``
  so that a face with a NaN vertex is refused rather than silently dropped.
  Vertices are merged afterwards (STL repeats them per face).
* STL stores float32 by definition: both STL encodings are rounded to
  float32, so an ASCII and a binary STL of one shape give the same mesh.
* A closed (watertight) mesh is a solid: its inside is obstacle (its winding
  is made consistent and outward). An open mesh, as photogrammetry gives, is
  a **thin shell**: no inside, clearance is measured from its surface. We do
  not repair holes: a filled hole is geometry nobody measured, and a shell
  keeps every measured triangle at ``clearance``.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SceneError

__all__ = ["MeshSource", "load_mesh", "MAX_FACES", "MAX_EXTENT", "MIN_EXTENT", "FORMATS"]

#: Most faces a mesh obstacle may have (decimate larger models first).
MAX_FACES = 200_000
#: A mesh larger than this (metres, largest bounding-box side) suggests wrong units.
MAX_EXTENT = 10_000.0
#: A mesh smaller than this (metres, largest bounding-box side) suggests wrong units.
MIN_EXTENT = 0.01
#: File suffixes read, and trimesh's name for each.
FORMATS = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".off": "off", ".glb": "glb", ".gltf": "gltf"}

_DECIMATE = ("decimate it first (e.g. trimesh's simplify_quadric_decimation, or MeshLab's "
             "Quadric Edge Collapse Decimation)")


@dataclass(frozen=True, eq=False)
class MeshSource:
    """The original triangles of one mesh obstacle, metres, local ENU (read-only arrays).

    Attributes
    ----------
    name : str
        The obstacle's name in the scene.
    file : str
        The model file it was read from.
    vertices : (n, 3) float
        After ``scale``, ``rotate_z`` and ``translate``.
    faces : (m, 3) int
        Vertex indices of each triangle; outward (counter-clockwise seen from
        outside) when ``watertight``.
    watertight : bool
        Closed: every edge is shared by exactly two faces. A watertight mesh
        is a solid; an open one is a thin shell.
    digest : str
        sha256 of the vertices and faces (the decomposition cache key's base).
    """

    name: str
    file: str
    vertices: np.ndarray
    faces: np.ndarray
    watertight: bool
    digest: str

    @property
    def handling(self) -> str:
        """``"solid"`` for a closed mesh, ``"thin shell"`` for an open one."""
        return "solid" if self.watertight else "thin shell"

    @property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3) corner coordinates of every face."""
        return self.vertices[self.faces]


def _read(path: Path, where: str):
    """trimesh's mesh of ``path`` (unprocessed), or a SceneError naming ``where`` and the file."""
    import trimesh  # heavy optional stack: only scenes with mesh obstacles pay for it

    if not path.exists():
        raise SceneError(where, f"no such file {str(path)!r}")
    if path.is_dir():
        raise SceneError(where, f"{str(path)!r} is a folder, not a mesh file")
    kind = FORMATS.get(path.suffix.lower())
    if kind is None:
        raise SceneError(where, f"{str(path)!r}: unknown mesh format {path.suffix or '(no suffix)'!r}; "
                                f"use one of {', '.join(FORMATS)}")
    try:
        if path.stat().st_size == 0:
            raise SceneError(where, f"{str(path)!r} is empty")
        with open(path, "rb") as fh:
            return trimesh.load(fh, file_type=kind, force="mesh", process=False)
    except SceneError:
        raise
    except PermissionError:
        raise SceneError(where, f"{str(path)!r} cannot be read (permission denied)") from None
    except Exception as exc:  # noqa: BLE001 - a third-party parser fails in many ways on a bad file
        text = str(exc).strip().splitlines()[0][:120] if str(exc).strip() else type(exc).__name__
        raise SceneError(where, f"{str(path)!r} is not a readable {kind.upper()} mesh ({text})") from None


def _arrays(raw, path: Path, where: str) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(getattr(raw, "vertices", np.zeros((0, 3))), float).reshape(-1, 3)
    f = np.asarray(getattr(raw, "faces", np.zeros((0, 3))), np.int64).reshape(-1, 3) if len(
        getattr(raw, "faces", ())) else np.zeros((0, 3), np.int64)
    if len(f) == 0:
        raise SceneError(where, f"{str(path)!r} has no faces (an empty, garbage or point-only file)")
    if len(f) > MAX_FACES:
        raise SceneError(where, f"{str(path)!r} has {len(f)} faces, more than the limit {MAX_FACES}; {_DECIMATE}")
    if not np.isfinite(v).all():
        bad = int(np.flatnonzero(~np.isfinite(v).all(axis=1))[0])
        raise SceneError(where, f"{str(path)!r}: vertex {bad} is not finite (NaN or infinity)")
    if f.min() < 0 or f.max() >= len(v):
        raise SceneError(where, f"{str(path)!r}: a face refers to a vertex that does not exist")
    if path.suffix.lower() == ".stl":
        v = v.astype(np.float32).astype(float)
    return v, f


def _place(v: np.ndarray, scale: float, rotate_z: float, translate) -> np.ndarray:
    """Model units to scene metres: scale, then turn about +z (degrees, CCW), then translate."""
    t = math.radians(rotate_z)
    c, s = math.cos(t), math.sin(t)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    out = (v * scale) @ R.T if rotate_z else v * scale
    return out + np.asarray(translate, float)


def load_mesh(path, *, name: str, where: str, scale: float = 1.0, rotate_z: float = 0.0,
              translate=(0.0, 0.0, 0.0)) -> MeshSource:
    """Read and validate a mesh file as a :class:`MeshSource`.

    Parameters
    ----------
    path : str or os.PathLike
        The model file.
    name : str
        The obstacle's name.
    where : str
        The scene field, for messages (``obstacles[arch].mesh.file``).
    scale, rotate_z, translate
        Model units to metres; degrees counter-clockwise about +z; metres.

    Raises
    ------
    SceneError
        Missing file, a folder, an unknown suffix, an empty or unreadable
        file, no faces, a non-finite vertex, more than :data:`MAX_FACES`
        faces, or an extent outside [:data:`MIN_EXTENT`, :data:`MAX_EXTENT`].
    """
    import trimesh  # heavy optional stack: only scenes with mesh obstacles pay for it

    path = Path(path)
    v, f = _arrays(_read(path, where), path, where)
    v = _place(v, scale, rotate_z, translate)
    m = trimesh.Trimesh(v, f, process=True, validate=False)  # merges repeated vertices
    extent = float((m.vertices.max(axis=0) - m.vertices.min(axis=0)).max())
    scale_field = where.rsplit(".", 1)[0] + ".scale"
    if extent > MAX_EXTENT:
        raise SceneError(where, f"{str(path)!r} is {extent:.4g} m across, larger than {MAX_EXTENT:g} m: wrong units? "
                                f"set {scale_field} (0.001 for millimetres)")
    if extent < MIN_EXTENT:
        raise SceneError(where, f"{str(path)!r} is {extent:.3g} m across, smaller than {MIN_EXTENT:g} m: wrong units? "
                                f"set {scale_field} (1000 for kilometres)")
    closed = bool(m.is_watertight)
    if closed:
        trimesh.repair.fix_winding(m)
        if m.volume < 0:
            m.invert()
    vertices = np.ascontiguousarray(m.vertices, float)
    faces = np.ascontiguousarray(m.faces, np.int64)
    digest = hashlib.sha256(vertices.tobytes() + faces.tobytes() + bytes([closed])).hexdigest()
    vertices.flags.writeable = False
    faces.flags.writeable = False
    return MeshSource(name=name, file=str(path), vertices=vertices, faces=faces, watertight=closed, digest=digest)
