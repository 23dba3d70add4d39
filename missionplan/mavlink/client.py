"""Missions to and from a MAVLink vehicle, through MAVSDK (the ``mavsdk`` 4.x package).

One code path for every vehicle: a PX4 SITL, a real drone, or the built-in
simulator (`missionplan.mavlink.vehicle`). :class:`VehicleLink` connects with a
MAVSDK connection URL (``udpin://127.0.0.1:14540``, ``udpout://HOST:PORT``,
``tcpout://HOST:PORT``, ``serial:///dev/ttyUSB0:57600``), then:

* `VehicleLink.upload` sends raw MAVLink items (MISSION_ITEM_INT, yaw in
  param4 of each waypoint) and `VehicleLink.download` reads them back;
  `compare_items` checks them item by item, to MAVLink's precision;
* `VehicleLink.check_yaw_mode` reads PX4's ``MIS_YAWMODE`` (PX4 follows
  waypoint yaw only when it is 0) and can set it;
* `VehicleLink.fly` arms, starts the mission and follows it to the landing.

Every wait is bounded: a vehicle that does not answer gives a
:class:`~missionplan.errors.LinkError` naming what it did not answer, never
a hang. The CLI imports this module only for the commands that talk to a vehicle.
The library never prints: progress and warnings go to callbacks.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from pathlib import Path
from typing import Callable

from mavsdk import ComponentType, Configuration, LogLevel, Mavsdk, log_subscribe
from mavsdk.exceptions import MavsdkError
from mavsdk.plugins.action import Action
from mavsdk.plugins.mission_raw import MissionRaw
from mavsdk.plugins.param import Param
from mavsdk.plugins.telemetry import LandedState, Telemetry

from ..errors import LinkError, MissionFileError
from ..export.qgc_plan import read_qgc_plan
from .follow import follow
from .reports import FlightReport, Progress, UploadReport, compare_items, item_tuple, report_json

__all__ = [
    "VehicleLink",
    "UploadReport",
    "FlightReport",
    "Progress",
    "compare_items",
    "item_tuple",
    "import_plan_items",
    "upload_mission",
    "fly_mission",
    "report_json",
]

log = logging.getLogger("missionplan")

_POSITIONAL_FRAMES = (0, 3, 5, 6)


_LOG_ROUTED = False


def _route_mavsdk_log() -> None:
    """Send MAVSDK's console log to the ``missionplan.mavsdk`` logger (warnings and errors only shown)."""
    global _LOG_ROUTED
    if _LOG_ROUTED:
        return
    mlog = logging.getLogger("missionplan.mavsdk")
    levels = {LogLevel.DEBUG: logging.DEBUG, LogLevel.INFO: logging.INFO, LogLevel.WARN: logging.WARNING,
              LogLevel.ERROR: logging.ERROR}

    def handler(level, message, file, line):
        mlog.log(levels.get(level, logging.INFO), "%s", message)
        return True  # no default console output

    log_subscribe(handler)
    _LOG_ROUTED = True


def _result_text(result) -> str:
    name = getattr(result, "name", str(result))
    return {
        "TIMEOUT": "no answer from the vehicle (timed out)",
        "DENIED": "the vehicle refused",
        "BUSY": "the vehicle is busy with another transfer",
        "NO_SYSTEM": "no vehicle connected",
        "PROTOCOL_ERROR": "the vehicle broke the mission protocol",
        "INT_MESSAGES_NOT_SUPPORTED": "the vehicle does not support MISSION_ITEM_INT",
        "TOO_MANY_MISSION_ITEMS": "too many items for the vehicle",
        "UNSUPPORTED": "the vehicle does not support an item",
        "INVALID_SEQUENCE": "the vehicle asked for items out of sequence",
        "TRANSFER_CANCELLED": "the transfer was cancelled",
        "COMMAND_DENIED": "the vehicle refused the command",
        "NO_MISSION_AVAILABLE": "no mission on the vehicle",
    }.get(name, name.lower().replace("_", " "))


