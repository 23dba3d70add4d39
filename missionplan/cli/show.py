"""``missionplan show``: the 3D view of a scene, its roadmap and its tour."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .app import app, fail_cleanly, is_tty, stderr, stdout
from ..errors import MissionFileError
from ..export.read import load_flight_plan
from ..view import check_mission
from ..scene import load_scene
from ..view import view_format, write_view
from ..planning.planner import plan as make_plan
from ..mission import from_plan

__all__ = ["show", "load_mission_for"]


def load_mission_for(scene, path: Path):
    """Read a ``.plan`` / ``.waypoints`` file into the scene's local frame.

    Raises
    ------
    MissionFileError
        The file is malformed, the scene has no ``origin`` to place it with,
        or the mission does not belong to the scene (see
        :func:`missionplan.view.check_mission`).
    """

    if scene.origin is None:
        raise MissionFileError(f"{path}: scene {scene.name!r} has no origin, so a geodetic mission file cannot be placed in it")
    flight = load_flight_plan(path, origin=scene.origin)
    check_mission(scene, flight, label=str(path))
    return flight


@app.command(rich_help_panel="Inspect")
def show(
    scene_path: Annotated[Path, typer.Argument(metavar="SCENE.yaml", exists=True, dir_okay=False, help="The scene.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="view.html (interactive, offline) or view.png (static).")],
    mission_path: Annotated[Optional[Path], typer.Option(
        "--mission", "-m", exists=True, dir_okay=False,
        help="A .plan or .waypoints file of this scene to show instead of planning it.")] = None,
    width: Annotated[Optional[int], typer.Option(min=1, max=20000, help="Pixels (PNG) or CSS pixels (HTML; default: the window).", rich_help_panel="Output")] = None,
    height: Annotated[Optional[int], typer.Option(min=1, max=20000, help="Pixels (PNG) or CSS pixels (HTML).", rich_help_panel="Output")] = None,
    dpi: Annotated[Optional[int], typer.Option(min=10, max=2000, help="PNG dots per inch: text and line size (default 100).", rich_help_panel="Output")] = None,
    parts: Annotated[bool, typer.Option("--parts", help="Also draw the convex parts of each mesh obstacle (orange, translucent) over its triangles.", rich_help_panel="Output")] = False,
) -> None:
    """Draw the scene, its roadmap and its tour: an interactive HTML page or a PNG.

    Without --mission the scene is planned first (as `build` does) and the
    page also holds the zones and roadmaps. With --mission the file's flight is
    drawn; a mission that does not belong to the scene is refused. A mesh
    obstacle is drawn by its original triangles; --parts adds its convex parts.
    """
    with fail_cleanly():

        view_format(output)  # refuse a bad suffix before any work
        scene = load_scene(scene_path)
        plan = mission = None
        if mission_path is not None:
            mission = load_mission_for(scene, mission_path)
        else:

            say = (lambda msg: stderr.print(msg, markup=False, style="dim")) if is_tty() else None
            plan = make_plan(scene, observer=say)
            mission = _mission_of(plan)
        written = write_view(output, scene, plan, mission, width=width, height=height, dpi=dpi, parts=parts)
        size = written.stat().st_size
        stdout.print(f"wrote {written} ({size / 1e6:.1f} MB)" if size >= 1e5 else f"wrote {written} ({size} bytes)", markup=False)


def _mission_of(plan):
    """The Mission of the plan (what ``build`` would write)."""
    return from_plan(plan)
