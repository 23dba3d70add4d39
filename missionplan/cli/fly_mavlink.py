"""``missionplan fly --connect URL`` and ``fly --sitl --mavlink``: fly a mission over MAVLink.

`fly_mavlink` is called by the ``fly`` command (``cli/fly.py``). With
``connect`` it talks to whatever vehicle is there; with ``sitl`` it first
starts the built-in vehicle (`missionplan.mavlink.vehicle`) on a loopback port and
then does exactly the same, through MAVSDK.
"""

from __future__ import annotations

import math
import socket
import tempfile
import threading
from pathlib import Path

from ..errors import MissionFileError, SafetyError
from .app import is_tty, stderr, stdout
from ..export.read import load_flight_plan
from ..export.qgc_plan import write_qgc_plan
from ..mission import Mission
from ..planning.planner import plan
from ..scene import load_scene
from ..mavlink.vehicle import MavlinkVehicle
from ..export.qgc_plan import read_qgc_plan
from ..simulate import model_params

__all__ = ["fly_mavlink", "estimate_flight_s"]


def estimate_flight_s(path: Path) -> float:
    """Rough simulated seconds a mission file takes: path length at its speed, plus holds and climbs."""
    import numpy as np


    fp = load_flight_plan(path)
    pts = [fp.start]
    if fp.takeoff is not None:
        pts.append(fp.takeoff)
    pts += list(fp.positions)
    if fp.land is not None:
        pts.append(fp.land)
    length = float(np.linalg.norm(np.diff(np.array(pts, float), axis=0), axis=1).sum()) if len(pts) > 1 else 0.0
    speed = fp.speed or 1.0
    return length / speed + float(np.nansum(fp.hold)) + 2.0 * len(pts)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _mission_file(mission: Path | None, scene: Path | None, tmp: Path) -> Path:
    if mission is not None:
        return mission
    if scene is None:
        raise MissionFileError("fly: give a MISSION.plan (or a scene to plan one)")

    from_plan = getattr(Mission, "from_plan", None)
    if from_plan is None:
        raise MissionFileError("fly: build the mission first (missionplan build SCENE -o MISSION.plan)")
    out = tmp / "mission.plan"
    write_qgc_plan(from_plan(plan(load_scene(scene))), out)
    return out


def _start_sitl(scene: Path | None, plan_path: Path, speedup: float, model: str | None):
    """The built-in vehicle on a thread, sending to a free loopback port; returns (vehicle, stop, url)."""


    loaded = None
    home = None
    if scene is not None:

        loaded = load_scene(scene)
    else:
        home, _ = read_qgc_plan(plan_path)

    params = model_params(model, loaded)
    port = _free_udp_port()
    record: dict = {}

    def on_event(kind, data):
        if kind in ("landed", "crash"):
            record[kind] = data

    vehicle = MavlinkVehicle(home=home, scene=loaded, outs=[f"udpout://127.0.0.1:{port}"], speedup=speedup,
                             params=params, on_event=on_event)
    stop = threading.Event()
    thread = threading.Thread(target=vehicle.run, kwargs={"should_stop": stop.is_set}, daemon=True,
                              name="sitl-vehicle")
    thread.start()
    return vehicle, stop, thread, f"udpin://127.0.0.1:{port}", record


def fly_mavlink(mission: Path | None, scene: Path | None, connect: str | None, sitl: bool, speedup: float,
                json_out: bool, model: str | None, *, set_yaw_mode: bool = False, timeout: float = 10.0,
                flight_timeout: float | None = None) -> None:
    """Upload, verify, arm, start and follow a mission over MAVLink; print the summary.

    Raises
    ------
    MissionPlanError
        Bad input (exit 2), a link failure (LinkError), or a flight that did
        not end landed (SafetyError, exit 1). The CLI's ``fail_cleanly``
        turns these into one line.
    """
    from ..mavlink.client import VehicleLink, fly_mission, report_json  # noqa: PLC0415 - MAVSDK, loaded only by commands that talk to a vehicle

    if (connect is None) == (not sitl):
        raise MissionFileError("fly: give either --connect URL or --sitl --mavlink")
    with tempfile.TemporaryDirectory(prefix="missionplan-fly-") as tmp:
        plan_path = _mission_file(mission, scene, Path(tmp))
        est = estimate_flight_s(plan_path)
        vehicle = stop = thread = None
        record: dict = {}
        if sitl:
            vehicle, stop, thread, connect, record = _start_sitl(scene, plan_path, speedup, model)
            budget = flight_timeout or 60.0 + 4.0 * est / speedup
        else:
            budget = flight_timeout or 120.0 + 3.0 * est
        try:
            with VehicleLink(connect, timeout=timeout) as link:
                items, home = link.import_plan(plan_path)
                with _ProgressBar(enabled=is_tty() and not json_out) as bar:
                    report = fly_mission(link, items, home=home, set_yaw_mode=set_yaw_mode,
                                         flight_timeout=budget, on_progress=bar.update)
        finally:
            if stop is not None:
                stop.set()
                thread.join(5.0)
    for w in report.upload.warnings:
        stderr.print(f"warning: {w}", markup=False)
    stdout.print(report_json(report) if json_out else report.summary(), markup=False)
    if report.outcome != "landed":
        crash = next((t for t in report.statustext if "crash" in t), "")
        raise SafetyError(f"flight ended {report.outcome}" + (f" ({crash})" if crash else "")
                          + f" after {len(set(report.reached))} of {report.total} items")


class _ProgressBar:
    """A Rich progress bar on stderr: item i of N, distance, elapsed time."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self._bar = None
        self._task = None

    def __enter__(self):
        if self.enabled:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(TextColumn("item {task.completed:.0f} of {task.total:.0f}"), BarColumn(),
                                 TextColumn("{task.fields[dist]:.1f} m"), TimeElapsedColumn(), console=stderr,
                                 transient=True)
            self._bar.__enter__()
            self._task = self._bar.add_task("flight", total=1, dist=0.0)
        return self

    def update(self, p) -> None:
        if self._bar is not None:
            self._bar.update(self._task, completed=p.current, total=max(p.total, 1),
                             dist=p.distance_m if math.isfinite(p.distance_m) else 0.0)

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)


