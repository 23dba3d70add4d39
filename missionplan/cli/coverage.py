"""``missionplan coverage MISSION --scene SCENE``: the coverage of any mission's camera stops."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import MissionFileError, SceneError
from .app import app, fail_cleanly, stdout
from ..coverage import measure
from ..coverage.stops import camera_stops
from ..export.read import load_flight_plan
from ..scene import load_scene
from ..view import view_format
from ..view.heat import write_heat

__all__ = ["coverage"]


@app.command()
def coverage(
    mission: Annotated[Path, typer.Argument(help="Mission file: .plan or .waypoints (ours, hand-made, or another tool's).")],
    scene: Annotated[Path, typer.Option("--scene", help="Scene YAML with a coverage section (targets, distance, ...).")],
    json_out: Annotated[bool, typer.Option("--json", help="Print the coverage as one JSON object.")] = False,
    view: Annotated[Optional[Path], typer.Option("--view", help="Also write a heat view: .html or .png.")] = None,
) -> None:
    """Measure how much of the scene's coverable surface the camera stops of MISSION photograph.

    Stops are the waypoints that hold or match a scene point; each looks along
    its waypoint yaw, at the pitch of the gimbal item before it.
    """

    with fail_cleanly():
        if view is not None:

            view_format(view)
        sc = load_scene(scene)
        if sc.coverage is None:
            raise SceneError("coverage", f"--scene {scene}: the scene has no coverage section to measure against")
        if sc.origin is None:
            raise MissionFileError(f"--scene {scene}: the scene has no origin; mission files are in latitude and "
                                   "longitude and cannot be placed in it")
        if not mission.is_file():
            raise MissionFileError(f"{mission}: no such file")
        pos, yaw, pitch = camera_stops(load_flight_plan(mission, origin=sc.origin), sc)
        result = measure(sc, pos, yaw, pitch)
        if view is not None:

            write_heat(view, result, pos, yaw, pitch)
    if json_out:
        stdout.print(json.dumps({"mission": str(mission), "scene": str(scene), "coverage": result.as_dict(),
                                 "seconds": round(result.seconds, 3)}, sort_keys=True), markup=False)
    else:
        stdout.print(f"coverage       {result.summary()}", markup=False)
        stdout.print(f"time           {result.seconds:.2f} s", markup=False)
        if view is not None:
            stdout.print(f"wrote          {view}", markup=False)
