"""The one flight-time estimate and the one mission item count.

* :func:`estimate_flight_time`: seconds to fly a polyline (take-off climb,
  legs between stops, holds, heading turns, landing descent) for the
  simulator model the scene's ``vehicle.model`` names (``"paper"`` or
  ``"px4"``, :func:`time_model`). The same estimate serves the build report,
  ``missionplan check``, the sortie split and the VRP, so a sortie the split
  accepts passes the check. In the ArduPilot dialect it adds the longer
  holds :func:`ardupilot_hold_extra` gives, the formula the exporter writes.
* :func:`mission_item_count`: MAVLink items of a mission.

Each model's constants were measured on the simulator (``sitl``, presets of
the same names) and are re-measured by ``tests/simulator/test_estimate.py``;
the estimate is within 3 % of the simulated flight time on every shipped
scene (``benchmarks/sitl.py``).

Units: metres (local ENU), seconds, m/s, degrees for headings.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from .core import path_yaw

__all__ = [
    "ACCEL",
    "CLIMB_SPEED",
    "DESCENT_SPEED",
    "STOP_OVERHEAD",
    "TimeModel",
    "time_model",
    "jerk_limited_time",
    "estimate_flight_time",
    "flight_time_parts",
    "rest_to_rest_time",
    "mission_item_count",
    "items_per_stop",
    "item_count",
    "FIXED_ITEMS",
    "polyline_yaw",
    "path_flight_time",
    "path_headings",
    "stretch_time",
    "ARDUPILOT_YAW_RATE",
    "ARDUPILOT_SETTLE",
    "ardupilot_hold_extra",
    "settle_times",
]

#: Trapezoid acceleration of :func:`rest_to_rest_time` (m/s^2): the paper
#: model's braking plan (``sitl.QuadrotorParams.brake_accel``).
ACCEL = 2.0
#: Vertical take-off speed, m/s (PX4 ``MPC_TKO_SPEED`` default 1.5), capped by ``max_speed``.
CLIMB_SPEED = 1.5
#: Landing descent speed, m/s (PX4 ``MPC_LAND_SPEED`` default 0.7), capped by ``max_speed``.
DESCENT_SPEED = 0.7
#: Paper model: seconds each stop leg costs beyond L / v (accelerating, braking, settling).
STOP_OVERHEAD = 1.06
#: ArduPilot dialect: turn rate asked of CONDITION_YAW, deg/s (ArduCopter's own default, ATC_SLEW_YAW, is 60).
ARDUPILOT_YAW_RATE = 45.0
#: ArduPilot dialect: seconds added to every stop's hold after the turn, for the yaw to settle.
ARDUPILOT_SETTLE = 1.0


@dataclass(frozen=True)
class TimeModel:
    """How long one simulator model takes, in closed form (seconds; measured on ``sitl``).

    Attributes
    ----------
    name : "paper" or "px4"
    stop_overhead : seconds per horizontal stop leg beyond the travel time of :meth:`leg` (paper:
        1.06 s, measured flat from 0.5 to 20 m legs; px4: 0, the jerk-limited profile holds it all).
    vertical_overhead : the same for a vertical leg (paper: 0.80 s: thrust acts at once, no tilt
        first); between, :meth:`overhead` interpolates.
    climb_speed, climb_extra : the take-off climb of h metres takes ``h / climb_speed + climb_extra``
        (paper); px4 flies it as a jerk-limited leg at MPC_TKO_SPEED.
    descent_speed, descent_extra : the landing descent, likewise.
    yaw_rate, yaw_extra : a stop whose heading turns by d degrees is reached no sooner than
        ``(d - yaw_tolerance) / yaw_rate + yaw_extra`` after its waypoint becomes active.
    accel, jerk : px4 only: MPC_ACC_HOR and MPC_JERK_AUTO of :meth:`leg`.
    max_speed : the model's speed bound (``sitl.QuadrotorParams.max_speed``): the simulator
        clips ``vehicle.max_speed`` to it, and so does :meth:`speed`.
    """

    name: str
    stop_overhead: float
    vertical_overhead: float
    climb_speed: float
    climb_extra: float
    descent_speed: float
    descent_extra: float
    yaw_rate: float
    yaw_tolerance: float
    yaw_extra: float
    accel: float = 3.0
    jerk: float = 4.0
    max_speed: float = 1.1

    def speed(self, vehicle) -> float:
        """The cruise speed the model flies ``vehicle`` at, m/s."""
        return min(float(vehicle.max_speed), self.max_speed)

    def leg(self, length, speed: float) -> np.ndarray:
        """Seconds of straight legs of ``length`` metres from rest to rest, without :attr:`stop_overhead`."""
        L = np.maximum(np.asarray(length, float), 0.0)
        if self.name == "px4":
            return jerk_limited_time(L, speed, self.accel, self.jerk)
        return L / speed

    def overhead(self, chord) -> np.ndarray:
        """Seconds per stop leg of chord vectors (m, 3): horizontal legs :attr:`stop_overhead`.

        Measured on the paper model: 1.06 s at 0 deg elevation, 0.98 at 30,
        0.90 at 45, 0.82 at 60, 0.80 at 90; the ramp in cos(elevation) from
        0.5 to 1 fits these within 0.02 s.
        """
        c = np.atleast_2d(np.asarray(chord, float))
        norm = np.linalg.norm(c, axis=1)
        cos = np.where(norm > 1e-9, np.linalg.norm(c[:, :2], axis=1) / np.maximum(norm, 1e-12), 1.0)
        w = np.clip(2.0 * cos - 1.0, 0.0, 1.0)
        return self.vertical_overhead + (self.stop_overhead - self.vertical_overhead) * w

    def turn_wait(self, turn, travel) -> np.ndarray:
        """Seconds a stop waits for its heading: a turn of ``turn`` degrees against ``travel`` seconds of flying."""
        turn = np.asarray(turn, float)
        need = np.where(turn > self.yaw_tolerance, (turn - self.yaw_tolerance) / self.yaw_rate + self.yaw_extra, 0.0)
        return np.maximum(need - travel, 0.0)

    def climb(self, height, speed: float) -> float:
        """Seconds of the vertical take-off climb."""
        h = max(float(height), 0.0)
        if self.name == "px4":  # vertical: min(MPC_ACC_UP_MAX, MPC_ACC_DOWN_MAX) = 3 = MPC_ACC_HOR
            return float(jerk_limited_time(h, self.climb_speed, self.accel, self.jerk))
        return h / min(speed, self.climb_speed) + (self.climb_extra if h > 0 else 0.0)

    def descent(self, height, speed: float) -> float:
        """Seconds of the landing descent, to touchdown."""
        h = max(float(height), 0.0)
        v = self.descent_speed if self.name == "px4" else min(speed, self.descent_speed)
        return h / v + (self.descent_extra if h > 0 else 0.0)


_MODELS = {
    # measured with sitl.QuadrotorParams.preset("paper"), 1.1 m/s (tests/simulator/test_estimate.py)
    "paper": TimeModel("paper", stop_overhead=STOP_OVERHEAD, vertical_overhead=0.80, climb_speed=1.1, climb_extra=0.81,
                       descent_speed=1.1, descent_extra=0.32, yaw_rate=45.0, yaw_tolerance=0.0, yaw_extra=1.33),
    # PX4 defaults (docs/sitl.md): MPC_TKO_SPEED 1.5, MPC_LAND_SPEED 0.7, MPC_YAWRAUTO_MAX 45, MIS_YAW_ERR 12
    "px4": TimeModel("px4", stop_overhead=0.0, vertical_overhead=0.0, climb_speed=1.5, climb_extra=0.0, descent_speed=0.7,
                     descent_extra=0.71, yaw_rate=45.0, yaw_tolerance=12.0, yaw_extra=0.27,
                     max_speed=12.0),
}


def time_model(vehicle) -> TimeModel:
    """The :class:`TimeModel` of ``vehicle.model`` (``"paper"`` when the vehicle has none)."""
    return _MODELS[getattr(vehicle, "model", "paper")]


def jerk_limited_time(length, speed: float, accel: float, jerk: float) -> np.ndarray:
    """Seconds of the time-optimal rest-to-rest profile over ``length`` metres (|v| <= speed, |a| <= accel, |j| <= jerk).

    Examples
    --------
    >>> round(float(jerk_limited_time(30.0, 1.1, 3.0, 4.0)), 3)  # 30 / 1.1 + 2 sqrt(1.1 / 4)
    28.322
    """
    L = np.maximum(np.asarray(length, float), 0.0)

    def ramp(w):  # seconds from rest to speed w and back to zero acceleration
        return np.where(w >= accel * accel / jerk, w / accel + accel / jerk, 2.0 * np.sqrt(np.maximum(w, 0.0) / jerk))

    full = L / speed + ramp(speed)
    w_sat = (-accel / jerk + np.sqrt((accel / jerk) ** 2 + 4.0 * L / accel)) * accel / 2.0
    w = np.where(w_sat >= accel * accel / jerk, w_sat, np.cbrt(L * L * jerk / 4.0))
    return np.where(L >= speed * ramp(speed), full, 2.0 * ramp(w))


def rest_to_rest_time(length, speed: float, accel: float = ACCEL) -> np.ndarray:
    """Seconds to fly ``length`` metres from rest to rest: trapezoid (or triangle) profile.

    The one rest-to-rest time: the flight-time estimate, the sortie split and
    VRP, and ``cost: time`` use it. Accelerate at ``accel`` (m/s^2) to
    ``speed`` (m/s), cruise, brake to a stop; a triangle when the leg is too
    short to reach ``speed``.

    Examples
    --------
    >>> float(rest_to_rest_time(11.0, 1.0, 1.0))
    12.0
    >>> rest_to_rest_time([11.0, 0.5], speed=1.1, accel=0.5).round(3).tolist()
    [12.2, 2.0]
    """
    if not (speed > 0 and accel > 0):
        raise ValueError(f"speed and accel must be positive (got {speed!r}, {accel!r})")
    L = np.maximum(np.asarray(length, float), 0.0)
    ramp = speed * speed / accel  # metres spent accelerating plus braking
    return np.where(L >= ramp, L / speed + speed / accel, 2.0 * np.sqrt(L / accel))


def _turns(yaw, n: int) -> np.ndarray:
    """Degrees the heading turns on arriving at each vertex (0 where unknown)."""
    if yaw is None:
        return np.zeros(n)
    y = np.asarray(yaw, float).reshape(-1)
    if y.shape != (n,):
        raise ValueError(f"yaw: one heading per polyline vertex expected ({n}), got {y.shape}")
    prev = np.concatenate([[np.nan], y[:-1]])
    d = np.abs((y - prev + 180.0) % 360.0 - 180.0)
    return np.where(np.isfinite(d), d, 0.0)


def ardupilot_hold_extra(turn) -> np.ndarray:
    """Seconds the ArduPilot dialect adds to a stop's hold for a heading turn of ``turn`` degrees.

    The turn at :data:`ARDUPILOT_YAW_RATE` plus :data:`ARDUPILOT_SETTLE`,
    rounded up to 0.1 s. The one formula: the exporter
    (`missionplan.export.ardupilot`, through :func:`settle_times`) writes it
    into each NAV_WAYPOINT's hold, and the flight-time estimate counts it.

    Examples
    --------
    >>> ardupilot_hold_extra([0.0, 90.0, 100.0]).tolist()
    [1.0, 3.0, 3.3]
    """
    turn = np.asarray(turn, float)
    return np.ceil(10.0 * (turn / ARDUPILOT_YAW_RATE + ARDUPILOT_SETTLE)) / 10.0


def settle_times(yaw, stop) -> np.ndarray:
    """Seconds each stop's hold is lengthened in the ArduPilot dialect (0 elsewhere).

    ``yaw`` and ``stop`` are a mission's (one per waypoint); the turn is from
    the previous waypoint's heading (the first waypoint's: none).
    """
    yaw = np.asarray(yaw, float).reshape(-1)
    stop = np.asarray(stop, bool).reshape(-1)
    before = np.r_[yaw[:1], yaw[:-1]]
    turn = np.abs((yaw - before + 180.0) % 360.0 - 180.0)
    return np.where(stop, ardupilot_hold_extra(np.where(stop, turn, 0.0)), 0.0)


def _stop_waits(tm: TimeModel, autopilot: str, turn, travel, is_stop) -> np.ndarray:
    """Seconds each rest vertex waits for its heading beyond its hold.

    Both dialects: the arrival waits for the turn (:meth:`TimeModel.turn_wait`;
    ArduCopter's CONDITION_YAW turns from the start of the leg, as PX4 does).
    ArduPilot dialect: the hold is also lengthened by
    :func:`ardupilot_hold_extra`, counted here with the wait.
    """
    wait = np.where(is_stop, tm.turn_wait(turn, travel), 0.0)
    if autopilot == "ardupilot":
        return wait + np.where(is_stop, ardupilot_hold_extra(turn), 0.0)
    return wait


def _px4_segments(p, rest, acc, speed) -> np.ndarray:
    """Seconds of each segment ``p[k] -> p[k + 1]`` as the PX4 model's reference flies it."""
    import sitl  # the simulator's own trajectory planner, so the estimate and the flight agree
    from sitl import px4  # noqa: PLC0415 - numba-compiled PX4 trajectory model, loaded for vehicle.model px4 only

    P = sitl.QuadrotorParams.preset("px4").packed()
    return px4.timeline(np.ascontiguousarray(p[1:]), rest[1:].astype(np.int64), np.full(len(p) - 1, acc),
                        float(speed), P, p[0].copy(), True)


def _leg_seconds(tm: TimeModel, p, seg, rest, lo, hi, speed, vehicle) -> tuple[float, np.ndarray, np.ndarray]:
    """(seconds of the horizontal part, seconds of each stop leg, seconds of each leg's last segment)."""
    cuts = np.flatnonzero(rest[lo : hi + 1]) + lo
    if len(cuts) < 2:
        return 0.0, np.zeros(0), np.zeros(0)
    if tm.name == "px4":
        times = _px4_segments(p[: hi + 1], rest[: hi + 1], float(getattr(vehicle, "acceptance_radius", 0.3)), speed)
        per_seg = times[lo:hi]  # segments lo -> lo + 1 ... hi - 1 -> hi
        cum = np.concatenate([[0.0], np.cumsum(per_seg)])
        legs = np.diff(cum[cuts - lo])
        last = per_seg[cuts[1:] - lo - 1] if len(cuts) > 1 else np.zeros(0)
        return float(legs.sum()), legs, last
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    legs = tm.leg(np.diff(cum[cuts]), speed)
    last = tm.leg(seg[cuts[1:] - 1], speed) if len(cuts) > 1 else np.zeros(0)
    return float(legs.sum()), legs, last


def flight_time_parts(polyline, stops, vehicle, *, hold=None, takeoff: bool = True, landing: bool = True,
                      yaw=None, autopilot: str | None = None, holds_written: bool = False) -> dict:
    """The terms of :func:`estimate_flight_time`, in seconds.

    Keys: ``takeoff``, ``legs`` (travel between rest vertices), ``holds``,
    ``settle`` (per-stop overhead), ``turns`` (waits for the heading at
    stops; ArduPilot dialect: the holds' lengthening), ``landing``,
    ``total``, and ``model``.
    """
    tm = time_model(vehicle)
    autopilot = getattr(vehicle, "autopilot", "px4") if autopilot is None else autopilot
    p = np.asarray(polyline, float).reshape(-1, 3)
    n = len(p)
    zero = {"takeoff": 0.0, "legs": 0.0, "holds": 0.0, "settle": 0.0, "turns": 0.0, "landing": 0.0, "total": 0.0,
            "model": tm.name}
    if n < 2:
        return zero
    stops = np.zeros(n, bool) if stops is None else np.asarray(stops, bool).copy()
    if stops.shape != (n,):
        raise ValueError(f"stops: one flag per polyline vertex expected ({n}), got {stops.shape}")
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    speed = tm.speed(vehicle)
    t_up = t_down = 0.0
    lo, hi = 0, n - 1  # vertex range of the horizontal part
    if takeoff:
        t_up = tm.climb(seg[0], speed)
        lo = 1
    if landing and hi > lo:
        t_down = tm.descent(seg[-1], speed)
        hi = n - 2
    rest = stops.copy()
    rest[lo] = rest[hi] = True
    t_legs, legs, last = _leg_seconds(tm, p, seg, rest, lo, hi, speed, vehicle)
    n_stops = int(stops.sum())
    if hold is None:
        t_hold = float(vehicle.hold_time) * n_stops
    else:
        t_hold = float(np.where(stops, np.asarray(hold, float), 0.0).sum())
    cuts = np.flatnonzero(rest[lo : hi + 1]) + lo
    ends = cuts[1:]
    turn = _turns(yaw, n)[ends]
    over_now = tm.overhead(p[ends] - p[cuts[:-1]]) if len(ends) else np.zeros(0)
    # the holds read from an ArduPilot file are already lengthened: only the turn waits are added
    dialect = "px4" if holds_written else autopilot
    waits = _stop_waits(tm, dialect, turn, last + over_now, stops[ends]) if len(ends) else np.zeros(0)
    t_turns = float(np.sum(waits))
    over = tm.overhead(p[ends] - p[cuts[:-1]]) if len(ends) else np.zeros(0)
    t_settle = float(np.sum(np.where(stops[ends], over, 0.0))) if len(ends) else 0.0
    total = t_up + t_legs + t_hold + t_settle + t_turns + t_down
    return {"takeoff": t_up, "legs": t_legs, "holds": t_hold, "settle": t_settle, "turns": t_turns,
            "landing": t_down, "total": total, "model": tm.name}


def estimate_flight_time(polyline, stops, vehicle, *, hold=None, takeoff: bool = True, landing: bool = True,
                         yaw=None, autopilot: str | None = None, holds_written: bool = False) -> float:
    """Estimated seconds to fly ``polyline`` with the simulator model ``vehicle.model``.

    ``paper``: a vertical climb (first segment), then between consecutive
    rest vertices (the stops, and the tops of the climb and of the descent)
    L / v plus :data:`STOP_OVERHEAD` at each stop (measured: accelerating,
    braking and settling cost 1.06 s per stop leg whatever its length);
    other vertices are passed at speed. ``px4``: the segments timed by the
    PX4 model's own trajectory planner (:func:`sitl.px4.timeline`: jerk
    limits, turn speeds, stops where the altitude changes). Both: a hold at
    every stop, a wait where the heading turn to a stop's yaw outlasts the
    leg's last segment (``yaw``), and the descent (last segment). In the
    ArduPilot dialect (``autopilot``, by default ``vehicle.autopilot``) each
    stop's hold is also lengthened by :func:`ardupilot_hold_extra` of its
    turn, as `missionplan.export.ardupilot` writes it.

    Parameters
    ----------
    polyline : (n, 3)
        Metres, local ENU: ``start``, the top of the climb, the waypoints,
        ``start`` again (as :attr:`Mission.polyline`).
    stops : (n,) bool
        Vertices where the vehicle stops (inspection points).
    vehicle : Vehicle
        ``max_speed``, ``hold_time``, ``acceptance_radius`` and ``model`` are used.
    hold : (n,) float, optional
        Seconds held at each stop; ``vehicle.hold_time`` at every stop when omitted.
    takeoff, landing : bool
        Whether the first / last segment is the vertical climb / descent.
    yaw : (n,) float, optional
        Compass heading at each vertex (degrees; NaN: none). Without it heading
        turns are not counted (the ArduPilot dialect still adds its settle).
    autopilot : "px4" or "ardupilot", optional
        The item dialect flown; ``vehicle.autopilot`` (else ``"px4"``) when omitted.
    holds_written : bool
        ``hold`` already holds the dialect's lengthening (read from an
        ArduPilot mission file): nothing is added to it.

    Returns
    -------
    float
        Seconds.

    Examples
    --------
    >>> from missionplan.scene import Vehicle
    >>> line = [[0, 0, 0], [0, 0, 1.5], [10, 0, 1.5], [0, 0, 1.5], [0, 0, 0]]
    >>> round(estimate_flight_time(line, [0, 0, 1, 0, 0], Vehicle(max_speed=1.0)), 3)
    25.19
    """
    return flight_time_parts(polyline, stops, vehicle, hold=hold, takeoff=takeoff, landing=landing,
                             yaw=yaw, autopilot=autopilot, holds_written=holds_written)["total"]


def polyline_yaw(mission) -> np.ndarray:
    """Compass heading at each vertex of ``mission.polyline`` (NaN: none); the take-off faces the first waypoint."""
    yaw = np.asarray(mission.yaw, float)
    return np.r_[np.nan, yaw[0] if len(yaw) else np.nan, yaw, np.nan]


def path_headings(scene, path, path_point) -> np.ndarray:
    """Heading at every vertex of ``path`` (the first faces like the second: the take-off)."""

    y = path_yaw(scene, path, path_point)
    return np.r_[y[0] if len(y) else np.nan, y]


def path_flight_time(scene, path, path_point) -> float:
    """Estimated seconds of a tour or sortie ``path`` (depot to depot, as :attr:`Plan.path`), climb and landing included.

    The headings are the ones :func:`missionplan.mission.from_plan` gives its
    mission, so this is the estimate of the mission that flies ``path``.
    """
    path = np.asarray(path, float).reshape(-1, 3)
    pp = np.asarray(path_point, int)
    start = np.asarray(scene.start, float)
    poly = np.vstack([start, path, start])
    yaw = np.r_[np.nan, path_headings(scene, path, pp), np.nan]
    return estimate_flight_time(poly, np.r_[False, pp >= 0, False], scene.vehicle, yaw=yaw)


def stretch_time(scene, pts, path_point, yaw=None) -> float:
    """Estimated seconds of one rest-to-rest stretch ``pts`` (no climb, landing or hold).

    Stretches that meet at rest add up to :func:`path_flight_time` minus the
    holds, climb and landing. ``path_point`` marks the stops (>= 0);
    ``yaw`` the headings, by default those of :func:`path_flight_time`.
    """
    pts = np.asarray(pts, float).reshape(-1, 3)
    pp = np.asarray(path_point, int)
    if yaw is None:
        yaw = path_headings(scene, pts, pp) if len(pts) > 1 else None
    stops = pp >= 0
    stops[0] = False  # the stop the stretch starts from belongs to the stretch before
    return estimate_flight_time(pts, stops, scene.vehicle, hold=np.zeros(len(pts)), takeoff=False, landing=False,
                                yaw=yaw)


#: Items of every mission besides its waypoints and stop actions: take-off, speed, landing.
FIXED_ITEMS = 3


def items_per_stop(camera=None, gimbal: bool = False, autopilot: str = "px4") -> int:
    """Action items at each stop: a gimbal item before it (``gimbal``), a photo after it (``camera.trigger``).

    ``autopilot="ardupilot"`` (`missionplan.export.ardupilot`): a CONDITION_YAW
    more, and the photo is two items (CONDITION_DISTANCE, DO_DIGICAM_CONTROL).
    """
    trigger = camera is not None and bool(camera.trigger)
    if autopilot == "ardupilot":
        return 1 + int(bool(gimbal)) + 2 * int(trigger)
    return int(bool(gimbal)) + int(trigger)


def item_count(n_waypoints, n_stops, per_stop: int):
    """``FIXED_ITEMS + waypoints + per_stop * stops``: numbers or arrays (the sortie searches count many runs at once)."""
    return FIXED_ITEMS + n_waypoints + per_stop * n_stops


def mission_item_count(n_waypoints: int, n_stops: int, camera=None, gimbal: bool = False,
                       autopilot: str = "px4") -> int:
    """MAVLink items of a mission (layout of `missionplan.export.items.mission_items`).

    Take-off, speed, landing, one NAV_WAYPOINT per waypoint, plus a gimbal
    item before (``gimbal``) and a photo after (``camera.trigger``) each stop.

    Examples
    --------
    >>> mission_item_count(10, 4)
    13
    """
    return int(item_count(int(n_waypoints), int(n_stops), items_per_stop(camera, gimbal, autopilot)))
