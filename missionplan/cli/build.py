"""``missionplan build``: scene YAML to a mission file."""

from __future__ import annotations

import dataclasses
import os
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ExportError
from .app import app, fail_cleanly, json_text, stderr, stdout
from .progress import build_progress


class Method(str, Enum):
    hierarchical = "hierarchical"
    flat = "flat"


FORMATS = {".plan": "plan", ".waypoints": "waypoints", ".kmz": "kmz"}


@dataclasses.dataclass(frozen=True)
class Dialect:
    """Who flies the file: the MAVLink autopilot (``.plan`` / ``.waypoints``) or the DJI aircraft (``.kmz``)."""

    autopilot: str = "px4"
    dji_drone: str = "M3E"


def check_output(path: Path) -> None:
    """Refuse an output path up front, before any planning."""
    if path.suffix.lower() not in FORMATS:
        raise ExportError(f"output {str(path)!r}: unknown format {path.suffix or '(no suffix)'!r}; use .plan, .waypoints or .kmz")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ExportError(f"output {str(path)!r}: folder {str(folder)!r} does not exist")
    if path.is_dir():
        raise ExportError(f"output {str(path)!r}: is a folder")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ExportError(f"output {str(path)!r}: not writable")


def write_mission(mission, path: Path, scene=None, dialect: Dialect | None = None) -> int:
    """Write ``mission`` in the format of ``path``'s suffix; returns the item (KMZ: waypoint) count."""
    from ..export import write_qgc_plan, write_qgc_wpl
    from ..export.dialects import dialect_items

    dialect = dialect or Dialect()
    kind = FORMATS[path.suffix.lower()]
    if kind == "kmz":
        from ..export.dji_wpml import write_dji_kmz

        _, figures = write_dji_kmz(mission, path, drone=dialect.dji_drone, scene=scene)
        if figures["closer_than_min_spacing"]:
            stderr.print(f"warning: {path.name}: {figures['closer_than_min_spacing']} pairs of adjacent waypoints "
                         f"are closer than 0.5 m (smallest {figures['min_spacing']} m); older DJI waypoint "
                         "missions refused that, WPML documents no minimum (untested on an aircraft)", markup=False)
        return int(figures["waypoints"])
    autopilot = dialect.autopilot
    if kind == "plan":
        fence = None
        if scene is not None and scene.geofence is not None:
            try:
                from ..export.fence import mission_fence
            except ImportError:  # pragma: no cover - fence module not installed
                mission_fence = None
            if mission_fence is not None:
                fence = mission_fence(mission, scene)
        write_qgc_plan(mission, path, fence=fence, firmware=autopilot)
    else:
        write_qgc_wpl(mission, path, autopilot=autopilot)
    return len(dialect_items(mission, autopilot))


def sortie_paths(output: Path, n: int) -> list[Path]:
    """``OUT-1.plan``, ``OUT-2.plan``, ... beside ``output``, same suffix."""
    return [output.with_name(f"{output.stem}-{i}{output.suffix}") for i in range(1, n + 1)]


def write_sorties(missions, output: Path, scene, dialect: Dialect | None = None) -> list:
    """Write each sortie's mission to ``OUT-i``: all or none.

    Every target is checked first; each file is written to a temporary name
    in the same folder, and only when all are written are they renamed into
    place. On any failure the temporary files are removed. Returns
    ``[(path, items), ...]``.
    """
    targets = sortie_paths(output, len(missions))
    for t in targets:
        check_output(t)
    done = []
    try:
        for m, t in zip(missions, targets):
            tmp = t.with_name(f".{t.stem}.{os.getpid()}.tmp{t.suffix}")
            done.append((tmp, t, write_mission(m, tmp, scene, dialect)))
        for tmp, t, _ in done:
            os.replace(tmp, t)
    except BaseException:
        for tmp, _, _ in done:
            tmp.unlink(missing_ok=True)
        raise
    return [(t, n) for _, t, n in done]


def plan_sorties(p, scene):
    """Split ``p`` into sorties when the scene's limits ask for it; ``(sorties, choice)``.

    ``sorties`` is ``None`` when the tour fits (one battery, one mission).
    Otherwise the optimal split of the tour (`split_sorties`, return and
    re-entry legs from the plan's leg planner), then the VRP warm-started
    from it (`missionplan.sorties.vrp.vrp_sorties`); the VRP result is kept only
    when feasible and its total estimated time is lower. ``choice`` holds
    both totals (seconds) and the winner.
    """
    from ..sorties.split import DEPOT, split_sorties

    v = scene.vehicle
    if v.max_flight_time is None and v.max_items is None:
        return None, None
    p = dataclasses.replace(p, scene=scene)
    warm = []

    def leg(a, b):  # the plan's roadmap legs; the first call plans every return leg in one batch
        if not warm:
            p.legs.legs([(DEPOT, int(i)) for i in p.order])
            warm.append(True)
        return p.legs.leg(a, b)

    split = split_sorties(p.path, p.path_point, scene, leg)
    if len(split) == 1:
        return None, None
    from ..sorties.vrp import vrp_sorties

    vrp = vrp_sorties(p, split, seed=scene.planner.seed)
    split_total = float(sum(s.time for s in split))
    use_vrp = vrp.feasible and vrp.total < split_total
    best = vrp.sorties if use_vrp else split
    choice = {
        "method": "vrp" if use_vrp else "split",
        "split_total_time": round(split_total, 1),
        "split_sorties": len(split),
        "vrp_total_time": round(vrp.total, 1),
        "vrp_sorties": len(vrp.sorties),
        "vrp_feasible": bool(vrp.feasible),
        "vrp_iterations": int(vrp.iterations),
        "saving_pct": round(100.0 * (split_total - vrp.total) / split_total, 2),
        "reason": _split_reason(p, scene),
    }
    return best, choice


