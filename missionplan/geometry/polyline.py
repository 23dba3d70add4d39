"""Polylines: the one length of a piecewise-straight path."""

from __future__ import annotations

import numpy as np

__all__ = ["polyline_length"]


def polyline_length(points) -> float:
    """Metres along a polyline ``(n, 3)``: 0 for fewer than two vertices.

    Examples
    --------
    >>> polyline_length([[0, 0, 0], [3, 4, 0], [3, 4, 2]])
    7.0
    """
    return float(np.linalg.norm(np.diff(np.asarray(points, float), axis=0), axis=1).sum())
