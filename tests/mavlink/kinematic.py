"""A kinematic stand-in for ``sitl`` (same interface, straight lines at constant speed).

Lets the MAVLink tests exercise the protocol without the full quadrotor
dynamics: the vehicle moves at ``speed`` towards its current waypoint, turns
its yaw instantly, and counts a waypoint reached inside its acceptance radius
(after ``hold`` seconds at stops).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class QuadrotorParams:
    max_speed: float = 50.0
    dt: float = 0.02


@dataclass(frozen=True)
class Waypoint:
    kind: str
    position: np.ndarray
    yaw_deg: float = 0.0
    stop: bool = False
    hold: float = 0.0
    acceptance: float = 0.3


class Flight:
    def __init__(self, params, start, waypoints, speed, dt=None):
        dt = params.dt if dt is None else dt
        self.params = params
        self.position = np.asarray(start, float).copy()
        self.velocity = np.zeros(3)
        self.attitude = np.zeros(3)
        self.yaw_deg = 0.0
        self.speed = float(speed)
        self.dt = float(dt)
        self.t = 0.0
        self.waypoints = list(waypoints)
        self.current = 0
        self.reached = []
        self.landed = False
        self._held = 0.0

    @property
    def done(self) -> bool:
        return self.current >= len(self.waypoints)

    def set_speed(self, speed):
        self.speed = float(speed)

    def replace_waypoints(self, waypoints, current=0):
        self.waypoints = list(waypoints)
        self.current = int(current)
        self._held = 0.0

    def step(self, n=1):
        for _ in range(int(n)):
            if self.done:
                self.velocity = np.zeros(3)
                return
            wp = self.waypoints[self.current]
            if wp.yaw_deg == wp.yaw_deg:  # NaN keeps the heading
                self.yaw_deg = float(wp.yaw_deg)
            target = np.asarray(wp.position, float)
            d = target - self.position
            dist = float(np.linalg.norm(d))
            step = self.speed * self.dt
            if dist > step:
                self.velocity = d / dist * self.speed
                self.position = self.position + d / dist * step
            else:
                self.velocity = np.zeros(3)
                self.position = target.copy()
            self.t += self.dt
            dist = float(np.linalg.norm(target - self.position))
            close = dist <= (0.02 if wp.stop or wp.kind == "land" else max(wp.acceptance, 0.02))
            if wp.kind == "takeoff":
                close = abs(target[2] - self.position[2]) <= 0.05
            if close:
                if wp.stop and self._held < wp.hold:
                    self._held += self.dt
                    continue
                self._held = 0.0
                self.reached.append((self.current, self.t))
                if wp.kind == "land":
                    self.landed = True
                self.current += 1
