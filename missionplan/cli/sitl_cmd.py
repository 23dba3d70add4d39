"""``missionplan sitl``: the built-in quadrotor as a MAVLink vehicle, like a PX4 SITL."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import MissionPlanError, SceneError
from .app import app, fail_cleanly, stderr, stdout, json_text
from ..export.dialects import check_autopilot
from ..mavlink.vehicle import DEFAULT_OUTS, MavlinkVehicle
from ..simulate import model_params
from ..scene import load_scene
from ..mavlink.arducopter import ArduCopterVehicle

__all__ = ["sitl", "parse_home"]


def parse_home(text: str) -> tuple[float, float, float]:
    """``LAT,LON,ALT`` (degrees, degrees, metres AMSL) as a tuple; SceneError naming ``--home`` otherwise."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        lat, lon, alt = (float(p) for p in parts)
    except ValueError:
        raise SceneError("--home", "expected LAT,LON,ALT (degrees, degrees, metres AMSL)", text) from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180) or not all(map(lambda v: v == v and abs(v) != float("inf"),
                                                                     (lat, lon, alt))):
        raise SceneError("--home", "latitude in [-90, 90], longitude in [-180, 180], all finite", text)
    return lat, lon, alt


@app.command()
def sitl(
    scene: Annotated[Path | None, typer.Option("--scene", exists=True, dir_okay=False,
                                               help="Stand at the scene's start; its obstacles can be hit.")] = None,
    home: Annotated[str | None, typer.Option("--home", help="LAT,LON,ALT to stand at, without a scene.")] = None,
    speedup: Annotated[float, typer.Option("--speedup", min=0.01, help="Simulated seconds per wall second.")] = 1.0,
    out: Annotated[list[str] | None, typer.Option("--out", help="udpout://HOST:PORT (or udpin://HOST:PORT; "
                                                  "port 0: a free port, printed as 'sitl: listening on URL'); "
                                                  "repeatable; replaces the defaults 127.0.0.1:14550 and :14540.")] = None,
    bind: Annotated[str, typer.Option("--bind", help="Local address of the vehicle's sockets.")] = "127.0.0.1",
    yaw_mode: Annotated[int, typer.Option("--yaw-mode", help="Initial MIS_YAWMODE (0: follow waypoint yaw, "
                                          "1: face the next waypoint, as PX4's default).")] = 0,
    model: Annotated[str | None, typer.Option("--model", help="paper or px4 (default: the scene's vehicle.model, "
                                              "else paper), or a quadrotor parameters YAML.")] = None,
    exit_after_landing: Annotated[bool, typer.Option("--exit-after-landing", help="Stop after the first landing "
                                                     "or crash and print the flight as JSON.")] = False,
    autopilot: Annotated[str, typer.Option("--autopilot", help="Personality: px4 (default) or ardupilot "
                                           "(ArduCopter: heartbeat, modes, mission order; docs/sitl.md).")] = "px4",
) -> None:
    """Run the built-in SITL quadrotor as a MAVLink vehicle until interrupted.

    It sends to 127.0.0.1:14550 (QGroundControl) and 127.0.0.1:14540 (MAVSDK),
    as PX4 SITL does, so `missionplan fly --connect udpin://127.0.0.1:14540`
    reaches it exactly as it would reach PX4.
    """
    with fail_cleanly():

        check_autopilot(autopilot)
        vehicle, flight = _make_vehicle(scene, home, speedup, out, bind, yaw_mode, model, exit_after_landing,
                                        autopilot)
        stderr.print(f"sitl: vehicle at {vehicle.home[0]:.7f}, {vehicle.home[1]:.7f}, {vehicle.home[2]:.2f} m; "
                     f"sending to {', '.join(lk.url for lk in vehicle.links)}; speedup {speedup:g}",
                     markup=False)
        for lk in vehicle.links:  # one line each, for scripts and tests: the port bound for udpin://HOST:0
            if lk.endpoint.mode == "in":
                stderr.print(f"sitl: listening on {lk.url}", markup=False)
        vehicle.run(should_stop=lambda: flight["end"])
        if exit_after_landing:
            stdout.print(json_text(flight["record"], sort_keys=True), markup=False)


def _make_vehicle(scene, home, speedup, out, bind, yaw_mode, model, exit_after_landing, autopilot="px4"):

    if (scene is None) == (home is None):
        raise SceneError("--scene/--home", "give exactly one of --scene SCENE.yaml or --home LAT,LON,ALT")
    loaded = None
    where = None
    if scene is not None:

        loaded = load_scene(scene)
        if loaded.origin is None:
            raise SceneError("origin", "the scene needs an origin to place the vehicle on the Earth")
    else:
        where = parse_home(home)

    params = model_params(model, loaded)
    flight = {"end": False, "record": {"reached": [], "statustext": []}}

    def on_event(kind, data):
        rec = flight["record"]
        if kind == "reached":
            rec["reached"].append([data["seq"], round(data["t"], 3)])
        elif kind == "statustext":
            rec["statustext"].append(data["text"])
            stderr.print(f"sitl: t={data['t']:.2f} s: {data['text']}", markup=False)
        elif kind in ("landed", "crash"):
            rec["outcome"] = "landed" if kind == "landed" else "crashed"
            rec.update({k: v for k, v in data.items() if k != "t"})
            rec["t"] = data["t"]
            if exit_after_landing:
                flight["end"] = True

    try:
        kw = dict(home=where, scene=loaded, outs=tuple(out) if out else DEFAULT_OUTS, speedup=speedup,
                  bind_host=bind, params=params, on_event=on_event)
        if autopilot == "ardupilot":

            vehicle = ArduCopterVehicle(**kw)
        else:
            vehicle = MavlinkVehicle(yaw_mode=yaw_mode, **kw)
    except ValueError as exc:
        raise SceneError("--out" if "://" in str(exc) else "sitl", str(exc)) from None
    except OSError as exc:
        raise MissionPlanError(f"sitl: cannot open the vehicle's sockets ({exc.strerror})") from None
    return vehicle, flight
