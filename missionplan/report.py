"""The build report: what a plan is, in numbers (stdout text or one JSON object)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from .mission.estimate import estimate_flight_time, polyline_yaw

__all__ = ["PlanReport", "plan_report", "mission_flight_time"]


@dataclass(frozen=True)
class PlanReport:
    """Numbers of one build; ``summary()`` for people, ``as_dict()`` for tools.

    Lengths in metres, times in seconds. ``lower_bound`` is proven (no
    mission through these points that keeps the clearance is shorter; ``bound_method`` says how) and
    ``ratio`` is ``tour_length / lower_bound``; ``euclidean_tour`` is LKH's
    straight-line tour, a good obstacle-free tour but not a bound. ``sorties`` (one dict per sortie:
    ``points``, ``length``, ``time``, ``items``, ``reason``, ``file``) and
    ``sortie_choice`` (``method`` "split" or "vrp", both totals, the saving
    in percent, the limit the tour exceeds) are set only when the tour was
    split into sorties. ``coverage`` (``targets_m2``, ``coverable_m2``,
    ``covered_m2``, ``fraction``, ``min_views``, ``viewpoints``, ``uncovered``:
    see :class:`missionplan.coverage.CoverageResult`) only for a scene with a
    ``coverage`` section. ``meshes``
    (one dict per mesh obstacle: ``name``, ``file``, ``faces``, ``handling``
    "solid" or "thin shell", ``parts``, ``margin``, ``concavity``,
    ``min_distance`` certified against its triangles) and ``mesh_run`` (per
    mesh: ``decompose`` and ``certify`` seconds, ``cached``) only for scenes
    with mesh obstacles. ``removed`` names the sortie files of an earlier run
    with more sorties that this build removed (absent when none).
    """

    scene: str
    method: str
    seed: int
    zones: list
    roadmap_nodes: int
    roadmap_edges: int
    tour_length: float
    lower_bound: float
    ratio: float
    bound_method: str
    euclidean_tour: float
    flight_time_estimate: float
    flight_time_model: str
    waypoints: int
    mission_items: int
    timings: dict
    outputs: list = field(default_factory=list)
    sorties: list | None = None
    sortie_choice: dict | None = None
    coverage: dict | None = None
    meshes: list | None = None
    mesh_run: dict | None = None
    removed: list = field(default_factory=list)

    def as_dict(self) -> dict:
        d = asdict(self)
        for key in ("sorties", "sortie_choice", "coverage", "meshes", "mesh_run"):  # absent when the tour is one mission / no coverage
            if d[key] is None:
                del d[key]
        if not d["removed"]:
            del d["removed"]
        return d

    def summary(self) -> str:
        t = self.timings
        lines = [
            f"scene          {self.scene}  ({self.method}, seed {self.seed})",
            f"zones          {len(self.zones)}: " + ", ".join(f"{z['label']} ({z['points']} pts)" for z in self.zones[:12])
            + (" ..." if len(self.zones) > 12 else ""),
            f"roadmaps       {self.roadmap_nodes} nodes, {self.roadmap_edges} edges",
            f"tour length    {self.tour_length:.1f} m  (lower bound {self.lower_bound:.1f} m, ratio {self.ratio:.3f};"
            f" straight-line tour {self.euclidean_tour:.1f} m)",
            f"flight time    {self.flight_time_estimate:.0f} s estimated for the {self.flight_time_model} model "
            "(vehicle.model: max_speed, stops, heading turns, holds, climb, landing)",
            f"waypoints      {self.waypoints} ({self.mission_items} mission items)",
            "planning       "
            + ", ".join(f"{k} {t[k]:.2f} s" for k in ("coverage", "graph", "paths", "tsp", "bound", "total") if k in t)
            + (f" ({t['processes']:.0f} processes side by side)" if t.get("processes") else ""),
        ]
        if self.sorties:
            c = self.sortie_choice or {}
            won = c.get("method", "split")
            lines.append(f"sorties        {len(self.sorties)} ({c.get('reason', '')})")
            lines.append(f"  split        {c.get('split_total_time', 0):.0f} s total in {c.get('split_sorties', 0)} sorties")
            if "vrp_skipped" in c:
                lines.append(f"  vrp          not run: {c['vrp_skipped']}")
                lines.append("  kept         split")
            else:
                lines.append(f"  vrp          {c.get('vrp_total_time', 0):.0f} s total in {c.get('vrp_sorties', 0)} sorties"
                             + ("" if c.get("vrp_feasible", True) else " (over a limit by the re-estimate)"))
                lines.append(f"  kept         {won}: " + (f"{c.get('saving_pct', 0):.1f} % less time than the split"
                                                          if won == "vrp" else
                                                          f"the VRP saves nothing ({c.get('saving_pct', 0):+.1f} %)"))
            for i, s in enumerate(self.sorties, start=1):
                lines.append(f"  {i:<12} {s['points']} pts, {s['length']:.1f} m, {s['time']:.0f} s, {s['items']} items;"
                             f" ends: {s['reason']}")
        if self.coverage is not None:
            c = self.coverage
            short = ", ".join(f"{u['surface']} {u['m2']:.2f} m2" for u in c["uncovered"][:4])
            lines.append(f"coverage       {100 * c['fraction']:.2f} % of {c['coverable_m2']:.1f} m2 coverable "
                         f"({c['targets_m2']:.1f} m2 targets) with {c['min_views']}+ views, {c['viewpoints']} viewpoints"
                         + (f"; uncovered: {short}" + (" ..." if len(c["uncovered"]) > 4 else "") if short else ""))
        for m in self.meshes or ():
            run = (self.mesh_run or {}).get(m["name"], {})
            made = "cached" if run.get("cached") else f"decomposed in {run.get('decompose', 0):.1f} s"
            lines.append(f"mesh           {m['name']} ({m['file']}): {m['faces']} faces, {m['handling']}, "
                         f"{m['parts']} convex parts (+{1000 * m['margin']:.1f} mm to contain it), {made}; "
                         f"certified nearest leg {m['min_distance']:.3f} m in {run.get('certify', 0):.2f} s")
        lines += [f"wrote          {o}" for o in self.outputs]
        lines += [f"removed        {o} (a sortie file of an earlier run)" for o in self.removed]
        return "\n".join(lines)


def mission_flight_time(mission, vehicle) -> float:
    """Estimated seconds to fly ``mission``: see :func:`missionplan.mission.estimate.estimate_flight_time`."""

    stops = np.r_[False, False, mission.stop, False]
    hold = np.r_[0.0, 0.0, mission.hold, 0.0]
    return estimate_flight_time(mission.polyline, stops, vehicle, hold=hold, yaw=polyline_yaw(mission))


def plan_report(plan, mission, n_items: int, outputs=(), *, sorties=None, sortie_choice=None,
                meshes=None, removed=()) -> PlanReport:
    """Collect the report of a plan and the mission made from it."""
    scene = plan.scene
    v = scene.vehicle
    estimate = mission_flight_time(mission, v)
    return PlanReport(
        scene=scene.name,
        method=plan.method,
        seed=scene.planner.seed,
        zones=[{"label": z.label, "points": int(len(z.points)), "obstacles": int(len(z.obstacles))} for z in plan.zones],
        roadmap_nodes=int(sum(len(r.nodes) for r in plan.roadmaps)),
        roadmap_edges=int(sum(len(r.edges) for r in plan.roadmaps)),
        tour_length=round(float(plan.length), 3),
        lower_bound=round(float(plan.lower_bound), 3),
        ratio=round(float(plan.ratio), 4),
        bound_method=plan.bound_method,
        euclidean_tour=round(float(plan.euclidean_tour), 3),
        flight_time_estimate=round(float(estimate), 1),
        flight_time_model=v.model,
        waypoints=len(mission),
        mission_items=int(n_items),
        timings={k: round(float(x), 4) for k, x in plan.timings.items()},
        outputs=[str(o) for o in outputs],
        sorties=None if sorties is None else [dict(s) for s in sorties],
        sortie_choice=None if sortie_choice is None else dict(sortie_choice),
        coverage=None if getattr(plan, "coverage", None) is None else plan.coverage.as_dict(),
        meshes=None if meshes is None else meshes[0],
        mesh_run=None if meshes is None else meshes[1],
        removed=[str(o) for o in removed],
    )
