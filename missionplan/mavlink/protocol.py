"""The mission protocol (MISSION_ITEM_INT upload, download, clear, set current), vehicle side.

A mixin of :class:`missionplan.mavlink.vehicle.MavlinkVehicle`: the handlers use its
``mav`` encoder, ``_send``, ``statustext``, ``mission`` and flight state. The
vehicle re-sends each MISSION_REQUEST_INT after :data:`MISSION_ITEM_TIMEOUT_S`,
up to :data:`MISSION_RETRIES` times, then cancels, as the protocol recommends;
a mission replaces the old one only once fully received.

A transfer belongs to one partner (system, component) on one link: items
from anywhere else are ignored, and a MISSION_COUNT always begins a new
transfer, on the link it came on, dropping whatever an earlier one had
received. A mission is ACCEPTED only when every item came from the transfer
acknowledged (a ground station killed mid-upload and restarted with the same
ids, on the same link or another, restarts cleanly from item 0).
"""

from __future__ import annotations

import struct
import time
import zlib
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from .descent import feasibility_refusal
from .udp import (
    PX4_MAIN_AUTO,
    PX4_SUB_AUTO_LAND,
    PX4_SUB_AUTO_LOITER,
    PX4_SUB_AUTO_MISSION,
    PX4_SUB_AUTO_RTL,
    Link,
    px4_custom_mode,
)

__all__ = ["MissionProtocol", "MISSION_ITEM_TIMEOUT_S", "MISSION_RETRIES", "MAX_MISSION_ITEMS"]

# MAV_FRAME_GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_INT, GLOBAL_RELATIVE_ALT_INT: x, y are degrees * 1e7 on the wire
_POSITIONAL_FRAMES = (0, 3, 5, 6)

#: Mission protocol: re-send a MISSION_REQUEST_INT after this long without the item.
MISSION_ITEM_TIMEOUT_S = 0.25
#: Mission protocol: re-sends before the vehicle cancels a transfer.
MISSION_RETRIES = 5
#: Items a mission may hold (PX4 on its flight controllers); a larger MISSION_COUNT gets NO_SPACE.
MAX_MISSION_ITEMS = 2000


@dataclass
class _Upload:
    """An upload in progress (the vehicle is the receiver)."""

    partner: tuple
    link: Link
    count: int
    mission_type: int
    items: list = field(default_factory=list)
    last_request: float = 0.0
    retries: int = 0


def _item_fields(msg) -> tuple:
    return (int(msg.frame), int(msg.command), int(msg.autocontinue), float(msg.param1), float(msg.param2),
            float(msg.param3), float(msg.param4), int(msg.x), int(msg.y), float(msg.z))


def _mission_id(items: list) -> int:
    data = b"".join(struct.pack("<BHBffffiif", *it) for it in items)
    return zlib.crc32(data) & 0xFFFFFFFF



