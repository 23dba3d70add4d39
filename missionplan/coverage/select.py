"""Viewpoint selection: candidate cameras, then a set multicover.

Candidates come from two places:

* a lattice over each surface: one seed sample per cube of side
  ``seed_spacing`` (about half the camera footprint at the middle distance),
  and from each seed a camera along the normal and four tilted half the
  incidence limit towards the face's tangents, at 65 % of the distance range, aimed at
  the seed; cameras that are not free are dropped. Cameras over one face
  lie on its offset face in rows, which the tour chains cheaply;
* witnesses: for each coverable sample that the lattice cameras see fewer
  than ``min_views`` times, the rays of :func:`~missionplan.coverage.visibility.probe`
  that see it, so every coverable sample can be covered.

Selection (:func:`greedy_cover`) is the greedy algorithm for weighted set
multicover: repeatedly take the camera adding the most still-needed area
(sample area times missing views), until ``goal`` of the coverable area has
``min_views`` views (``tour_slack`` > 0 would let the camera nearest the
previous pick win among those within that share of the best gain; measured
on the bridge and the gas station it saved nothing, so it is 0). Then
redundancy removal (:func:`prune`): drop, last pick first, every camera
whose removal keeps the goal; two-for-one exchanges (:func:`exchange`): two
nearby chosen cameras give way to one candidate whenever the goal still
holds; redundancy removal once more; and the tour-aware step
(:func:`relocate`): in the order of the straight-line tour, each camera moves
to the candidate that shortens its detour most while the goal holds. Everything is deterministic: ties go to the
lower index.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix

from ..tsp import lkh_euclidean
from .visibility import _tangents, aim, free_positions

__all__ = ["relocate", "exchange", "tiling_candidates", "seed_candidates", "visibility_matrix", "greedy_cover", "prune", "seed_spacing", "TOUR_SLACK"]

#: Where lattice cameras stand, as fractions of the way from ``distance`` min to max.
LATTICE_DISTANCES = (0.65,)

#: Seed spacing as a fraction of the smaller footprint side at the middle distance.
SEED_FRACTION = 0.5

#: Cameras whose gain is within this fraction of the best compete on distance to the previous pick
#: (0: plain greedy; 0.1 saved nothing on the shipped scenes, see benchmarks/coverage.py's history).
TOUR_SLACK = 0.0


def seed_spacing(model) -> float:
    """Metres between seed samples: half the smaller side of the footprint at the middle distance."""
    mid = 0.5 * (model.dmin + model.dmax)
    return max(2.0 * SEED_FRACTION * min(model.tan_h, model.tan_v) * mid, 1e-3)


def seed_candidates(model, samples, spacing: float):
    """Lattice cameras (positions, yaw, pitch) over the samples; see the module docstring."""
    if not len(samples):
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0)
    cell = np.floor(samples.points / spacing).astype(np.int64)
    key = np.c_[samples.surface, cell]
    _, first = np.unique(key, axis=0, return_index=True)
    seeds = np.sort(first)
    s = samples.points[seeds]
    n = samples.normals[seeds]
    t1, t2 = _tangents(n)
    tilt = math.radians(0.5 * model.max_incidence)
    dirs = [n] + [math.cos(tilt) * n + math.sin(tilt) * sg * t for t in (t1, t2) for sg in (1.0, -1.0)]
    span = model.dmax - model.dmin
    cams, targets = [], []
    for dist in (model.dmin + k * span for k in LATTICE_DISTANCES):
        for v in dirs:
            cams.append(s + dist * v)
            targets.append(s)
    cams = np.vstack(cams)
    targets = np.vstack(targets)
    ok = free_positions(model, cams)
    yaw, pitch = aim(model, cams[ok], targets[ok])
    return cams[ok], yaw, pitch


#: Distances tried for face tilings, as fractions of the way from ``distance`` min to max.
TILING_DISTANCES = (0.4, 0.55, 0.7, 0.85)

#: Tiles are this fraction of the footprint, so neighbouring views overlap a little.
TILE_SHRINK = 0.92


def tiling_candidates(model, samples):
    """Cameras squarely in front of each planar face, its extent split into footprint-sized tiles.

    For each face and each of :data:`TILING_DISTANCES`: the face's extent
    along its horizontal tangent and the one across it is cut into the
    fewest tiles of (shrunk) footprint size, and a camera along the normal
    is aimed at each tile's centre. Faces too small for one tile get one
    camera. These are the placements a careful pilot would fly.
    """
    out_c, out_t = [], []
    span = model.dmax - model.dmin
    for f in np.unique(samples.face):
        idx = np.flatnonzero(samples.face == f)
        n = samples.normals[idx[0]]
        t1, t2 = (t[0] for t in _tangents(n[None]))
        x = samples.points[idx]
        a, b = x @ t1, x @ t2
        base = x[0] - (x[0] @ t1) * t1 - (x[0] @ t2) * t2
        for k in TILING_DISTANCES:
            d = model.dmin + k * span
            w, h = 2 * d * model.tan_h * TILE_SHRINK, 2 * d * model.tan_v * TILE_SHRINK
            nu = max(1, int(np.ceil((np.ptp(a) + 1e-9) / w)))
            nv = max(1, int(np.ceil((np.ptp(b) + 1e-9) / h)))
            ua = a.min() + (np.arange(nu) + 0.5) * np.ptp(a) / nu
            vb = b.min() + (np.arange(nv) + 0.5) * np.ptp(b) / nv
            g = np.stack(np.meshgrid(ua, vb, indexing="ij"), axis=-1).reshape(-1, 2)
            centre = base + g[:, :1] * t1 + g[:, 1:] * t2
            out_t.append(centre)
            out_c.append(centre + d * n)
    if not out_c:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0)
    cams, targets = np.vstack(out_c), np.vstack(out_t)
    ok = free_positions(model, cams)
    yaw, pitch = aim(model, cams[ok], targets[ok])
    return cams[ok], yaw, pitch


def visibility_matrix(cam_idx, sample_idx, n_cams: int, n_samples: int) -> csr_matrix:
    """Boolean camera-by-sample matrix (CSR) of the seen pairs."""
    data = np.ones(len(cam_idx), np.float64)
    return csr_matrix((data, (cam_idx, sample_idx)), shape=(n_cams, n_samples))


def greedy_cover(M: csr_matrix, area: np.ndarray, min_views: int, target: float, positions,
                 tour_slack: float | None = None):
    """Greedy weighted multicover of samples by cameras (rows of ``M``), until ``target`` m^2 is covered.

    Samples seen by fewer than ``min_views`` cameras cannot be covered and
    carry no weight. Returns ``(selected, views)``: camera indices in pick
    order and the views each sample got.
    """
    tour_slack = TOUR_SLACK if tour_slack is None else tour_slack
    seen = np.asarray(M.sum(axis=0)).ravel()
    need = np.where(seen >= min_views, min_views, 0).astype(np.int64)
    views = np.zeros(M.shape[1], np.int64)
    w = np.where(need > 0, area, 0.0)
    gains = M @ w
    csc = M.tocsc()
    covered, selected, last = 0.0, [], None
    taken = np.zeros(M.shape[0], bool)
    while covered < target - 1e-12:
        best = gains.max(initial=0.0)
        if best <= 1e-15:
            break
        pool = np.flatnonzero((gains >= (1.0 - tour_slack) * best) & ~taken)
        if last is not None and len(pool) > 1:
            j = int(pool[np.argmin(np.linalg.norm(positions[pool] - positions[last], axis=1))])
        else:
            j = int(pool[np.argmax(gains[pool])])
        taken[j] = True
        selected.append(j)
        last = j
        row = M.indices[M.indptr[j]:M.indptr[j + 1]]
        before = views[row] < need[row]
        views[row] += 1
        done = row[before & (views[row] >= need[row])]
        covered += float(area[done].sum())
        active = row[before]  # each of these views was worth its area to every camera seeing the sample
        still = active[views[active] < need[active]]
        gone = np.setdiff1d(active, still, assume_unique=True)
        gains[j] = 0.0
        if len(gone):
            _subtract_columns(csc, gains, gone, area)
        gains[taken] = 0.0
    return np.asarray(selected, int), views


def _subtract_columns(csc, gains: np.ndarray, cols: np.ndarray, area: np.ndarray) -> None:
    starts, ends = csc.indptr[cols], csc.indptr[cols + 1]
    reps = ends - starts
    if not reps.sum():
        return
    idx = np.repeat(starts - np.cumsum(reps) + reps, reps) + np.arange(reps.sum())
    np.subtract.at(gains, csc.indices[idx], np.repeat(area[cols], reps))


def prune(M: csr_matrix, selected: np.ndarray, views: np.ndarray, area: np.ndarray, min_views: int,
          target: float) -> np.ndarray:
    """Redundancy removal: drop, last pick first, each camera whose removal keeps ``target`` m^2 covered."""
    views = views.copy()
    covered = float(area[views >= min_views].sum())
    keep = np.ones(len(selected), bool)
    for k in range(len(selected) - 1, -1, -1):
        j = selected[k]
        row = M.indices[M.indptr[j]:M.indptr[j + 1]]
        lost = float(area[row[views[row] == min_views]].sum())
        if covered - lost >= target - 1e-12:
            keep[k] = False
            views[row] -= 1
            covered -= lost
    return selected[keep]


def exchange(M: csr_matrix, selected: np.ndarray, area: np.ndarray, min_views: int, target: float, positions,
             reach: float, passes: int = 2) -> np.ndarray:
    """Two-for-one exchanges: replace two nearby chosen cameras by one candidate whenever the goal still holds.

    For each pair of chosen cameras within ``reach`` of each other, a
    replacement is credited only for the samples the pair's removal leaves
    one view short (a conservative gain); the lowest-index candidate making
    up the loss wins. Up to ``passes`` passes, or until one changes nothing.
    """
    from scipy.spatial import cKDTree  # the pair search only

    csc = M.tocsc()
    sel = [int(j) for j in selected]
    views = np.asarray(M[sel].sum(axis=0)).ravel().astype(np.int64)
    covered = float(area[views >= min_views].sum())
    inj = np.zeros(M.shape[1], bool)
    ink = np.zeros(M.shape[1], bool)
    for _ in range(passes):
        changed = False
        chosen = np.zeros(M.shape[0], bool)
        chosen[sel] = True
        for a, b in sorted(cKDTree(positions[sel]).query_pairs(reach)) if len(sel) > 1 else []:
            j, k = sel[a], sel[b]
            if j < 0 or k < 0:
                continue
            rj, rk = M.indices[M.indptr[j]:M.indptr[j + 1]], M.indices[M.indptr[k]:M.indptr[k + 1]]
            inj[rj] = True
            ink[rk] = True
            rows = np.concatenate([rj, rk[~inj[rk]]])
            after = views[rows] - inj[rows] - ink[rows]
            inj[rj] = False
            ink[rk] = False
            short = (views[rows] >= min_views) & (after < min_views)
            lost = float(area[rows[short]].sum())
            need = target - (covered - lost)
            if need <= 1e-12:
                continue  # redundancy removal's business
            fix = rows[after == min_views - 1]
            fix = fix[area[fix] > 0]
            reps = csc.indptr[fix + 1] - csc.indptr[fix]
            idx = np.repeat(csc.indptr[fix] - np.cumsum(reps) + reps, reps) + np.arange(reps.sum())
            gains = np.bincount(csc.indices[idx], weights=np.repeat(area[fix], reps), minlength=M.shape[0])
            ok = np.flatnonzero((gains >= need - 1e-12) & ~chosen)
            if not len(ok):
                continue
            c = int(ok[0])
            views[rj] -= 1
            views[rk] -= 1
            views[M.indices[M.indptr[c]:M.indptr[c + 1]]] += 1
            covered = float(area[views >= min_views].sum())
            chosen[[j, k]] = False
            chosen[c] = True
            sel[a], sel[b] = c, -1
            changed = True
        sel = [j for j in sel if j >= 0]
        if not changed:
            break
    return np.asarray(sel, int)


def relocate(M: csr_matrix, selected: np.ndarray, area: np.ndarray, min_views: int, target: float, positions,
             depot, passes: int = 2) -> np.ndarray:
    """Tour-aware relocation: move each chosen camera to the candidate shortening its straight-line detour.

    The chosen cameras are put in the order of the obstacle-free Euclidean
    tour from ``depot`` (LKH). Each camera in turn may be replaced by any
    candidate credited (conservatively, as in :func:`exchange`) with the
    samples its removal leaves short, whichever makes
    ``|prev - c| + |c - next|`` smallest; the goal keeps holding throughout.
    Returns the cameras in that tour order.
    """
    if len(selected) < 3:
        return np.asarray(selected, int)
    csc = M.tocsc()
    ring = np.asarray(lkh_euclidean(np.vstack([depot, positions[selected]])))[:-1]
    sel = [int(selected[k - 1]) for k in ring if k > 0]
    views = np.asarray(M[sel].sum(axis=0)).ravel().astype(np.int64)
    covered = float(area[views >= min_views].sum())
    chosen = np.zeros(M.shape[0], bool)
    chosen[sel] = True
    for _ in range(passes):
        moved = False
        for i, j in enumerate(sel):
            prev = depot if i == 0 else positions[sel[i - 1]]
            nxt = depot if i == len(sel) - 1 else positions[sel[i + 1]]
            rj = M.indices[M.indptr[j]:M.indptr[j + 1]]
            short = rj[(views[rj] == min_views) & (area[rj] > 0)]
            need = target - (covered - float(area[short].sum()))
            fix = short if need > 1e-12 else short[:0]
            reps = csc.indptr[fix + 1] - csc.indptr[fix]
            idx = np.repeat(csc.indptr[fix] - np.cumsum(reps) + reps, reps) + np.arange(reps.sum())
            gains = np.bincount(csc.indices[idx], weights=np.repeat(area[fix], reps), minlength=M.shape[0])
            ok = np.flatnonzero((gains >= need - 1e-12) & ~chosen) if need > 1e-12 else np.flatnonzero(~chosen)
            if not len(ok):
                continue
            detour = np.linalg.norm(positions[ok] - prev, axis=1) + np.linalg.norm(positions[ok] - nxt, axis=1)
            k = int(np.argmin(detour))
            if detour[k] >= np.linalg.norm(positions[j] - prev) + np.linalg.norm(positions[j] - nxt) - 1e-6:
                continue
            c = int(ok[k])
            views[rj] -= 1
            views[M.indices[M.indptr[c]:M.indptr[c + 1]]] += 1
            covered = float(area[views >= min_views].sum())
            chosen[j], chosen[c] = False, True
            sel[i] = c
            moved = True
        if not moved:
            break
    return np.asarray(sel, int)
