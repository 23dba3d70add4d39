"""Sorties as a library call: split a plan into battery sorties, and the sortie missions.

`plan_sorties` decides whether the scene's limits (``vehicle.max_flight_time``,
``vehicle.max_items``) need more than one sortie, computes the optimal split
along the tour (:mod:`.split`) and the VRP warm-started from it (:mod:`.vrp`),
keeps the better, and builds one :class:`~missionplan.mission.Mission` per
sortie. The VRP holds dense (1 + k) x (1 + k) matrices: when they would
take more than :data:`VRP_MEMORY_SHARE` of the available memory (about
8,000 points on a 24 GB machine) it is not run and the split is kept,
which grows with the tour, not its square; ``choice["vrp_skipped"]`` says
why. Writing them is :func:`missionplan.sorties.files.write_sorties`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..mission import from_plan
from ..mission.estimate import mission_item_count, path_flight_time
from ..planning.nearpaths import available_memory
from .split import DEPOT, split_sorties
from .vrp import vrp_sorties

__all__ = ["SortiePlan", "plan_sorties", "sortie_rows", "VRP_BYTES_PER_ENTRY", "VRP_MEMORY_SHARE"]

#: Bytes the VRP holds per (point, point) entry: the straight-line distances built from an (m, m, 3)
#: difference (24 + 8), lengths, vertex counts, durations in s and ms, items (8 each), PyVRP's own copies.
VRP_BYTES_PER_ENTRY = 96.0
#: The VRP runs only when its matrices fit in this share of the available memory.
VRP_MEMORY_SHARE = 0.5


@dataclass(frozen=True)
class SortiePlan:
    """The sorties kept, their missions, and how the choice was made.

    ``choice`` holds both totals (seconds), the sortie counts, the winner
    (``method`` "split" or "vrp"), the saving in percent and the limit the
    whole tour exceeds (``reason``).
    """

    sorties: tuple
    missions: tuple
    choice: dict


def plan_sorties(p, scene=None) -> SortiePlan | None:
    """Split plan ``p`` into sorties when the scene's limits ask for it; ``None`` when the tour fits.

    The optimal split of the tour (return and re-entry legs from the plan's
    leg planner), then the VRP warm-started from it; the VRP result is kept
    only when feasible and its total estimated time is lower.
    """
    scene = p.scene if scene is None else scene
    v = scene.vehicle
    if v.max_flight_time is None and v.max_items is None:
        return None
    p = dataclasses.replace(p, scene=scene)
    split = split_sorties(p.path, p.path_point, scene, _batched_legs(p))
    if len(split) == 1:
        return None
    split_total = float(sum(s.time for s in split))
    skipped = _vrp_too_big(1 + len(scene.points))
    if skipped:
        choice = {"method": "split", "split_total_time": round(split_total, 1), "split_sorties": len(split),
                  "vrp_skipped": skipped, "reason": _split_reason(p, scene)}
        return SortiePlan(tuple(split), _missions(p, split), choice)
    vrp = vrp_sorties(p, split, seed=scene.planner.seed)
    use_vrp = vrp.feasible and vrp.total < split_total
    best = tuple(vrp.sorties if use_vrp else split)
    choice = {
        "method": "vrp" if use_vrp else "split",
        "split_total_time": round(split_total, 1),
        "split_sorties": len(split),
        "vrp_total_time": round(vrp.total, 1),
        "vrp_sorties": len(vrp.sorties),
        "vrp_feasible": bool(vrp.feasible),
        "vrp_iterations": int(vrp.iterations),
        "saving_pct": round(100.0 * (split_total - vrp.total) / split_total, 2),
        "reason": _split_reason(p, scene),
    }
    return SortiePlan(best, _missions(p, best), choice)


def _missions(p, sorties) -> tuple:
    return tuple(from_plan(dataclasses.replace(p, path=s.path, path_point=s.path_point, order=s.order))
                 for s in sorties)


def _vrp_too_big(m: int) -> str:
    """Why the VRP's dense matrices for ``m`` nodes are not built ("" when they fit)."""
    need = VRP_BYTES_PER_ENTRY * m * m
    have = available_memory()
    if need <= VRP_MEMORY_SHARE * have:
        return ""
    return (f"its {m} x {m} matrices would need about {need / 2**30:.1f} GB of the {have / 2**30:.1f} GB available; "
            "the split along the tour is kept")


def _batched_legs(p):
    """``leg(a, b)`` on the plan's roadmap legs; the first call plans every return leg in one batch."""
    warm = []

    def leg(a, b):
        if not warm:
            p.legs.legs([(DEPOT, int(i)) for i in p.order])
            warm.append(True)
        return p.legs.leg(a, b)

    return leg


def _split_reason(p, scene) -> str:
    """Which limits the whole tour exceeds, in words."""
    v = scene.vehicle
    pp = np.asarray(p.path_point)
    t = path_flight_time(scene, p.path, pp)
    n = mission_item_count(len(p.path) - 1, int((pp >= 0).sum()), scene.camera, scene.camera is not None,
                           scene.vehicle.autopilot)
    why = []
    if v.max_flight_time is not None and t > v.max_flight_time:
        why.append(f"tour {t:.0f} s > vehicle.max_flight_time {v.max_flight_time:g} s")
    if v.max_items is not None and n > v.max_items:
        why.append(f"tour {n} items > vehicle.max_items {v.max_items}")
    return "; ".join(why)


def sortie_rows(sp: SortiePlan) -> list[dict]:
    """One report row per sortie: points, length, time, items, why it ends."""
    return [{"points": int(len(s.order)), "length": round(s.length, 1), "time": round(s.time, 1),
             "items": int(s.items), "reason": s.reason} for s in sp.sorties]
