"""Software-in-the-loop simulation of the paper's quadrotor (Sections 2.1 and 3.1).

The vehicle of eqs. 1-3 (rotor lift and drag, eq. 2's inputs, rigid-body
dynamics with the gyroscopic term), three nested control loops tracking
``[x, y, z, psi]`` references, and the paper's waypoint switching. It knows
nothing about planning: it takes plain waypoints in local ENU metres.

Public API
----------
QuadrotorParams : parameters with documented defaults (``preset``, ``from_yaml``, ``replace``)
MODELS : the named models, ``("paper", "px4")``
Waypoint : one waypoint (takeoff / waypoint / land)
Ground : where the vehicle can stand (a ground plane, a platform at the start)
Flight : a steppable simulation (``step``, ``replace_waypoints``, state properties)
fly : run a Flight to its end -> FlightResult
leg_times : batch simulated time of polyline legs (edge weights)
"""

from __future__ import annotations

from sitl import _cache

_cache.sync()

from sitl.flight import Flight as Flight
from sitl.flight import Ground as Ground
from sitl.flight import Waypoint as Waypoint
from sitl.flight import fly as fly
from sitl.flight import leg_times as leg_times
from sitl.params import MODELS as MODELS
from sitl.params import ParamsError as ParamsError
from sitl.params import QuadrotorParams as QuadrotorParams
from sitl.result import COLUMNS as COLUMNS
from sitl.result import FlightResult as FlightResult
from sitl.result import plot_positions as plot_positions
from sitl.result import trajectory_csv as trajectory_csv

__all__ = [
    "QuadrotorParams",
    "ParamsError",
    "MODELS",
    "Waypoint",
    "Ground",
    "Flight",
    "fly",
    "leg_times",
    "FlightResult",
    "COLUMNS",
    "trajectory_csv",
    "plot_positions",
]
