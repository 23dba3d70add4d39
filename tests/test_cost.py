"""planner.cost: time and simulated weights (missionplan.planning.cost) on the tiny scene."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from missionplan.planning import cost
from missionplan.mission.estimate import rest_to_rest_time
from missionplan.simulate import simulated_leg_times
from missionplan.mission import from_plan
from missionplan.planning.planner import plan
from missionplan.geometry.obstacles import segments_clearance_ok
from missionplan.planning.roadmap import Roadmap
from missionplan.scene import load_scene
from missionplan.verify.legs import assert_mission_clear, assert_visits_once


def _tiny(cost_name="distance", **vehicle):
    from pathlib import Path

    scene = load_scene(Path(__file__).resolve().parent / "data" / "scenes" / "tiny.yaml")
    return dataclasses.replace(scene, planner=dataclasses.replace(scene.planner, cost=cost_name),
                               vehicle=dataclasses.replace(scene.vehicle, **vehicle))


@functools.lru_cache(maxsize=None)
def _plan(cost_name):
    return plan(_tiny(cost_name))


def _zone(p, z=0):
    """The zone's roadmap (rebuilt from its view) and the plan's legs of that zone."""
    v = p.roadmaps[z]
    length = np.linalg.norm(v.nodes[v.edges[:, 0]] - v.nodes[v.edges[:, 1]], axis=1)
    rm = Roadmap(v.label, v.nodes, v.n_terminals, v.edges, length)
    return rm, p.legs.zone_legs[z]


@pytest.mark.parametrize("cost_name", ["time", "simulated"])
def test_plan_with_cost_is_valid(cost_name):
    p = _plan(cost_name)
    sc = p.scene
    assert sc.planner.cost == cost_name
    assert sorted(p.order.tolist()) == list(range(len(sc.points)))
    assert np.array_equal(p.path[0], sc.depot) and np.array_equal(p.path[-1], sc.depot)
    m = from_plan(p)
    assert_visits_once(m, sc)
    assert_mission_clear(m, sc, tol=1e-6)
    if cost_name == "simulated":
        assert p.timings["simulate"] > 0


def test_time_weights_are_the_trapezoid_of_the_legs():
    p = _plan("distance")
    _, legs = _zone(p)
    sc = _tiny("time", hold_time=2.0)
    W = cost.zone_weights(sc, legs)
    n = len(W)
    off = ~np.eye(n, dtype=bool)
    expect = rest_to_rest_time(legs.length, sc.vehicle.max_speed, cost.leg_accel()) + 2.0
    np.testing.assert_allclose(W[off], expect[off])
    assert np.all(np.diag(W) == 0)
    np.testing.assert_array_equal(W, W.T)
    assert np.all(W[off] > legs.length[off] / sc.vehicle.max_speed + 2.0)
    # one leg by hand: 11 m at 1.1 m/s with 2 m/s^2 ramps (the paper model's braking) is
    # 10 s cruise + 0.55 s, plus the 2 s hold
    assert cost.leg_accel() == 2.0
    assert cost.global_weights(sc, np.array([[0.0, 11.0], [11.0, 0.0]]))[0, 1] == pytest.approx(12.55)
    assert cost.global_weights(sc, np.array([[0.0, 11.0], [11.0, 0.0]]))[0, 0] == 0.0


def test_distance_weights_are_lengths():
    _, legs = _zone(_plan("distance"))
    assert cost.zone_weights(_tiny("distance"), legs) is legs.length


def test_simulated_weights_positive_symmetric_and_above_cruise_time():
    p = _plan("distance")
    rm, legs = _zone(p)
    sc = _tiny("simulated")
    new, W, rank = cost.simulated_zone_legs(sc, rm, legs)
    n = len(W)
    off = ~np.eye(n, dtype=bool)
    np.testing.assert_array_equal(W, W.T)
    assert np.all(np.diag(W) == 0) and np.all(W[off] > 0)
    assert np.all(W[off] > new.length[off] / sc.vehicle.max_speed)
    # the fastest of the candidates is never slower than the shortest path flown alone
    pairs = sorted(legs.polylines)
    first = simulated_leg_times([legs.polylines[q] for q in pairs], sc.vehicle.max_speed,
                                sc.vehicle.acceptance_radius)
    for (a, b), t in zip(pairs, first):
        assert W[a, b] <= t + 1e-9
        if rank[a, b] == 0:
            assert W[a, b] == pytest.approx(t)
            np.testing.assert_array_equal(new.polylines[(a, b)], legs.polylines[(a, b)])
        pl = new.polylines[(a, b)]
        np.testing.assert_array_equal(pl[0], rm.nodes[a])
        np.testing.assert_array_equal(pl[-1], rm.nodes[b])
        assert segments_clearance_ok(sc.obstacle_set, pl[:-1], pl[1:], sc.vehicle.clearance).all()
    # the zone_weights fallback flies the given legs only
    np.testing.assert_allclose(cost.zone_weights(sc, legs)[np.triu_indices(n, 1)], first)


def test_alternatives_are_roadmap_paths_off_the_first_corridor():
    p = _plan("distance")
    rm, legs = _zone(p)
    sc = _tiny("simulated")
    alts = cost.alternative_chains(sc, rm, legs.polylines)
    edges = {tuple(e) for e in rm.edges.tolist()}
    index = {tuple(x): i for i, x in enumerate(rm.nodes.tolist())}
    radius = cost.CORRIDOR_FRACTION * sc.planner.edge_radius
    found = 0
    for (a, b), chains in alts.items():
        assert len(chains) <= cost.ALTERNATIVES - 1
        for c in chains:
            found += 1
            ids = [index[tuple(x)] for x in c.tolist()]
            assert ids[0] == a and ids[-1] == b
            assert all((min(i, j), max(i, j)) in edges for i, j in zip(ids, ids[1:]))
            # some node of the alternative lies outside the first path's corridor
            assert not cost._near(c, legs.polylines[(a, b)], radius).all()
    assert found > 0


def test_simulated_plan_is_deterministic():
    a = _plan("simulated")
    b = plan(_tiny("simulated"))
    assert a.path.tobytes() == b.path.tobytes() and a.order.tolist() == b.order.tolist()


def test_simulated_weights_fly_the_scene_model():
    """cost: simulated flies vehicle.model: the px4 weights are the PX4 model's leg times, not the paper's."""
    import sitl

    p = _plan("distance")
    rm, legs = _zone(p)
    sc = _tiny("simulated", model="px4")
    new, W, rank = cost.simulated_zone_legs(sc, rm, legs)
    pairs = [q for q in sorted(new.polylines) if q[0] < q[1]][:20]
    polys = [new.polylines[q] for q in pairs]
    px4 = sitl.leg_times(sitl.QuadrotorParams.preset("px4"), polys, sc.vehicle.max_speed, True,
                         acceptance=sc.vehicle.acceptance_radius) + sc.vehicle.hold_time
    paper = sitl.leg_times(sitl.QuadrotorParams.preset("paper"), polys, sc.vehicle.max_speed, True,
                           acceptance=sc.vehicle.acceptance_radius) + sc.vehicle.hold_time
    got = np.array([W[a, b] for a, b in pairs])
    np.testing.assert_allclose(got, px4)
    assert np.max(np.abs(got - paper)) > 0.05
