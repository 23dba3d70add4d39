"""Following a flight from MAVSDK's telemetry: events in, a :class:`FlightReport` out.

Part of :mod:`missionplan.mavlink.client`. The client subscribes to MAVSDK's
streams and puts ``(kind, data)`` events on a queue; :func:`follow` reads
them until the flight ends. Kinds: ``"progress"`` (current, total),
``"position"`` (lat, lon, alt AMSL, relative alt), ``"on_ground"`` (bool),
``"armed"`` (bool), ``"text"`` (severity name, text). No MAVSDK needed, so
a test can feed it a queue.
"""

from __future__ import annotations

import math
import queue
import re
import time
from dataclasses import dataclass, field
from typing import Callable

from ..errors import LinkError
from ..geometry.geodesy import geodetic_to_enu
from .reports import FlightReport, Progress

__all__ = ["follow", "FlightState"]

_FLIGHT_TIME = re.compile(r"flight time ([0-9.]+) s")


@dataclass
class FlightState:
    """What is known of a flight so far."""

    total: int
    t0: float
    reached: list = field(default_factory=list)
    current: int = 0                     # items done
    prev_pos: tuple | None = None
    last_pos: tuple | None = None
    distance_m: float = 0.0
    armed_seen: bool = False
    disarmed: bool = False               # disarmed after having been armed
    on_ground: bool | None = None
    crashed: bool = False
    vehicle_flight_time_s: float | None = None
    statustext: list = field(default_factory=list)

    @property
    def finished(self) -> bool:
        return self.current >= self.total and self.total > 0


def _on_progress(st: FlightState, data) -> None:
    cur, tot = data
    if tot > 0 and cur > st.current:
        st.reached.extend(range(st.current, min(cur, tot)))
        st.current = min(cur, tot)


def _on_position(st: FlightState, data) -> None:
    lat, lon, amsl, _ = data
    if not (math.isfinite(lat) and math.isfinite(lon)):
        return
    st.last_pos = data
    if st.prev_pos is not None:
        d = geodetic_to_enu([lat], [lon], [amsl], st.prev_pos[:3])[0]
        st.distance_m += float(math.sqrt(float(d @ d)))
    st.prev_pos = data


def _on_armed(st: FlightState, armed) -> None:
    # A first False may be stale (from before arming): it counts once True was seen.
    st.armed_seen |= bool(armed)
    if not armed and st.armed_seen:
        st.disarmed = True


def _on_text(st: FlightState, data) -> None:
    """A STATUSTEXT: kept, and read for the vehicle's flight time and a crash."""
    level, text = data
    st.statustext.append(f"{level.lower()}: {text}")
    m = _FLIGHT_TIME.search(text)
    if m:
        st.vehicle_flight_time_s = float(m.group(1))
    if "crash" in text.lower():
        st.crashed = True


def _on_ground(st: FlightState, data) -> None:
    st.on_ground = bool(data)


_HANDLERS: dict[str, Callable] = {"progress": _on_progress, "position": _on_position, "on_ground": _on_ground,
                                  "armed": _on_armed, "text": _on_text}


def _outcome(st: FlightState) -> str | None:
    """"crashed", "landed", "disarmed", or None while the flight goes on."""
    if st.crashed and st.disarmed:
        return "crashed"
    # The landing item is reached on touchdown: on the ground or disarmed after it is the end.
    if st.finished and (st.disarmed or st.on_ground):
        return "landed"
    if st.disarmed and not st.finished:
        return "disarmed"
    return None


def _drain(events: queue.Queue, st: FlightState, seconds: float) -> None:
    """Collect the last messages (the flight time) and positions for a moment."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            kind, data = events.get(timeout=0.1)
        except queue.Empty:
            continue
        if kind == "text":
            _on_text(st, data)
        elif kind == "position":
            st.last_pos = data


def _report(st: FlightState, outcome: str, home) -> FlightReport:
    rep = FlightReport(outcome=outcome, total=st.total, reached=st.reached, in_order=st.reached == list(range(st.total)),
                       elapsed_s=time.monotonic() - st.t0, vehicle_flight_time_s=st.vehicle_flight_time_s,
                       distance_m=st.distance_m, statustext=st.statustext)
    if st.last_pos is not None:
        rep.final_position = list(st.last_pos)
        if home is not None:
            d = geodetic_to_enu([st.last_pos[0]], [st.last_pos[1]], [home[2]], home)[0]
            rep.landing_offset_m = float(math.hypot(d[0], d[1]))
    return rep


def follow(events: queue.Queue, total: int, *, home=None, timeout: float, silence_s: float = 10.0,
           on_progress: Callable | None = None) -> FlightReport:
    """Read flight events until the flight ends; the :class:`FlightReport` (without ``upload``).

    Raises
    ------
    LinkError
        No telemetry for ``silence_s`` seconds, or no end within ``timeout``.
    """
    st = FlightState(total=total, t0=time.monotonic())
    last_heard = st.t0
    while True:
        now = time.monotonic()
        if now - st.t0 > timeout:
            raise LinkError(f"flight not finished within {timeout:g} s (item {st.current} of {total} done)")
        if now - last_heard > silence_s:
            raise LinkError(f"lost the vehicle: no telemetry for {silence_s:g} s (item {st.current} of {total} done)")
        try:
            kind, data = events.get(timeout=0.2)
        except queue.Empty:
            continue
        last_heard = time.monotonic()
        _HANDLERS[kind](st, data)
        if on_progress is not None and kind in ("progress", "position"):
            on_progress(Progress(st.current, total, st.distance_m, time.monotonic() - st.t0,
                                 st.last_pos[3] if st.last_pos else math.nan))
        outcome = _outcome(st)
        if outcome is not None:
            if outcome == "landed":
                _drain(events, st, 0.5)
            return _report(st, outcome, home)
