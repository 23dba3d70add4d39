"""Mission exporters and readers: .plan (QGroundControl), .waypoints (QGC WPL 110), MAVSDK.

Every format serialises the same `mission_items` list; see ``docs/outputs.md``.
MAVSDK helpers live in :mod:`missionplan.export.mavsdk` (imported on demand).
"""

from __future__ import annotations

from .items import MavItem as MavItem
from .items import home_position as home_position
from .items import mission_items as mission_items
from .qgc_plan import qgc_plan_dict as qgc_plan_dict
from .qgc_plan import qgc_plan_text as qgc_plan_text
from .qgc_plan import read_qgc_plan as read_qgc_plan
from .qgc_plan import write_qgc_plan as write_qgc_plan
from .qgc_wpl import qgc_wpl_lines as qgc_wpl_lines
from .qgc_wpl import read_qgc_wpl as read_qgc_wpl
from .qgc_wpl import write_qgc_wpl as write_qgc_wpl
from .read import FlightPlan as FlightPlan
from .read import load_flight_plan as load_flight_plan
from .read import read_mission_file as read_mission_file
from .read import waypoints_from_items as waypoints_from_items

__all__ = [
    "MavItem",
    "home_position",
    "mission_items",
    "qgc_plan_dict",
    "qgc_plan_text",
    "read_qgc_plan",
    "write_qgc_plan",
    "qgc_wpl_lines",
    "read_qgc_wpl",
    "write_qgc_wpl",
    "FlightPlan",
    "load_flight_plan",
    "read_mission_file",
    "waypoints_from_items",
]
