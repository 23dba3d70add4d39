"""Viewpoints from the structure and the camera: the stops ``cov-<k>`` of a coverage scene.

:func:`generate_viewpoints` samples the target surfaces, decides what is
coverable, builds candidate cameras (:mod:`missionplan.coverage.select`),
chooses a small set reaching ``goal`` with ``min_views``, and returns them
with their coverage. :func:`with_viewpoints` appends them to the scene's
inspection points (after the given ones), each with its yaw and gimbal
pitch, so the planner treats them as any other point.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..errors import CoverageError
from .measure import CoverageResult, prepare, result_of
from .select import exchange, greedy_cover, relocate, prune, seed_candidates, seed_spacing, tiling_candidates, visibility_matrix
from .spec import RESERVED_PREFIX
from .visibility import probe, seen_pairs

__all__ = ["Viewpoints", "generate_viewpoints", "with_viewpoints", "EXCHANGE_REACH"]

#: Chosen cameras nearer each other than this many ``distance`` maxima are tried as two-for-one exchanges.
EXCHANGE_REACH = 1.0


@dataclass(frozen=True, eq=False)
class Viewpoints:
    """Chosen cameras: positions (k, 3) metres local ENU, compass yaw (k,), gimbal pitch (k,) degrees."""

    positions: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    coverage: CoverageResult
    candidates: int = 0

    @property
    def names(self) -> tuple:
        return tuple(f"{RESERVED_PREFIX}{k}" for k in range(len(self.positions)))


def _candidates(prep, tree):
    """Lattice cameras plus witnesses for the samples they leave short; and their seen pairs."""
    model, samples, mv = prep.model, prep.samples, int(prep.spec.min_views)
    parts = [tiling_candidates(model, samples), seed_candidates(model, samples, seed_spacing(model))]
    cams = np.vstack([p[0] for p in parts])
    yaw = np.concatenate([p[1] for p in parts])
    pitch = np.concatenate([p[2] for p in parts])
    ci, si = seen_pairs(model, samples, cams, yaw, pitch, tree=tree)
    count = np.bincount(si, minlength=len(samples))
    needy = np.flatnonzero(prep.coverable & (count < mv))
    if len(needy):
        _, (_, wc, wy, wp) = probe(model, samples, needy, want=mv)
        if len(wc):
            wci, wsi = seen_pairs(model, samples, wc, wy, wp, tree=tree)
            ci = np.r_[ci, wci + len(cams)]
            si = np.r_[si, wsi]
            cams, yaw, pitch = np.vstack([cams, wc]), np.r_[yaw, wy], np.r_[pitch, wp]
    return cams, yaw, pitch, ci, si


def generate_viewpoints(scene, spec=None) -> Viewpoints:
    """Choose viewpoints covering ``goal`` of the coverable area with ``min_views`` (see the module docstring).

    Raises
    ------
    CoverageError
        No choice of candidates reaches ``goal``; names the surfaces left short.
    """
    t = time.perf_counter()
    prep = prepare(scene, spec)
    samples, mv, goal = prep.samples, int(prep.spec.min_views), float(prep.spec.goal)
    tree = cKDTree(samples.points) if len(samples) else None
    cams, yaw, pitch, ci, si = _candidates(prep, tree)
    M = visibility_matrix(ci, si, len(cams), len(samples))
    area = np.where(prep.coverable, samples.area, 0.0)
    target = goal * float(area.sum())
    best = np.asarray(M.sum(axis=0)).ravel()
    reachable = float(area[best >= mv].sum())
    if reachable < target - 1e-9:
        short = result_of(prep, np.where(best >= mv, mv, 0), len(cams))
        raise CoverageError(
            f"coverage.goal {goal:g} cannot be reached: at most {reachable:.2f} of {area.sum():.2f} m2 coverable "
            f"can get min_views {mv}", [u["surface"] for u in short.uncovered])
    selected, views = greedy_cover(M, area, mv, target, cams)
    selected = prune(M, selected, views, area, mv, target)
    selected = exchange(M, selected, area, mv, target, cams, reach=EXCHANGE_REACH * prep.model.dmax)
    views = np.asarray(M[selected].sum(axis=0)).ravel().astype(np.int64)
    selected = prune(M, selected, views, area, mv, target)
    selected = relocate(M, selected, area, mv, target, cams, scene.depot)
    views = np.asarray(M[selected].sum(axis=0)).ravel().astype(np.int64)
    result = result_of(prep, views, len(selected), time.perf_counter() - t)
    return Viewpoints(positions=cams[selected], yaw=np.round(yaw[selected], 6), pitch=np.round(pitch[selected], 6),
                      coverage=result, candidates=len(cams))


def with_viewpoints(scene, viewpoints: Viewpoints):
    """``scene`` with the viewpoints appended to its inspection points (names ``cov-<k>``, yaw and pitch set)."""
    n = len(scene.points)
    pitch = getattr(scene, "pitch", None)
    pitch = np.full(n, np.nan) if pitch is None else np.asarray(pitch, float)
    points = np.vstack([scene.points, viewpoints.positions])
    yaw = np.r_[scene.yaw, viewpoints.yaw]
    pitch = np.r_[pitch, viewpoints.pitch]
    for a in (points, yaw, pitch):
        a.flags.writeable = False
    if not len(points):
        raise CoverageError("coverage: no viewpoint is needed and the scene lists no inspection point; "
                            "nothing to fly", [])
    return dataclasses.replace(scene, points=points, yaw=yaw, pitch=pitch, generated=viewpoints,
                               point_names=tuple(scene.point_names) + viewpoints.names)