class VehicleLink:
    """A MAVSDK connection to one autopilot; a context manager.

    Parameters
    ----------
    url : str
        MAVSDK connection URL, e.g. ``udpin://127.0.0.1:14540``.
    timeout : float
        Seconds to wait for the vehicle's heartbeat, and for each request.

    Raises
    ------
    LinkError
        The URL cannot be opened, or no autopilot is heard within ``timeout``.
    """

    def __init__(self, url: str, *, timeout: float = 10.0) -> None:
        self.url = url
        self.timeout = float(timeout)
        self._mavsdk = None
        self.system = None
        self.connect_s = 0.0

    # ------------------------------------------------------------ connection

    def __enter__(self) -> "VehicleLink":
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def open(self) -> None:
        _route_mavsdk_log()
        t0 = time.monotonic()
        self._mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            self._mavsdk.add_any_connection_with_handle(self.url)
        except MavsdkError as exc:  # MAVSDK's ConnectionError, with its result name
            self.close()
            raise LinkError(f"--connect {self.url}: cannot open ({exc})") from None
        box: list = []
        done = threading.Event()

        def found(system):
            box.append(system)
            done.set()

        handle = self._mavsdk.first_autopilot_async(self.timeout, found)
        finished = done.wait(self.timeout + 2.0)
        self._mavsdk.cancel_first_autopilot(handle)
        if not finished or not box or box[0] is None:
            self.close()
            raise LinkError(f"--connect {self.url}: no MAVLink autopilot heard within {self.timeout:g} s "
                            "(is the vehicle running and sending to this address?)")
        self.system = box[0]
        self.mission = MissionRaw(self.system)
        self.action = Action(self.system)
        self.param = Param(self.system)
        self.telemetry = Telemetry(self.system)
        self.connect_s = time.monotonic() - t0

    def close(self) -> None:
        if self._mavsdk is not None:
            self._mavsdk.destroy()
            self._mavsdk = None

    @property
    def autopilot(self) -> str:
        """"PX4", "ARDUPILOT", "GENERIC" or "UNKNOWN", from the heartbeat."""
        return self.system.autopilot_type().name

    # ------------------------------------------------------------ bounded calls

    def _wait_async(self, start: Callable, what: str, timeout: float | None = None):
        """Run a MAVSDK ``*_async`` call and wait for its callback, at most ``timeout`` s."""
        timeout = self.timeout if timeout is None else timeout
        box: list = []
        done = threading.Event()

        def callback(result, *rest):
            box.append((result, rest[:-1]))  # the last argument is MAVSDK's user_data
            done.set()

        start(callback)
        if not done.wait(timeout):
            raise LinkError(f"{what}: no answer from the vehicle within {timeout:g} s")
        return box[0]

    def _blocking(self, fn: Callable, what: str, timeout: float | None = None):
        """Run a blocking MAVSDK call in a daemon thread, waiting at most ``timeout`` s."""
        timeout = self.timeout if timeout is None else timeout
        box: list = []

        def run():
            try:
                box.append((True, fn()))
            except Exception as exc:  # handed to the caller's thread
                box.append((False, exc))

        th = threading.Thread(target=run, daemon=True, name=f"mavsdk {what}")
        th.start()
        th.join(timeout)
        if not box:
            raise LinkError(f"{what}: no answer from the vehicle within {timeout:g} s")
        ok, value = box[0]
        if not ok:
            raise value
        return value

    # ------------------------------------------------------------ missions

    def import_plan(self, path) -> tuple[list, tuple]:
        """Raw items of a QGroundControl .plan, read by MAVSDK's own importer, and its home.

        The file is first read by the project's reader
        (`missionplan.export.qgc_plan.read_qgc_plan`), which names what is
        wrong with a bad file; MAVSDK's result is then checked against it,
        because MAVSDK reads some forms (the 4-param + ``coordinate`` item)
        silently as latitude = longitude = 0.
        """
        return import_plan_items(path, self.mission)

    def upload(self, items, *, timeout: float | None = None) -> float:
        """Upload raw items (the vehicle's mission is replaced once all arrived); seconds taken."""
        timeout = max(self.timeout, 2.0 + 0.5 * len(items)) if timeout is None else timeout
        t0 = time.monotonic()
        try:
            result, _ = self._wait_async(lambda cb: self.mission.upload_mission_async(list(items), cb),
                                         f"mission upload ({len(items)} items)", timeout)
        except LinkError:
            try:
                self.mission.cancel_mission_upload()
            except MavsdkError:  # nothing to cancel
                pass
            raise
        if result.name != "SUCCESS":
            raise LinkError(f"mission upload ({len(items)} items) to {self.url} failed: {_result_text(result)}")
        return time.monotonic() - t0

    def download(self, *, timeout: float | None = None) -> list:
        """The vehicle's mission as raw items."""
        result, rest = self._wait_async(self.mission.download_mission_async, "mission download",
                                        timeout if timeout is not None else max(self.timeout, 10.0))
        if result.name != "SUCCESS":
            raise LinkError(f"mission download from {self.url} failed: {_result_text(result)}")
        return list(rest[0])

    def check_yaw_mode(self, *, set_zero: bool = False) -> tuple[int | None, bool, list]:
        """Read PX4's MIS_YAWMODE; set it to 0 when asked. Returns (value, was_set, warnings)."""
        if self.autopilot == "ARDUPILOT":
            return None, False, ["autopilot ARDUPILOT: ArduCopter ignores waypoint yaw (param 4); only CONDITION_YAW "
                                 "items set headings (missionplan build --autopilot ardupilot writes them)"]
        if self.autopilot != "PX4":
            return None, False, [f"autopilot {self.autopilot}: its yaw behaviour is not checked; make sure it "
                                 "follows waypoint yaw (param 4)"]
        try:
            value = int(self._blocking(lambda: self.param.get_param_int("MIS_YAWMODE"), "reading MIS_YAWMODE"))
        except (MavsdkError, LinkError) as exc:  # ParamError, or no answer
            return None, False, [f"could not read MIS_YAWMODE ({exc}); yaw setpoints may be ignored"]
        if value == 0:
            return 0, False, []
        if not set_zero:
            return value, False, [f"MIS_YAWMODE is {value}: PX4 will face the next waypoint and ignore the "
                                  "mission's yaw setpoints; pass --set-yaw-mode to set it to 0"]
        try:
            self._blocking(lambda: self.param.set_param_int("MIS_YAWMODE", 0), "setting MIS_YAWMODE")
            value = int(self._blocking(lambda: self.param.get_param_int("MIS_YAWMODE"), "reading MIS_YAWMODE"))
        except (MavsdkError, LinkError) as exc:  # ParamError, or no answer
            raise LinkError(f"--set-yaw-mode: could not set MIS_YAWMODE to 0 ({exc})") from None
        if value != 0:
            raise LinkError(f"--set-yaw-mode: MIS_YAWMODE reads {value} after setting it to 0")
        return 0, True, []

    # ------------------------------------------------------------ flying

    def fly(self, total: int, *, home=None, timeout: float, on_progress: Callable | None = None,
            silence_s: float = 10.0, upload: UploadReport | None = None) -> FlightReport:
        """Arm, start the uploaded mission and follow it until it lands (or fails).

        Parameters
        ----------
        total : int
            Items in the mission.
        home : (lat, lon, alt), optional
            Planned home, for the landing offset.
        timeout : float
            Wall-clock seconds the whole flight may take.
        on_progress : callable(Progress), optional
        silence_s : float
            Seconds without telemetry after which the vehicle counts as lost.
        upload : UploadReport, optional
            Kept in the report.

        Raises
        ------
        LinkError
            Arming or the mission start is refused, the vehicle goes silent,
            or the flight does not end within ``timeout``.
        """
        events: queue.Queue = queue.Queue()
        subs = self._subscribe(events)
        try:
            result, _ = self._wait_async(self.action.arm_async, "arming")
            if result.name != "SUCCESS":
                raise LinkError(f"arming refused: {_result_text(result)} ({result.name})")
            result, _ = self._wait_async(self.mission.start_mission_async, "mission start")
            if result.name != "SUCCESS":
                raise LinkError(f"mission start refused: {_result_text(result)} ({result.name})")
            report = follow(events, total, home=home, timeout=timeout, silence_s=silence_s, on_progress=on_progress)
        finally:
            for unsub, handle in subs:
                try:
                    unsub(handle)
                except MavsdkError:  # the plugin is gone already
                    pass
        report.upload = upload
        return report

    def _subscribe(self, events: queue.Queue) -> list:
        """Telemetry streams onto ``events`` as `missionplan.mavlink.follow` reads them; (unsubscribe, handle) pairs."""
        m, t = self.mission, self.telemetry
        return [
            (m.unsubscribe_mission_progress,
             m.subscribe_mission_progress(lambda p, u: events.put(("progress", (p.current, p.total))))),
            (t.unsubscribe_position, t.subscribe_position(lambda p, u: events.put(
                ("position", (p.latitude_deg, p.longitude_deg, p.absolute_altitude_m, p.relative_altitude_m))))),
            (t.unsubscribe_landed_state,
             t.subscribe_landed_state(lambda s, u: events.put(("on_ground", s == LandedState.ON_GROUND)))),
            (t.unsubscribe_armed, t.subscribe_armed(lambda a, u: events.put(("armed", a)))),
            (t.unsubscribe_status_text,
             t.subscribe_status_text(lambda s, u: events.put(("text", (s.type.name, s.text))))),
        ]


