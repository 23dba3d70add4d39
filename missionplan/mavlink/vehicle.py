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
* COMMAND_LONG / COMMAND_INT: ARM_DISARM, DO_SET_MODE, MISSION_START,
  DO_SET_MISSION_CURRENT, REQUEST_MESSAGE, with a COMMAND_ACK for every
  command (UNSUPPORTED for the others).
* Telemetry: GLOBAL_POSITION_INT, ATTITUDE, SYS_STATUS, HOME_POSITION,
  EXTENDED_SYS_STATE, STATUSTEXT.
* The parameter protocol for a few PX4 parameters (``MIS_YAWMODE``,
  ``NAV_ACC_RAD``), INT32 values encoded bytewise as PX4 does.

Yaw: with ``MIS_YAWMODE = 0`` (this vehicle's default) the vehicle follows
each waypoint's param4, as the paper's controller tracks psi; with any other
value it faces the next waypoint, as PX4's default (1) does.

Given a scene, flying into an obstacle is a crash: a STATUSTEXT (CRITICAL),
the vehicle disarmed where it hit, and further arming refused.

Time: the simulation runs ``speedup`` times faster than the wall clock;
heartbeats, telemetry and protocol timeouts follow the wall clock, so a
ground station sees a normal link.

Local frame: ENU metres about ``origin`` (the scene's, or the home position
when there is no scene); the vehicle stands at ``start`` until it flies.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import select
import struct
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from .udp import (
    PX4_MAIN_AUTO,
    PX4_SUB_AUTO_LOITER,
    PX4_SUB_AUTO_MISSION,
    Endpoint,
    Link,
    parse_endpoint,
    px4_custom_mode,
)
from .protocol import MISSION_ITEM_TIMEOUT_S, MISSION_RETRIES, MissionProtocol, _Upload  # noqa: E402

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

_POSITIONAL_FRAMES = (0, 3, 5, 6)
_PARAM_INT32 = mavlink.MAV_PARAM_TYPE_INT32
_PARAM_REAL32 = mavlink.MAV_PARAM_TYPE_REAL32


@dataclass
class _Plan:
    """A stored mission made ready to fly: waypoints and their item numbers."""

    waypoints: list
    wp_seq: list          # item seq of each waypoint
    after: dict           # waypoint index -> seqs of the action items that follow it
    leading: list         # action items before the first waypoint
    speed: float | None


def _face_next(wps: list, position, yaw_deg: float) -> list:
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


class MavlinkVehicle(MissionProtocol):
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
        ("landed", ...), ("mission", ...) and ("statustext", ...) events.
    """

    def __init__(self, *, home=None, scene=None, outs=DEFAULT_OUTS, speedup: float = 1.0,
                 bind_host: str = "127.0.0.1", params=None, dt: float | None = None, yaw_mode: int = 0,
                 body_radius: float = 0.1, sim=None, on_event: Callable | None = None) -> None:
        from ..geometry.geodesy import enu_to_geodetic, geodetic_to_enu

        if sim is None:
            import sitl as sim  # noqa: PLC0415 - the simulator package, loaded on use
        self._sim = sim
        self._enu_to_geodetic = enu_to_geodetic
        self._geodetic_to_enu = geodetic_to_enu
        if not speedup > 0:
            raise ValueError(f"speedup: must be > 0 (got {speedup!r})")
        self.speedup = float(speedup)
        self.scene = scene
        if scene is not None:
            if scene.origin is None:
                raise ValueError("scene has no origin: the vehicle needs one to report a position")
            self.origin = (scene.origin.lat, scene.origin.lon, scene.origin.alt)
            self.start = np.asarray(scene.start, float).copy()
            lat, lon, alt = enu_to_geodetic(self.start[None, :], self.origin)
            self.home = (float(lat[0]), float(lon[0]), float(alt[0]))
            self.default_speed = float(scene.vehicle.max_speed)
        else:
            if home is None:
                raise ValueError("give a home (lat, lon, alt) or a scene")
            self.home = tuple(float(v) for v in home)
            self.origin = self.home
            self.start = np.zeros(3)
            self.default_speed = 5.0
        self.params = params if params is not None else sim.QuadrotorParams()
        self.dt = dt
        self.body_radius = float(body_radius)
        self.on_event = on_event or (lambda kind, data: None)
        self.px4_params = {"MIS_YAWMODE": (int(yaw_mode), _PARAM_INT32),
                           # The project's default acceptance radius (PX4's default is 2 m).
                           "NAV_ACC_RAD": (float(scene.vehicle.acceptance_radius) if scene is not None else 0.3,
                                           _PARAM_REAL32)}

        self._warm_up()
        self.links = [Link(parse_endpoint(u), bind_host) for u in outs]
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=mavlink.MAV_COMP_ID_AUTOPILOT1)

        self.mission: list = []            # stored items: tuples of _item_fields
        self.mission_id = 0
        self.current = 0                   # current item seq
        self.upload: _Upload | None = None
        self.last_upload: tuple | None = None   # (partner, count, id) to re-ACK a lost final ACK
        self.armed = False
        self.crashed = False
        self.mode = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_LOITER)
        self.flight = None
        self.plan: _Plan | None = None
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
                    except Exception:  # a malformed message must not kill the vehicle
                        log.exception("vehicle: cannot handle %s", msg.get_type())
        now = time.monotonic()
        self._advance((now - self._wall0) * self.speedup)
        self._mission_timeouts(now)
        self._telemetry(now)

    # ------------------------------------------------------------------ simulation

    def _advance(self, t_target: float) -> None:
        flying = self.flight is not None and self.armed and not self.crashed and self._mode_is(PX4_SUB_AUTO_MISSION)
        if not flying:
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
                    self.mode = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_LOITER)
                    self.statustext(mavlink.MAV_SEVERITY_INFO, "mission finished: holding")
                break
        if self.flight is not None:
            self.t = self.flight.t + self.t0_offset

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
        from ..geometry.polytope import segments_clearance_ok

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
        from ..geometry.polytope import point_distance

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
        self.armed = False
        self.landed_state = mavlink.MAV_LANDED_STATE_ON_GROUND
        self.velocity = np.zeros(3)
        self.flight = None
        self._state_changed()
        self.on_event("landed", {"t": self.t, "flight_time": flight_time, "position": self.position.tolist()})
        self.statustext(mavlink.MAV_SEVERITY_INFO, f"mission finished: flight time {flight_time:.2f} s")
        self.statustext(mavlink.MAV_SEVERITY_INFO, "landed, disarmed")

    # ------------------------------------------------------------------ mission -> waypoints

    def _build_plan(self, items: list) -> _Plan:
        """Interpret stored items with the project's reader (`waypoints_from_items`)."""
        from ..export.items import MavItem
        from ..export.read import waypoints_from_items
        from ..simulate import flightplan_waypoints

        mav_items = []
        for fr, cmd, ac, p1, p2, p3, p4, x, y, z in items:
            if fr in _POSITIONAL_FRAMES:
                mav_items.append(MavItem(cmd, fr, (p1, p2, p3, p4), x * 1e-7, y * 1e-7, z, bool(ac)))
            else:
                mav_items.append(MavItem(cmd, fr, (p1, p2, p3, p4), float(x), float(y), z, bool(ac)))
        fp = waypoints_from_items(mav_items, self.home, self.origin)
        if fp.speed is None and self.scene is None:
            fp = dataclasses.replace(fp, speed=self.default_speed)
        # The same waypoints as plain `missionplan fly --sitl` flies from this file.
        _, wps, _ = flightplan_waypoints(fp, self.scene, acceptance=float(self.px4_params["NAV_ACC_RAD"][0]))
        if int(self.px4_params["MIS_YAWMODE"][0]) != 0:
            wps = _face_next(wps, self.position, self.yaw_deg)
        nav_seq = [k for k, it in enumerate(mav_items) if it.command in (16, 21, 22)]
        seqs = []
        if fp.takeoff is not None:
            seqs.append(next(k for k in nav_seq if mav_items[k].command == 22))
        seqs += [int(k) for k in fp.item_index]
        if fp.land is not None:
            seqs.append(next(k for k in nav_seq if mav_items[k].command == 21))
        # Items that are not flown (actions, unknown commands) run right after the waypoint before them.
        order = sorted(range(len(seqs)), key=lambda k: seqs[k])
        flown = set(seqs)
        after: dict = {}
        leading = []
        for k in range(len(mav_items)):
            if k in flown:
                continue
            before = [j for j in order if seqs[j] < k]
            if before:
                after.setdefault(before[-1], []).append(k)
            else:
                leading.append(k)
        return _Plan(wps, seqs, after, leading, fp.speed)

    def _start_flight(self, seq: int) -> bool:
        """Begin (or continue) flying the stored mission from item ``seq``."""
        if not self.mission:
            self.statustext(mavlink.MAV_SEVERITY_WARNING, "mission start refused: no mission")
            return False
        try:
            plan = self._build_plan(self.mission)
        except Exception as exc:  # a mission this vehicle cannot fly
            self.statustext(mavlink.MAV_SEVERITY_ERROR, f"mission refused: {exc}"[:50])
            return False
        if not plan.waypoints:
            self.statustext(mavlink.MAV_SEVERITY_WARNING, "mission start refused: nothing to fly")
            return False
        k = next((j for j, s in enumerate(plan.wp_seq) if s >= seq), len(plan.wp_seq) - 1)
        self.plan = plan
        for s in plan.leading:
            if s >= seq:
                self._item_reached(s)
        speed = plan.speed if plan.speed is not None else self.default_speed
        if self.flight is None:
            kwargs = {} if self.dt is None else {"dt": self.dt}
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

    # ------------------------------------------------------------------ message handling

    def _mode_is(self, sub: int) -> bool:
        return self.mode == px4_custom_mode(PX4_MAIN_AUTO, sub)

    def _handle(self, msg, link: Link) -> None:
        kind = msg.get_type()
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        target = getattr(msg, "target_system", None)
        if target not in (None, 0, self.mav.srcSystem):
            return
        handler = getattr(self, f"_on_{kind.lower()}", None)
        if handler is not None:
            handler(msg, src, link)

    # -- mission protocol: upload (the ground station sends, we request)

    def _on_command_long(self, msg, src, link) -> None:
        result = self._command(int(msg.command), [msg.param1, msg.param2, msg.param3, msg.param4,
                                                  msg.param5, msg.param6, msg.param7], link)
        self._send(self.mav.command_ack_encode(msg.command, result, 0, 0, src[0], src[1]), link)

    def _on_command_int(self, msg, src, link) -> None:
        result = self._command(int(msg.command), [msg.param1, msg.param2, msg.param3, msg.param4,
                                                  msg.x, msg.y, msg.z], link)
        self._send(self.mav.command_ack_encode(msg.command, result, 0, 0, src[0], src[1]), link)

    def _command(self, cmd: int, p: list, link: Link) -> int:
        A = mavlink
        if cmd == A.MAV_CMD_COMPONENT_ARM_DISARM:
            return self._arm(p[0] >= 0.5, force=abs(p[1] - 21196) < 0.5)
        if cmd == A.MAV_CMD_DO_SET_MODE:
            return self._set_mode(int(p[0]), int(p[1]), int(p[2]))
        if cmd == A.MAV_CMD_MISSION_START:
            if not self.mission:
                return A.MAV_RESULT_DENIED
            self.mode = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_MISSION)
            first = int(p[0]) if 0 < p[0] < len(self.mission) else 0
            if self.armed:
                return A.MAV_RESULT_ACCEPTED if self._start_flight(first) else A.MAV_RESULT_FAILED
            self.current = first
            return A.MAV_RESULT_ACCEPTED
        if cmd == A.MAV_CMD_DO_SET_MISSION_CURRENT:
            return A.MAV_RESULT_ACCEPTED if self._set_current(int(p[0])) else A.MAV_RESULT_DENIED
        if cmd == A.MAV_CMD_REQUEST_MESSAGE:
            return A.MAV_RESULT_ACCEPTED if self._send_requested(int(p[0]), link) else A.MAV_RESULT_UNSUPPORTED
        if cmd == A.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._send_requested(A.MAVLINK_MSG_ID_AUTOPILOT_VERSION, link)
            return A.MAV_RESULT_ACCEPTED
        if cmd == A.MAV_CMD_SET_MESSAGE_INTERVAL:
            return A.MAV_RESULT_ACCEPTED  # streams have fixed rates here; accepted as PX4 does
        return A.MAV_RESULT_UNSUPPORTED

    def _arm(self, arm: bool, force: bool) -> int:
        A = mavlink
        if arm:
            if self.crashed:
                self.statustext(A.MAV_SEVERITY_CRITICAL, "arming refused: vehicle crashed")
                return A.MAV_RESULT_DENIED
            if self.armed:
                return A.MAV_RESULT_ACCEPTED
            self.armed = True
            self.on_event("armed", {"t": self.t})
            self._state_changed()
            self.statustext(A.MAV_SEVERITY_INFO, "armed")
            if self._mode_is(PX4_SUB_AUTO_MISSION) and self.mission:
                self._start_flight(self.current)
            return A.MAV_RESULT_ACCEPTED
        in_air = self.flight is not None and self.landed_state != A.MAV_LANDED_STATE_ON_GROUND
        if in_air and not force:
            self.statustext(A.MAV_SEVERITY_WARNING, "disarming refused: in air")
            return A.MAV_RESULT_DENIED
        self.armed = False
        self.flight = None
        self.statustext(A.MAV_SEVERITY_INFO, "disarmed")
        self._state_changed()
        return A.MAV_RESULT_ACCEPTED

    def _set_mode(self, base: int, main: int, sub: int) -> int:
        A = mavlink
        if not base & A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED or main != PX4_MAIN_AUTO:
            return A.MAV_RESULT_UNSUPPORTED
        if sub == PX4_SUB_AUTO_MISSION:
            if not self.mission:
                self.statustext(A.MAV_SEVERITY_WARNING, "mission mode refused: no mission")
                return A.MAV_RESULT_DENIED
            self.mode = px4_custom_mode(main, sub)
            self._state_changed()
            if self.armed:
                return A.MAV_RESULT_ACCEPTED if self._start_flight(self.current) else A.MAV_RESULT_FAILED
            return A.MAV_RESULT_ACCEPTED
        if sub == PX4_SUB_AUTO_LOITER:
            # Hold: the simulation pauses where it is (a hover), and resumes in MISSION mode.
            self.mode = px4_custom_mode(main, sub)
            return A.MAV_RESULT_ACCEPTED
        return A.MAV_RESULT_UNSUPPORTED

    def _send_requested(self, msg_id: int, link: Link) -> bool:
        A = mavlink
        now = time.monotonic()
        if msg_id == A.MAVLINK_MSG_ID_HOME_POSITION:
            self._send_home(link)
        elif msg_id == A.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (A.MAV_PROTOCOL_CAPABILITY_MISSION_INT | A.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | A.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE | A.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
            self._send(self.mav.autopilot_version_encode(caps, 0x010E0000, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8,
                                                         0, 0, 0x5349544C), link)
        elif msg_id in (A.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, A.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
                        A.MAVLINK_MSG_ID_SYS_STATUS, A.MAVLINK_MSG_ID_ATTITUDE, A.MAVLINK_MSG_ID_MISSION_CURRENT):
            self._next.clear()
            self._telemetry(now)
        else:
            return False
        return True

    # -- parameters

    def _param_value(self, name: str, link: Link | None) -> None:
        names = sorted(self.px4_params)
        value, ptype = self.px4_params[name]
        wire = struct.unpack("<f", struct.pack("<i", int(value)))[0] if ptype == _PARAM_INT32 else float(value)
        self._send(self.mav.param_value_encode(name.encode(), wire, ptype, len(names), names.index(name)), link)

    def _on_param_request_read(self, msg, src, link) -> None:
        names = sorted(self.px4_params)
        name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode(errors="replace")
        name = name.rstrip("\x00")
        if msg.param_index >= 0:
            if msg.param_index < len(names):
                self._param_value(names[msg.param_index], link)
            return
        if name in self.px4_params:
            self._param_value(name, link)

    def _on_param_request_list(self, msg, src, link) -> None:
        for name in sorted(self.px4_params):
            self._param_value(name, link)

    def _on_param_set(self, msg, src, link) -> None:
        name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode(errors="replace")
        name = name.rstrip("\x00")
        if name not in self.px4_params:
            return  # unknown parameters get no answer, as PX4 does
        _, ptype = self.px4_params[name]
        if ptype == _PARAM_INT32:
            value = struct.unpack("<i", struct.pack("<f", msg.param_value))[0]
        else:
            value = float(msg.param_value)
        self.px4_params[name] = (value, ptype)
        self._param_value(name, None)  # broadcast, so every ground station sees the change

    # ------------------------------------------------------------------ telemetry

    def _due(self, key: str, now: float, period: float) -> bool:
        if now >= self._next.get(key, 0.0):
            self._next[key] = now + period
            return True
        return False

    def _send_home(self, link: Link | None = None) -> None:
        lat, lon, alt = self.home
        s = self.start  # home in the local frame (ENU here, NED on the wire)
        self._send(self.mav.home_position_encode(int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000)),
                                                 float(s[1]), float(s[0]), float(-s[2]), [1.0, 0.0, 0.0, 0.0],
                                                 0.0, 0.0, 0.0), link)

    def _state_changed(self) -> None:
        """Send heartbeat, landed state and position now: a fast simulation must not hide a change.

        The position goes too: at a large speedup GLOBAL_POSITION_INT comes
        only every ``speedup / 50`` simulated seconds, and a client's last one
        would otherwise be from the descent, metres above and beside the
        touchdown point (the landing offset a client reports).
        """
        self._next.pop("heartbeat", None)
        self._next.pop("status", None)
        self._next.pop("position", None)

    def _telemetry(self, now: float) -> None:
        A = mavlink
        tb = int(self.t * 1000) & 0xFFFFFFFF
        if self._due("heartbeat", now, 1.0):
            base = A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | A.MAV_MODE_FLAG_STABILIZE_ENABLED \
                | A.MAV_MODE_FLAG_GUIDED_ENABLED | A.MAV_MODE_FLAG_AUTO_ENABLED
            if self.armed:
                base |= A.MAV_MODE_FLAG_SAFETY_ARMED
            status = (A.MAV_STATE_EMERGENCY if self.crashed else A.MAV_STATE_ACTIVE if self.armed
                      else A.MAV_STATE_STANDBY)
            self._send(self.mav.heartbeat_encode(A.MAV_TYPE_QUADROTOR, A.MAV_AUTOPILOT_PX4, base, self.mode, status))
        if self._due("position", now, max(0.02, 0.1 / self.speedup)):  # ~10 Hz of simulated time, 50 Hz at most
            lat, lon, alt = self._enu_to_geodetic(self.position[None, :], self.origin)
            v = self.velocity
            self._send(self.mav.global_position_int_encode(
                tb, int(round(lat[0] * 1e7)), int(round(lon[0] * 1e7)), int(round(alt[0] * 1000)),
                int(round((self.position[2] - self.start[2]) * 1000)),
                int(round(v[1] * 100)), int(round(v[0] * 100)), int(round(-v[2] * 100)),
                int(round(self.yaw_deg * 100)) % 36000))
            yaw = math.radians(((self.yaw_deg + 180.0) % 360.0) - 180.0)
            # The simulator reports FLU body angles; MAVLink wants FRD (same roll, pitch negated).
            self._send(self.mav.attitude_encode(tb, float(self.attitude[0]), -float(self.attitude[1]), yaw, 0, 0, 0))
        if self._due("status", now, 0.5):
            sensors = (A.MAV_SYS_STATUS_SENSOR_3D_GYRO | A.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                       | A.MAV_SYS_STATUS_SENSOR_3D_MAG | A.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                       | A.MAV_SYS_STATUS_SENSOR_GPS)
            self._send(self.mav.sys_status_encode(sensors, sensors, sensors, 100, 16800, 100, 100,
                                                  0, 0, 0, 0, 0, 0))
            self._send(self.mav.extended_sys_state_encode(A.MAV_VTOL_STATE_UNDEFINED, self.landed_state))
            self._send_mission_current()
        if self._due("home", now, 2.0):
            self._send_home()

