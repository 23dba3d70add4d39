"""``missionplan check MISSION --scene SCENE``: an independent check of a mission file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import MissionFileError
from .app import app, fail_cleanly, stdout, json_text
from ..verify.check import check_mission, read_plan_fence
from ..export.read import load_flight_plan
from ..scene import load_scene

__all__ = ["check"]


@app.command()
def check(
    mission: Annotated[Path, typer.Argument(help="Mission file: .plan or .waypoints (ours, or edited in QGroundControl).")],
    scene: Annotated[Path, typer.Option("--scene", help="The scene YAML the mission was planned for.")],
    json_out: Annotated[bool, typer.Option("--json", help="Print the report as JSON instead of a table.")] = False,
) -> None:
    """Check every leg's clearance, the fence, altitude, item count, flight time and landing of MISSION.

    Exit status: 0 when every check passes, 1 when one fails, 2 on bad input.
    """

    with fail_cleanly():
        sc = load_scene(scene)
        if sc.origin is None:
            raise MissionFileError(f"--scene {scene}: the scene has no origin; mission files are in latitude and "
                                   "longitude and cannot be placed in it")
        if not mission.is_file():
            raise MissionFileError(f"{mission}: no such file")
        fp = load_flight_plan(mission, origin=sc.origin)
        report = check_mission(fp, sc, fence=read_plan_fence(mission))
    if json_out:
        typer.echo(json_text({"mission": str(mission), "scene": str(scene), **report.to_dict()}, indent=2))
    else:
        from rich.table import Table
        from rich.text import Text

        table = Table(title=f"check: {mission.name} against {scene.name}", title_justify="left")
        table.add_column("check")
        table.add_column("result")
        table.add_column("detail", overflow="fold")
        for r in report.rows:
            table.add_row(r.name, Text("pass", style="green") if r.passed else Text("FAIL", style="bold red"), Text(r.detail))
        stdout.print(table)
        stdout.print("all checks pass" if report.passed else f"{len(report.failed)} check(s) fail", markup=False)
    if not report.passed:
        raise typer.Exit(1)
