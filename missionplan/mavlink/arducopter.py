"""The built-in vehicle with an ArduCopter personality (``missionplan sitl --autopilot ardupilot``).

What changes from the PX4 face of :class:`~missionplan.mavlink.vehicle.MavlinkVehicle`,
each point as ArduCopter does it (sources in ``docs/outputs.md``, "ArduPilot dialect"):

* HEARTBEAT says MAV_AUTOPILOT_ARDUPILOTMEGA with ArduCopter's mode numbers
  (STABILIZE 0, AUTO 3, GUIDED 4, LOITER 5, LAND 9) as ``custom_mode``;
  DO_SET_MODE takes the mode number in param 2.
* Arming is refused in AUTO; the way to fly is GUIDED, arm, then
  MAV_CMD_MISSION_START (which switches to AUTO), or arm and switch to AUTO.
* Mission item 0 is home, never flown (ArduPilot's convention; ground
  stations upload the home position there).
* NAV_WAYPOINT's yaw (param 4) is ignored: each leg faces the waypoint it
  flies to (``WP_YAW_BEHAVIOR`` 2, the default; 0 keeps the heading), the
  take-off holds the heading. A CONDITION_YAW among the commands after a
  NAV_WAYPOINT fixes the heading from the start of that leg until the next
  NAV command.
* The commands after a NAV command run, in order, while it is active: DO
  commands at once, CONDITION_YAW once the heading is within 2 degrees,
  CONDITION_DISTANCE once within its distance of the waypoint,
  CONDITION_DELAY after its seconds; a CONDITION holds back the commands
  after it, and what has not run when the NAV command ends is dropped.
  Each is reported (MISSION_ITEM_REACHED) when it runs, a NAV_WAYPOINT when
  it ends (after its hold), as ArduCopter does.
* A stop's hold starts on arrival whatever the heading (the simulator's
  stop-yaw gate is opened), as ArduCopter's waypoint delay does.

Simplification: CONDITION_YAW is applied from the start of its leg even when
another CONDITION stands before it (our missions never do that), and its
rate is the simulator's yaw rate limit (``max_yaw_rate_deg``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .onboard import face_next, onboard_plan
from .vehicle import MavlinkVehicle, mavlink

__all__ = ["ArduCopterVehicle", "COPTER_MODES", "CONDITION_DELAY", "CONDITION_DISTANCE", "CONDITION_YAW"]

#: ArduCopter flight mode numbers (custom_mode).
COPTER_MODES = {"STABILIZE": 0, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6, "LAND": 9}
CONDITION_DELAY = 112
CONDITION_DISTANCE = 114
CONDITION_YAW = 115
_NAV = (16, 21, 22)
_YAW_DONE_DEG = 2.0      # ArduCopter's verify_yaw tolerance
_PX4_MISSION, _PX4_LOITER = 4, 3   # PX4 sub-modes the base class asks about


def _wrap(a: float) -> float:
    return (float(a) + 180.0) % 360.0 - 180.0


class ArduCopterVehicle(MavlinkVehicle):
    """:class:`MavlinkVehicle` speaking and flying as ArduCopter; same arguments, plus ``wp_yaw_behavior``."""

    AUTOPILOT = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA

    def __init__(self, *, wp_yaw_behavior: int = 2, params=None, sim=None, **kw) -> None:
        if params is None:
            if sim is None:
                import sitl as sim  # noqa: PLC0415 - the simulator package, loaded on use
            params = sim.QuadrotorParams()
        params = dataclasses.replace(params, stop_yaw_deg=180.0)  # hold starts on arrival
        super().__init__(params=params, sim=sim, **kw)
        acc = float(self.scene.vehicle.acceptance_radius) if self.scene is not None else 0.3
        self.px4_params = {"WP_YAW_BEHAVIOR": (int(wp_yaw_behavior), mavlink.MAV_PARAM_TYPE_INT32),
                           "WPNAV_RADIUS": (acc * 100.0, mavlink.MAV_PARAM_TYPE_REAL32)}
        self.mode = COPTER_MODES["STABILIZE"]
        self._ap_nav = 0          # plan index of the active NAV command
        self._ap_queue: list = []  # seqs of the commands after it still to run
        self._ap_since = 0.0      # sim time the active NAV began
        self._ap_yaw: dict = {}   # CONDITION_YAW seq -> target heading, compass deg

    # ------------------------------------------------------------------ modes and commands

    def _mode_is(self, sub: int) -> bool:
        if sub == _PX4_MISSION:
            return self.mode == COPTER_MODES["AUTO"]
        if sub == _PX4_LOITER:
            return self.mode == COPTER_MODES["LOITER"]
        return False

    def _command(self, cmd: int, p: list, link) -> int:
        A = mavlink
        if cmd == A.MAV_CMD_DO_SET_MODE:
            return self._copter_mode(int(p[0]), int(p[1]))
        if cmd == A.MAV_CMD_COMPONENT_ARM_DISARM and p[0] >= 0.5 and self.mode == COPTER_MODES["AUTO"] \
                and abs(p[1] - 21196) >= 0.5:
            self.statustext(A.MAV_SEVERITY_CRITICAL, "Arm: Mode not armable")
            return A.MAV_RESULT_FAILED
        if cmd == A.MAV_CMD_MISSION_START:
            if not self.armed or len(self.mission) < 2:
                return A.MAV_RESULT_FAILED
            self.mode = COPTER_MODES["AUTO"]
            self._state_changed()
            return A.MAV_RESULT_ACCEPTED if self._start_flight(max(1, int(p[0]))) else A.MAV_RESULT_FAILED
        return super()._command(cmd, p, link)

    def _copter_mode(self, base: int, number: int) -> int:
        A = mavlink
        if not base & A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED or number not in COPTER_MODES.values():
            return A.MAV_RESULT_UNSUPPORTED
        if number == COPTER_MODES["AUTO"] and len(self.mission) < 2:
            self.statustext(A.MAV_SEVERITY_WARNING, "Auto: no mission")
            return A.MAV_RESULT_FAILED
        self.mode = number
        self._state_changed()
        if number == COPTER_MODES["AUTO"] and self.armed:
            return A.MAV_RESULT_ACCEPTED if self._start_flight(max(1, self.current)) else A.MAV_RESULT_FAILED
        return A.MAV_RESULT_ACCEPTED

    def _sync_state(self) -> None:
        """After each simulated chunk (0.25 s at most): ATTITUDE stamped with the simulated time.

        ArduCopter streams ATTITUDE (SRn_EXTRA1); sent per chunk, the stream
        keeps 4 Hz or more of simulated time at any speedup.
        """
        super()._sync_state()
        yaw = math.radians(_wrap(self.yaw_deg))
        self._send(self.mav.attitude_encode(int(self.t * 1000) & 0xFFFFFFFF, float(self.attitude[0]),
                                            -float(self.attitude[1]), yaw, 0, 0, 0))

    # ------------------------------------------------------------------ mission -> waypoints

    def _feasibility(self, items) -> str | None:
        """ArduCopter stores any mission; AUTO checks for a take-off only when armed on the ground."""
        return None

    def _build_plan(self, items: list):
        """Fly items 1.. (0 is home); headings as ArduCopter sets them (module docstring)."""
        plan = onboard_plan(items[1:], home=self.home, origin=self.origin, scene=self.scene,
                            default_speed=self.default_speed,
                            acceptance=float(self.px4_params["WPNAV_RADIUS"][0]) / 100.0, yaw_mode=0,
                            position=self.position, yaw_deg=self.yaw_deg)
        plan = dataclasses.replace(plan, wp_seq=[s + 1 for s in plan.wp_seq], leading=[s + 1 for s in plan.leading],
                                   after={k: [s + 1 for s in v] for k, v in plan.after.items()})
        wps = plan.waypoints
        keep = int(self.px4_params["WP_YAW_BEHAVIOR"][0]) == 0
        base = [dataclasses.replace(w, yaw_deg=math.nan) for w in wps] if keep else \
            face_next(wps, self.position, self.yaw_deg)
        out, heading, self._ap_yaw = [], float(self.yaw_deg), {}
        for k, w in enumerate(base):
            yaw = w.yaw_deg if w.kind == "waypoint" else math.nan
            for s in plan.after.get(k, []):
                if items[s][1] != CONDITION_YAW:
                    continue
                angle, _, direction, relative = items[s][3:7]
                yaw = (heading + (direction or 1.0) * angle) % 360.0 if relative else float(angle) % 360.0
                self._ap_yaw[s] = yaw
            heading = yaw if math.isfinite(yaw) else heading
            out.append(dataclasses.replace(w, yaw_deg=yaw))
        return dataclasses.replace(plan, waypoints=out)

    def _start_flight(self, seq: int) -> bool:
        ok = super()._start_flight(max(1, seq))
        if ok:
            k = self.wp_offset + int(self.flight.current)
            self._ap_nav, self._ap_since = k, self.t
            self._ap_queue = list(self.plan.after.get(k, []))
            self._run_queue()
        return ok

    # ------------------------------------------------------------------ ArduCopter's mission order

    def _report_reached(self) -> None:
        f = self.flight
        active = self.wp_offset + int(f.current)
        if f.done:
            active = len(self.plan.wp_seq)
        while self._ap_nav < active:  # the active NAV ended: drop what it did not run, report it
            self._item_reached(self.plan.wp_seq[self._ap_nav], self._nav_end_time(self._ap_nav))
            self._ap_nav += 1
            self._ap_since = self.t
            self._ap_queue = list(self.plan.after.get(self._ap_nav, []))
        self.reached_seen = len(f.reached)
        self._run_queue()

    def _nav_end_time(self, k: int) -> float:
        w = self.plan.waypoints[k]
        for idx, t in reversed(self.flight.reached):
            if self.wp_offset + int(idx) == k:
                return float(t) + self.t0_offset + (w.hold if w.kind == "waypoint" else 0.0)
        return self.t

    def _run_queue(self) -> None:
        while self._ap_queue and self._ap_nav < len(self.plan.waypoints):
            s = self._ap_queue[0]
            cmd, p1 = self.mission[s][1], self.mission[s][3]
            if cmd == CONDITION_YAW and abs(_wrap(self.yaw_deg - self._ap_yaw.get(s, self.yaw_deg))) > _YAW_DONE_DEG:
                return
            if cmd == CONDITION_DISTANCE:
                target = np.asarray(self.plan.waypoints[self._ap_nav].position, float)
                if float(np.linalg.norm(self.position - target)) >= p1:
                    return
            if cmd == CONDITION_DELAY and self.t - self._ap_since < p1:
                return
            self._ap_queue.pop(0)
            self._item_reached(s)
