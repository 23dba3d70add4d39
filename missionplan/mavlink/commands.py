"""The simulated vehicle's commands and parameters: COMMAND_LONG / COMMAND_INT, PARAM_*.

A mixin of :class:`missionplan.mavlink.vehicle.MavlinkVehicle` (see there for
the commands answered); it uses the vehicle's ``mav`` encoder, ``_send``,
``statustext``, mode and flight state.
"""

from __future__ import annotations

import logging
import math
import struct
import time

from pymavlink.dialects.v20 import common as mavlink

from .udp import PX4_MAIN_AUTO, PX4_SUB_AUTO_LAND, PX4_SUB_AUTO_LOITER, PX4_SUB_AUTO_MISSION, PX4_SUB_AUTO_RTL
from .udp import Link, px4_custom_mode

__all__ = ["Commands", "PARAM_INT32", "PARAM_REAL32"]

PARAM_INT32 = mavlink.MAV_PARAM_TYPE_INT32
PARAM_REAL32 = mavlink.MAV_PARAM_TYPE_REAL32

log = logging.getLogger("missionplan.sitl")

# Parameters (indices) each command reads: a NaN or infinite one is DENIED.
_PARAMS_READ = {
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM: (0,),
    mavlink.MAV_CMD_DO_SET_MODE: (0, 1, 2),
    mavlink.MAV_CMD_MISSION_START: (0,),
    mavlink.MAV_CMD_DO_SET_MISSION_CURRENT: (0,),
    mavlink.MAV_CMD_REQUEST_MESSAGE: (0,),
}
# Accepted values of the parameters (PX4's ranges where it has them; NAV_ACC_RAD must be > 0).
_PARAM_RANGES = {"MIS_YAWMODE": (0, 4), "NAV_ACC_RAD": (1e-3, 200.0), "RTL_RETURN_ALT": (0.0, 1000.0)}


class Commands:
    """Message dispatch, commands (arm, mode, mission start, requests) and the parameter protocol."""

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

    # -- commands

    def _on_command_long(self, msg, src, link) -> None:
        self._ack_command(msg.command, [msg.param1, msg.param2, msg.param3, msg.param4,
                                        msg.param5, msg.param6, msg.param7], src, link)

    def _on_command_int(self, msg, src, link) -> None:
        self._ack_command(msg.command, [msg.param1, msg.param2, msg.param3, msg.param4,
                                        msg.x, msg.y, msg.z], src, link)

    def _ack_command(self, cmd, p: list, src, link) -> None:
        """Run a command and always answer it: FAILED (and a warning, no traceback) when it cannot run."""
        try:
            result = self._command(int(cmd), p, link)
        except (ValueError, OverflowError, TypeError, ArithmeticError) as exc:
            log.warning("vehicle: command %s failed: %s", cmd, exc)
            result = mavlink.MAV_RESULT_FAILED
        self._send(self.mav.command_ack_encode(cmd, result, 0, 0, src[0], src[1]), link)

    def _command(self, cmd: int, p: list, link: Link) -> int:
        A = mavlink
        used = _PARAMS_READ.get(cmd, ())
        if any(not math.isfinite(p[k]) for k in used):
            return A.MAV_RESULT_DENIED  # a NaN or infinite parameter the command reads
        if cmd == A.MAV_CMD_COMPONENT_ARM_DISARM:
            return self._arm(p[0] >= 0.5, force=abs(p[1] - 21196) < 0.5)
        if cmd == A.MAV_CMD_DO_SET_MODE:
            return self._set_mode(int(p[0]), int(p[1]), int(p[2]))
        if cmd == A.MAV_CMD_MISSION_START:
            if not self.mission or self.mission_refusal:
                if self.mission_refusal:
                    self.statustext(A.MAV_SEVERITY_CRITICAL, self.mission_refusal)
                return A.MAV_RESULT_DENIED
            self.mode = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_MISSION)
            first = int(p[0]) if 0 < p[0] < len(self.mission) else 0
            if self.armed:
                return A.MAV_RESULT_ACCEPTED if self._start_flight(first) else A.MAV_RESULT_FAILED
            self.current = first
            return A.MAV_RESULT_ACCEPTED
        if cmd == A.MAV_CMD_NAV_LAND:
            return self._descend(PX4_SUB_AUTO_LAND)
        if cmd == A.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self._descend(PX4_SUB_AUTO_RTL)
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
            if self.mission_refusal:
                self.statustext(A.MAV_SEVERITY_CRITICAL, self.mission_refusal)
                return A.MAV_RESULT_DENIED
            self.mode = px4_custom_mode(main, sub)
            self._state_changed()
            if self.armed:
                return A.MAV_RESULT_ACCEPTED if self._start_flight(self.current) else A.MAV_RESULT_FAILED
            return A.MAV_RESULT_ACCEPTED
        if sub == PX4_SUB_AUTO_LOITER:
            # Hold: the vehicle holds where it is (simulated time runs on), and resumes in MISSION mode.
            self.mode = px4_custom_mode(main, sub)
            self._send_mission_current()
            return A.MAV_RESULT_ACCEPTED
        if sub in (PX4_SUB_AUTO_RTL, PX4_SUB_AUTO_LAND):
            return self._descend(sub)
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
        wire = struct.unpack("<f", struct.pack("<i", int(value)))[0] if ptype == PARAM_INT32 else float(value)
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
        if ptype == PARAM_INT32:
            value = struct.unpack("<i", struct.pack("<f", msg.param_value))[0]
        else:
            value = float(msg.param_value)
        low, high = _PARAM_RANGES.get(name, (-math.inf, math.inf))
        if math.isfinite(value) and low <= value <= high:
            self.px4_params[name] = (value, ptype)
        self._param_value(name, None)  # broadcast (the unchanged value when refused), as PX4 answers a set
