"""The built-in quadrotor as a MAVLink vehicle, reachable the way a PX4 SITL is.

:class:`MavlinkVehicle` wraps the simulator (``sitl.Flight``) in enough
MAVLink (v2, common dialect, written on pymavlink's message codec) for
MAVSDK and QGroundControl to fly it as a PX4 multicopter:

* HEARTBEAT from component 1: MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_PX4, PX4's
  custom-mode encoding (``main << 16 | sub << 24``; AUTO = 4 with
  LOITER = 3, MISSION = 4).
* The mission protocol with MISSION_ITEM_INT: upload, download, clear, set
  current; the vehicle re-sends each MISSION_REQUEST_INT after 250 ms, up to
  5 times, then cancels (the protocol's recommended timeouts); a mission
  replaces the old one only once fully received (the old one keeps flying
  meanwhile). MISSION_CURRENT and MISSION_ITEM_REACHED as items go by.
* COMMAND_LONG / COMMAND_INT: ARM_DISARM, DO_SET_MODE (AUTO.MISSION, LOITER,
  RTL, LAND), MISSION_START, DO_SET_MISSION_CURRENT, NAV_LAND,
  NAV_RETURN_TO_LAUNCH, REQUEST_MESSAGE, with a COMMAND_ACK for every command
  (DENIED for NaN / infinite parameters, UNSUPPORTED for other commands).
* Ways down from anywhere in the air (`missionplan.mavlink.descent`): LAND
  where it is; RTL climbs to ``RTL_RETURN_ALT`` (and above the structure),
  returns and lands, as PX4's Return mode does.
* Telemetry: GLOBAL_POSITION_INT, ATTITUDE, SYS_STATUS, HOME_POSITION,
  EXTENDED_SYS_STATE, STATUSTEXT.
* The parameter protocol for a few PX4 parameters (``MIS_YAWMODE``,
  ``NAV_ACC_RAD``), INT32 values encoded bytewise as PX4 does.

Yaw: with ``MIS_YAWMODE = 0`` (this vehicle's default) the vehicle follows
each waypoint's param4, as the paper's controller tracks psi; with any other
value it faces the next waypoint, as PX4's default (1) does.

Given a scene, flying into an obstacle is a crash: a STATUSTEXT (CRITICAL),
the vehicle disarmed where it hit, and further arming refused.

Time: the simulation runs ``speedup`` times faster than the wall clock, the
whole time (a pause in AUTO.LOITER holds the flight while simulated time runs
on; ``time_boot_ms`` never decreases); heartbeats, telemetry and protocol
timeouts follow the wall clock, so a ground station sees a normal link.

Local frame: ENU metres about ``origin`` (the scene's, or the home position
when there is no scene); the vehicle stands at ``start`` until it flies.
"""

from __future__ import annotations

import dataclasses
import logging
import select
import struct
import time
from typing import Callable

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from ..errors import MissionPlanError
from ..geometry.geodesy import enu_to_geodetic
from ..geometry.polytope import point_distance
from ..geometry.obstacles import segments_clearance_ok
from ..simulate import sim_ground
from .commands import PARAM_INT32, PARAM_REAL32, Commands
from .onboard import OnboardPlan, onboard_plan
from .protocol import MISSION_ITEM_TIMEOUT_S, MISSION_RETRIES, MissionProtocol, _Upload
from .telemetry import Telemetry
from .descent import RTL_RETURN_ALT_DEFAULT, land_waypoints, rtl_altitude, rtl_waypoints
from .udp import (
    PX4_MAIN_AUTO,
    PX4_SUB_AUTO_LAND,
    PX4_SUB_AUTO_LOITER,
    PX4_SUB_AUTO_MISSION,
    PX4_SUB_AUTO_RTL,
    Endpoint,
    Link,
    parse_endpoint,
    px4_custom_mode,
)

__all__ = [
    "MavlinkVehicle",
    "Endpoint",
    "parse_endpoint",
    "px4_custom_mode",
    "DEFAULT_OUTS",
    "MISSION_ITEM_TIMEOUT_S",
    "MISSION_RETRIES",
]

log = logging.getLogger("missionplan.sitl")

#: Where PX4 SITL sends by default: QGroundControl, then MAVSDK and other APIs.
DEFAULT_OUTS = ("udpout://127.0.0.1:14550", "udpout://127.0.0.1:14540")



