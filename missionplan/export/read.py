"""Read any mission file back to local ENU: the inverse of `mission_items`.

`waypoints_from_items` turns MAVLink items (ours, or a hand-edited .plan)
into a :class:`FlightPlan` the simulator and ``missionplan check`` use;
`read_mission_file` picks the reader from the file suffix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import MissionFileError
from ..geometry.geodesy import EXTENT_LIMIT, geodetic_to_enu, geodetic_to_enu_at_height
from .items import (
    DO_CHANGE_SPEED,
    DO_GIMBAL_MANAGER_PITCHYAW,
    DO_MOUNT_CONTROL,
    FRAME_GLOBAL,
    FRAME_GLOBAL_INT,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_GLOBAL_RELATIVE_ALT_INT,
    FRAME_MISSION,
    IMAGE_START_CAPTURE,
    NAV_LAND,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    MavItem,
)
from .qgc_plan import read_qgc_plan
from .qgc_wpl import read_qgc_wpl

__all__ = ["FlightPlan", "waypoints_from_items", "read_mission_file", "load_flight_plan"]

_ACTIONS = (DO_CHANGE_SPEED, DO_GIMBAL_MANAGER_PITCHYAW, DO_MOUNT_CONTROL, IMAGE_START_CAPTURE)


@dataclass(frozen=True, eq=False)
class FlightPlan:
    """A mission file's flight in local ENU metres.

    Attributes
    ----------
    home : (lat deg, lon deg, alt m AMSL)
    start : (3,)
        Home in local ENU (zeros when read without an ``origin``).
    takeoff : (3,) or None
        Top of the NAV_TAKEOFF climb; ``takeoff_yaw`` its param4 (compass deg, NaN = none).
    positions : (n, 3)
        NAV_WAYPOINT positions.
    yaw, hold, acceptance : (n,)
        param4 (compass degrees, NaN = no preference), param1 (s), param2
        (metres; NaN when 0 or unset: the autopilot default applies).
    item_index : (n,) int
        Index of each waypoint in ``items``.
    land : (3,) or None
        NAV_LAND position (ground level of its frame); ``land_yaw`` its param4.
    speed : float or None
        The first DO_CHANGE_SPEED's speed, m/s.
    rtl : bool
        A NAV_RETURN_TO_LAUNCH is present (our contract never writes one).
    actions : tuple of (int, MavItem)
        Known DO items (speed, gimbal, camera) with the number of waypoints before them.
    unknown : tuple of (int, MavItem)
        Items this reader does not interpret (index in ``items``), kept for the caller.
    items : tuple of MavItem
        Everything, in file order.
    """

    home: tuple
    start: np.ndarray
    takeoff: np.ndarray | None
    takeoff_yaw: float
    positions: np.ndarray
    yaw: np.ndarray
    hold: np.ndarray
    acceptance: np.ndarray
    item_index: np.ndarray
    land: np.ndarray | None
    land_yaw: float
    speed: float | None
    rtl: bool
    actions: tuple = field(default=())
    unknown: tuple = field(default=())
    items: tuple = field(default=())

    @property
    def warnings(self) -> list[str]:
        """Human-readable notes on what departs from our contract."""
        out = []
        if self.rtl:
            out.append("mission uses NAV_RETURN_TO_LAUNCH (its return ignores obstacles)")
        if self.takeoff is None:
            out.append("no NAV_TAKEOFF item")
        if self.land is None:
            out.append("no NAV_LAND item")
        for k, item in self.unknown:
            out.append(f"item {k}: command {item.command} in frame {item.frame} not interpreted")
        return out


def _local(items: list[MavItem], home, ref) -> np.ndarray:
    """Local ENU of positional items (rows follow ``items``)."""
    if not items:
        return np.zeros((0, 3))
    lat = np.array([it.x for it in items])
    lon = np.array([it.y for it in items])
    z = np.array([it.z for it in items])
    amsl = np.array([it.frame in (FRAME_GLOBAL, FRAME_GLOBAL_INT) for it in items])
    start = geodetic_to_enu([home[0]], [home[1]], [home[2]], ref)[0]
    # Frames 3 and 6: z is the local height above start (our exporters' convention).
    out = geodetic_to_enu_at_height(lat, lon, z + start[2], ref)
    if amsl.any():  # frames 0 and 5: metres AMSL, a plain geodetic conversion
        out[amsl] = geodetic_to_enu(lat[amsl], lon[amsl], z[amsl], ref)
    return out


def waypoints_from_items(items, home, origin=None) -> FlightPlan:
    """Interpret MAVLink items as a flight in local ENU metres.

    Parameters
    ----------
    items : list of MavItem
        As `read_qgc_plan` / `read_qgc_wpl` return them.
    home : (lat deg, lon deg, alt m AMSL)
        Home position; relative altitudes (frame 3) are above it.
    origin : Origin or (lat, lon, alt), optional
        Local frame to express the result in (the scene's). Without it the
        frame is centred on ``home``.

    Returns
    -------
    FlightPlan
        Exact inverse of `mission_items` for our files (positions agree to
        well below a millimetre); hand-edited files keep unknown items in
        ``unknown`` and say so in ``warnings``.

    Raises
    ------
    MissionFileError
        A positional command in a frame without a position.
    """
    items = list(items)
    home = (float(home[0]), float(home[1]), float(home[2]))
    _check_position("home", home[0], home[1], home[2])
    for k, it in enumerate(items):
        _check_item(k, it)
    ref = origin if origin is not None else home
    start = geodetic_to_enu([home[0]], [home[1]], [home[2]], ref)[0]
    where = _nav_positions(items, home, ref)
    _check_extent(start, where)
    walk = _Walk()
    for k, it in enumerate(items):
        walk.add(k, it, where)
    return FlightPlan(
        home=home,
        start=np.asarray(start, float),
        takeoff=None if walk.takeoff is None else np.asarray(walk.takeoff, float),
        takeoff_yaw=float(walk.takeoff_yaw),
        positions=np.array(walk.wp_pos, float).reshape(-1, 3),
        yaw=np.array(walk.wp_yaw, float),
        hold=np.array(walk.wp_hold, float),
        acceptance=np.array(walk.wp_acc, float),
        item_index=np.array(walk.wp_idx, int),
        land=None if walk.land is None else np.asarray(walk.land, float),
        land_yaw=float(walk.land_yaw),
        speed=walk.speed,
        rtl=walk.rtl,
        actions=tuple(walk.actions),
        unknown=tuple(walk.unknown),
        items=tuple(items),
    )


#: Largest |altitude| read, metres (above Everest, below the Dead Sea shore by far).
MAX_ALTITUDE = 20_000.0
#: Longest hold (param 1 of a waypoint) read, seconds.
MAX_HOLD = 3600.0


def _check_position(what: str, lat: float, lon: float, alt: float, *, nan_ok: bool = False) -> None:
    """Latitude in [-90, 90], longitude in [-180, 180], altitude finite and within :data:`MAX_ALTITUDE`."""
    for name, v, lim in (("latitude", lat, 90.0), ("longitude", lon, 180.0), ("altitude", alt, MAX_ALTITUDE)):
        if nan_ok and math.isnan(v):
            continue
        if not (math.isfinite(v) and -lim <= v <= lim):
            raise MissionFileError(f"{what}: {name} {v:.6g} is not a finite number in [{-lim:g}, {lim:g}]")


def _check_item(k: int, it: MavItem) -> None:
    """Ranges and finiteness of one item's position and hold (NaN lat/lon: take-off or landing in place)."""
    if it.command in _NAV and it.frame in _POSITION_FRAMES:
        in_place = it.command != NAV_WAYPOINT
        _check_position(f"items[{k}]", it.x, it.y, it.z, nan_ok=in_place)
    if it.command == NAV_WAYPOINT:
        hold = it.params[0]
        if not (math.isnan(hold) or 0.0 <= hold <= MAX_HOLD):
            raise MissionFileError(f"items[{k}]: hold (param 1) {hold:.6g} s is not in [0, {MAX_HOLD:g}]")


def _check_extent(start, where: dict) -> None:
    """Every position within :data:`~missionplan.geometry.geodesy.EXTENT_LIMIT` of the local origin."""
    for k, p in [(-1, start)] + sorted(where.items()):
        far = float(np.abs(p).max())
        if far > EXTENT_LIMIT:
            what = "home" if k < 0 else f"items[{k}]"
            raise MissionFileError(f"{what}: {far / 1000:.6g} km from the local origin (the scene or home), beyond "
                                   f"the extent limit {EXTENT_LIMIT / 1000:g} km")


_POSITION_FRAMES = (FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT)
_NAV = (NAV_TAKEOFF, NAV_WAYPOINT, NAV_LAND)


def _nav_positions(items: list[MavItem], home: tuple, ref) -> dict:
    """Item index -> local ENU position of each take-off, waypoint and landing item."""
    positional_idx = []
    for k, it in enumerate(items):
        if it.command in _NAV:
            if it.frame not in _POSITION_FRAMES:
                raise MissionFileError(
                    f"items[{k}]: command {it.command} in frame {it.frame}; frames 0, 3, 5, 6 carry a position")
            if not (math.isfinite(it.x) and math.isfinite(it.y)):
                if it.command == NAV_WAYPOINT:
                    raise MissionFileError(f"items[{k}]: waypoint without latitude / longitude")
            positional_idx.append(k)
    # Take-off and landing without lat/lon (NaN) happen at the current position: use home.
    filled = [MavItem(it.command, it.frame, it.params,
                      it.x if math.isfinite(it.x) else home[0],
                      it.y if math.isfinite(it.y) else home[1],
                      it.z if math.isfinite(it.z) else 0.0, it.autocontinue)
              for it in (items[k] for k in positional_idx)]
    return dict(zip(positional_idx, _local(filled, home, ref)))


class _Walk:
    """The items read in file order, sorted into take-off, waypoints, landing, actions and the rest."""

    def __init__(self) -> None:
        self.takeoff = self.land = None
        self.takeoff_yaw = self.land_yaw = math.nan
        self.wp_pos, self.wp_yaw, self.wp_hold, self.wp_acc, self.wp_idx = [], [], [], [], []
        self.speed = None
        self.rtl = False
        self.actions, self.unknown = [], []

    def add(self, k: int, it: MavItem, where: dict) -> None:
        c = it.command
        if c == NAV_TAKEOFF and self.takeoff is None:
            self.takeoff, self.takeoff_yaw = where[k], it.params[3]
        elif c == NAV_WAYPOINT:
            self._waypoint(k, it, where[k])
        elif c == NAV_LAND and self.land is None:
            self.land, self.land_yaw = where[k], it.params[3]
        elif c == NAV_RETURN_TO_LAUNCH:
            self.rtl = True
            self.unknown.append((k, it))
        elif c in _ACTIONS and it.frame == FRAME_MISSION:
            if c == DO_CHANGE_SPEED and self.speed is None and math.isfinite(it.params[1]) and it.params[1] > 0:
                self.speed = float(it.params[1])
            self.actions.append((len(self.wp_pos), it))
        else:
            self.unknown.append((k, it))

    def _waypoint(self, k: int, it: MavItem, position) -> None:
        self.wp_pos.append(position)
        self.wp_yaw.append(it.params[3])
        self.wp_hold.append(it.params[0] if math.isfinite(it.params[0]) else 0.0)
        acc = it.params[1]
        self.wp_acc.append(acc if math.isfinite(acc) and acc > 0 else math.nan)
        self.wp_idx.append(k)


def read_mission_file(path) -> tuple[tuple[float, float, float], list[MavItem]]:
    """Home and items of a ``.plan`` or ``.waypoints`` / ``.txt`` (QGC WPL) file.

    Raises
    ------
    MissionFileError
        Unknown suffix, or the file is malformed (see the format's reader).
    """

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".plan":
        return read_qgc_plan(path)
    if suffix in (".waypoints", ".txt", ".mission"):
        return read_qgc_wpl(path)
    raise MissionFileError(f"{path}: unknown mission format {suffix!r} (expected .plan or .waypoints)")


def load_flight_plan(path, origin=None) -> FlightPlan:
    """`read_mission_file` then `waypoints_from_items` (errors name the file)."""
    home, items = read_mission_file(path)
    try:
        return waypoints_from_items(items, home, origin)
    except MissionFileError as exc:
        raise MissionFileError(f"{path}: {exc}") from None
