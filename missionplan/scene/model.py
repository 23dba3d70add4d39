"""The scene's values: :class:`Scene` and its sections, the size limits.

Part of :mod:`missionplan.scene` (import from there).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..coverage.spec import DEFAULT_HFOV, DEFAULT_VFOV, CoverageSpec
from ..geometry.mesh import MeshSource
from ..geometry.geodesy import EXTENT_LIMIT
from ..geometry.polytope import Polytope
from ..geometry.obstacles import ObstacleSet

__all__ = ["Origin", "Vehicle", "PlannerParams", "Camera", "Geofence", "Obstacle", "Scene", "LIMITS", "VEHICLE_MAX",
           "takeoff_height"]

#: Sizes refused up front (absurd inputs are never attempted). ``extent``: metres from local
#: (0, 0, 0) that no coordinate (start, ground, point, obstacle vertex) may exceed on any axis; beyond
#: it the local tangent frame is no longer the mission's (the landing check of a scene 5,000 km out
#: misses by 27 km) and float spacing grows past a millimetre.
LIMITS = {
    "intermediate_points": 200_000,
    "global_intermediate_points": 200_000,
    "obstacles": 20_000,
    "inspection_points": 200_000,  # issue 12: fields of thousands of pylons (57,600 points planned in the benchmark)
    "vertices": 10_000,
    "halfspaces": 10_000,
    "extent": EXTENT_LIMIT,
}
#: Largest values of the vehicle's numbers (beyond them a value is a typo, and arithmetic overflows).
VEHICLE_MAX = {"max_speed": 50.0, "clearance": 100.0, "acceptance_radius": 100.0, "hold_time": 3600.0,
               "max_flight_time": 86_400.0}



@dataclass(frozen=True)
class Origin:
    """WGS84 position of local (0, 0, 0): degrees, and metres above mean sea level."""

    lat: float
    lon: float
    alt: float


@dataclass(frozen=True)
class Vehicle:
    """Vehicle limits of the mission (metres, seconds, m/s).

    ``max_flight_time`` (s per battery, reserve included) and ``max_items``
    (autopilot mission size limit) are optional; ``None`` means unlimited.
    ``autopilot`` (``"px4"`` or ``"ardupilot"``) picks the MAVLink item layout.
    ``model`` is the simulator model the flight-time estimate and
    ``planner.cost: simulated`` stand for: ``"paper"`` or ``"px4"``
    (:meth:`sitl.QuadrotorParams.preset`).
    """

    max_speed: float = 1.1
    clearance: float = 0.6
    acceptance_radius: float = 0.3
    hold_time: float = 0.0
    max_flight_time: float | None = None
    max_items: int | None = None
    autopilot: str = "px4"
    model: str = "paper"


@dataclass(frozen=True)
class Camera:
    """Camera and gimbal actions at inspection points (optional scene section).

    ``gimbal_pitch`` is degrees (0 level, -90 down), or ``None`` for
    ``auto``: aim at the nearest obstacle point. ``protocol`` is
    ``"gimbal_manager"`` (MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW) or ``"mount"``
    (MAV_CMD_DO_MOUNT_CONTROL). ``hfov`` / ``vfov``: horizontal and vertical
    field of view, degrees in (0, 180); only ``coverage`` uses them.
    """

    trigger: bool = True
    gimbal_pitch: float | None = None
    protocol: str = "gimbal_manager"
    hfov: float = DEFAULT_HFOV
    vfov: float = DEFAULT_VFOV


@dataclass(frozen=True)
class Geofence:
    """Inclusion fence around everything the mission flies (optional scene section)."""

    margin: float = 5.0
    max_altitude: float | None = None


@dataclass(frozen=True)
class PlannerParams:
    """Planner knobs; the paper's symbols in brackets.

    Attributes
    ----------
    intermediate_points : [n_i] random roadmap points per zone.
    edge_radius : [d-bar] longest roadmap edge inside a zone, metres.
    global_intermediate_points : [n_i] random points of the global roadmap.
    global_edge_radius : [d-bar_g] longest global roadmap edge, metres.
    seed : the same scene and seed give the same mission, byte for byte.
    cost : edge weight of the TSPs: ``"distance"`` (default), ``"time"``
        (trapezoidal speed profile) or ``"simulated"`` (the quadrotor model).
    refine : after the hierarchical tour, re-order all points with LKH over
        the legs already computed, and keep the result if shorter; then
        re-plan the flown legs on local denser roadmaps
        (:mod:`missionplan.planning.resample`; not with ``cost: simulated``)
        (beyond the paper; ``false`` gives the paper's plain Algorithm 1).
    """

    intermediate_points: int = 1000
    edge_radius: float = 3.0
    global_intermediate_points: int = 1000
    global_edge_radius: float = 12.0
    seed: int = 0
    cost: str = "distance"
    refine: bool = True


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A named convex obstacle, with the zone label the user gave (or ``None``).

    ``name`` is the user's, or ``obstacle-<index>`` (0-based, as listed) when
    the scene gives none; names are unique within a scene.

    A mesh obstacle (form ``mesh``) becomes one Obstacle per convex part,
    named ``<name>#<k>``, each with the mesh's zone and ``mesh`` set: the
    :class:`~missionplan.geometry.mesh.MeshSource` holding the original
    triangles (``vertices (n, 3)``, ``faces (m, 3)``, ``watertight``), one
    object shared by all parts of that mesh (:attr:`Scene.meshes` lists
    each once). ``mesh`` is ``None`` for box, vertices and halfspaces.
    """

    name: str
    polytope: Polytope
    zone: str | None = None
    mesh: MeshSource | None = None


@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene.

    Attributes
    ----------
    name : str
    origin : Origin or None
        Needed for geodetic exports only.
    start : (3,) float
        p*, the take-off and landing position.
    ground : float or None
        z of the ground plane; a scene read without ``ground`` gets the
        start's z (the plane the vehicle stands on, the simulator's ground).
        None only for a Scene built by hand.
    vehicle, planner : Vehicle, PlannerParams
    obstacles : tuple of Obstacle
    points : (k, 3) float
        Inspection points, in the order the user listed them.
    yaw : (k,) float
        Compass degrees the user asked for, NaN where unset.
    point_names : tuple of str
        The user's names, ``p<index>`` where unnamed (0-based, as listed).
    camera, geofence : optional sections, ``None`` when absent.
    source : str
        Where the scene came from (a path, or ``"<mapping>"``), for messages.
    mesh_fields : tuple of MeshField
        Each mesh obstacle as given: its triangles, its decomposition
        (parts, enlargement, time, cached or not) and ``concavity``.
    coverage : CoverageSpec or None
        The ``coverage`` section (see :mod:`missionplan.coverage`).
    pitch : (k,) float or None
        Gimbal pitch in degrees for each point, NaN where unset; set only on
        generated viewpoints (``None``: no point carries one).
    generated : Viewpoints or None
        The viewpoints generated from ``coverage``, once they are among the
        points (:func:`missionplan.coverage.with_viewpoints`).
    obstacle_set : ObstacleSet
        All obstacles, prepared for bulk clearance queries: derived from
        ``obstacles`` when the scene is made (also by ``dataclasses.replace``).
    """

    name: str
    origin: Origin | None
    start: np.ndarray
    ground: float | None
    vehicle: Vehicle
    planner: PlannerParams
    obstacles: tuple
    points: np.ndarray
    yaw: np.ndarray
    point_names: tuple
    camera: Camera | None = None
    geofence: Geofence | None = None
    source: str = "<mapping>"
    mesh_fields: tuple = ()
    coverage: CoverageSpec | None = None
    pitch: np.ndarray | None = None
    generated: object = None
    #: All obstacles, prepared for bulk clearance queries: derived from ``obstacles``
    #: when the scene is made (also by ``dataclasses.replace``), never changed after.
    obstacle_set: ObstacleSet = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "obstacle_set", ObstacleSet.of([o.polytope for o in self.obstacles]))

    @property
    def meshes(self) -> tuple:
        """The :class:`~missionplan.geometry.mesh.MeshSource` of each mesh obstacle, once each, in scene order."""
        return tuple(f.source for f in self.mesh_fields)

    @property
    def takeoff_height(self) -> float:
        """Metres above ``start`` the take-off climbs to before the first leg.

        The vertical take-off and landing columns are checked clear by the
        loader; every other waypoint stays ``clearance`` above ``ground``.
        """
        return takeoff_height(self.start, self.ground, self.vehicle.clearance)

    @property
    def depot(self) -> np.ndarray:
        """The point above ``start`` where the tour begins and ends, (3,)."""
        return self.start + np.array([0.0, 0.0, self.takeoff_height])


def takeoff_height(start: np.ndarray, ground: float | None, clearance: float) -> float:
    """Take-off climb: at least 1 m, and ``clearance`` above ``ground``."""
    base = 1.0 if ground is None else max(1.0, ground + clearance - float(start[2]))
    return max(base, clearance)

