"""The simulated vehicle's reading of its stored mission: items -> the waypoints it flies.

Part of :mod:`missionplan.mavlink.vehicle`. The items are read with the
project's reader (`missionplan.export.read.waypoints_from_items`) and turned
into simulator waypoints the same way ``missionplan fly --sitl`` does
(`missionplan.simulate.flightplan_waypoints`), so the MAVLink vehicle and the
plain bridge fly a file alike.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..export.items import MavItem
from ..export.read import waypoints_from_items
from ..simulate import flightplan_waypoints

__all__ = ["OnboardPlan", "onboard_plan", "face_next"]

# MAV_FRAME_GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_INT, GLOBAL_RELATIVE_ALT_INT: x, y are degrees * 1e7 on the wire
_POSITIONAL_FRAMES = (0, 3, 5, 6)
_NAV_WAYPOINT, _NAV_LAND, _NAV_TAKEOFF = 16, 21, 22


@dataclass
class OnboardPlan:
    """A stored mission made ready to fly: waypoints and their item numbers."""

    waypoints: list
    wp_seq: list          # item seq of each waypoint
    after: dict           # waypoint index -> seqs of the action items that follow it
    leading: list         # action items before the first waypoint
    speed: float | None


def face_next(wps: list, position, yaw_deg: float) -> list:
    """PX4's MIS_YAWMODE = 1: each waypoint faces along the leg that reaches it (take-off and landing keep it)."""
    out = []
    prev = np.asarray(position, float)
    yaw = float(yaw_deg)
    for w in wps:
        d = np.asarray(w.position, float) - prev
        if w.kind == "waypoint" and math.hypot(d[0], d[1]) > 1e-6:
            yaw = math.degrees(math.atan2(d[0], d[1])) % 360.0
        out.append(dataclasses.replace(w, yaw_deg=yaw))
        prev = np.asarray(w.position, float)
    return out


def _mav_items(items: list) -> list[MavItem]:
    """Stored item tuples (frame, command, autocontinue, p1-p4, x, y, z) as `MavItem`."""
    out = []
    for fr, cmd, ac, p1, p2, p3, p4, x, y, z in items:
        if fr in _POSITIONAL_FRAMES:
            out.append(MavItem(cmd, fr, (p1, p2, p3, p4), x * 1e-7, y * 1e-7, z, bool(ac)))
        else:
            out.append(MavItem(cmd, fr, (p1, p2, p3, p4), float(x), float(y), z, bool(ac)))
    return out


def _flown_seqs(mav_items: list[MavItem], fp) -> list[int]:
    """Item seq of each flown waypoint: take-off, the read waypoints, landing."""
    nav_seq = [k for k, it in enumerate(mav_items) if it.command in (_NAV_WAYPOINT, _NAV_LAND, _NAV_TAKEOFF)]
    seqs = []
    if fp.takeoff is not None:
        seqs.append(next(k for k in nav_seq if mav_items[k].command == _NAV_TAKEOFF))
    seqs += [int(k) for k in fp.item_index]
    if fp.land is not None:
        seqs.append(next(k for k in nav_seq if mav_items[k].command == _NAV_LAND))
    return seqs


def _attach_actions(n_items: int, seqs: list[int]) -> tuple[dict, list]:
    """Items that are not flown (actions, unknown commands) run right after the waypoint before them."""
    order = sorted(range(len(seqs)), key=lambda k: seqs[k])
    flown = set(seqs)
    after: dict = {}
    leading = []
    for k in range(n_items):
        if k in flown:
            continue
        before = [j for j in order if seqs[j] < k]
        if before:
            after.setdefault(before[-1], []).append(k)
        else:
            leading.append(k)
    return after, leading


def onboard_plan(items: list, *, home, origin, scene, default_speed: float, acceptance: float,
                 yaw_mode: int, position, yaw_deg: float) -> OnboardPlan:
    """Interpret stored items as the waypoints to fly.

    Raises `MissionFileError` (or `SafetyError` with a scene) for a mission
    this vehicle cannot fly.
    """
    mav_items = _mav_items(items)
    fp = waypoints_from_items(mav_items, home, origin)
    if fp.speed is None and scene is None:
        fp = dataclasses.replace(fp, speed=default_speed)
    # The same waypoints as plain `missionplan fly --sitl` flies from this file.
    _, wps, _ = flightplan_waypoints(fp, scene, acceptance=acceptance)
    if yaw_mode != 0:
        wps = face_next(wps, position, yaw_deg)
    seqs = _flown_seqs(mav_items, fp)
    after, leading = _attach_actions(len(mav_items), seqs)
    return OnboardPlan(wps, seqs, after, leading, fp.speed)
