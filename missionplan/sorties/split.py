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
from ..geometry.polyline import polyline_length
from ..mission.estimate import (
    item_count,
    items_per_stop,
    path_flight_time,
    path_headings,
    stretch_time,
    time_model,
)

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
    if gimbal is None:
        gimbal = scene.camera is not None
    c = _Costs(path, path_point, scene, items_per_stop(scene.camera, gimbal, scene.vehicle.autopilot))
    if c.k == 0:
        raise SortieError("tour: no inspection point to split")
    if c.whole_fits():
        return [_sortie(path, path_point, scene, c.per_stop, "last")]
    if leg is None:
        raise SortieError("tour: exceeds the vehicle's limits and no leg planner was given to split it")
    c.add_depot_legs(leg)
    c.check_each_point_fits()
    cuts = c.best_cuts()
    return [c.sortie(cuts[s], cuts[s + 1] - 1) for s in range(len(cuts) - 1)]


class _Costs:
    """Time and items of every run ``i..j`` of the tour's points, from prefix sums over its own legs.

    The run flies the re-entry leg from the depot to point ``i``, the tour's
    legs ``i -> ... -> j`` and the return leg from ``j`` (the tour's own
    first and last legs where the run starts or ends the tour).
    """

    def __init__(self, path, path_point, scene, per_stop: int) -> None:
        self.path, self.path_point, self.scene, self.per_stop = path, path_point, scene, per_stop
        v = scene.vehicle
        self.max_t = math.inf if v.max_flight_time is None else float(v.max_flight_time)
        self.max_n = math.inf if v.max_items is None else int(v.max_items)
        self.hold = float(v.hold_time)  # per stop; settling and heading turns are in the stretch times
        tm = time_model(v)
        speed = tm.speed(v)
        self.vidx, self.order = _stretches(path, path_point)
        self.k = len(self.order)
        if not self.k:
            return
        depot, start = np.asarray(scene.depot, float), np.asarray(scene.start, float)
        self.climb = tm.climb(depot[2] - start[2], speed)
        self.descent = tm.descent(depot[2] - start[2], speed)
        self.yaw = path_headings(scene, path, path_point)
        vidx = self.vidx
        # The tour's own legs between consecutive points: time and waypoints they add.
        mid_t = np.array([self._stretch(vidx[t], vidx[t + 1]) for t in range(self.k - 1)])
        mid_w = np.diff(vidx).astype(float)  # waypoints added (transit + the next point)
        self.S_t = np.concatenate([[0.0], np.cumsum(mid_t)])
        self.S_w = np.concatenate([[0.0], np.cumsum(mid_w)])
        self.own_in, self.own_out = path[: vidx[0] + 1], path[vidx[-1] :]

    def _stretch(self, a: int, b: int) -> float:
        """Seconds over tour vertices ``a..b``, at rest at both ends."""
        return stretch_time(self.scene, self.path[a : b + 1], self.path_point[a : b + 1], self.yaw[a : b + 1])

    def whole_fits(self) -> bool:
        """The tour as one sortie is within both limits."""
        vidx, n = self.vidx, len(self.path)
        whole_t = self.climb + self._stretch(0, vidx[0]) + self.S_t[-1] + self.hold * self.k \
            + self._stretch(vidx[-1], n - 1) + self.descent
        return whole_t <= self.max_t and item_count(n - 1, self.k, self.per_stop) <= self.max_n

    def add_depot_legs(self, leg: Callable) -> None:
        """Re-entry and return legs of every point: the planner's, the tour's own at its ends."""
        k, order, vidx, scene = self.k, self.order, self.vidx, self.scene
        self.legs_in, self.legs_out = [], []
        for t in range(k):
            o = int(order[t])
            self.legs_in.append(self.own_in if t == 0 else np.asarray(leg(DEPOT, o), float).reshape(-1, 3))
            self.legs_out.append(self.own_out if t == k - 1 else np.asarray(leg(o, DEPOT), float).reshape(-1, 3))
        self.in_t = np.array([self._stretch(0, vidx[0]) if t == 0 else
                              stretch_time(scene, a, np.r_[np.full(len(a) - 1, -1), order[t]])
                              for t, a in enumerate(self.legs_in)])
        self.out_t = np.array([self._stretch(vidx[-1], len(self.path) - 1) if t == k - 1 else
                               stretch_time(scene, b, np.full(len(b), -1)) for t, b in enumerate(self.legs_out)])
        self.in_w = np.array([len(a) - 1 for a in self.legs_in], float)  # depot excluded, the point included
        self.out_w = np.array([len(b) - 1 for b in self.legs_out], float)  # the point excluded, depot included

    def run_time(self, i, j):
        """Seconds of the sortie through points ``i..j`` inclusive (vectorised over ``i``)."""
        return self.climb + self.in_t[i] + (self.S_t[j] - self.S_t[i]) + self.hold * (j - i + 1) + self.out_t[j] \
            + self.descent

    def run_items(self, i, j):
        """Mission items of the sortie through points ``i..j`` inclusive (vectorised over ``i``)."""
        return item_count(self.in_w[i] + (self.S_w[j] - self.S_w[i]) + self.out_w[j], j - i + 1, self.per_stop)

    def _inner_too_long(self, i: int, j: int) -> bool:
        """Points ``i..j`` exceed a limit even without their depot legs."""
        return self.climb + (self.S_t[j] - self.S_t[i]) + self.hold * (j - i + 1) + self.descent > self.max_t or \
            item_count(self.S_w[j] - self.S_w[i], j - i + 1, self.per_stop) > self.max_n

    def check_each_point_fits(self) -> None:
        """Every point alone, there and back, within the limits; else a `SortieError` naming it."""
        for t in range(self.k):
            tt, nn = self.run_time(t, t), self.run_items(t, t)
            if tt > self.max_t or nn > self.max_n:
                name = self.scene.point_names[int(self.order[t])]
                what = (f"needs {tt:.0f} s there and back, more than vehicle.max_flight_time {self.max_t:g} s"
                        if tt > self.max_t else f"needs {nn:.0f} mission items, more than vehicle.max_items {self.max_n:g}")
                raise SortieError(f"inspection point {name!r} cannot be inspected within one battery: {what}")

    def best_cuts(self) -> list[int]:
        """Cut points ``0 = c_0 < ... < c_s = k`` of least total time: a shortest path over the split points."""
        k = self.k
        best = np.full(k + 1, np.inf)
        best[0] = 0.0
        prev = np.zeros(k + 1, int)
        lo = 0
        for j in range(k):  # the sortie ending at point j (inclusive), starting at i
            while self._inner_too_long(lo, j):  # inner time only grows as i decreases: feasible starts are i >= lo
                lo += 1
            i = np.arange(lo, j + 1)
            t = self.run_time(i, j)
            ok = (t <= self.max_t) & (self.run_items(i, j) <= self.max_n)
            cand = np.where(ok, best[i] + t, np.inf)
            m = int(np.argmin(cand))  # first minimum: deterministic
            best[j + 1] = cand[m]
            prev[j + 1] = i[m]
        cuts = [k]
        while cuts[-1] > 0:
            cuts.append(int(prev[cuts[-1]]))
        return cuts[::-1]

    def _reason(self, i: int, j: int) -> str:
        """Why the sortie ``i..j`` ends at ``j``."""
        if j == self.k - 1:
            return "last"
        why = []
        if self.run_time(i, j + 1) > self.max_t:
            why.append("max_flight_time")
        if self.run_items(i, j + 1) > self.max_n:
            why.append("max_items")
        return " and ".join(why) if why else "shorter total"

    def sortie(self, i: int, j: int) -> Sortie:
        """The sortie through points ``i..j``: re-entry leg, the tour's stretch, return leg."""
        vidx, path = self.vidx, self.path
        pieces = [self.legs_in[i][:-1], path[vidx[i] : vidx[j] + 1], self.legs_out[j][1:]]
        sp = np.vstack([p for p in pieces if len(p)])
        spp = np.full(len(sp), -1)
        n_in = len(self.legs_in[i]) - 1
        spp[n_in : n_in + vidx[j] - vidx[i] + 1] = self.path_point[vidx[i] : vidx[j] + 1]
        return _sortie(sp, spp, self.scene, self.per_stop, self._reason(i, j))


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
        length=polyline_length(poly),
        items=int(item_count(len(path) - 1, k, per_stop)),
        reason=reason,
    )