class MissionProtocol:
    """Mission-protocol handlers, mixed into the vehicle."""

    #: The last item of the stored mission has been done (MISSION_CURRENT says COMPLETE).
    mission_complete: bool = False
    #: Why PX4 would not fly the stored mission (its feasibility check), or None.
    mission_refusal: str | None = None

    def _on_mission_count(self, msg, src, link) -> None:
        mtype = getattr(msg, "mission_type", 0)
        if mtype != mavlink.MAV_MISSION_TYPE_MISSION:
            result = mavlink.MAV_MISSION_ACCEPTED if msg.count == 0 else mavlink.MAV_MISSION_UNSUPPORTED
            self._send(self.mav.mission_ack_encode(src[0], src[1], result, mtype), link)
            return
        up = self.upload
        if up is not None and up.partner != src:
            self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_DENIED, mtype), link)
            return
        if msg.count > MAX_MISSION_ITEMS:
            self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_NO_SPACE, mtype), link)
            self.upload = None
            return
        if msg.count == 0:
            self.upload = None
            self._replace_mission([], src, link)
            return
        # Always a new transfer, on this link: a repeated COUNT (our first request was lost) and a
        # ground station restarted with the same ids both begin again from item 0, never mixing items.
        self.upload = _Upload(src, link, int(msg.count), mtype)
        self._request_next(time.monotonic())

    def _request_next(self, now: float) -> None:
        up = self.upload
        up.last_request = now
        self._send(self.mav.mission_request_int_encode(up.partner[0], up.partner[1], len(up.items),
                                                       up.mission_type), up.link)

    def _on_mission_item_int(self, msg, src, link) -> None:
        up = self.upload
        if up is None or up.partner != src or up.link is not link:
            last = self.last_upload
            if last is not None and last[0] == src and msg.seq == last[1] - 1:
                # Our final ACK was lost and the sender repeats its last item: acknowledge again.
                self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_ACCEPTED, 0), link)
            return
        if getattr(msg, "mission_type", 0) != up.mission_type:
            return
        if msg.seq != len(up.items):
            if msg.seq > len(up.items):
                self._request_next(time.monotonic())  # out of sequence: ask again for the one expected
            return  # an older duplicate
        up.items.append(_item_fields(msg))
        up.retries = 0
        if len(up.items) < up.count:
            self._request_next(time.monotonic())
            return
        self.upload = None
        self._replace_mission(up.items, src, link)

    def _on_mission_item(self, msg, src, link) -> None:
        # Deprecated float MISSION_ITEM: refuse, so the sender switches to the INT protocol.
        if self.upload is not None and self.upload.partner == src and self.upload.link is link:
            self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_UNSUPPORTED, 0), link)
            self.upload = None

    def _feasibility(self, items) -> str | None:
        """Why the autopilot would not fly stored items (PX4's checks), or None."""
        return feasibility_refusal(items)

    def _replace_mission(self, items: list, src, link, mtype: int = 0) -> None:
        was_flying = self.flight is not None
        old_current = self.current
        self.mission = list(items)
        self.mission_id = _mission_id(self.mission)
        self.mission_complete = False
        self.last_upload = (src, len(items), self.mission_id)
        self.on_event("uploaded", {"partner": tuple(src), "items": list(items), "t": self.t})
        self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_ACCEPTED, mtype), link)
        self.statustext(mavlink.MAV_SEVERITY_INFO, f"mission accepted: {len(items)} items")
        self.mission_refusal = self._feasibility(items)
        if self.mission_refusal:  # stored, as PX4 stores it, but not flown
            self.statustext(mavlink.MAV_SEVERITY_CRITICAL, self.mission_refusal)
        descending = self._mode_is(PX4_SUB_AUTO_RTL) or self._mode_is(PX4_SUB_AUTO_LAND)
        if not items or self.mission_refusal:
            self.current = 0
            if was_flying and not descending:  # nothing (feasible) left to fly: hold where we are
                self.mode = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_AUTO_LOITER)
        elif was_flying and not descending:
            # PX4 keeps flying the new mission from the same item number when it exists.
            self._start_flight(min(old_current, len(items) - 1))
        else:
            self.current = 0  # on the ground, or returning / landing: stored for later
        self._send_mission_current()

    def _mission_timeouts(self, now: float) -> None:
        up = self.upload
        if up is None or now - up.last_request < MISSION_ITEM_TIMEOUT_S:
            return
        if up.retries >= MISSION_RETRIES:
            self._send(self.mav.mission_ack_encode(up.partner[0], up.partner[1],
                                                   mavlink.MAV_MISSION_OPERATION_CANCELLED, up.mission_type), up.link)
            self.statustext(mavlink.MAV_SEVERITY_WARNING, "mission upload timed out: old mission kept")
            self.upload = None
            return
        up.retries += 1
        self._request_next(now)

    # -- mission protocol: download (the ground station requests, we send)

    def _on_mission_request_list(self, msg, src, link) -> None:
        mtype = getattr(msg, "mission_type", 0)
        count = len(self.mission) if mtype == mavlink.MAV_MISSION_TYPE_MISSION else 0
        self._send(self.mav.mission_count_encode(src[0], src[1], count, mtype), link)

    def _on_mission_request_int(self, msg, src, link) -> None:
        mtype = getattr(msg, "mission_type", 0)
        if mtype != mavlink.MAV_MISSION_TYPE_MISSION or not 0 <= msg.seq < len(self.mission):
            self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype), link)
            return
        fr, cmd, ac, p1, p2, p3, p4, x, y, z = self.mission[msg.seq]
        self._send(self.mav.mission_item_int_encode(src[0], src[1], msg.seq, fr, cmd, int(msg.seq == self.current),
                                                    ac, p1, p2, p3, p4, x, y, z, mtype), link)

    def _on_mission_request(self, msg, src, link) -> None:
        """The deprecated float request gets the float MISSION_ITEM, as PX4 answers it
        (mavlink_mission.cpp: "The request comes in the old float mode, so we switch to it")."""
        mtype = getattr(msg, "mission_type", 0)
        if mtype != mavlink.MAV_MISSION_TYPE_MISSION or not 0 <= msg.seq < len(self.mission):
            self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype), link)
            return
        fr, cmd, ac, p1, p2, p3, p4, x, y, z = self.mission[msg.seq]
        fx, fy = (x * 1e-7, y * 1e-7) if fr in _POSITIONAL_FRAMES else (float(x), float(y))
        self._send(self.mav.mission_item_encode(src[0], src[1], msg.seq, fr, cmd, int(msg.seq == self.current),
                                                ac, p1, p2, p3, p4, fx, fy, z, mtype), link)

    def _on_mission_ack(self, msg, src, link) -> None:
        pass  # the end of a download: nothing to do

    def _on_mission_clear_all(self, msg, src, link) -> None:
        mtype = getattr(msg, "mission_type", 0)
        if mtype in (mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_ALL):
            if self.upload is not None and self.upload.partner != src:
                self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_DENIED, mtype), link)
                return
            self.upload = None
            self._replace_mission([], src, link, mtype)  # acknowledged with the type asked (ALL = 255)
            return
        self._send(self.mav.mission_ack_encode(src[0], src[1], mavlink.MAV_MISSION_ACCEPTED, mtype), link)

    def _on_mission_set_current(self, msg, src, link) -> None:
        self._set_current(int(msg.seq))

    def _set_current(self, seq: int) -> bool:
        if not 0 <= seq < len(self.mission):
            self.statustext(mavlink.MAV_SEVERITY_WARNING, f"set current refused: no item {seq}")
            return False
        if self.flight is not None:
            return self._start_flight(seq)
        self.current = seq
        self._send_mission_current()
        return True

    def _mission_state(self) -> int:
        """MISSION_CURRENT's mission_state: PAUSED when flying outside AUTO.MISSION, COMPLETE after the last item."""
        if not self.mission:
            return mavlink.MISSION_STATE_NO_MISSION
        if self.mission_complete:
            return mavlink.MISSION_STATE_COMPLETE
        if self.flight is not None and self.armed:
            return mavlink.MISSION_STATE_ACTIVE if self._mode_is(PX4_SUB_AUTO_MISSION) else mavlink.MISSION_STATE_PAUSED
        return mavlink.MISSION_STATE_NOT_STARTED

    def _send_mission_current(self) -> None:
        self._send(self.mav.mission_current_encode(self.current, len(self.mission), self._mission_state(), 0))

    # -- commands
