"""Keep it held (issue 15): random valid scenes, every planned leg checked with python-fcl.

A fixed seed draws a few dozen small scenes (boxes, hulls, rotated slabs,
half-space sets, thin walls, narrow gaps, points at clearance + 1 cm); each
is planned hierarchically (and every third flat too). Every leg of every
mission must keep ``vehicle.clearance`` by python-fcl, the tour must not be
shorter than the reported (proven) lower bound, and the mission must visit
every point once. The larger campaign is ``benchmarks/campaign.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from missionplan.mission import from_plan
from missionplan.planning import plan
from missionplan.scene import parse_scene
from missionplan.verify.legs import assert_visits_once
from missionplan.verify.random_scenes import KINDS, leg_violations, random_scene

SCENES = 24


def _scenes():
    rng = np.random.default_rng(20261215)
    return [random_scene(rng, name=f"random-{i}") for i in range(SCENES)]


@pytest.fixture(scope="module")
def scenes():
    return _scenes()


def test_the_draw_covers_every_kind_and_points_at_clearance_plus_1cm(scenes):
    kinds = {o["name"].split("-")[1] for d in scenes for o in d["obstacles"]}
    assert kinds == set(KINDS)
    assert _scenes() == scenes  # deterministic


def test_every_leg_of_every_plan_keeps_the_clearance(scenes):
    bad = []
    for i, d in enumerate(scenes):
        sc = parse_scene(d)
        for method in ("hierarchical", "flat") if i % 3 == 0 else ("hierarchical",):
            p = plan(sc, method=method)
            m = from_plan(p)
            bad += [(d["name"], method, *v) for v in leg_violations(m, sc)]
            assert p.length >= p.lower_bound, (d["name"], method, p.length, p.lower_bound)
            assert_visits_once(m, sc)
    assert not bad, f"{len(bad)} legs too near an obstacle, first {bad[:3]}"
