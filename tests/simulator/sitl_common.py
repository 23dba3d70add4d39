"""Small missions shared by the sitl tests."""

import numpy as np

import sitl

P = sitl.QuadrotorParams()


def straight(length=10.0, height=3.0, stop=True, hold=0.0):
    """Take-off, one straight leg east, land back at the start."""
    return [
        sitl.Waypoint("takeoff", [0, 0, height], yaw_deg=90.0, stop=True),
        sitl.Waypoint("waypoint", [length, 0, height], yaw_deg=90.0, stop=stop, hold=hold),
        sitl.Waypoint("waypoint", [0, 0, height], yaw_deg=90.0, stop=False),
        sitl.Waypoint("land", [0, 0, 0]),
    ]


def small_mission():
    """Take-off, a square with two inspection stops and pass-through corners, landing."""
    h = 3.0
    return [
        sitl.Waypoint("takeoff", [0, 0, h], yaw_deg=0.0, stop=True),
        sitl.Waypoint("waypoint", [5, 0, h], yaw_deg=0.0),
        sitl.Waypoint("waypoint", [5, 5, h], yaw_deg=270.0, stop=True, hold=2.0),
        sitl.Waypoint("waypoint", [0, 5, 4], yaw_deg=180.0),
        sitl.Waypoint("waypoint", [-3, 2, 4], yaw_deg=180.0, stop=True, hold=1.0),
        sitl.Waypoint("waypoint", [0, 0, h], yaw_deg=180.0),
        sitl.Waypoint("land", [0, 0, 0]),
    ]


def polyline_length(start, wps):
    pts = np.vstack([np.asarray(start, float)] + [w.position for w in wps])
    pts[-1, 2] = start[2]
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