# ---------------------------------------------------------------- plan files


def import_plan_items(path, mission_raw) -> tuple[list, tuple]:
    """MAVSDK's import of a .plan, checked against the project's reader; see `VehicleLink.import_plan`.

    Returns
    -------
    items : list of mavsdk MissionRaw.MissionItem
    home : (lat deg, lon deg, alt m AMSL)
        The plan's ``plannedHomePosition``.
    """
    path = Path(path)
    home, ours = read_qgc_plan(path)  # MissionFileError naming the problem
    try:
        data = mission_raw.import_qgroundcontrol_mission(str(path))
    except MavsdkError as exc:  # MissionRawError with MAVSDK's reason
        raise MissionFileError(f"{path}: MAVSDK cannot import this plan ({exc})") from None
    items = list(data.mission_items)
    # For an ArduPilot vehicle MAVSDK's importer puts the home position in front as item 0
    # (ArduPilot's convention); it stays in the upload, and the check skips it.
    extra = 1 if len(items) == len(ours) + 1 and items[0].command == 16 else 0
    if len(items) - extra != len(ours):
        raise MissionFileError(f"{path}: MAVSDK read {len(items)} items, the plan has {len(ours)}")
    for k, (a, b) in enumerate(zip(items[extra:], ours)):
        if b.frame in _POSITIONAL_FRAMES and (abs(a.x - round(b.x * 1e7)) > 1 or abs(a.y - round(b.y * 1e7)) > 1):
            raise MissionFileError(f"{path}: item {k}: MAVSDK read latitude/longitude {a.x * 1e-7:.7f}, "
                                   f"{a.y * 1e-7:.7f}, the plan says {b.x:.7f}, {b.y:.7f}")
        if a.command != b.command:
            raise MissionFileError(f"{path}: item {k}: MAVSDK read command {a.command}, the plan says {b.command}")
    return items, home


