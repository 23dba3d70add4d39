"""planning.legs: the leg planner's one state is an explicit LegCache (issue 9)."""

from __future__ import annotations

import numpy as np

from missionplan import load_scene
from missionplan.planning import plan
from missionplan.planning.legs import LegCache, LegPlanner
from missionplan.planning.paths import polyline_length

TINY = "tests/data/scenes/tiny.yaml"


def test_cache_returns_a_leg_in_either_direction():
    pl = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])
    c = LegCache({(3, -1): pl})  # stored from 3 to the depot
    assert len(c) == 1
    assert np.array_equal(c.get(3, -1), pl)
    assert np.array_equal(c.get(-1, 3), pl[::-1])
    assert c.get(0, 1) is None
    c.put(0, 1, pl)
    assert np.array_equal(c.get(1, 0), pl[::-1]) and len(c) == 2


def test_plan_holds_a_typed_leg_planner_whose_cache_is_the_state_it_reads():
    scene = load_scene(TINY)
    p = plan(scene, method="flat")
    assert isinstance(p.legs, LegPlanner) and isinstance(p.legs.cache, LegCache)
    n = len(scene.points)
    assert len(p.legs.cache) == n * (n + 1) // 2  # flat: every pair of depot and points seeded from the roadmap legs
    leg = p.legs.leg(-1, n - 1)
    assert np.allclose(leg[0], scene.depot) and np.allclose(leg[-1], scene.points[n - 1])
    assert np.isclose(p.legs.length(n - 1, -1), polyline_length(leg))
    marker = np.array([scene.depot, scene.depot + [0.0, 0.0, 1.0], scene.points[0]])
    p.legs.cache.put(0, -1, marker[::-1])
    assert np.array_equal(p.legs.leg(-1, 0), marker)  # read from the cache, not planned again


def test_a_leg_not_cached_is_planned_once_and_kept():
    scene = load_scene(TINY)
    p = plan(scene)  # hierarchical: the planner's cache holds what the refinement asked for
    fresh = LegPlanner(scene, p.legs.roadmap, p.legs.closure, p.legs.where, p.legs.local, p.legs.zone_legs)
    assert len(fresh.cache) == 0
    a, b = -1, len(scene.points) - 1
    first = fresh.leg(a, b)
    assert len(fresh.cache) == 1 and fresh.cache.get(a, b) is first
    assert fresh.leg(a, b) is first