def _frame(scene, home) -> tuple:
    """(origin, home, start, default speed) of a vehicle placed by its scene, or at ``home`` without one."""
    if scene is not None:
        if scene.origin is None:
            raise ValueError("scene has no origin: the vehicle needs one to report a position")
        origin = (scene.origin.lat, scene.origin.lon, scene.origin.alt)
        start = np.asarray(scene.start, float).copy()
        lat, lon, alt = enu_to_geodetic(start[None, :], origin)
        return origin, (float(lat[0]), float(lon[0]), float(alt[0])), start, float(scene.vehicle.max_speed)
    if home is None:
        raise ValueError("give a home (lat, lon, alt) or a scene")
    home = tuple(float(v) for v in home)
    return home, home, np.zeros(3), 5.0


class MavlinkVehicle(Commands, Telemetry, MissionProtocol):
    """The SITL quadrotor behind a MAVLink face.

    Parameters
    ----------
    home : (lat deg, lon deg, alt m AMSL), optional
        Where the vehicle stands, when there is no ``scene``.
    scene : Scene, optional
        Gives ``origin``, ``start`` (the vehicle stands there), the cruise
        speed default and the obstacles (flying into one is a crash).
    outs : sequence of str
        ``udpout://`` / ``udpin://`` URLs (see `parse_endpoint`).
    speedup : float
        Simulated seconds per wall-clock second.
    bind_host : str
        Local address of the sockets of ``udpout`` links.
    params : QuadrotorParams, optional
        Simulator parameters (``sitl.QuadrotorParams()`` by default).
    dt : float, optional
        Simulator step, seconds (the simulator's default when omitted).
    yaw_mode : int
        Initial ``MIS_YAWMODE``: 0 follows waypoint yaw, else face the next waypoint.
    body_radius : float
        Metres: a crash is the vehicle centre coming this near an obstacle.
    sim : module-like, optional
        Provides ``Flight``, ``Waypoint`` and ``QuadrotorParams`` (the
        ``sitl`` package by default); tests may pass a stand-in.
    on_event : callable(str, dict), optional
        Called with ("armed", ...), ("reached", {"seq", "t"}), ("crash", ...),
        ("landed", ...), ("mission", ...), ("uploaded", {"partner", "items", "t"})
        (before the ACCEPTED ACK) and ("statustext", ...) events.
    """

    def __init__(self, *, home=None, scene=None, outs=DEFAULT_OUTS, speedup: float = 1.0,
                 bind_host: str = "127.0.0.1", params=None, dt: float | None = None, yaw_mode: int = 0,
                 body_radius: float = 0.1, sim=None, on_event: Callable | None = None) -> None:
        if sim is None:
            import sitl as sim  # noqa: PLC0415 - the numba-compiled simulator, loaded when a vehicle is made
        self._sim = sim
        if not speedup > 0:
            raise ValueError(f"speedup: must be > 0 (got {speedup!r})")
        self.speedup = float(speedup)
        self.scene = scene
        self.origin, self.home, self.start, self.default_speed = _frame(scene, home)
        self.ground = sim_ground(scene) if sim is not None and hasattr(sim, "Ground") else None
        self.params = params if params is not None else sim.QuadrotorParams()
        self.dt = dt
        self.body_radius = float(body_radius)
        self.on_event = on_event or (lambda kind, data: None)
        self.px4_params = {"MIS_YAWMODE": (int(yaw_mode), PARAM_INT32),
                           # The project's default acceptance radius (PX4's default is 2 m).
                           "NAV_ACC_RAD": (float(scene.vehicle.acceptance_radius) if scene is not None else 0.3,
                                           PARAM_REAL32),
                           "RTL_RETURN_ALT": (RTL_RETURN_ALT_DEFAULT, PARAM_REAL32)}

        self._warm_up()
        self.links = [Link(parse_endpoint(u), bind_host) for u in outs]
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=mavlink.MAV_COMP_ID_AUTOPILOT1)

        self._reset_state()

    def _reset_state(self) -> None:
        """Boot state: no mission, disarmed, on the ground at ``start``, loitering."""
        self.mission: list = []            # stored items: tuples of _item_fields
        self.mission_id = 0
        self.mission_complete = False      # the last item has been done
        self.mission_refusal = None        # why PX4 would not fly the stored mission
        self.current = 0                   # current item seq
        self.upload: _Upload | None = None
        self.last_upload: tuple | None = None   # (partner, count, id) to re-ACK a lost final ACK
        self.armed = False
        self.crashed = False
        self.mode = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_LOITER)
        self.flight = None
        self.plan: OnboardPlan | None = None
        self.wp_offset = 0                 # waypoints of the plan before the flight's list
        self.reached_seen = 0
        self.reached_log: list = []        # (seq, sim t) in order
        self.position = self.start.copy()
        self.velocity = np.zeros(3)
        self.attitude = np.zeros(3)        # roll, pitch (rad), yaw compass deg
        self.yaw_deg = 0.0
        self.landed_state = mavlink.MAV_LANDED_STATE_ON_GROUND
        self.t = 0.0                       # simulated seconds since boot
        self.flight_t0 = None              # sim time of take-off
        self.t0_offset = 0.0               # sim time at which the current Flight began
        self._wall0 = None
        self._next = {}

    def _warm_up(self) -> None:
        """Step a throw-away flight once, so that a compiling simulator does it before the link is up."""
        W = self._sim.Waypoint
        f = self._sim.Flight(self.params, self.start, [W(kind="takeoff", position=self.start + [0, 0, 1.0])], 1.0)
        f.step(2)

    # ------------------------------------------------------------------ I/O

    def _send(self, msg, link: Link | None = None) -> None:
        data = msg.pack(self.mav)
        for lk in ([link] if link is not None else self.links):
            lk.send(data)

    def statustext(self, severity: int, text: str) -> None:
        """Broadcast a STATUSTEXT (50 characters at most) and log it."""
        log.info("vehicle: %s", text)
        self.on_event("statustext", {"severity": severity, "text": text, "t": self.t})
        self._send(self.mav.statustext_encode(severity, text.encode()[:50]))

    def close(self) -> None:
        for lk in self.links:
            lk.close()

    # ------------------------------------------------------------------ main loop

    def run(self, *, should_stop: Callable[[], bool] = lambda: False, tick: float = 0.01) -> None:
        """Serve MAVLink and fly until ``should_stop()`` is true (or KeyboardInterrupt)."""
        self._wall0 = time.monotonic()
        try:
            while not should_stop():
                self.spin_once(tick)
        finally:
            self.close()

    def spin_once(self, timeout: float = 0.01) -> None:
        """One turn: wait up to ``timeout`` s for input, handle it, advance the simulation, send."""
        if self._wall0 is None:
            self._wall0 = time.monotonic()
        ready, _, _ = select.select([lk.sock for lk in self.links], [], [], timeout)
        for lk in self.links:
            if lk.sock in ready:
                for msg in lk.receive():
                    try:
                        self._handle(msg, lk)
                    except (ValueError, struct.error) as exc:  # a field value we cannot use: drop the message
                        log.warning("vehicle: cannot handle %s (%s)", msg.get_type(), exc)
        now = time.monotonic()
        self._advance((now - self._wall0) * self.speedup)
        self._mission_timeouts(now)
        self._telemetry(now)

    # ------------------------------------------------------------------ simulation

    def _flying_mode(self) -> bool:
        """A mode in which the simulation flies (the mission, or a way down)."""
        return self._mode_is(PX4_SUB_AUTO_MISSION) or self._descending()

    def _descending(self) -> bool:
        return self._mode_is(PX4_SUB_AUTO_RTL) or self._mode_is(PX4_SUB_AUTO_LAND)

    def _advance(self, t_target: float) -> None:
        flying = self.flight is not None and self.armed and not self.crashed and self._flying_mode()
        if not flying:
            if self.flight is not None and t_target > self.t:
                # Paused (AUTO.LOITER) in the air: the flight is held where it is while simulated
                # time runs on at the speedup, so it does not fly the pause at CPU speed afterwards.
                self.t0_offset += t_target - self.t
            self.t = max(self.t, t_target)
            self.velocity = np.zeros(3)
            return
        dt = float(self.flight.params.dt) if hasattr(self.flight.params, "dt") else float(self.flight.dt)
        budget_end = time.monotonic() + 0.02  # keep the link served: at most 20 ms of simulation per turn
        while self.flight.t + self.t0_offset + dt <= t_target and not self.crashed:
            if time.monotonic() > budget_end:
                break  # behind the wall clock: the simulated clock lags, and catches up next turns
            # Chunks of at most 0.25 s simulated: the crash check looks at each chunk's straight segment.
            n = max(1, min(int((t_target - self.flight.t - self.t0_offset) / dt), int(0.25 / dt)))
            before = np.asarray(self.flight.position, float).copy()
            self.flight.step(n)
            self.t = self.flight.t + self.t0_offset
            self._sync_state()
            self._check_crash(before, self.position)
            self._report_reached()
            if self.flight.done:
                if self._landing_done():
                    self._finish()
                else:  # no landing at the end: hover there, as PX4 loiters after its last item
                    self.mission_complete = self._mode_is(PX4_SUB_AUTO_MISSION)
                    self.mode = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_LOITER)
                    self.statustext(mavlink.MAV_SEVERITY_INFO, "mission finished: holding")
                    self._send_mission_current()
                break
        if self.flight is not None:
            self.t = max(self.t, self.flight.t + self.t0_offset)

    def _sync_state(self) -> None:
        f = self.flight
        self.position = np.asarray(f.position, float).copy()
        self.velocity = np.asarray(f.velocity, float).copy()
        self.attitude = np.asarray(f.attitude, float).copy()
        self.yaw_deg = float(f.yaw_deg)
        kind = self.plan.waypoints[min(self.wp_offset + int(f.current), len(self.plan.waypoints) - 1)].kind
        before = self.landed_state
        self.landed_state = (mavlink.MAV_LANDED_STATE_TAKEOFF if kind == "takeoff" else
                             mavlink.MAV_LANDED_STATE_LANDING if kind == "land" else mavlink.MAV_LANDED_STATE_IN_AIR)
        if self.landed_state != before:
            self._state_changed()

    def _landing_done(self) -> bool:
        return self.plan is not None and bool(self.plan.waypoints) and self.plan.waypoints[-1].kind == "land"

    def _check_crash(self, p0: np.ndarray, p1: np.ndarray) -> None:
        if self.scene is None or not self.scene.obstacles:
            return
        ok = segments_clearance_ok(self.scene.obstacle_set, p0[None, :], p1[None, :], self.body_radius)
        if bool(ok[0]):
            return
        hit = self._obstacle_near(p1)
        self.crashed = True
        self.armed = False
        self._state_changed()
        self.velocity = np.zeros(3)
        self.landed_state = mavlink.MAV_LANDED_STATE_UNDEFINED
        where = ", ".join(f"{v:.1f}" for v in p1)
        self.on_event("crash", {"obstacle": hit, "position": p1.tolist(), "t": self.t})
        self.statustext(mavlink.MAV_SEVERITY_CRITICAL, f"crash: hit {hit} at ({where})"[:50])
        self.statustext(mavlink.MAV_SEVERITY_CRITICAL, "crash: vehicle disarmed")

    def _obstacle_near(self, p: np.ndarray) -> str:
        d = [float(point_distance(p[None, :], o.polytope)[0]) for o in self.scene.obstacles]
        return self.scene.obstacles[int(np.argmin(d))].name

    def _report_reached(self) -> None:
        reached = self.flight.reached
        if len(reached) < self.reached_seen:  # the simulator restarted its list
            self.reached_seen = 0
        for idx, t in reached[self.reached_seen:]:
            k = self.wp_offset + int(idx)
            if k >= len(self.plan.wp_seq):
                continue
            for seq in [self.plan.wp_seq[k], *self.plan.after.get(k, [])]:
                if seq >= 0:  # RTL / LAND waypoints are no mission items
                    self._item_reached(seq, float(t) + self.t0_offset)
        self.reached_seen = len(reached)

    def _item_reached(self, seq: int, t: float | None = None) -> None:
        t = self.t if t is None else t
        self.reached_log.append((seq, t))
        self.on_event("reached", {"seq": seq, "t": t})
        self._send(self.mav.mission_item_reached_encode(seq))
        self.current = min(seq + 1, max(len(self.mission) - 1, 0))
        self._send_mission_current()

    def _finish(self) -> None:
        # Touchdown time as the simulator recorded it (not the end of the chunk it fell in).
        end = self.flight.reached[-1][1] + self.t0_offset if self.flight.reached else self.t
        flight_time = end - (self.flight_t0 or 0.0)
        descent = self._descending()
        self.mission_complete = not descent
        if descent:  # landed by RTL / LAND: back to the boot mode, the mission kept for another flight
            self.mode = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_LOITER)
        self.armed = False
        self.landed_state = mavlink.MAV_LANDED_STATE_ON_GROUND
        self.velocity = np.zeros(3)
        self.flight = None
        self._state_changed()
        self.on_event("landed", {"t": self.t, "flight_time": flight_time, "position": self.position.tolist()})
        if not descent:
            self.statustext(mavlink.MAV_SEVERITY_INFO, f"mission finished: flight time {flight_time:.2f} s")
        self.statustext(mavlink.MAV_SEVERITY_INFO, "landed, disarmed")
        self._send_mission_current()

    # ------------------------------------------------------------------ mission -> waypoints

    def _build_plan(self, items: list) -> OnboardPlan:
        return onboard_plan(items, home=self.home, origin=self.origin, scene=self.scene,
                            default_speed=self.default_speed, acceptance=float(self.px4_params["NAV_ACC_RAD"][0]),
                            yaw_mode=int(self.px4_params["MIS_YAWMODE"][0]), position=self.position,
                            yaw_deg=self.yaw_deg)

    def _start_flight(self, seq: int) -> bool:
        """Begin (or continue) flying the stored mission from item ``seq``."""
        if not self.mission:
            self.statustext(mavlink.MAV_SEVERITY_WARNING, "mission start refused: no mission")
            return False
        if self.mission_refusal:
            self.statustext(mavlink.MAV_SEVERITY_CRITICAL, self.mission_refusal)
            return False
        try:
            plan = self._build_plan(self.mission)
        except MissionPlanError as exc:  # a mission this vehicle cannot fly (MissionFileError, SafetyError)
            self.statustext(mavlink.MAV_SEVERITY_ERROR, f"mission refused: {exc}"[:50])
            return False
        if not plan.waypoints:
            self.statustext(mavlink.MAV_SEVERITY_WARNING, "mission start refused: nothing to fly")
            return False
        k = next((j for j, s in enumerate(plan.wp_seq) if s >= seq), len(plan.wp_seq) - 1)
        if self.flight is not None and self.landed_state != mavlink.MAV_LANDED_STATE_ON_GROUND:
            # PX4 Mission mode: "On copters PX4 will treat a takeoff item as a normal waypoint if
            # already flying" (docs.px4.io, Mission Mode): flown to its position, not climbed in place.
            plan = dataclasses.replace(plan, waypoints=[
                dataclasses.replace(w, kind="waypoint", stop=True) if w.kind == "takeoff" else w
                for w in plan.waypoints])
        self.mission_complete = False
        self.plan = plan
        for s in plan.leading:
            if s >= seq:
                self._item_reached(s)
        speed = plan.speed if plan.speed is not None else self.default_speed
        if self.flight is None:
            kwargs = {} if self.dt is None else {"dt": self.dt}
            if self.ground is not None:  # the scene's ground, and the platform of a start above it
                kwargs["ground"] = self.ground
            self.flight = self._sim.Flight(self.params, self.position.copy(), plan.waypoints[k:], speed, **kwargs)
            self.t0_offset = self.t
            self.wp_offset = k
            self.reached_seen = len(self.flight.reached)
            if self.flight_t0 is None or self.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND:
                self.flight_t0 = self.t
        else:
            self.flight.replace_waypoints(plan.waypoints, k)
            if hasattr(self.flight, "set_speed"):
                self.flight.set_speed(speed)
            self.wp_offset = 0
            self.reached_seen = len(self.flight.reached)
        self.current = plan.wp_seq[k]
        self._send_mission_current()
        self.on_event("mission", {"start_seq": self.current, "t": self.t, "items": len(self.mission)})
        return True

    def _descend(self, sub: int) -> int:
        """AUTO.LAND (descend here) or AUTO.RTL (climb, return, land), from wherever the vehicle flies."""
        A = mavlink
        in_air = (self.flight is not None and self.armed and not self.crashed
                  and self.landed_state != A.MAV_LANDED_STATE_ON_GROUND)
        if not in_air:
            self.statustext(A.MAV_SEVERITY_WARNING, "landing refused: not flying")
            return A.MAV_RESULT_DENIED
        acc = float(self.px4_params["NAV_ACC_RAD"][0])
        if sub == PX4_SUB_AUTO_LAND:
            wps = land_waypoints(self._sim, self.position, self.start, acc)
            text = "landing"
        else:
            z = rtl_altitude(self.position, self.start, float(self.px4_params["RTL_RETURN_ALT"][0]), self.scene)
            wps = rtl_waypoints(self._sim, self.position, self.start, z, acc)
            text = f"RTL: climb to {z - self.start[2]:.1f} m, return, land"
        self.plan = OnboardPlan(wps, [-1] * len(wps), {}, [], None)
        self.flight.replace_waypoints(wps, 0)
        self.wp_offset = 0
        self.reached_seen = len(self.flight.reached)
        self.mode = px4_custom_mode(PX4_MAIN_AUTO, sub)
        self._state_changed()
        self.statustext(A.MAV_SEVERITY_INFO, text)
        self._send_mission_current()
        return A.MAV_RESULT_ACCEPTED
