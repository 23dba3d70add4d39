"""Which autopilot a mission file was written for, which one answers, and refusing a mismatch.

A .plan says its dialect in ``mission.firmwareType`` (12 PX4, 3 ArduPilot;
QGroundControl's own values). The vehicle says its autopilot in every
HEARTBEAT (``autopilot``: MAV_AUTOPILOT_PX4 12, MAV_AUTOPILOT_ARDUPILOTMEGA 3),
which MAVSDK reports as ``System.autopilot_type()``.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import LinkError

__all__ = ["plan_autopilot", "system_autopilot", "check_dialect"]

_FIRMWARE = {12: "px4", 3: "ardupilot"}
_NAMES = {"px4": "PX4", "ardupilot": "ArduPilot"}


def plan_autopilot(path) -> str | None:
    """``"px4"``, ``"ardupilot"`` or None (a .waypoints file, or a firmwareType we do not know)."""
    path = Path(path)
    if path.suffix.lower() != ".plan":
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None  # the reader that follows names what is wrong
    mission = doc.get("mission") if isinstance(doc, dict) else None
    return _FIRMWARE.get(mission.get("firmwareType")) if isinstance(mission, dict) else None


def system_autopilot(system) -> str | None:
    """The autopilot of a MAVSDK ``System`` (from its heartbeat): ``"px4"``, ``"ardupilot"`` or None."""
    try:
        kind = system.autopilot_type()
    except Exception:  # an older MAVSDK without the call: nothing to compare
        return None
    return {"PX4": "px4", "ARDUPILOT": "ardupilot"}.get(getattr(kind, "name", ""))


def check_dialect(mission_dialect: str | None, vehicle: str | None, *, force: bool = False) -> str | None:
    """Refuse (LinkError, exit 1) a mission written for another autopilot; a warning text when forced."""
    if mission_dialect is None or vehicle is None or mission_dialect == vehicle:
        return None
    text = (f"the mission is written for {_NAMES[mission_dialect]} but the vehicle's heartbeat says "
            f"{_NAMES[vehicle]}")
    if not force:
        hint = "--autopilot ardupilot" if vehicle == "ardupilot" else "--autopilot px4"
        raise LinkError(f"{text}; rebuild it with `missionplan build ... {hint}`, or pass --force")
    return f"{text} (--force: uploaded anyway)"
