"""One mission to one file, the format picked by the suffix: ``.plan``, ``.waypoints`` or ``.kmz``.

`check_output` refuses a path before any planning; `write_mission` writes
(atomically: a temporary file, then a rename). A new export format: its
writer in its own module of ``missionplan/export/``, a suffix in
:data:`FORMATS`, a branch in `write_mission`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..atomic import check_output_path
from ..errors import ExportError
from .dialects import dialect_items
from .dji_wpml import write_dji_kmz
from .fence import mission_fence
from .qgc_plan import write_qgc_plan
from .qgc_wpl import write_qgc_wpl

__all__ = ["FORMATS", "Dialect", "Written", "check_output", "write_mission"]

FORMATS = {".plan": "plan", ".waypoints": "waypoints", ".kmz": "kmz"}


@dataclass(frozen=True)
class Dialect:
    """Who flies the file: the MAVLink autopilot (``.plan`` / ``.waypoints``) or the DJI aircraft (``.kmz``)."""

    autopilot: str = "px4"
    dji_drone: str = "M3E"


@dataclass(frozen=True)
class Written:
    """What `write_mission` wrote: the item count (KMZ: waypoints) and warnings for the user."""

    path: Path
    items: int
    warnings: tuple = ()


def check_output(path: Path) -> None:
    """Refuse an output path up front, before any planning."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ExportError(f"output {str(path)!r}: unknown format {path.suffix or '(no suffix)'!r}; use .plan, .waypoints or .kmz")
    check_output_path(path, writable=True)


def write_mission(mission, path: Path, scene=None, dialect: Dialect | None = None) -> Written:
    """Write ``mission`` in the format of ``path``'s suffix."""
    path = Path(path)
    dialect = dialect or Dialect()
    kind = FORMATS[path.suffix.lower()]
    if kind == "kmz":
        _, figures = write_dji_kmz(mission, path, drone=dialect.dji_drone, scene=scene)
        warnings = ()
        if figures["closer_than_min_spacing"]:
            warnings = (f"{path.name}: {figures['closer_than_min_spacing']} pairs of adjacent waypoints "
                        f"are closer than 0.5 m (smallest {figures['min_spacing']} m); older DJI waypoint "
                        "missions refused that, WPML documents no minimum (untested on an aircraft)",)
        return Written(path, int(figures["waypoints"]), warnings)
    if kind == "plan":
        fence = mission_fence(mission, scene) if scene is not None and scene.geofence is not None else None
        write_qgc_plan(mission, path, fence=fence, firmware=dialect.autopilot)
    else:
        write_qgc_wpl(mission, path, autopilot=dialect.autopilot)
    return Written(path, len(dialect_items(mission, dialect.autopilot)))