def _yaw_warnings(items) -> list:
    missing = [k for k, it in enumerate(items) if it.command == 16 and not math.isfinite(it.param4)]
    if not missing:
        return []
    shown = ", ".join(map(str, missing[:8])) + (" ..." if len(missing) > 8 else "")
    return [f"{len(missing)} waypoints without a yaw setpoint (param 4 NaN): items {shown}"]


def upload_mission(link: VehicleLink, items, *, set_yaw_mode: bool = False, timeout: float | None = None,
                   home=None) -> UploadReport:
    """Check yaw handling, upload ``items``, download them back and compare.

    Raises
    ------
    LinkError
        The upload fails, or the vehicle's copy differs (the first
        differences are named).
    """
    rep = UploadReport(url=link.url, autopilot=link.autopilot, items=len(items), connect_s=link.connect_s)
    rep.warnings += _yaw_warnings(items)
    rep.yaw_mode, rep.yaw_mode_set, warn = link.check_yaw_mode(set_zero=set_yaw_mode)
    if link.autopilot == "ARDUPILOT" and any(int(it.command) == 115 for it in items):
        warn = []  # the ArduPilot dialect: headings in CONDITION_YAW, as ArduCopter wants
    rep.warnings += warn
    for w in rep.warnings:
        log.warning("%s", w)
    rep.upload_s = link.upload(items, timeout=timeout)
    t0 = time.monotonic()
    back = link.download(timeout=timeout)
    diff = compare_items(items, back)
    rep.verify_s = time.monotonic() - t0
    if diff:
        more = f" (and {len(diff) - 3} more)" if len(diff) > 3 else ""
        raise LinkError(f"the vehicle's mission differs from the one sent: {'; '.join(diff[:3])}{more}")
    rep.verified = True
    return rep


def fly_mission(link: VehicleLink, items, *, home=None, set_yaw_mode: bool = False, timeout: float | None = None,
                flight_timeout: float = 600.0, on_progress: Callable | None = None) -> FlightReport:
    """`upload_mission`, then `VehicleLink.fly`; returns the :class:`FlightReport`."""
    up = upload_mission(link, items, set_yaw_mode=set_yaw_mode, timeout=timeout, home=home)
    return link.fly(len(items), home=home, timeout=flight_timeout, on_progress=on_progress, upload=up)
