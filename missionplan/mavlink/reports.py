"""What a MAVSDK session reports: item comparison, upload and flight reports, progress.

Part of :mod:`missionplan.mavlink.client`; plain data, no MAVSDK needed.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

__all__ = ["Progress", "UploadReport", "FlightReport", "compare_items", "item_tuple", "report_json"]


def item_tuple(item) -> tuple:
    """The fields of a MAVSDK raw ``MissionItem`` that a round trip must keep, in MAVLink order."""
    return (int(item.seq), int(item.frame), int(item.command), int(item.autocontinue), float(item.param1),
            float(item.param2), float(item.param3), float(item.param4), int(item.x), int(item.y), float(item.z),
            int(item.mission_type))


_FIELDS = ("seq", "frame", "command", "autocontinue", "param1", "param2", "param3", "param4", "x", "y", "z",
           "mission_type")


def _float_equal(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    # MAVLink params are float32: a round trip may keep only float32's 24-bit mantissa.
    return abs(a - b) <= 1e-6 * max(1.0, abs(a), abs(b))


def compare_items(sent, received) -> list[str]:
    """Differences between two raw item lists, beyond MAVLink's precision.

    Integer fields (sequence, frame, command, autocontinue, latitude and
    longitude in 1e-7 degrees, mission type) must be equal; float32 fields
    (param1-4, z) equal to float32 precision, NaN matching NaN. The
    ``current`` flag is not compared (a vehicle marks its current item).

    Returns
    -------
    list of str
        One line per difference (empty when the lists agree).

    Examples
    --------
    >>> from types import SimpleNamespace as I
    >>> a = I(seq=0, frame=3, command=16, autocontinue=1, param1=0.0, param2=0.3, param3=0.0,
    ...       param4=float("nan"), x=1, y=2, z=5.0, mission_type=0)
    >>> compare_items([a], [a])
    []
    >>> compare_items([a], [I(**{**vars(a), "x": 3})])
    ['item 0 (command 16): x sent 1, received 3']
    """
    out = []
    if len(sent) != len(received):
        out.append(f"{len(sent)} items sent, {len(received)} received")
    for k, (a, b) in enumerate(zip(sent, received)):
        ta, tb = item_tuple(a), item_tuple(b)
        for name, va, vb in zip(_FIELDS, ta, tb):
            same = _float_equal(va, vb) if isinstance(va, float) else va == vb
            if not same:
                out.append(f"item {k} (command {ta[2]}): {name} sent {va!r}, received {vb!r}")
    return out


@dataclass(frozen=True)
class Progress:
    """One progress update of a flight (what a progress bar shows)."""

    current: int        # items done (MAVSDK's mission progress: current == total at the end)
    total: int
    distance_m: float   # flown so far, from position telemetry
    elapsed_s: float    # wall-clock seconds since the mission started
    relative_alt_m: float


@dataclass
class UploadReport:
    """What an upload did. ``verified`` is True when the download matched item by item."""

    url: str
    autopilot: str
    items: int
    verified: bool = False
    yaw_mode: int | None = None
    yaw_mode_set: bool = False
    warnings: list = field(default_factory=list)
    connect_s: float = 0.0
    upload_s: float = 0.0
    verify_s: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        lines = [f"vehicle      {self.autopilot} on {self.url}",
                 f"uploaded     {self.items} items in {self.upload_s:.2f} s",
                 f"verified     {'identical after download' if self.verified else 'not verified'}"
                 f" ({self.verify_s:.2f} s)"]
        if self.yaw_mode is not None:
            lines.append(f"MIS_YAWMODE  {self.yaw_mode}" + (" (set by us)" if self.yaw_mode_set else ""))
        lines += [f"warning      {w}" for w in self.warnings]
        return "\n".join(lines)


@dataclass
class FlightReport:
    """How a flight went, from the vehicle's telemetry.

    ``outcome`` is "landed" (mission finished, on the ground), "crashed"
    (the vehicle reported a crash) or "disarmed" (it stopped before the end).
    ``reached`` lists item numbers in the order MAVSDK reported them done.
    """

    upload: UploadReport | None = None
    outcome: str = ""
    total: int = 0
    reached: list = field(default_factory=list)
    in_order: bool = False
    elapsed_s: float = 0.0
    vehicle_flight_time_s: float | None = None
    distance_m: float = 0.0
    landing_offset_m: float | None = None
    final_position: list | None = None
    statustext: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        ft = "" if self.vehicle_flight_time_s is None else f", vehicle clock {self.vehicle_flight_time_s:.2f} s"
        lines = ([self.upload.summary()] if self.upload is not None else []) + [
                 f"outcome      {self.outcome}",
                 f"items        {len(set(self.reached))} of {self.total} reached"
                 + (" in order" if self.in_order else " (not in order)"),
                 f"time         {self.elapsed_s:.1f} s wall{ft}",
                 f"distance     {self.distance_m:.1f} m"]
        if self.landing_offset_m is not None:
            lines.append(f"landing      {self.landing_offset_m:.2f} m from home")
        return "\n".join(lines)


def report_json(report) -> str:
    """One JSON object (NaN written as null)."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v
    return json.dumps(clean(report.to_dict()), sort_keys=True)
