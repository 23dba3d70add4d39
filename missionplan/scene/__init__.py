"""The scene: what the user gives (``../shared/scene-format.md``, version 1).

``load_scene(path)`` reads a YAML file and ``parse_scene(mapping)``
validates it; both return a frozen :class:`Scene` or raise
:class:`~missionplan.errors.SceneError` naming the field. The stages after
this one trust their input: every rule of the format is enforced here, once.

Coordinates are local ENU metres (x east, y north, z up); yaw is compass
degrees (0 north, 90 east).

The package: :mod:`.model` (the values), :mod:`.parse` (``load_scene``,
``parse_scene``, one reader per section), :mod:`.checks` (rules across
sections). A new scene field: its value in ``model``, its reader in
``parse``, a cross-section rule (if any) in ``checks``, and a line in
``docs/scene-format.md``.
"""

from __future__ import annotations

from .model import LIMITS as LIMITS
from .model import Camera as Camera
from .model import Geofence as Geofence
from .model import Obstacle as Obstacle
from .model import Origin as Origin
from .model import PlannerParams as PlannerParams
from .model import Scene as Scene
from .model import Vehicle as Vehicle
from .model import takeoff_height as takeoff_height
from .parse import load_scene as load_scene
from .parse import parse_scene as parse_scene

__all__ = [
    "Origin",
    "Vehicle",
    "PlannerParams",
    "Camera",
    "Geofence",
    "Obstacle",
    "Scene",
    "load_scene",
    "parse_scene",
    "LIMITS",
    "takeoff_height",
]
