"""Which autopilot a MAVLink mission is written for: PX4 (default) or ArduPilot (ArduCopter).

`dialect_items` picks the item layout; every MAVLink format (.plan,
.waypoints, MAVSDK raw items) serialises the list it returns.
"""

from __future__ import annotations

from ..errors import ExportError
from .ardupilot import ardupilot_items
from .items import mission_items

__all__ = ["AUTOPILOTS", "check_autopilot", "dialect_items"]

AUTOPILOTS = ("px4", "ardupilot")


def check_autopilot(autopilot: str, field: str = "--autopilot") -> str:
    """``autopilot`` if known, else ExportError naming the accepted values."""
    if autopilot not in AUTOPILOTS:
        raise ExportError(f"{field}: unknown autopilot {autopilot!r}; accepted: {', '.join(AUTOPILOTS)}")
    return autopilot


def dialect_items(mission, autopilot: str = "px4") -> list:
    """The MAVLink items of ``mission`` in the layout ``autopilot`` flies as planned."""
    if check_autopilot(autopilot, "autopilot") == "ardupilot":
        return ardupilot_items(mission)
    return mission_items(mission)
