"""Polylines: the one length of a piecewise-straight path."""

from __future__ import annotations

import numpy as np

__all__ = ["polyline_length", "polyline_lengths"]


def polyline_length(points) -> float:
    """Metres along a polyline ``(n, 3)``: 0 for fewer than two vertices.

    Examples
    --------
    >>> polyline_length([[0, 0, 0], [3, 4, 0], [3, 4, 2]])
    7.0
    """
    return float(np.linalg.norm(np.diff(np.asarray(points, float), axis=0), axis=1).sum())


def polyline_lengths(polylines) -> np.ndarray:
    """:func:`polyline_length` of each polyline, bit for bit, with one numpy pass per vertex count.

    Polylines of one vertex count are stacked (g, k, 3); the segment norms
    and their sums along each row are the same operations on the same
    numbers as one polyline at a time.
    """
    lines = [np.asarray(p, float) for p in polylines]
    out = np.zeros(len(lines))
    sizes = np.array([len(p) for p in lines], int)
    for k in np.unique(sizes[sizes >= 2]).tolist():
        group = np.flatnonzero(sizes == k)
        pts = np.stack([lines[i] for i in group])
        out[group] = np.linalg.norm(np.diff(pts, axis=1), axis=2).sum(axis=1)
    return out
