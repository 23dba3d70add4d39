"""``plan(scene)``: Algorithm 1 of the paper, or its flat variant.

(Being written by the lead; the dataclass below is the contract.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Plan", "Zone", "RoadmapView", "plan"]


@dataclass(frozen=True, eq=False)
class Zone:
    """A zone: obstacle indices and inspection point indices into the Scene."""

    label: str
    obstacles: np.ndarray  # (o,) int
    points: np.ndarray  # (k,) int
    lower: np.ndarray  # (3,) region box
    upper: np.ndarray  # (3,)


@dataclass(frozen=True, eq=False)
class RoadmapView:
    """A roadmap for display: node coordinates and edges (index pairs)."""

    label: str  # zone label, or "global" / "flat"
    nodes: np.ndarray  # (n, 3) metres, local ENU
    edges: np.ndarray  # (m, 2) int


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned tour.

    Attributes
    ----------
    scene : Scene
    method : "hierarchical" or "flat"
    order : (k,) int
        Inspection point indices in visiting order.
    path : (w, 3)
        The flown polyline from ``scene.depot`` through every inspection point
        back to ``scene.depot`` (smoothed legs).
    path_point : (w,) int
        Inspection point index of each path vertex, -1 for transit vertices.
    zones : tuple of Zone
    roadmaps : tuple of RoadmapView
    length : float
        Metres along ``path`` plus the take-off climb and the landing.
    lower_bound : float
        Obstacle-free Euclidean TSP tour length through depot and points.
    timings : dict
        Seconds per phase ("graph", "tsp", "smooth", ...).
    """

    scene: object
    method: str
    order: np.ndarray
    path: np.ndarray
    path_point: np.ndarray
    zones: tuple
    roadmaps: tuple
    length: float
    lower_bound: float
    timings: dict = field(default_factory=dict)
