"""planning.resample: flown legs re-planned locally are never longer, stay clear (fcl), are deterministic."""

from __future__ import annotations

import numpy as np

from missionplan import load_scene
from missionplan.geometry.obstacles import ObstacleSet, segments_clearance_ok
from missionplan.geometry.polytope import box
from missionplan.planning import plan
from missionplan.planning.legs import LegPlanner
from missionplan.planning.paths import polyline_length
from missionplan.planning.resample import local_legs
from missionplan.verify.legs import fcl_leg_distances

TINY = "tests/data/scenes/tiny.yaml"
CLEARANCE = 0.6
BLOCK = box([0.0, 0.0, 0.0], [2.0, 2.0, 3.0])
OBSTACLES = ObstacleSet.of([BLOCK, box([4.0, -3.0, 0.0], [4.5, 5.0, 2.0])])

#: Clear legs past the block: a wide detour round it, a zig-zag over it, a straight one beside it.
DETOUR = np.array([[-1.0, 1.0, 1.0], [-1.0, -2.0, 1.0], [3.0, -2.0, 1.0], [3.0, 1.0, 1.0]])
ZIGZAG = np.array([[-1.0, 1.0, 1.5], [-1.5, 0.0, 4.5], [1.0, 2.5, 5.0], [2.5, -0.5, 4.2], [3.0, 1.0, 1.5]])
STRAIGHT = np.array([[-1.0, -2.0, 1.0], [3.0, -2.0, 1.0]])


def _replanned(seed: int = 0) -> list:
    legs = [DETOUR, ZIGZAG, STRAIGHT]
    for pl in legs:  # the inputs are clear legs (what the planner hands over)
        assert segments_clearance_ok(OBSTACLES, pl[:-1], pl[1:], CLEARANCE).all()
    return local_legs(legs, OBSTACLES, CLEARANCE, np.random.default_rng(seed), pad=1.5, floor=CLEARANCE)


def test_local_legs_never_lengthen_and_shorten_a_detour():
    old = [DETOUR, ZIGZAG, STRAIGHT]
    new = _replanned()
    for before, after in zip(old, new):
        assert np.array_equal(after[0], before[0]) and np.array_equal(after[-1], before[-1])
        assert polyline_length(after) <= polyline_length(before) + 1e-12
    # The shortest way round the block's side at clearance is about 5.8 m; 200 samples
    # and smoothing (no tightening here) get within about 1.3 m of it (7.09 m from 10 m).
    assert polyline_length(new[0]) < 0.75 * polyline_length(DETOUR)
    assert polyline_length(new[1]) < polyline_length(ZIGZAG) - 1.0
    assert new[2] is STRAIGHT or np.array_equal(new[2], STRAIGHT)  # a straight leg is already shortest


def test_local_legs_keep_clearance_by_fcl():
    for pl in _replanned():
        d = fcl_leg_distances(pl, OBSTACLES.polytopes)
        assert d.min() >= CLEARANCE - 1e-6, d.min()


def test_local_legs_are_deterministic_and_depend_on_the_seed():
    a, b, c = _replanned(0), _replanned(0), _replanned(1)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_plan_legs_replaced_only_by_shorter_clear_ones():
    """On the tiny scene every leg the pass cached is no longer than the planner's own leg for that pair."""
    scene = load_scene(TINY)
    p = plan(scene)
    fresh = LegPlanner(scene, p.legs.roadmap, p.legs.closure, p.legs.where, p.legs.local, p.legs.zone_legs)
    zone_pairs = [(a, b) for (a, b), _ in p.legs.cache.items() if a >= 0 and p.legs.where[a] == p.legs.where[b]]
    assert zone_pairs, "the pass shortened no zone leg on the tiny scene"
    for (a, b), pl in p.legs.cache.items():
        assert polyline_length(pl) <= fresh.length(a, b) + 1e-9
        assert fcl_leg_distances(pl, scene.obstacle_set.polytopes).min() >= scene.vehicle.clearance - 1e-6
    again = plan(load_scene(TINY))
    assert np.array_equal(p.path, again.path) and np.array_equal(p.order, again.order)
