"""``missionplan fly``: fly a mission in the built-in simulator (or over MAVLink) and time it.

MAVLink flights (``--connect`` / ``--mavlink``) are delegated to
``missionplan.cli.fly_mavlink.fly_mavlink``, whose agreed signature is::

    fly_mavlink(mission: Path | None, scene: Path | None, connect: str | None,
                sitl: bool, speedup: float, json_out: bool, model: str | None,
                *, set_yaw_mode: bool = False, timeout: float = 10.0) -> None

``mission`` is the mission file to fly, ``scene`` the scene file (the
argument or ``--scene``), ``sitl`` asks for the built-in simulator behind a
MAVLink face, ``speedup`` simulated seconds per wall second, ``model`` the
``--model`` (paper, px4 or a YAML file), ``set_yaw_mode`` and ``timeout`` the ``--set-yaw-mode`` and
``--timeout`` options (as for ``missionplan upload``). When MISSION is a
scene, this command plans it first and hands fly_mavlink a temporary .plan.
It prints its own report and raises MissionPlanError on failure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..atomic import check_output_path
from ..errors import MissionFileError, MissionPlanError
from ..simulate import SAFETY_FRACTION, check_above_ground, check_clearance, model_params, obstacle_distance, sim_ground
from .app import app, fail_cleanly, is_tty, json_text, stderr, stdout
from ..simulate import flightplan_waypoints, mission_waypoints
from ..scene import load_scene
from ..export.read import load_flight_plan
from ..mission import from_plan
from ..planning.planner import plan
from .fly_mavlink import fly_mavlink
from ..export.qgc_plan import write_qgc_plan
from ..atomic import write_atomic

__all__ = ["fly"]

_SCENE_SUFFIXES = (".yaml", ".yml")


def _check_output(path: Path | None, option: str) -> None:
    if path is not None:
        check_output_path(path, option)


def _inputs(path: Path, scene_path: Path | None):
    """``(scene or None, start, waypoints, speed, label)`` from a scene or a mission file."""

    if path.suffix.lower() in _SCENE_SUFFIXES:
        if scene_path is not None:
            raise MissionFileError(f"--scene {scene_path}: not needed when MISSION is a scene ({path})")

        scene = load_scene(path)
        mission = from_plan(plan(scene))
        return scene, mission.start, mission_waypoints(mission), float(mission.speed), f"{path.name} (planned)"

    scene = load_scene(scene_path) if scene_path is not None else None
    fp = load_flight_plan(path, origin=scene.origin if scene is not None else None)
    start, wps, speed = flightplan_waypoints(fp, scene)
    return scene, start, wps, speed, path.name


def _summary_table(result, label: str, scene) -> object:
    from rich.table import Table

    s = result.summary()
    table = Table(title=f"simulated flight: {label}", show_header=False, title_justify="left")
    table.add_column("what")
    table.add_column("value", justify="right")
    table.add_row("flight time c", f"{s['flight_time']:.1f} s")
    table.add_row("distance flown", f"{s['distance']:.1f} m")
    table.add_row("path length L", f"{s['path_length']:.1f} m")
    table.add_row("L / speed", f"{s['nominal_time']:.1f} s (c = {s['time_ratio']:.3f} L / speed)")
    table.add_row("speed", f"{s['speed']:.2f} m/s")
    table.add_row("waypoints reached", f"{s['waypoints_reached']} / {s['waypoints']}")
    table.add_row("legs (stop to stop)", f"{len(s['leg_times'])}, longest {max(s['leg_times'], default=0):.1f} s")
    if result.min_clearance is None:
        table.add_row("smallest clearance", "not measured (no scene)")
    else:
        x, y, z = s["clearance_at"]
        table.add_row("smallest clearance", f"{s['min_clearance']:.3f} m at t = {s['clearance_time']:.1f} s "
                      f"({x:.2f}, {y:.2f}, {z:.2f})")
    return table


@app.command()
def fly(
    mission: Annotated[Path, typer.Argument(exists=True, dir_okay=False,
                                            help="Mission file (.plan, .waypoints), or a scene (.yaml) to plan first.")],
    sitl: Annotated[bool, typer.Option("--sitl", help="Fly in the built-in simulator of the paper's quadrotor.")] = False,
    scene: Annotated[Path | None, typer.Option("--scene", exists=True, dir_okay=False,
                                               help="Scene of a mission file: obstacles for the clearance, "
                                               "inspection points for the stops.")] = None,
    trajectory: Annotated[Path | None, typer.Option("--trajectory", help="Write the flown trajectory as CSV.",
                                                    rich_help_panel="Output")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write position against time as PNG (paper Fig. 3).",
                                              rich_help_panel="Output")] = None,
    model: Annotated[str | None, typer.Option("--model", help="paper or px4 (default: the scene's vehicle.model, "
                                              "else paper), or a YAML of parameter overrides (docs/sitl.md).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object on stdout.",
                                           rich_help_panel="Output")] = False,
    connect: Annotated[str | None, typer.Option("--connect", help="Fly a MAVLink vehicle at this MAVSDK URL.",
                                                rich_help_panel="MAVLink")] = None,
    mavlink: Annotated[bool, typer.Option("--mavlink", help="Fly through MAVLink (with --sitl: the built-in "
                                          "simulator behind a MAVLink face).", rich_help_panel="MAVLink")] = False,
    speedup: Annotated[float, typer.Option("--speedup", min=0.01, help="Simulated seconds per wall second "
                                           "(MAVLink flights).", rich_help_panel="MAVLink")] = 1.0,
    set_yaw_mode: Annotated[bool, typer.Option("--set-yaw-mode", help="On PX4, set MIS_YAWMODE to 0 so that the "
                                               "vehicle follows the waypoints' yaw (MAVLink flights).",
                                               rich_help_panel="MAVLink")] = False,
    timeout: Annotated[float, typer.Option("--timeout", min=0.5, help="Seconds to wait for the vehicle and for "
                                           "each request (MAVLink flights).", rich_help_panel="MAVLink")] = 10.0,
) -> None:
    """Fly MISSION and report its flight time (the paper's cost c), distance and clearance.

    With --sitl the built-in simulator flies it as fast as it can; a
    trajectory nearer an obstacle than half the scene's clearance fails
    (exit 1) after writing the requested outputs.
    """
    with fail_cleanly():
        is_scene = mission.suffix.lower() in _SCENE_SUFFIXES
        if connect or mavlink:
            _fly_mavlink(mission, scene, is_scene, connect, sitl, speedup, json_out, model,
                         set_yaw_mode=set_yaw_mode, timeout=timeout)
            return
        if not sitl:
            raise MissionFileError("fly: choose --sitl (built-in simulator) or --connect URL (a MAVLink vehicle)")
        _check_output(trajectory, "--trajectory")
        _check_output(plot, "--plot")
        if model is not None:  # a bad --model fails before any planning or flying
            model_params(model)
        scn, start, wps, speed, label = _inputs(mission, scene)
        params = model_params(model, scn)
        if speed > params.max_speed:
            stderr.print(f"note: mission speed {speed:g} m/s exceeds the model's max_speed "
                         f"{params.max_speed:g} m/s; flying at {params.max_speed:g}", markup=False)
        dist = obstacle_distance(scn.obstacle_set) if scn is not None and len(scn.obstacles) else None
        ground = sim_ground(scn)
        check_above_ground(start, wps, ground)
        result = _run(params, start, wps, speed, dist, ground, show=not json_out and is_tty())
        _write_outputs(result, wps, trajectory, plot, label)
        _print_result(result, label, scn, json_out)
        _fail_unless_done(result, scn)


def _fail_unless_done(result, scn) -> None:
    """Exit 1 unless the flight finished, landed, and (with a scene) kept half the clearance."""
    if not result.finished:
        raise MissionPlanError(f"flight did not finish within {result.total_time:.0f} s simulated "
                               f"({len(result.reached)} of {result.n_waypoints} waypoints reached)")
    if not result.landed:
        raise MissionPlanError("the mission ends without landing (no NAV_LAND item): the vehicle is left "
                               "hovering after its last waypoint")
    if scn is not None:
        check_clearance(result, scn.vehicle.clearance)


def _print_result(result, label: str, scn, json_out: bool) -> None:
    """The flight's summary: one JSON object, or a table (and a note when there is no scene)."""
    if json_out:
        out = result.summary()
        out["finished"] = bool(result.finished and result.landed)  # a flight that never lands has not finished
        out["mission"] = label
        out["clearance_limit"] = SAFETY_FRACTION * scn.vehicle.clearance if scn is not None else None
        typer.echo(json_text(out, sort_keys=True))
        return
    stdout.print(_summary_table(result, label, scn))
    if scn is None:
        stderr.print("note: no --scene: times only, clearance not measured", markup=False)


def _fly_mavlink(mission: Path, scene: Path | None, is_scene: bool, connect, sitl: bool, speedup: float,
                 json_out: bool, model: str | None, **kw) -> None:
    """Hand a MAVLink flight to fly_mavlink; a scene is planned first into a temporary .plan."""
    import tempfile


    if not is_scene:
        fly_mavlink(mission, scene, connect, sitl, speedup, json_out, model, **kw)
        return
    if scene is not None:
        raise MissionFileError(f"--scene {scene}: not needed when MISSION is a scene ({mission})")

    with tempfile.TemporaryDirectory(prefix="missionplan-fly-") as tmp:
        plan_path = write_qgc_plan(from_plan(plan(load_scene(mission))), Path(tmp) / f"{mission.stem}.plan")
        fly_mavlink(plan_path, mission, connect, sitl, speedup, json_out, model, **kw)


def _run(params, start, wps, speed, dist, ground, show: bool):
    import sitl as sim  # noqa: PLC0415 - the numba-compiled simulator, loaded only to fly

    if not show:
        return sim.fly(params, start, wps, speed, obstacles=dist, ground=ground)
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("flying"), BarColumn(), TextColumn("{task.fields[t]:.0f} s simulated"),
                  TimeElapsedColumn(), console=stderr, transient=True) as bar:
        task = bar.add_task("fly", total=1.0, t=0.0)

        def progress(t, expected):
            bar.update(task, completed=min(t / max(expected, 1e-9), 0.99), t=t)

        return sim.fly(params, start, wps, speed, obstacles=dist, progress=progress, ground=ground)


def _write_outputs(result, wps, trajectory: Path | None, plot: Path | None, label: str) -> None:
    import sitl as sim  # noqa: PLC0415 - the numba-compiled simulator, loaded only to fly


    if trajectory is not None:
        write_atomic(trajectory, sim.trajectory_csv(result))
    if plot is not None:
        write_atomic(plot, sim.plot_positions(result, wps, title=f"{label}: {result.total_time:.1f} s"))
