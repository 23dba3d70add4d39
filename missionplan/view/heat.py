"""The coverage heat view: every surface sample coloured by the number of views that see it.

Samples not coverable (no free camera could see them) are grey; coverable
samples short of ``min_views`` views are red crosses (the uncovered
patches); the rest run from yellow (``min_views``) to dark blue (many views).
Camera stops are black cones' tips (dots) with a short line along their view
axis. ``.html``: an interactive plotly page (plotly.js inlined, offline);
``.png``: a matplotlib figure. Written atomically.
"""

from __future__ import annotations

import numpy as np

from ..atomic import write_atomic
from . import view_format
from ..coverage.visibility import camera_axes

__all__ = ["write_heat", "heat_layers"]

_AXIS_LENGTH = 1.0  # metres of the drawn view axis


def heat_layers(result, positions=None, yaw=None, pitch=None) -> dict:
    """What the heat view draws, as arrays: samples by class, view counts, stops and their view axes."""

    prep = result.prepared
    pts = prep.samples.points
    views = np.asarray(result.views)
    ok = prep.coverable
    short = ok & (views < result.min_views)
    covered = ok & ~short
    stops = np.zeros((0, 3)) if positions is None else np.asarray(positions, float).reshape(-1, 3)
    axes = np.zeros((0, 3))
    if len(stops):
        axes = camera_axes(np.asarray(yaw, float), np.asarray(pitch, float))[0] * _AXIS_LENGTH
    return {"covered": pts[covered], "views": views[covered], "short": pts[short], "hidden": pts[~ok],
            "stops": stops, "axes": axes}


def _title(result) -> str:
    return (f"coverage {100 * result.fraction:.2f} % of {result.coverable_m2:.1f} m2 coverable, min_views "
            f"{result.min_views}, {result.viewpoints} stops")


def _html(result, layers) -> str:
    import plotly.graph_objects as go  # heavy optional stack: only for the HTML view
    import plotly.io as pio

    fig = go.Figure()
    c = layers["covered"]
    fig.add_trace(go.Scatter3d(x=c[:, 0], y=c[:, 1], z=c[:, 2], mode="markers", name="covered (views)",
                               marker={"size": 2, "color": layers["views"], "colorscale": "Viridis_r",
                                       "colorbar": {"title": "views"}, "cmin": result.min_views}))
    for key, colour, name, symbol in (("short", "red", "uncovered", "x"), ("hidden", "#aaaaaa", "not coverable",
                                                                          "circle")):
        p = layers[key]
        fig.add_trace(go.Scatter3d(x=p[:, 0], y=p[:, 1], z=p[:, 2], mode="markers", name=name,
                                   marker={"size": 2.5, "color": colour, "symbol": symbol}))
    s, a = layers["stops"], layers["axes"]
    if len(s):
        seg = np.full((3 * len(s), 3), np.nan)
        seg[0::3], seg[1::3] = s, s + a
        fig.add_trace(go.Scatter3d(x=s[:, 0], y=s[:, 1], z=s[:, 2], mode="markers", name="stops",
                                   marker={"size": 3, "color": "black"}))
        fig.add_trace(go.Scatter3d(x=seg[:, 0], y=seg[:, 1], z=seg[:, 2], mode="lines", name="view axes",
                                   line={"color": "black", "width": 2}))
    fig.update_layout(title=_title(result), scene={"aspectmode": "data"}, margin={"l": 0, "r": 0, "t": 40, "b": 0})
    return pio.to_html(fig, include_plotlyjs=True, include_mathjax=False, full_html=True, div_id="coverage-heat",
                       config={"displaylogo": False})


def _png(result, layers) -> bytes:
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg  # heavy optional stack: only for the PNG view
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 9), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    c = layers["covered"]
    if len(c):
        sc = ax.scatter(c[:, 0], c[:, 1], c[:, 2], c=layers["views"], cmap="viridis_r", s=2, vmin=result.min_views)
        fig.colorbar(sc, ax=ax, shrink=0.6, label="views")
    for key, colour, marker, name in (("short", "red", "x", "uncovered"), ("hidden", "#aaaaaa", ".", "not coverable")):
        p = layers[key]
        if len(p):
            ax.scatter(p[:, 0], p[:, 1], p[:, 2], c=colour, marker=marker, s=6, label=name)
    s = layers["stops"]
    if len(s):
        ax.scatter(s[:, 0], s[:, 1], s[:, 2], c="black", s=8, label="stops")
    allp = np.vstack([layers[k] for k in ("covered", "short", "hidden", "stops") if len(layers[k])] or [np.zeros((1, 3))])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    ax.set_box_aspect(np.maximum(hi - lo, 1e-3))
    ax.set_title(_title(result))
    ax.legend(loc="upper left")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


def write_heat(path, result, positions=None, yaw=None, pitch=None):
    """Write the heat view of a :class:`~missionplan.coverage.CoverageResult` to ``path`` (.html or .png)."""
    fmt = view_format(path)
    layers = heat_layers(result, positions, yaw, pitch)
    return write_atomic(path, _html(result, layers) if fmt == "html" else _png(result, layers))
