"""The flight-time estimate against the simulator it stands for (issue 14).

* every shipped scene, both models: the report's estimate is within 3 % of
  the simulated flight time of the same mission;
* the paper model's measured constants (missionplan.mission.estimate) still
  hold for the simulator: a horizontal stop leg costs 1.06 s beyond L/v, a
  vertical one 0.80 s, a heading turn (d / 45 deg/s + 1.33 s).
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import sitl
from missionplan.mission import from_plan
from missionplan.mission.estimate import STOP_OVERHEAD, time_model
from missionplan.planning import plan
from missionplan.report import mission_flight_time
from missionplan.scene import load_scene
from missionplan.simulate import fly_mission

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "missions").glob("*.yaml"))


@pytest.fixture(scope="module")
def shipped_missions():
    out = {}
    for path in SHIPPED:
        scene = load_scene(path)
        out[path.stem] = (scene, from_plan(plan(scene)))
    return out


def test_shipped_scenes_are_there():
    assert {p.stem for p in SHIPPED} >= {"bridge", "gas_station"}


@pytest.mark.parametrize("model", ["paper", "px4"])
def test_estimate_within_3_percent_of_the_simulated_flight_on_every_shipped_scene(shipped_missions, model):
    for name, (scene, mission) in shipped_missions.items():
        vehicle = dataclasses.replace(scene.vehicle, model=model)
        r = fly_mission(mission, params=sitl.QuadrotorParams.preset(model))
        assert r.finished and r.landed, name
        est = mission_flight_time(mission, vehicle)
        assert abs(est / r.total_time - 1.0) <= 0.03, (name, model, est, r.total_time)


def _leg_overhead(params, direction, length=3.0):
    u = np.asarray(direction, float) / np.linalg.norm(direction)
    t = sitl.leg_times(params, [np.array([[0.0, 0.0, 5.0], [0.0, 0.0, 5.0] + length * u])], 1.1)[0]
    return t - length / 1.1


def test_paper_constants_still_match_the_simulator():
    paper = sitl.QuadrotorParams.preset("paper")
    tm = time_model(type("V", (), {"model": "paper"})())
    assert _leg_overhead(paper, [1, 0, 0]) == pytest.approx(STOP_OVERHEAD, abs=0.03)
    assert _leg_overhead(paper, [0, 0, 1]) == pytest.approx(tm.vertical_overhead, abs=0.03)
    assert _leg_overhead(paper, [1, 0, 1]) == pytest.approx(float(tm.overhead([[1, 0, 1]])[0]), abs=0.03)
    # a 0.5 m stop leg with a 135 deg turn is heading-limited: d / 45 deg/s + yaw_extra
    wps = [sitl.Waypoint("takeoff", [0, 0, 3], yaw_deg=0, stop=True),
           sitl.Waypoint("waypoint", [0.5, 0, 3], yaw_deg=135, stop=True), sitl.Waypoint("land", [0, 0, 0])]
    r = sitl.fly(paper, [0, 0, 0], wps, 1.1)
    (_, t0), (_, t1) = r.reached[:2]
    assert t1 - t0 == pytest.approx(135 / tm.yaw_rate + tm.yaw_extra, abs=0.05)
    # climb and descent of 3 m
    wps = [sitl.Waypoint("takeoff", [0, 0, 3], stop=True), sitl.Waypoint("land", [0, 0, 0])]
    r = sitl.fly(paper, [0, 0, 0], wps, 1.1)
    (_, up), (_, down) = r.reached
    assert up == pytest.approx(tm.climb(3.0, 1.1), abs=0.05)
    assert down - up == pytest.approx(tm.descent(3.0, 1.1), abs=0.05)


def test_px4_estimate_counts_the_model_turn_and_climb_limits():
    px4 = sitl.QuadrotorParams.preset("px4")
    tm = time_model(type("V", (), {"model": "px4"})())
    wps = [sitl.Waypoint("takeoff", [0, 0, 3], yaw_deg=0, stop=True),
           sitl.Waypoint("waypoint", [0.5, 0, 3], yaw_deg=135, stop=True), sitl.Waypoint("land", [0, 0, 0])]
    r = sitl.fly(px4, [0, 0, 0], wps, 1.1)
    (_, t0), (_, t1), (_, t2) = r.reached
    assert t0 == pytest.approx(tm.climb(3.0, 1.1), abs=0.05)
    assert t1 - t0 == pytest.approx((135 - tm.yaw_tolerance) / tm.yaw_rate + tm.yaw_extra, abs=0.05)
