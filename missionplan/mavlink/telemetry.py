"""The simulated vehicle's telemetry: heartbeat, position, attitude, status, home.

A mixin of :class:`missionplan.mavlink.vehicle.MavlinkVehicle`. Streams follow
the wall clock (heartbeat 1 Hz, status 2 Hz, home 0.5 Hz, position about
10 Hz of simulated time and 50 Hz at most), so a ground station sees a normal link.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from ..geometry.geodesy import enu_to_geodetic
from .udp import Link

__all__ = ["Telemetry"]


class Telemetry:
    """Periodic and on-change telemetry of the vehicle's state."""

    #: MAV_AUTOPILOT of the heartbeat (a personality speaks for another autopilot).
    AUTOPILOT = mavlink.MAV_AUTOPILOT_PX4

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
            self._send(self.mav.heartbeat_encode(A.MAV_TYPE_QUADROTOR, self.AUTOPILOT, base, self.mode, status))
        if self._due("position", now, max(0.02, 0.1 / self.speedup)):  # ~10 Hz of simulated time, 50 Hz at most
            lat, lon, alt = enu_to_geodetic(self.position[None, :], self.origin)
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
