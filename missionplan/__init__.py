"""missionplan: hierarchical inspection mission planning for multicopter drones."""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import ExportError as ExportError
from .errors import MissionFileError as MissionFileError
from .errors import MissionPlanError as MissionPlanError
from .errors import SceneError as SceneError
from .errors import UnreachableError as UnreachableError
from .mission import Mission as Mission
from .scene import Scene as Scene
from .scene import load_scene as load_scene
from .scene import parse_scene as parse_scene

__all__ = [
    "__version__",
    "ExportError",
    "MissionFileError",
    "MissionPlanError",
    "SceneError",
    "UnreachableError",
    "Mission",
    "Scene",
    "load_scene",
    "parse_scene",
]
