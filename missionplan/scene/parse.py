"""Reading a scene: YAML or a mapping -> a validated :class:`~missionplan.scene.Scene`.

Part of :mod:`missionplan.scene` (import from there). One reader per section;
the rules across sections are in :mod:`missionplan.scene.checks`; the typed
field readers (number, coordinate, ...) in :mod:`missionplan._scene_parse`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial import QhullError

from .. import _scene_parse as P
from ..errors import SceneError
from ..geometry import polytope as poly
from ..geometry.polytope import Polytope
from ..geometry.obstacles import ObstacleSet
from .._scene_mesh import check_mesh_clearance, mesh_obstacle
from ..coverage.spec import RESERVED_PREFIX, CoverageSpec, parse_coverage, parse_fov
from .checks import check_ceiling, check_clearance, check_ground, check_takeoff
from .model import LIMITS, VEHICLE_MAX, Camera, Geofence, Obstacle, Origin, PlannerParams, Scene, Vehicle, takeoff_height

__all__ = ["load_scene", "parse_scene"]


def load_scene(path, *, mesh_cache: bool = True) -> Scene:
    """Read and validate a scene YAML file; see :func:`parse_scene`.

    Parameters
    ----------
    path : str or os.PathLike
        The scene file. Its stem is the scene's name when the file gives none.
    mesh_cache : bool
        Use the decomposition cache of mesh obstacles (``build --no-cache``: False).

    Raises
    ------
    SceneError
        The file is missing, a folder, unreadable, not UTF-8, malformed YAML
        (with line and column), has a duplicate key, or breaks a rule of the
        format (the field path names the field, obstacle or point).
    """
    return parse_scene(P.read_yaml(path), source=str(path), mesh_cache=mesh_cache)


_TOP_KEYS = (
    "missionplan",
    "name",
    "origin",
    "start",
    "ground",
    "vehicle",
    "obstacles",
    "inspection_points",
    "planner",
    "camera",
    "geofence",
    "coverage",
)


def parse_scene(mapping, *, source: str = "<mapping>", mesh_cache: bool = True) -> Scene:
    """Validate a scene mapping against every rule of the format.

    Parameters
    ----------
    mapping : dict
        The scene as YAML reads it (see ``docs/scene-format.md``).
    source : str
        Where it came from, kept in :attr:`Scene.source`; a path's stem is the
        default name (``"scene"`` otherwise), and mesh files are found
        relative to its folder.
    mesh_cache : bool
        Use the decomposition cache of mesh obstacles.

    Returns
    -------
    Scene
        Frozen; its arrays are read-only.

    Raises
    ------
    SceneError
        The first rule broken, naming the field path and the value.

    Examples
    --------
    >>> s = parse_scene({"missionplan": 1, "start": [0, 0, 0],
    ...                  "obstacles": [{"box": {"min": [2, 2, 0], "max": [3, 3, 3]}}],
    ...                  "inspection_points": [[1, 1, 1], {"position": [4, 4, 2], "yaw": -90}]})
    >>> s.obstacles[0].name, s.point_names, s.yaw.tolist()
    ('obstacle-0', ('p0', 'p1'), [nan, 270.0])
    """
    top = P.mapping(mapping, "scene")
    P.check_keys(top, _TOP_KEYS, "")
    version = P.require(top, "missionplan", "")
    if isinstance(version, bool) or not isinstance(version, int) or version != 1:
        raise SceneError("missionplan", "must be 1 (the only scene format version)", version)
    raw_obstacles, raw_points = _sized_lists(top)
    kw = _sections(top, source)  # in the order of the format, so the first broken rule is the one reported
    start = P.coordinate(P.require(top, "start", ""), "start")
    # Without `ground`, the ground is the plane through `start`: the vehicle stands there, the simulator's
    # ground is there, so planner, check and simulator all keep waypoints `clearance` above it (D2).
    ground = P.number(top["ground"], "ground") if top.get("ground") is not None else float(start[2])
    points, yaw, point_names = _points(raw_points)
    _check_extent(start, ground, points, [])  # before any geometry is built on far coordinates
    obstacles, mesh_fields = _obstacles(raw_obstacles, source, mesh_cache)
    _check_extent(start, ground, points, obstacles)
    clearance = kw["vehicle"].clearance
    coverage = _coverage(top, kw["camera"], obstacles, clearance, point_names)
    _check_rules(obstacles, mesh_fields, start, points, ground, clearance, kw["geofence"])
    for array in (start, points, yaw):
        array.flags.writeable = False
    return Scene(start=start, ground=ground, obstacles=tuple(obstacles), points=points, yaw=yaw,
                 point_names=tuple(point_names), source=source, mesh_fields=tuple(mesh_fields), coverage=coverage, **kw)


def _sections(top: dict, source: str) -> dict:
    """name, vehicle, planner, camera, geofence and origin, read in this order."""
    return {
        "name": _name(top, source),
        "vehicle": _vehicle(top.get("vehicle")),
        "planner": _planner(top.get("planner")),
        "camera": _camera(top["camera"]) if top.get("camera") is not None else None,
        "geofence": _geofence(top["geofence"]) if top.get("geofence") is not None else None,
        "origin": _origin(top["origin"]) if top.get("origin") is not None else None,
    }


def _sized_lists(top: dict) -> tuple[list, list]:
    """The obstacle and point lists, sizes checked first: an absurd scene is refused before any work on it."""
    raw_obstacles = top.get("obstacles")
    raw_obstacles = [] if raw_obstacles is None else P.sized_list(raw_obstacles, "obstacles", limit=LIMITS["obstacles"])
    wants_coverage = "coverage" in top  # then the points may be left to the generated viewpoints
    raw_points = top.get("inspection_points") if wants_coverage else P.require(top, "inspection_points", "")
    raw_points = [] if raw_points is None else P.sized_list(raw_points, "inspection_points",
                                                            limit=LIMITS["inspection_points"])
    if not raw_points and not wants_coverage:
        raise SceneError("inspection_points", "must list at least one point (or give a coverage section)", raw_points)
    return raw_obstacles, raw_points


def _coverage(top: dict, camera, obstacles, clearance: float, point_names) -> CoverageSpec | None:
    """The ``coverage`` section; it needs ``camera``, and keeps the ``cov-`` names for its viewpoints."""
    if "coverage" not in top:
        return None
    if camera is None:
        raise SceneError("camera", "is required with coverage (hfov, vfov and the gimbal)")
    spec = parse_coverage(top["coverage"], obstacles, clearance)
    for i, name in enumerate(point_names):
        if name.startswith(RESERVED_PREFIX):
            raise SceneError(f"inspection_points[{i}].name", f"names starting {RESERVED_PREFIX!r} are kept for "
                             "generated viewpoints when the scene has a coverage section", name)
    return spec


def _name(top: dict, source: str) -> str:
    if "name" in top:
        return P.string(top["name"], "name")
    return Path(source).stem if source and not source.startswith("<") else "scene"


def _check_rules(obstacles, mesh_fields, start, points, ground, clearance, geofence) -> None:
    """The rules across sections (:mod:`missionplan.scene.checks`); mesh obstacles against their triangles."""
    check_ground(start, points, ground, clearance)
    top = start + np.array([0.0, 0.0, takeoff_height(start, ground, clearance)])
    check_mesh_clearance(mesh_fields, start, top, points, clearance)
    convex = [o for o in obstacles if o.mesh is None]
    convex_set = ObstacleSet.of([o.polytope for o in convex])
    check_clearance(convex, convex_set, start, points, clearance)
    check_takeoff(convex, convex_set, start, ground, clearance)
    if geofence is not None and geofence.max_altitude is not None:
        check_ceiling(start, points, ground, clearance, geofence.max_altitude)



# ----------------------------------------------------------------------------
# Sections
# ----------------------------------------------------------------------------


def _vehicle(raw) -> Vehicle:
    v = P.mapping(raw, "vehicle", optional=True)
    P.check_keys(v, ("max_speed", "clearance", "acceptance_radius", "hold_time", "max_flight_time", "max_items",
                     "autopilot", "model"), "vehicle")
    kw: dict = {}
    for key in ("max_speed", "clearance", "acceptance_radius"):
        if key in v:
            kw[key] = _bounded(P.number(v[key], f"vehicle.{key}", positive=True), key, v[key])
    if v.get("max_flight_time") is not None:  # null: unlimited, as when absent
        kw["max_flight_time"] = _bounded(P.number(v["max_flight_time"], "vehicle.max_flight_time", positive=True),
                                         "max_flight_time", v["max_flight_time"])
    if "hold_time" in v:
        kw["hold_time"] = _bounded(P.number(v["hold_time"], "vehicle.hold_time", nonnegative=True), "hold_time",
                                   v["hold_time"])
    if v.get("max_items") is not None:
        kw["max_items"] = P.integer(v["max_items"], "vehicle.max_items", minimum=4)
    if "autopilot" in v:
        kw["autopilot"] = P.choice(v["autopilot"], "vehicle.autopilot", ("px4", "ardupilot"))
    if "model" in v:
        kw["model"] = P.choice(v["model"], "vehicle.model", ("paper", "px4"))
    return Vehicle(**kw)


def _bounded(x: float, key: str, raw) -> float:
    if x > VEHICLE_MAX[key]:
        raise SceneError(f"vehicle.{key}", f"must be at most {VEHICLE_MAX[key]:g}", raw)
    return x


def _check_extent(start, ground, points, obstacles) -> None:
    """No coordinate farther than ``LIMITS["extent"]`` from local (0, 0, 0) on any axis."""
    limit = LIMITS["extent"]
    parts = [("start", start[None]), ("inspection_points", points)]
    parts += [(f"obstacles[{o.name}]", o.polytope.vertices) for o in obstacles]
    if ground is not None and abs(ground) > limit:
        raise SceneError("ground", f"is more than {limit:g} m from the origin (the scene extent limit)", ground)
    for path, x in parts:
        far = np.flatnonzero(np.abs(x).max(axis=1) > limit) if len(x) else []
        if len(far):
            i = int(far[0])
            where = f"{path}[{i}]" if path == "inspection_points" else path
            raise SceneError(where, f"is more than {limit:g} m from the origin on an axis (the scene extent limit)",
                             [float(f"{v:.6g}") for v in x[i]])


def _planner(raw) -> PlannerParams:
    p = P.mapping(raw, "planner", optional=True)
    P.check_keys(
        p,
        ("intermediate_points", "edge_radius", "global_intermediate_points", "global_edge_radius", "seed", "cost", "refine"),
        "planner",
    )
    kw: dict = {}
    for key in ("intermediate_points", "global_intermediate_points"):
        if key in p:
            kw[key] = P.integer(p[key], f"planner.{key}", minimum=1, maximum=LIMITS[key])
    for key in ("edge_radius", "global_edge_radius"):
        if key in p:
            kw[key] = P.number(p[key], f"planner.{key}", positive=True)
    if "seed" in p:
        kw["seed"] = P.integer(p["seed"], "planner.seed", minimum=0, maximum=2**63 - 1)
    if "cost" in p:
        kw["cost"] = P.choice(p["cost"], "planner.cost", ("distance", "time", "simulated"))
    if "refine" in p:
        kw["refine"] = P.boolean(p["refine"], "planner.refine")
    return PlannerParams(**kw)


def _camera(raw) -> Camera:
    c = P.mapping(raw, "camera")
    P.check_keys(c, ("trigger", "gimbal_pitch", "protocol", "hfov", "vfov"), "camera")
    kw: dict = {"hfov": parse_fov(c, "hfov", Camera.hfov), "vfov": parse_fov(c, "vfov", Camera.vfov)}
    if "trigger" in c:
        kw["trigger"] = P.boolean(c["trigger"], "camera.trigger")
    if "gimbal_pitch" in c and c["gimbal_pitch"] != "auto":
        if isinstance(c["gimbal_pitch"], str):
            raise SceneError("camera.gimbal_pitch", 'must be a number of degrees or "auto"', c["gimbal_pitch"])
        kw["gimbal_pitch"] = P.number(c["gimbal_pitch"], "camera.gimbal_pitch", lo=-90.0, hi=30.0)
    if "protocol" in c:
        kw["protocol"] = P.choice(c["protocol"], "camera.protocol", ("gimbal_manager", "mount"))
    return Camera(**kw)


def _geofence(raw) -> Geofence:
    g = P.mapping(raw, "geofence")
    P.check_keys(g, ("margin", "max_altitude"), "geofence")
    kw: dict = {}
    if "margin" in g:
        kw["margin"] = P.number(g["margin"], "geofence.margin", positive=True)
    if g.get("max_altitude") is not None:
        kw["max_altitude"] = P.number(g["max_altitude"], "geofence.max_altitude", positive=True)
    return Geofence(**kw)


def _origin(raw) -> Origin:
    o = P.mapping(raw, "origin")
    P.check_keys(o, ("lat", "lon", "alt"), "origin")
    lat = P.number(P.require(o, "lat", "origin"), "origin.lat", lo=-90.0, hi=90.0)
    lon = P.number(P.require(o, "lon", "origin"), "origin.lon", lo=-180.0, hi=180.0)
    alt = P.number(P.require(o, "alt", "origin"), "origin.alt")
    return Origin(lat=lat, lon=lon, alt=alt)


def _points(raw_points: list) -> tuple[np.ndarray, np.ndarray, list]:
    positions, yaws, names = [], [], []
    seen: dict[str, int] = {}
    for i, raw in enumerate(raw_points):
        path = f"inspection_points[{i}]"
        yaw = math.nan
        name = f"p{i}"
        if isinstance(raw, dict):
            P.check_keys(raw, ("position", "yaw", "name"), path)
            pos = P.coordinate(P.require(raw, "position", path), f"{path}.position")
            if "yaw" in raw:
                yaw = P.number(raw["yaw"], f"{path}.yaw") % 360.0
                yaw = 0.0 if yaw >= 360.0 else yaw  # -1e-20 % 360 rounds to 360
            if "name" in raw:
                name = P.string(raw["name"], f"{path}.name")
        elif isinstance(raw, (list, tuple)):
            pos = P.coordinate(raw, path)
        else:
            raise SceneError(path, "must be [x, y, z] or a mapping {position, yaw, name}", raw)
        if name in seen:
            raise SceneError(
                f"{path}.name" if isinstance(raw, dict) and "name" in raw else path,
                f"duplicate point name {name!r}, also inspection_points[{seen[name]}] "
                "(unnamed points are called p<index>)",
            )
        seen[name] = i
        positions.append(pos)
        yaws.append(yaw)
        names.append(name)
    return np.array(positions, float).reshape(-1, 3), np.array(yaws, float), names


_FORMS = ("box", "vertices", "halfspaces", "mesh")


def _obstacles(raw_obstacles: list, source: str, mesh_cache: bool) -> tuple[list[Obstacle], list]:
    out: list[Obstacle] = []
    meshes: list = []
    seen: dict[str, int] = {}
    for i, raw in enumerate(raw_obstacles):
        path = f"obstacles[{i}]"
        o = P.mapping(raw, path)
        if "name" in o:
            name = P.string(o["name"], f"{path}.name")
            if name in seen:
                raise SceneError(
                    f"{path}.name",
                    f"duplicate obstacle name {name!r}, also obstacles[{seen[name]}] "
                    "(unnamed obstacles are called obstacle-<index>)",
                )
            path = f"obstacles[{name}]"
        else:
            name = f"obstacle-{i}"
            if name in seen:
                raise SceneError(path, f"its default name {name!r} is taken by obstacles[{seen[name]}]")
        seen[name] = i
        P.check_keys(o, ("name", "zone") + _FORMS, path)
        forms = [k for k in _FORMS if k in o]
        if len(forms) != 1:
            raise SceneError(path, "needs exactly one of box, vertices, halfspaces, mesh", forms)
        form = forms[0]
        zone = P.string(o["zone"], f"{path}.zone") if o.get("zone") is not None else None
        if form == "mesh":
            f = mesh_obstacle(o["mesh"], name, f"{path}.mesh", source=source, cache=mesh_cache)
            meshes.append(f)
            out.extend(Obstacle(name=f"{name}#{k}", polytope=q, zone=zone, mesh=f.source)
                       for k, q in enumerate(f.decomposition.parts))
            continue
        polytope = _polytope(form, o[form], f"{path}.{form}")
        out.append(Obstacle(name=name, polytope=polytope, zone=zone))
    names = [o.name for o in out]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise SceneError("obstacles", f"obstacle name {dup!r} is given twice (a mesh's convex parts are named "
                                      "<name>#<k>)")
    return out, meshes


def _polytope(form: str, raw, path: str) -> Polytope:
    if form == "box":
        b = P.mapping(raw, path)
        P.check_keys(b, ("min", "max"), path)
        lo = P.coordinate(P.require(b, "min", path), f"{path}.min")
        hi = P.coordinate(P.require(b, "max", path), f"{path}.max")
        if not np.all(lo < hi):
            raise SceneError(f"{path}.min", "must be below max on every axis", {"min": b["min"], "max": b["max"]})
        return _wrap(path, poly.box, lo, hi)
    if form == "vertices":
        verts = P.coordinate_list(raw, path, limit=LIMITS["vertices"])
        if len(verts) < 4:
            raise SceneError(path, "needs at least 4 points spanning a volume", len(verts))
        return _wrap(path, poly.from_vertices, verts)
    h = P.mapping(raw, path)
    P.check_keys(h, ("A", "b"), path)
    rows = P.sized_list(P.require(h, "A", path), f"{path}.A", limit=LIMITS["halfspaces"])
    A = np.array([P.coordinate(r, f"{path}.A[{j}]", what="[a_x, a_y, a_z]") for j, r in enumerate(rows)]).reshape(-1, 3)
    b_raw = P.sized_list(P.require(h, "b", path), f"{path}.b", limit=LIMITS["halfspaces"])
    b = np.array([P.number(v, f"{path}.b[{j}]") for j, v in enumerate(b_raw)])
    if len(b) != len(A):
        raise SceneError(f"{path}.b", f"must have one entry per row of A ({len(A)})", len(b))
    if len(A) < 4:
        raise SceneError(f"{path}.A", "needs at least 4 rows to bound a volume", len(A))
    return _wrap(path, poly.from_halfspaces, A, b)


def _wrap(path: str, build, *args) -> Polytope:
    """Call a polytope constructor, turning its ValueError into a SceneError."""
    try:
        return build(*args)
    except (ValueError, QhullError) as exc:
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else "does not describe a convex volume"
        raise SceneError(path, text) from None


# ----------------------------------------------------------------------------
# Rules across sections
