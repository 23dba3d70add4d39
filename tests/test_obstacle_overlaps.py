"""The box broad phase of the obstacle set: with many obstacles (a k-d tree, or a scan of those near a small
query region) it finds exactly the overlapping boxes."""

from __future__ import annotations

import numpy as np

from missionplan.geometry import obstacles as ob
from missionplan.geometry.polytope import box


def _brute(lower, upper, lo_q, hi_q, margin):
    return {(i, q) for i in range(len(lower)) for q in range(len(lo_q))
            if np.all(lo_q[q] <= upper[i] + margin) and np.all(hi_q[q] >= lower[i] - margin)}


def test_tree_overlaps_equal_a_scan_and_survive_reuse():
    rng = np.random.default_rng(5)
    lows = rng.uniform(0, 100, size=(ob._TREE_FROM + 40, 3))
    sizes = rng.uniform(0.2, 8.0, size=lows.shape)
    obstacles = ob.ObstacleSet.of([box(lo, lo + s) for lo, s in zip(lows, sizes)])
    for trial in range(4):  # the cached centre tree serves every later query the same
        # trials 0-2 spread over the field (the tree), trial 3 in a 12 m box round one obstacle (the scan of the few near it)
        a = rng.uniform(-5, 105, size=(300, 3)) if trial < 3 else lows[0] + rng.uniform(-6, 6, size=(300, 3))
        b = a + rng.normal(scale=[1.0, 4.0, 20.0, 1.0][trial], size=a.shape)
        lo_q, hi_q = np.minimum(a, b), np.maximum(a, b)
        got = {(i, int(q)) for i, near in ob._overlaps(obstacles, lo_q, hi_q, 0.7) for q in near}
        assert got == _brute(obstacles.lower, obstacles.upper, lo_q, hi_q, 0.7)
        assert len(got) > 0
