"""Battery sorties by splitting the tour: "route first, cluster second".

:func:`split_sorties` cuts the optimised tour into consecutive runs of
points, each flown from ``start`` and back within ``vehicle.max_flight_time``
and ``vehicle.max_items``; the cut points minimise the total estimated flight
time (a shortest path over the split points, exact for the given tour order).

Units: metres (local ENU), seconds, m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import MissionPlanError
from ..mission.estimate import path_headings, path_flight_time, stretch_time, time_model

__all__ = ["DEPOT", "Sortie", "split_sorties", "SortieError"]

#: ``leg`` argument naming the depot (the point above ``start``) in :func:`split_sorties`.
DEPOT = -1


class SortieError(MissionPlanError):
    """A tour cannot be split into sorties that fit the vehicle's limits."""

    exit_code = 1



@dataclass(frozen=True, eq=False)
class Sortie:
    """One battery: from ``start`` through some points and back.

    Attributes
    ----------
    order : (m,) int
        Inspection point indices in visiting order.
    path : (w, 3)
        Metres, local ENU, from ``scene.depot`` through the points back to
        ``scene.depot`` (as :attr:`Plan.path`).
    path_point : (w,) int
        Inspection point index per path vertex, -1 for transit.
    time : float
        Estimated seconds, take-off to landing (:func:`estimate_flight_time`).
    length : float
        Metres along ``path`` plus climb and descent.
    items : int
        MAVLink items of its mission file.
    reason : str
        Why the sortie ends where it does: ``"max_flight_time"``,
        ``"max_items"``, both joined by ``" and "``, ``"shorter total"``
        (adding the next point would fit, but the split is cheaper), or
        ``"last"``.
    """

    order: np.ndarray
    path: np.ndarray
    path_point: np.ndarray
    time: float
    length: float
    items: int
    reason: str


def _stretches(path: np.ndarray, path_point: np.ndarray):
    """Vertex index of each stop on the path, in order, with its point index."""
    idx = np.flatnonzero(path_point >= 0)
    return idx, path_point[idx]


