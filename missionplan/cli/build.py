"""``missionplan build``: scene YAML to a mission file."""

from __future__ import annotations

import dataclasses
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ExportError
from ..export.dialects import check_autopilot, dialect_items
from ..export.dji_limits import dji_drone as check_drone
from ..export.write import Dialect, check_output, write_mission
from ..scene import load_scene
from ..sorties.files import remove_stale_sorties, write_sorties
from ..view import view_format, write_view
from .app import app, fail_cleanly, json_text, stderr, stdout
from .progress import build_progress
from ..verify.mesh import certify_missions, mesh_report
from ..mission import from_plan
from ..planning.planner import plan
from ..report import plan_report
from ..sorties.plan import plan_sorties, sortie_rows
from ..verify.certify import certify_mission


class Method(str, Enum):
    hierarchical = "hierarchical"
    flat = "flat"


def _mesh_rows(scene, missions):
    """The report's rows of each mesh (certified nearest leg over all missions); ``None`` without meshes."""
    if not scene.meshes:
        return None

    return mesh_report(scene, certify_missions(missions, scene))


def _with_autopilot(sc, autopilot: str | None):
    """The scene with ``--autopilot`` as its vehicle's (the flag wins), so sorties count that dialect's items."""
    if autopilot is None or autopilot == sc.vehicle.autopilot:
        return sc
    return dataclasses.replace(sc, vehicle=dataclasses.replace(sc.vehicle, autopilot=autopilot))


@app.command()
def build(
    scene: Annotated[Path, typer.Argument(help="Scene YAML file (see the README's scene format).")],
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Mission file to write: .plan (QGroundControl) or .waypoints (QGC WPL 110).", rich_help_panel="Output")] = None,
    flat: Annotated[bool, typer.Option("--flat", help="Plan with the paper's non-hierarchical variant (one roadmap, one TSP).", rich_help_panel="Planner")] = False,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, max=2**63 - 1, help="Override planner.seed (0 to 2^63 - 1, as in the scene).", rich_help_panel="Planner")] = None,
    no_refine: Annotated[bool, typer.Option("--no-refine", help="Skip the global re-ordering pass (the paper's plain Algorithm 1).", rich_help_panel="Planner")] = False,
    view: Annotated[Optional[Path], typer.Option("--view", help="Also write a 3-D view: .html (interactive) or .png.", rich_help_panel="Output")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the report as one JSON object on stdout.", rich_help_panel="Output")] = False,
    autopilot: Annotated[Optional[str], typer.Option("--autopilot", help="MAVLink dialect of .plan / .waypoints: px4 or ardupilot (default: the scene's vehicle.autopilot, else px4).", rich_help_panel="Output")] = None,
    dji_drone: Annotated[str, typer.Option("--dji-drone", help="Aircraft of a .kmz: M30, M30T, M3E, M3T, M350 or M300.", rich_help_panel="Output")] = "M3E",
    workers: Annotated[Optional[int], typer.Option("--workers", min=1, help="Processes planning the zones (default: the cores; 1: in-process). Same mission for any value.", rich_help_panel="Scale")] = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="Plan the zones on a Dask distributed cluster at this address (tcp://host:8786; needs missionplan[dask]).", rich_help_panel="Scale")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display on stderr.", rich_help_panel="Output")] = False,
    no_cache: Annotated[bool, typer.Option("--no-cache", help="Decompose mesh obstacles again, ignoring and not writing the cache.", rich_help_panel="Planner")] = False,
) -> None:
    """Plan the inspection tour of SCENE and write it as a mission.

    Prints a report: zones, roadmap size, tour length beside a lower bound,
    estimated flight time, waypoint count and time per planning phase.
    Every leg is certified clear by an independent check (python-fcl)
    before anything is written; a leg too near an obstacle is exit 1.
    """
    with fail_cleanly():
        if autopilot is not None:
            check_autopilot(autopilot)
        check_drone(dji_drone)
        if output is not None:
            check_output(output)
        if view is not None:
            view_format(view)
        sc = _with_autopilot(_scene(scene, output, seed, no_refine, no_cache), autopilot)
        with build_progress(stderr, stderr.is_terminal and not quiet) as (observer, progress):
            p = plan(sc, method="flat" if flat else "hierarchical", observer=observer, progress=progress,
                     workers=workers, scheduler=scheduler)
        sc = p.scene  # with the generated viewpoints, when the scene asks for coverage
        mission = from_plan(p)
        dialect = Dialect(sc.vehicle.autopilot, dji_drone.upper())
        n_items = len(dialect_items(mission, dialect.autopilot)) if mission.origin is not None else 0
        sp = plan_sorties(p, sc)
        missions = list(sp.missions) if sp is not None else [mission]
        for i, m in enumerate(missions, start=1):  # every mission certified before any is written
            certify_mission(m, sc, **({"what": f"sortie {i}"} if sp is not None else {}))
        rows = sortie_rows(sp) if sp is not None else None
        outputs, removed = [], ()
        if output is not None:
            n_items, outputs, removed = _write(sp, mission, output, sc, dialect, rows, n_items)
        if view is not None:
            write_view(view, sc, plan=p, mission=mission)
            outputs.append(view)
        report = plan_report(p, mission, n_items, outputs, sorties=rows, sortie_choice=None if sp is None else sp.choice,
                             meshes=_mesh_rows(sc, missions), removed=removed)
        stdout.print(json_text(report.as_dict(), sort_keys=True) if json_out else report.summary(), markup=False)


def _write(sp, mission, output: Path, sc, dialect, rows, n_items: int) -> tuple:
    """Write the sorties (their files named in ``rows``) or the one mission; (items, files written, files removed)."""
    if sp is not None:
        files = write_sorties(sp.missions, output, sc, dialect)
        for row, w in zip(rows, files.written):
            row["file"] = str(w.path)
            _warn(w.warnings)
        return n_items, [w.path for w in files.written], files.removed
    w = write_mission(mission, output, sc, dialect)
    _warn(w.warnings)
    return w.items, [output], remove_stale_sorties(output, 0)


def _scene(path: Path, output: Path | None, seed: int | None, no_refine: bool, no_cache: bool):
    """The scene, with the command line's planner overrides."""
    sc = load_scene(path, mesh_cache=not no_cache)
    if output is not None and sc.origin is None:  # refuse before planning, not after
        raise ExportError(f"origin: the scene has no `origin`; {output.suffix} files are geodetic and need it")
    params = sc.planner
    if seed is not None:
        params = dataclasses.replace(params, seed=seed)
    if no_refine:
        params = dataclasses.replace(params, refine=False)
    return sc if params is sc.planner else dataclasses.replace(sc, planner=params)


def _warn(warnings) -> None:
    for w in warnings:
        stderr.print(f"warning: {w}", markup=False)