def _split_reason(p, scene) -> str:
    """Which limits the whole tour exceeds, in words."""
    import numpy as np

    from ..mission.estimate import mission_item_count, path_flight_time

    v = scene.vehicle
    pp = np.asarray(p.path_point)
    t = path_flight_time(scene, p.path, pp)
    n = mission_item_count(len(p.path) - 1, int((pp >= 0).sum()), scene.camera, scene.camera is not None)
    why = []
    if v.max_flight_time is not None and t > v.max_flight_time:
        why.append(f"tour {t:.0f} s > vehicle.max_flight_time {v.max_flight_time:g} s")
    if v.max_items is not None and n > v.max_items:
        why.append(f"tour {n} items > vehicle.max_items {v.max_items}")
    return "; ".join(why)


def _mesh_rows(scene, missions):
    """The report's rows of each mesh (certified nearest leg over all missions); ``None`` without meshes."""
    if not scene.meshes:
        return None
    from ..verify.mesh import certify_missions, mesh_report

    return mesh_report(scene, certify_missions(missions, scene))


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
    from ..mission import from_plan
    from ..planning.planner import plan
    from ..report import plan_report
    from ..scene import load_scene
    from ..verify.certify import certify_mission

    with fail_cleanly():
        from ..export.dialects import check_autopilot
        from ..export.dji_limits import dji_drone as check_drone

        if autopilot is not None:
            check_autopilot(autopilot)
        check_drone(dji_drone)
        if output is not None:
            check_output(output)
        if view is not None:
            from ..view import view_format

            view_format(view)
        sc = load_scene(scene, mesh_cache=not no_cache)
        if output is not None and sc.origin is None:  # refuse before planning, not after
            raise ExportError(f"origin: the scene has no `origin`; {output.suffix} files are geodetic and need it")
        params = sc.planner
        if seed is not None:
            params = dataclasses.replace(params, seed=seed)
        if no_refine:
            params = dataclasses.replace(params, refine=False)
        if params is not sc.planner:
            sc = dataclasses.replace(sc, planner=params)
        with build_progress(stderr, stderr.is_terminal and not quiet) as (observer, progress):
            p = plan(sc, method="flat" if flat else "hierarchical", observer=observer, progress=progress,
                     workers=workers, scheduler=scheduler)
        sc = p.scene  # with the generated viewpoints, when the scene asks for coverage
        mission = from_plan(p)
        outputs = []
        from ..export.dialects import dialect_items

        dialect = Dialect(autopilot or sc.vehicle.autopilot, dji_drone.upper())
        n_items = len(dialect_items(mission, dialect.autopilot)) if mission.origin is not None else 0
        sorties, choice = plan_sorties(p, sc)
        sortie_rows = None
        if sorties is not None:
            missions = [from_plan(dataclasses.replace(p, path=s.path, path_point=s.path_point, order=s.order))
                        for s in sorties]
            for i, m in enumerate(missions, start=1):  # every sortie certified before any is written
                certify_mission(m, sc, what=f"sortie {i}")
            sortie_rows = [{"points": int(len(s.order)), "length": round(s.length, 1), "time": round(s.time, 1),
                            "items": int(s.items), "reason": s.reason} for s in sorties]
            if output is not None:
                written = write_sorties(missions, output, sc, dialect)
                for row, (path, _) in zip(sortie_rows, written):
                    row["file"] = str(path)
                outputs.extend(path for path, _ in written)
        else:
            certify_mission(mission, sc)
        if sorties is None and output is not None:
            n_items = write_mission(mission, output, sc, dialect)
            outputs.append(output)
        if view is not None:
            from ..view import write_view

            write_view(view, sc, plan=p, mission=mission)
            outputs.append(view)
        report = plan_report(p, mission, n_items, outputs, sorties=sortie_rows, sortie_choice=choice,
                             meshes=_mesh_rows(sc, missions if sorties is not None else [mission]))
        if json_out:
            stdout.print(json_text(report.as_dict(), sort_keys=True), markup=False)
        else:
            stdout.print(report.summary(), markup=False)
