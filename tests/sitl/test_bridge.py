"""End to end: the bridge scene planned, then flown (skipped until the planner's from_plan exists)."""

from pathlib import Path

import pytest

import missionplan.mission

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(not hasattr(missionplan.mission, "from_plan"),
                                reason="missionplan.mission.from_plan not written yet")


def test_bridge_mission_flies_every_stop_in_order_within_bounds():
    """Every inspection point is reached in order, it lands, L/v <= c <= 1.5 L/v, clearance kept."""
    from missionplan.flight import SAFETY_FRACTION, fly_mission, mission_waypoints
    from missionplan.plan import plan
    from missionplan.scene import load_scene

    scene = load_scene(ROOT / "missions" / "bridge.yaml")
    mission = missionplan.mission.from_plan(plan(scene))
    r = fly_mission(mission, obstacles=scene.obstacle_set)
    assert r.finished and r.landed
    wps = mission_waypoints(mission)
    stops = [j for j, w in enumerate(wps) if w.is_stop]
    assert list(r.leg_ends) == stops
    assert [j for j, _ in r.reached] == list(range(len(wps)))
    L = mission.length
    holds = float(mission.hold[mission.stop].sum())
    assert L / mission.speed <= r.total_time <= 1.5 * L / mission.speed + holds
    assert r.min_clearance >= SAFETY_FRACTION * scene.vehicle.clearance
