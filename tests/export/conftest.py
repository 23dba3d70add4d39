"""A small hand-built Mission shared by the exporter tests."""

from __future__ import annotations

import numpy as np
import pytest

from missionplan.mission import Mission
from missionplan.scene import Camera, Origin

ORIGIN = Origin(lat=45.4785, lon=9.2272, alt=122.0)
START = np.array([10.0, -1.0, 0.0])


def make_mission(*, origin=ORIGIN, gimbal=False, camera=None) -> Mission:
    """Take-off at START to 3 m, two stops (yaw 90 and 270), two pass-throughs, back above START."""
    positions = np.array([
        [12.0, 1.0, 4.0],     # stop, inspection point 0
        [14.0, 3.0, 5.5],     # pass-through
        [12.0, 3.0, 6.0],     # stop, inspection point 1
        [10.0, -1.0, 3.0],    # above START: the landing descends from here
    ])
    stop = np.array([True, False, True, False])
    return Mission(
        name="fixture",
        origin=origin,
        start=START.copy(),
        takeoff_height=3.0,
        speed=1.1,
        positions=positions,
        yaw=np.array([90.0, 45.5, 270.0, 181.25]),
        stop=stop,
        hold=np.array([2.0, 0.0, 1.5, 0.0]),
        acceptance=np.array([0.3, 0.3, 0.3, 0.3]),
        point=np.array([0, -1, 1, -1]),
        point_names=("p0", "", "crack-7", ""),
        gimbal_pitch=np.array([-30.0, np.nan, -90.0, np.nan]) if gimbal else None,
        camera=camera,
    )


@pytest.fixture
def build_mission():
    """The `make_mission` factory, for tests that need variants."""
    return make_mission


@pytest.fixture
def mission() -> Mission:
    return make_mission()


@pytest.fixture
def camera_mission() -> Mission:
    return make_mission(gimbal=True, camera=Camera(trigger=True, gimbal_pitch=None, protocol="gimbal_manager"))


@pytest.fixture
def mount_mission() -> Mission:
    return make_mission(gimbal=True, camera=Camera(trigger=False, gimbal_pitch=-45.0, protocol="mount"))
