"""The coverage of a set of camera stops: areas, fraction, and what is left uncovered.

:func:`measure` applies the rules of :mod:`missionplan.coverage.visibility`
to any stops (generated viewpoints, or the stops of any mission file) and
returns a :class:`CoverageResult`. The coverable area depends on the scene
and the ``coverage`` section only, never on the stops measured, so missions
are compared on the same denominator.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .surfaces import SurfaceSamples, sample_surfaces
from .visibility import ViewModel, probe, seen_pairs, view_model

__all__ = ["CoverageResult", "Prepared", "prepare", "measure", "result_of"]


@dataclass(frozen=True, eq=False)
class Prepared:
    """Samples, view model and coverable mask of a scene's ``coverage`` section (stop-independent)."""

    spec: object
    samples: SurfaceSamples
    model: ViewModel
    coverable: np.ndarray


def prepare(scene, spec=None) -> Prepared:
    """Sample the target surfaces and decide which samples are coverable (see :func:`~missionplan.coverage.visibility.probe`)."""
    spec = spec if spec is not None else scene.coverage
    samples = sample_surfaces(scene, spec)
    model = view_model(scene, spec)
    found, _ = probe(model, samples, want=1)
    return Prepared(spec=spec, samples=samples, model=model, coverable=found > 0)


@dataclass(frozen=True, eq=False)
class CoverageResult:
    """Coverage of some camera stops (areas in m^2).

    ``uncovered`` lists the surfaces (``"<obstacle>:<side>"``) with coverable
    area short of ``min_views`` views, largest first. ``views`` (per sample)
    and ``prepared`` are kept for the heat view; ``seconds`` is wall-clock time.
    """

    targets_m2: float
    coverable_m2: float
    covered_m2: float
    min_views: int
    viewpoints: int
    uncovered: list
    views: np.ndarray = field(repr=False)
    prepared: Prepared = field(repr=False)
    seconds: float = 0.0

    @property
    def fraction(self) -> float:
        """Covered share of the coverable area (1 when nothing is coverable)."""
        return self.covered_m2 / self.coverable_m2 if self.coverable_m2 > 0 else 1.0

    def as_dict(self) -> dict:
        return {
            "targets_m2": round(self.targets_m2, 3),
            "coverable_m2": round(self.coverable_m2, 3),
            "covered_m2": round(self.covered_m2, 3),
            "fraction": round(self.fraction, 5),
            "min_views": int(self.min_views),
            "viewpoints": int(self.viewpoints),
            "uncovered": [dict(u) for u in self.uncovered],
        }

    def summary(self) -> str:
        short = ", ".join(f"{u['surface']} {u['m2']:.2f} m2" for u in self.uncovered[:6])
        text = (f"{self.covered_m2:.1f} of {self.coverable_m2:.1f} m2 coverable covered ({100 * self.fraction:.2f} %, "
                f"min_views {self.min_views}) by {self.viewpoints} viewpoints; targets {self.targets_m2:.1f} m2")
        return text + (f"; uncovered: {short}" + (" ..." if len(self.uncovered) > 6 else "") if short else "")


def result_of(prep: Prepared, views: np.ndarray, n_stops: int, seconds: float = 0.0) -> CoverageResult:
    """The :class:`CoverageResult` of per-sample view counts."""
    s, ok = prep.samples, prep.coverable
    mv = int(prep.spec.min_views)
    covered = ok & (views >= mv)
    short = ok & ~covered
    per = np.bincount(s.surface[short], weights=s.area[short], minlength=len(s.labels))
    order = sorted(np.flatnonzero(per > 0).tolist(), key=lambda k: (-per[k], s.labels[k]))
    return CoverageResult(targets_m2=s.total_area, coverable_m2=float(s.area[ok].sum()),
                          covered_m2=float(s.area[covered].sum()), min_views=mv, viewpoints=int(n_stops),
                          uncovered=[{"surface": s.labels[k], "m2": round(float(per[k]), 3)} for k in order],
                          views=views, prepared=prep, seconds=seconds)


def measure(scene, positions, yaw, pitch, *, spec=None, prepared: Prepared | None = None) -> CoverageResult:
    """Coverage of camera stops at ``positions`` (k, 3; metres, local ENU), compass ``yaw`` and gimbal ``pitch`` (degrees).

    Examples
    --------
    >>> from missionplan.scene import parse_scene
    >>> s = parse_scene({"missionplan": 1, "start": [0, 0, 0], "ground": 0.0, "camera": {},
    ...                  "coverage": {"resolution": 0.5, "distance": [1.0, 6.0]},
    ...                  "obstacles": [{"name": "b", "box": {"min": [3, -1, 0], "max": [4, 1, 2]}}]})
    >>> r = measure(s, [[0.0, 0.0, 1.0]], [90.0], [0.0])   # facing the west face from 3 m
    >>> r.uncovered[0]["surface"], round(r.covered_m2, 2)
    ('b:east', 4.0)
    """
    t = time.perf_counter()
    prep = prepared if prepared is not None else prepare(scene, spec)
    pos = np.asarray(positions, float).reshape(-1, 3)
    views = np.zeros(len(prep.samples), np.int64)
    if len(pos):
        _, si = seen_pairs(prep.model, prep.samples, pos, np.asarray(yaw, float), np.asarray(pitch, float))
        views = np.bincount(si, minlength=len(prep.samples)).astype(np.int64)
    return result_of(prep, views, len(pos), time.perf_counter() - t)
