"""``missionplan build``: scene YAML to a mission file."""

from __future__ import annotations

import dataclasses
import json
import os
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ExportError
from .app import app, fail_cleanly, stderr, stdout


class Method(str, Enum):
    hierarchical = "hierarchical"
    flat = "flat"


FORMATS = {".plan": "plan", ".waypoints": "waypoints"}


def check_output(path: Path) -> None:
    """Refuse an output path up front, before any planning."""
    if path.suffix.lower() not in FORMATS:
        raise ExportError(f"output {str(path)!r}: unknown format {path.suffix or '(no suffix)'!r}; use .plan or .waypoints")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ExportError(f"output {str(path)!r}: folder {str(folder)!r} does not exist")
    if path.is_dir():
        raise ExportError(f"output {str(path)!r}: is a folder")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ExportError(f"output {str(path)!r}: not writable")


def write_mission(mission, path: Path, scene=None) -> int:
    """Write ``mission`` in the format of ``path``'s suffix; returns the item count."""
    from ..export import mission_items, write_qgc_plan, write_qgc_wpl

    if FORMATS[path.suffix.lower()] == "plan":
        fence = None
        if scene is not None and scene.geofence is not None:
            try:
                from ..fence import mission_fence
            except ImportError:  # pragma: no cover - fence module not installed
                mission_fence = None
            if mission_fence is not None:
                fence = mission_fence(mission, scene)
        write_qgc_plan(mission, path, fence=fence)
    else:
        write_qgc_wpl(mission, path)
    return len(mission_items(mission))


@app.command()
def build(
    scene: Annotated[Path, typer.Argument(help="Scene YAML file (see the README's scene format).")],
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Mission file to write: .plan (QGroundControl) or .waypoints (QGC WPL 110).", rich_help_panel="Output")] = None,
    flat: Annotated[bool, typer.Option("--flat", help="Plan with the paper's non-hierarchical variant (one roadmap, one TSP).", rich_help_panel="Planner")] = False,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, help="Override planner.seed.", rich_help_panel="Planner")] = None,
    no_refine: Annotated[bool, typer.Option("--no-refine", help="Skip the global re-ordering pass (the paper's plain Algorithm 1).", rich_help_panel="Planner")] = False,
    view: Annotated[Optional[Path], typer.Option("--view", help="Also write a 3-D view: .html (interactive) or .png.", rich_help_panel="Output")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the report as one JSON object on stdout.", rich_help_panel="Output")] = False,
) -> None:
    """Plan the inspection tour of SCENE and write it as a mission.

    Prints a report: zones, roadmap size, tour length beside a lower bound,
    estimated flight time, waypoint count and time per planning phase.
    """
    from ..mission import from_plan
    from ..plan import plan
    from ..report import plan_report
    from ..scene import load_scene

    with fail_cleanly():
        if output is not None:
            check_output(output)
        if view is not None:
            from ..view import view_format

            view_format(view)
        sc = load_scene(scene)
        params = sc.planner
        if seed is not None:
            params = dataclasses.replace(params, seed=seed)
        if no_refine:
            params = dataclasses.replace(params, refine=False)
        if params is not sc.planner:
            sc = dataclasses.replace(sc, planner=params, _prepared=sc._prepared)
        show = (lambda msg: stderr.print(f"[dim]{msg}[/dim]")) if (stderr.is_terminal and not json_out) else None
        p = plan(sc, method="flat" if flat else "hierarchical", observer=show)
        mission = from_plan(p)
        outputs = []
        from ..export import mission_items

        n_items = len(mission_items(mission)) if mission.origin is not None else 0
        if output is not None:
            n_items = write_mission(mission, output, sc)
            outputs.append(output)
        if view is not None:
            from ..view import write_view

            write_view(view, sc, plan=p, mission=mission)
            outputs.append(view)
        report = plan_report(p, mission, n_items, outputs)
        if json_out:
            stdout.print(json.dumps(report.as_dict(), sort_keys=True), markup=False)
        else:
            stdout.print(report.summary(), markup=False)