def split_sorties(path, path_point, scene, leg: Callable | None = None, *, gimbal: bool | None = None) -> list[Sortie]:
    """Split a tour into battery- and item-feasible sorties of least total time.

    Route first, cluster second: the points keep the tour's order and the
    sorties are consecutive runs of it. Sortie ``i..j`` flies the re-entry
    leg ``leg(DEPOT, o_i)``, the tour's own legs ``o_i -> ... -> o_j`` and
    the return leg ``leg(o_j, DEPOT)`` (the tour's own first and last legs
    where the run starts or ends the tour). The cut points minimise the sum
    of estimated flight times, a shortest path over the ``k + 1`` split
    points (O(k^2) with the runs that exceed the battery pruned).

    Parameters
    ----------
    path : (w, 3)
        The tour, from ``scene.depot`` through every point back to
        ``scene.depot`` (:attr:`Plan.path`); metres, local ENU.
    path_point : (w,) int
        Inspection point per vertex, -1 for transit (:attr:`Plan.path_point`).
        Every point appears once.
    scene : Scene
        ``vehicle.max_flight_time`` (s) and ``vehicle.max_items`` bound each
        sortie; ``None`` means unlimited. ``camera`` counts photo items.
    leg : callable, optional
        ``leg(a, b) -> (m, 3)`` polyline from ``a`` to ``b`` (both included),
        each an inspection point index or :data:`DEPOT`, planned on the
        roadmap like any other leg. Needed only when the tour must be split.
    gimbal : bool, optional
        Whether each stop carries a gimbal item; by default when the scene
        has a ``camera``.

    Returns
    -------
    list of Sortie
        One sortie (the tour itself) when it fits.

    Raises
    ------
    SortieError
        A point cannot be reached and returned from within one battery (or
        one mission's ``max_items``): names the point, its time and the limit.
    """
    path = np.asarray(path, float).reshape(-1, 3)
    path_point = np.asarray(path_point, int)
    v = scene.vehicle
    depot = np.asarray(scene.depot, float)
    start = np.asarray(scene.start, float)
    max_t = math.inf if v.max_flight_time is None else float(v.max_flight_time)
    max_n = math.inf if v.max_items is None else int(v.max_items)
    if gimbal is None:
        gimbal = scene.camera is not None
    per_stop = int(bool(gimbal)) + int(scene.camera is not None and bool(scene.camera.trigger))
    hold = float(v.hold_time)  # per stop; settling and heading turns are in the stretch times
    tm = time_model(v)
    speed = tm.speed(v)

    vidx, order = _stretches(path, path_point)
    k = len(order)
    if k == 0:
        raise SortieError("tour: no inspection point to split")
    climb = tm.climb(depot[2] - start[2], speed)
    descent = tm.descent(depot[2] - start[2], speed)
    # The tour's own legs between consecutive points: time and waypoints they add.
    yaw = path_headings(scene, path, path_point)

    def stretch(a, b):  # tour vertices a..b, at rest at both ends
        return stretch_time(scene, path[a : b + 1], path_point[a : b + 1], yaw[a : b + 1])

    mid_t = np.array([stretch(vidx[t], vidx[t + 1]) for t in range(k - 1)])
    mid_w = np.diff(vidx).astype(float)  # waypoints added (transit + the next point)
    S_t = np.concatenate([[0.0], np.cumsum(mid_t)])
    S_w = np.concatenate([[0.0], np.cumsum(mid_w)])

    own_in = path[: vidx[0] + 1]
    own_out = path[vidx[-1] :]
    whole_t = climb + stretch(0, vidx[0]) + S_t[-1] + hold * k + stretch(vidx[-1], len(path) - 1) + descent
    whole_items = 3 + (len(path) - 1) + per_stop * k
    if whole_t <= max_t and whole_items <= max_n:
        return [_sortie(path, path_point, scene, per_stop, "last")]
    if leg is None:
        raise SortieError("tour: exceeds the vehicle's limits and no leg planner was given to split it")

    legs_in, legs_out = [], []
    for t in range(k):
        a = own_in if t == 0 else np.asarray(leg(DEPOT, int(order[t])), float).reshape(-1, 3)
        b = own_out if t == k - 1 else np.asarray(leg(int(order[t]), DEPOT), float).reshape(-1, 3)
        legs_in.append(a)
        legs_out.append(b)
    in_t = np.array([stretch(0, vidx[0]) if t == 0 else
                     stretch_time(scene, a, np.r_[np.full(len(a) - 1, -1), order[t]]) for t, a in enumerate(legs_in)])
    out_t = np.array([stretch(vidx[-1], len(path) - 1) if t == k - 1 else
                      stretch_time(scene, b, np.full(len(b), -1)) for t, b in enumerate(legs_out)])
    in_w = np.array([len(a) - 1 for a in legs_in], float)  # depot excluded, the point included
    out_w = np.array([len(b) - 1 for b in legs_out], float)  # the point excluded, depot included

    def run_time(i, j):  # points i..j inclusive (vectorised over i)
        return climb + in_t[i] + (S_t[j] - S_t[i]) + hold * (j - i + 1) + out_t[j] + descent

    def run_items(i, j):
        return 3 + in_w[i] + (S_w[j] - S_w[i]) + out_w[j] + per_stop * (j - i + 1)

    for t in range(k):
        tt, nn = run_time(t, t), run_items(t, t)
        if tt > max_t or nn > max_n:
            name = scene.point_names[int(order[t])]
            what = (f"needs {tt:.0f} s there and back, more than vehicle.max_flight_time {max_t:g} s"
                    if tt > max_t else f"needs {nn:.0f} mission items, more than vehicle.max_items {max_n:g}")
            raise SortieError(f"inspection point {name!r} cannot be inspected within one battery: {what}")

    best = np.full(k + 1, np.inf)
    best[0] = 0.0
    prev = np.zeros(k + 1, int)
    lo = 0
    for j in range(k):  # the sortie ending at point j (inclusive), starting at i
        # inner time only grows as i decreases: the feasible starts are i >= lo
        while climb + (S_t[j] - S_t[lo]) + hold * (j - lo + 1) + descent > max_t or \
                3 + (S_w[j] - S_w[lo]) + per_stop * (j - lo + 1) > max_n:
            lo += 1
        i = np.arange(lo, j + 1)
        t = run_time(i, j)
        ok = (t <= max_t) & (run_items(i, j) <= max_n)
        cand = np.where(ok, best[i] + t, np.inf)
        m = int(np.argmin(cand))  # first minimum: deterministic
        best[j + 1] = cand[m]
        prev[j + 1] = i[m]
    cuts = [k]
    while cuts[-1] > 0:
        cuts.append(int(prev[cuts[-1]]))
    cuts.reverse()

    sorties = []
    for s in range(len(cuts) - 1):
        i, j = cuts[s], cuts[s + 1] - 1
        pieces = [legs_in[i][:-1], path[vidx[i] : vidx[j] + 1], legs_out[j][1:]]
        sp = np.vstack([p for p in pieces if len(p)])
        spp = np.full(len(sp), -1)
        n_in = len(legs_in[i]) - 1
        spp[n_in : n_in + vidx[j] - vidx[i] + 1] = path_point[vidx[i] : vidx[j] + 1]
        if j == k - 1:
            reason = "last"
        else:
            why = []
            if run_time(i, j + 1) > max_t:
                why.append("max_flight_time")
            if run_items(i, j + 1) > max_n:
                why.append("max_items")
            reason = " and ".join(why) if why else "shorter total"
        sorties.append(_sortie(sp, spp, scene, per_stop, reason))
    return sorties


def _sortie(path, path_point, scene, per_stop, reason) -> Sortie:
    start = np.asarray(scene.start, float)
    poly = np.vstack([start, path, start])
    t = path_flight_time(scene, path, path_point)
    k = int((path_point >= 0).sum())
    return Sortie(
        order=path_point[path_point >= 0].copy(),
        path=path,
        path_point=path_point,
        time=t,
        length=float(np.linalg.norm(np.diff(poly, axis=0), axis=1).sum()),
        items=3 + (len(path) - 1) + per_stop * k,
        reason=reason,
    )
