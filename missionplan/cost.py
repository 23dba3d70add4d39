"""TSP edge weights: ``planner.cost`` (distance, time or simulated).

The planner computes legs (polylines) and their lengths; this module turns
them into the weights the TSPs minimise. ``distance`` (the default, the
paper's choice) is the length itself.
"""

from __future__ import annotations

import numpy as np

__all__ = ["zone_weights", "global_weights"]


def zone_weights(scene, legs) -> np.ndarray:
    """Weights (t, t) between a zone's points from its smoothed legs.

    Parameters
    ----------
    legs : missionplan.plan.Legs
        ``legs.length`` (t, t) metres and ``legs.polylines`` {(a, b): (k, 3)}.
    """
    if scene.planner.cost == "distance":
        return legs.length
    raise NotImplementedError(f"planner.cost {scene.planner.cost!r}")


def global_weights(scene, lengths: np.ndarray) -> np.ndarray:
    """Weights from roadmap path lengths (metres) between any terminals."""
    if scene.planner.cost == "distance":
        return lengths
    raise NotImplementedError(f"planner.cost {scene.planner.cost!r}")
