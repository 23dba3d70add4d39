"""``missionplan upload``: send a mission to a vehicle over MAVLink and verify it."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import app, fail_cleanly, stderr, stdout
from ..mavlink.dialect import check_dialect, plan_autopilot, system_autopilot

__all__ = ["upload"]


@app.command()
def upload(
    mission: Annotated[Path, typer.Argument(exists=True, dir_okay=False, help="QGroundControl .plan file.")],
    connect: Annotated[str, typer.Option("--connect", help="MAVSDK connection URL, e.g. udpin://127.0.0.1:14540, "
                                         "udpout://HOST:PORT, tcpout://HOST:PORT, serial:///dev/ttyUSB0:57600.")],
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON object.")] = False,
    set_yaw_mode: Annotated[bool, typer.Option("--set-yaw-mode", help="On PX4, set MIS_YAWMODE to 0 so that the "
                                               "vehicle follows the waypoints' yaw.")] = False,
    timeout: Annotated[float, typer.Option("--timeout", min=0.5, help="Seconds to wait for the vehicle and for "
                                           "each request.")] = 10.0,
    force: Annotated[bool, typer.Option("--force", help="Upload even when the vehicle's autopilot (from its "
                                        "heartbeat) is not the one the mission was written for.")] = False,
) -> None:
    """Upload MISSION to a MAVLink vehicle through MAVSDK, download it back and compare item by item."""
    from ..mavlink.client import VehicleLink, report_json, upload_mission  # noqa: PLC0415 - MAVSDK, loaded only by commands that talk to a vehicle

    with fail_cleanly():
        with VehicleLink(connect, timeout=timeout) as link:
            forced = check_dialect(plan_autopilot(mission), system_autopilot(link.system), force=force)
            items, home = link.import_plan(mission)
            report = upload_mission(link, items, set_yaw_mode=set_yaw_mode, home=home)
        if forced:
            stderr.print(f"warning: {forced}", markup=False)
        for w in report.warnings:
            stderr.print(f"warning: {w}", markup=False)
        if json_out:
            stdout.print(report_json(report), markup=False)
        else:
            stdout.print(report.summary(), markup=False)
