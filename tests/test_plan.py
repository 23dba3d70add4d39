"""plan(): visits, depot, fcl-independent clearance, determinism, refine, bound, unreachable points."""

from __future__ import annotations

import copy
import functools

import numpy as np
import pytest
import yaml

from pathlib import Path as _Path

_ROOT = _Path(__file__).resolve().parents[1]
SCENES = _ROOT / "tests" / "data" / "scenes"
from missionplan import examples
from missionplan.errors import UnreachableError
from missionplan.mission import from_plan
from missionplan.planning.bound import held_karp_bound
from missionplan.planning.planner import plan
from missionplan.scene import parse_scene
from missionplan.verify.legs import assert_mission_clear, assert_visits_once

METHODS = ("hierarchical", "flat")


def _tiny_mapping() -> dict:
    return yaml.safe_load((SCENES / "tiny.yaml").read_text())


def _mapping(name: str) -> dict:
    return _tiny_mapping() if name == "tiny" else examples.bridge(2, 10)


@functools.lru_cache(maxsize=None)
def _plan(name: str, method: str, seed: int = 0, refine: bool = True):
    m = copy.deepcopy(_mapping(name))
    m["planner"]["seed"] = seed
    m["planner"]["refine"] = refine
    return plan(parse_scene(m), method=method)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", ["tiny", "bridge2"])
def test_plan_visits_each_point_once_from_depot_and_stays_clear(name, method):
    p = _plan(name, method)
    sc = p.scene
    counts = np.bincount(p.path_point[p.path_point >= 0], minlength=len(sc.points))
    assert counts.tolist() == [1] * len(sc.points)
    assert sorted(p.order.tolist()) == list(range(len(sc.points)))
    assert np.array_equal(p.path[0], sc.depot) and np.array_equal(p.path[-1], sc.depot)
    assert p.path_point[0] == -1 and p.path_point[-1] == -1
    at = p.path_point >= 0
    np.testing.assert_array_equal(p.path[at], sc.points[p.path_point[at]])
    mission = from_plan(p)
    assert np.array_equal(mission.polyline[0], sc.start) and np.array_equal(mission.polyline[-1], sc.start)
    assert_visits_once(mission, sc)
    assert_mission_clear(mission, sc, tol=1e-6)
    assert p.length == pytest.approx(mission.length, abs=1e-9)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", ["tiny", "bridge2"])
def test_length_not_below_lower_bound(name, method):
    p = _plan(name, method)
    # lower_bound is proven (Held-Karp with the clearance detours): no slack. The straight-line tour
    # may be below it (it flies through the clearance), but never below the straight-line bound alone.
    assert p.length >= p.lower_bound > 0, (p.length, p.lower_bound)
    pts = np.vstack([p.scene.depot[None], p.scene.points])
    climb = 2.0 * p.scene.takeoff_height
    straight = held_karp_bound(pts, p.euclidean_tour - climb).value + climb
    assert p.euclidean_tour >= straight - 1e-9, (p.euclidean_tour, straight)
    assert p.lower_bound >= straight - 1e-9, (p.lower_bound, straight)
    assert p.ratio == pytest.approx(p.length / p.lower_bound)


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_same_path_bit_for_bit(method):
    a = _plan("tiny", method, seed=3)
    m = copy.deepcopy(_tiny_mapping())
    m["planner"]["seed"] = 3
    b = plan(parse_scene(m), method=method)
    assert np.array_equal(a.path, b.path)
    assert np.array_equal(a.path_point, b.path_point)
    assert a.length == b.length


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("seed", [1, 7])
def test_other_seed_still_valid(method, seed):
    p = _plan("tiny", method, seed=seed)
    mission = from_plan(p)
    assert_visits_once(mission, p.scene)
    assert_mission_clear(mission, p.scene)


def test_different_seeds_sample_different_roadmaps():
    a, b = _plan("tiny", "hierarchical", seed=1), _plan("tiny", "hierarchical", seed=7)
    assert not np.array_equal(a.roadmaps[0].nodes, b.roadmaps[0].nodes)


@pytest.mark.parametrize("name,seed", [("tiny", 0), ("tiny", 1), ("tiny", 7), ("bridge2", 0)])
def test_refine_never_lengthens_the_tour(name, seed):
    on = _plan(name, "hierarchical", seed=seed, refine=True)
    off = _plan(name, "hierarchical", seed=seed, refine=False)
    assert on.length <= off.length + 1e-9, (on.length, off.length)


def _cage_mapping() -> dict:
    """tiny plus a hollow cage of six walls around one extra point (unreachable)."""
    m = _tiny_mapping()
    lo, hi, t = np.array([8.0, 8.0, 1.0]), np.array([12.0, 12.0, 5.0]), 0.3
    walls = []
    for axis in range(3):
        for side in (0, 1):
            a, b = lo.copy(), hi.copy()
            if side == 0:
                b[axis] = lo[axis] + t
            else:
                a[axis] = hi[axis] - t
            walls.append({"name": f"wall-{axis}{side}", "box": {"min": a.tolist(), "max": b.tolist()}})
    m["obstacles"] += walls
    m["inspection_points"].append({"position": [10.0, 10.0, 3.0], "name": "caged"})
    return m


@pytest.mark.parametrize("method", METHODS)
def test_point_in_closed_pocket_is_unreachable(method):
    sc = parse_scene(_cage_mapping())
    with pytest.raises(UnreachableError) as err:
        plan(sc, method=method)
    assert err.value.points == ["caged"]
    assert err.value.knob in ("planner.intermediate_points", "planner.global_intermediate_points")
    assert "caged" in str(err.value) and err.value.knob in str(err.value)


def test_too_small_edge_radius_names_points_and_knob():
    m = _tiny_mapping()
    m["planner"]["edge_radius"] = 0.05
    m["planner"]["intermediate_points"] = 20
    sc = parse_scene(m)
    with pytest.raises(UnreachableError) as err:
        plan(sc, method="hierarchical")
    assert err.value.knob == "planner.edge_radius"  # edges shorter than the sample spacing: the radius helps
    assert err.value.points and set(err.value.points) <= set(sc.point_names)
    assert all(name in str(err.value) for name in err.value.points)


def test_windowed_refinement_with_limited_searches(monkeypatch):
    """Large-scene mode on a small scene: windows of 12 points, global searches cut at 1 edge radius.

    Legs between points farther apart than the search limit are made exact
    on demand; the tour must still visit every point once, stay clear
    (checked with fcl), and be no longer than the plain Algorithm 1.
    """
    import missionplan.planning.hierarchy as planmod
    from missionplan.planning.nearpaths import NearClosure

    scene = parse_scene(examples.bridge(3, 8))
    plain = plan(parse_scene({**examples.bridge(3, 8), "planner": {**examples.bridge(3, 8).get("planner", {}), "refine": False}}))
    monkeypatch.setattr(planmod, "REFINE_WINDOW", 12)
    monkeypatch.setattr(planmod, "NEAR_RADII", 1.0)
    p = plan(scene)
    assert isinstance(p.legs.closure, NearClosure) and np.isfinite(p.legs.closure.limit)  # the limited mode ran
    mission = from_plan(p)
    assert_visits_once(mission, scene)
    assert_mission_clear(mission, scene)
    assert p.length <= plain.length + 1e-6
    # A leg between the two ends of the row, beyond the search limit, is still planned exactly.
    far = p.legs.leg(int(scene.points[:, 0].argmin()), int(scene.points[:, 0].argmax()))
    assert np.linalg.norm(far[0] - far[-1]) > scene.planner.global_edge_radius
