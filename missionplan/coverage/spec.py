"""The scene's ``coverage`` section and the camera's field of view, validated.

:func:`parse_coverage` is called by the scene loader; it returns a frozen
:class:`CoverageSpec` or raises :class:`~missionplan.errors.SceneError`
naming the field and the value. Angles are degrees, lengths metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _scene_parse as P
from ..errors import SceneError

__all__ = ["CoverageSpec", "parse_coverage", "target_name", "parse_fov", "MAX_SAMPLES", "DEFAULT_HFOV", "DEFAULT_VFOV",
           "surface_area", "RESERVED_PREFIX"]

#: Largest number of surface samples a scene may ask for (area / resolution^2).
MAX_SAMPLES = 400_000

#: Field of view when the camera section gives none, degrees.
DEFAULT_HFOV = 70.0
DEFAULT_VFOV = 52.0

#: Names of generated viewpoints: ``cov-<k>``; user points may not use the prefix.
RESERVED_PREFIX = "cov-"

_KEYS = ("targets", "distance", "max_incidence", "min_views", "goal", "resolution")


@dataclass(frozen=True)
class CoverageSpec:
    """What to photograph and how (the ``coverage`` scene section).

    Attributes
    ----------
    targets : tuple of str
        Names of the obstacles whose surfaces are inspected (all when the
        scene says ``all``).
    distance : (float, float)
        Metres from the camera to a surface point, ``min < max``, ``min >= clearance``.
    max_incidence : float
        Degrees between the viewing ray and the surface normal, in (0, 90).
    min_views : int
        Views each surface point needs.
    goal : float
        Fraction of the coverable area to cover, in (0, 1].
    resolution : float
        Metres between surface samples.
    """

    targets: tuple
    distance: tuple = (2.0, 4.0)
    max_incidence: float = 60.0
    min_views: int = 1
    goal: float = 0.99
    resolution: float = 0.25


def parse_fov(raw: dict, key: str, default: float) -> float:
    """``camera.hfov`` / ``camera.vfov``: degrees in the open interval (0, 180)."""
    if key not in raw:
        return default
    x = P.number(raw[key], f"camera.{key}")
    if not 0.0 < x < 180.0:
        raise SceneError(f"camera.{key}", "must be in (0, 180) degrees", raw[key])
    return x


def surface_area(obstacles) -> float:
    """Total surface area of the obstacles, m^2 (triangles of each polytope or mesh)."""
    total, seen = 0.0, set()
    for o in obstacles:
        mesh = getattr(o, "mesh", None)
        if mesh is not None:
            if id(mesh) in seen:  # the convex parts of one mesh share it
                continue
            seen.add(id(mesh))
            v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, int)
        else:
            v, f = o.polytope.vertices, o.polytope.triangles
        t = v[f]
        total += 0.5 * float(np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())
    return total


def target_name(obstacle) -> str:
    """The name ``coverage.targets`` knows an obstacle by: a mesh's own name for each of its convex parts."""
    mesh = getattr(obstacle, "mesh", None)
    return obstacle.name if mesh is None else str(getattr(mesh, "name", obstacle.name))


def parse_coverage(raw, obstacles, clearance: float) -> CoverageSpec:
    """Validate the ``coverage`` mapping against the scene's obstacles and clearance.

    Raises
    ------
    SceneError
        ``coverage.distance`` not an increasing pair or its minimum below
        ``vehicle.clearance``; ``max_incidence`` outside (0, 90); ``goal``
        outside (0, 1]; ``min_views`` below 1; ``targets`` naming no
        obstacle; ``resolution`` so fine that the samples would exceed
        :data:`MAX_SAMPLES`.
    """
    c = P.mapping(raw, "coverage", optional=True)
    P.check_keys(c, _KEYS, "coverage")
    names = list(dict.fromkeys(target_name(o) for o in obstacles))
    targets = _targets(c.get("targets", "all"), names)
    kw: dict = {"targets": targets}
    if "distance" in c:
        kw["distance"] = _distance(c["distance"], clearance)
    elif clearance > CoverageSpec.distance[0]:
        raise SceneError("coverage.distance", f"the default minimum {CoverageSpec.distance[0]:g} m is below "
                         f"vehicle.clearance {clearance:g}; give coverage.distance")
    if "max_incidence" in c:
        x = P.number(c["max_incidence"], "coverage.max_incidence")
        if not 0.0 < x < 90.0:
            raise SceneError("coverage.max_incidence", "must be in (0, 90) degrees", c["max_incidence"])
        kw["max_incidence"] = x
    if "min_views" in c:
        kw["min_views"] = P.integer(c["min_views"], "coverage.min_views", minimum=1, maximum=16)
    if "goal" in c:
        x = P.number(c["goal"], "coverage.goal")
        if not 0.0 < x <= 1.0:
            raise SceneError("coverage.goal", "must be in (0, 1]", c["goal"])
        kw["goal"] = x
    if "resolution" in c:
        kw["resolution"] = P.number(c["resolution"], "coverage.resolution", positive=True)
    spec = CoverageSpec(**kw)
    chosen = [o for o in obstacles if target_name(o) in set(targets)]
    estimate = surface_area(chosen) / spec.resolution**2
    if estimate > MAX_SAMPLES:
        raise SceneError("coverage.resolution", f"gives about {math.ceil(estimate)} surface samples, more than the "
                         f"limit {MAX_SAMPLES}", spec.resolution)
    return spec


def _targets(raw, names: list) -> tuple:
    if raw == "all":
        if not names:
            raise SceneError("coverage.targets", "names no obstacle (the scene has none)", raw)
        return tuple(names)
    if isinstance(raw, str):
        raw = [raw]
    items = P.sized_list(raw, "coverage.targets", limit=None, what='list of obstacle names or "all"')
    if not items:
        raise SceneError("coverage.targets", "names no obstacle", raw)
    known = set(names)
    for i, t in enumerate(items):
        P.string(t, f"coverage.targets[{i}]")
        if t not in known:
            raise SceneError(f"coverage.targets[{i}]", "names no obstacle", t)
    return tuple(dict.fromkeys(items))


def _distance(raw, clearance: float) -> tuple:
    if not isinstance(raw, (list, tuple)) or len(raw) != 2:
        raise SceneError("coverage.distance", "must be a pair [min, max] of metres", raw)
    lo = P.number(raw[0], "coverage.distance")
    hi = P.number(raw[1], "coverage.distance")
    if not lo < hi:
        raise SceneError("coverage.distance", "must be an increasing pair [min, max]", raw)
    if lo < clearance:
        raise SceneError("coverage.distance", f"minimum is below vehicle.clearance {clearance:g}", raw)
    return (lo, hi)
