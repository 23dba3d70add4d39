"""missionplan: hierarchical inspection mission planning for multicopter drones."""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import ExportError as ExportError
from .errors import MissionFileError as MissionFileError
from .errors import MissionPlanError as MissionPlanError
from .errors import SceneError as SceneError
from .errors import UnreachableError as UnreachableError

# Mission and the scene loader pull in numpy and scipy; they load on first
# use, so ``missionplan --help`` and the light commands start fast.
_LAZY = {"Mission": ".mission", "Scene": ".scene", "load_scene": ".scene", "parse_scene": ".scene"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
