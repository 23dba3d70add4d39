"""The interactive 3D page: one self-contained HTML file (plotly).

plotly.js is inlined (``include_plotlyjs=True``): the page opens offline and
fetches nothing. Traces are merged per layer (one mesh per zone, one line
trace per roadmap with NaN separators between edges) so that a scene of
thousands of points stays a few traces the browser draws at once. The div
id is fixed and coordinates are stored as float32 typed arrays, so the same
inputs give the same bytes.
"""

from __future__ import annotations

import numpy as np

from .layers import ViewData, segments_with_gaps, box_edges, view_data, yaw_vectors

__all__ = ["DIV_ID", "DIRECTION_CONES", "LEGEND_ZONES", "figure", "html_page"]

#: The plotly div's id (plotly picks a random one otherwise).
DIV_ID = "missionplan-view"

#: Zones listed one by one in the legend; beyond this, one entry toggles them all.
LEGEND_ZONES = 12

#: Direction cones along the tour: about this many, one every k segments.
DIRECTION_CONES = 120

#: Colour of the convex parts of mesh obstacles (``show --parts``).
PARTS_COLOUR = "#ff7f0e"
_ZONE_COLOURS = ("#8c8c8c", "#a6761d", "#7570b3", "#66a61e", "#e7298a", "#1b9e77", "#d95f02", "#666666")
_ROADMAP_COLOURS = ("#4c72b0", "#55a868", "#c44e52", "#8172b2", "#ccb974", "#64b5cd")
_TOUR_SCALE = "Viridis"


def _f32(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, float), dtype=np.float32)


def _xyz(a) -> dict:
    a = np.asarray(a, float).reshape(-1, 3)
    return {"x": _f32(a[:, 0]), "y": _f32(a[:, 1]), "z": _f32(a[:, 2])}


def _cones(go, at, vec, size: float, colour: str, **kw):
    """One Cone trace: a cone of ``size`` metres at each row of ``at``, pointing along ``vec``."""
    at = np.asarray(at, float).reshape(-1, 3)
    v = np.asarray(vec, float).reshape(-1, 3)
    n = np.linalg.norm(v, axis=1, keepdims=True)
    v = np.where(n > 0, v / np.where(n > 0, n, 1.0), 0.0) * size
    return go.Cone(
        **_xyz(at),
        u=_f32(v[:, 0]),
        v=_f32(v[:, 1]),
        w=_f32(v[:, 2]),
        sizemode="raw",
        sizeref=1.0,
        anchor="tip",
        colorscale=[[0, colour], [1, colour]],
        showscale=False,
        hoverinfo="skip",
        **kw,
    )


def _tour_traces(go, d: ViewData) -> list:
    tour = d.tour
    if tour is None or len(tour) < 2:
        return []
    w = len(tour)
    progress = np.linspace(0.0, 1.0, w)
    traces = [
        # plotly.js cannot draw a legend sample for a line coloured by an
        # array: a one-point stand-in carries the legend entry for the group.
        go.Scatter3d(x=[None], y=[None], z=[None], mode="lines", name="tour", legendgroup="tour",
                     line={"width": 5, "color": "#21918c"}, hoverinfo="skip"),
        go.Scatter3d(
            **_xyz(tour),
            mode="lines",
            name="tour",
            legendgroup="tour",
            showlegend=False,
            line={
                "width": 5,
                "color": np.round(progress, 4).tolist(),
                "colorscale": _TOUR_SCALE,
                "cmin": 0.0,
                "cmax": 1.0,
                "colorbar": {"title": {"text": "tour<br>progress"}, "len": 0.5, "thickness": 14, "x": 1.0},
            },
            customdata=np.arange(w, dtype=np.int32),
            hovertemplate="tour vertex %{customdata}<extra></extra>",
        )
    ]
    seg = np.diff(tour, axis=0)
    length = np.linalg.norm(seg, axis=1)
    moving = np.flatnonzero(length > 1e-6)
    if len(moving):
        step = max(1, int(np.ceil(len(moving) / DIRECTION_CONES)))
        pick = moving[step // 2 :: step]
        mid = tour[pick] + 0.5 * seg[pick]
        size = min(0.015 * d.size, max(0.5 * d.arrow, 0.3 * float(np.median(length[moving]))))
        traces.append(_cones(go, mid + 0.5 * size * seg[pick] / length[pick, None], seg[pick], size, "#222222",
                             name="tour direction", legendgroup="tour", showlegend=False))
    return traces


def _yaw_traces(go, d: ViewData) -> list:
    known = np.flatnonzero(np.isfinite(d.yaw))
    if not len(known):
        return []
    length = d.arrow
    vec = yaw_vectors(d.yaw[known])
    tips = d.points[known] + length * vec
    return [
        go.Scatter3d(
            **_xyz(segments_with_gaps(d.points[known], tips)),
            mode="lines",
            name="yaw",
            legendgroup="yaw",
            line={"width": 3, "color": "#d62728"},
            hoverinfo="skip",
        ),
        _cones(go, tips, vec, 0.4 * length, "#d62728", name="yaw", legendgroup="yaw", showlegend=False),
    ]


def _point_trace(go, d: ViewData):
    n = len(d.points)
    visited = d.tour_index >= 0
    order = d.tour_index.astype(float)
    count = int(visited.sum())
    text = []
    for i in range(n):
        step = f"tour #{d.tour_index[i] + 1} of {count}" if visited[i] else "not in the tour"
        yaw = f"yaw {d.yaw[i]:.1f}°" if np.isfinite(d.yaw[i]) else "yaw auto"
        text.append(f"{d.point_names[i]} (point {i})<br>{step}<br>{yaw}")
    if count:
        colours = _hex_scale(order / max(1.0, count - 1.0))
        colour = [c if v else "#7f7f7f" for c, v in zip(colours, visited)]
    else:
        colour = "#d62728"
    marker = {"size": 4, "color": colour, "line": {"width": 0}}
    return go.Scatter3d(
        **_xyz(d.points), mode="markers", name=f"inspection points ({n})", marker=marker,
        text=text, hovertemplate="%{text}<extra></extra>",
    )


def _hex_scale(t) -> list[str]:
    """Viridis colours of values in [0, 1], as hex strings (matplotlib's table)."""
    from matplotlib import colormaps

    rgba = colormaps["viridis"](np.clip(np.nan_to_num(np.asarray(t, float)), 0, 1))
    return ["#%02x%02x%02x" % tuple(int(round(255 * c)) for c in row[:3]) for row in rgba]


def figure(scene, plan=None, mission=None, *, data: ViewData | None = None, parts: bool = False):
    """The plotly figure of a scene, with its plan and/or mission when given.

    Parameters
    ----------
    scene : Scene
    plan : Plan, optional
        Adds the zone regions and roadmap layers; gives the tour when no mission.
    mission : Mission, optional
        The tour flown (checked against the scene: ``MissionFileError`` if it
        does not belong to it, see :func:`~missionplan.view.layers.check_mission`).
    data : ViewData, optional
        Precomputed :func:`~missionplan.view.layers.view_data`.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    import plotly.graph_objects as go  # noqa: PLC0415 - plotly, loaded for an HTML view only

    d = data if data is not None else view_data(scene, plan, mission, parts=parts)
    traces = _mesh_traces(go, d) + _region_roadmap_traces(go, d)
    traces += _tour_traces(go, d)
    traces += _yaw_traces(go, d)
    if len(d.points):
        traces.append(_point_trace(go, d))
    traces.append(go.Scatter3d(
        **_xyz(d.start[None]), mode="markers", name="start",
        marker={"size": 7, "color": "#000000", "symbol": "diamond"},
        hovertemplate="start [%{x:.1f}, %{y:.1f}, %{z:.1f}]<extra></extra>",
    ))
    fig = go.Figure(data=traces)
    fig.update_layout(
        template="none",
        title={"text": d.title, "x": 0.01},
        margin={"l": 0, "r": 0, "t": 36, "b": 0},
        legend={"x": 0.0, "y": 0.97, "bgcolor": "rgba(255,255,255,0.7)", "itemsizing": "constant"},
        scene={
            "aspectmode": "data",
            # From the south-east and above, far enough for a long structure to fit.
            "camera": {"eye": {"x": 1.3, "y": -2.3, "z": 1.1}, "up": {"x": 0, "y": 0, "z": 1}},
            "xaxis": {"title": {"text": "east (m)"}},
            "yaxis": {"title": {"text": "north (m)"}},
            "zaxis": {"title": {"text": "up (m)"}},
        },
        paper_bgcolor="#ffffff",
    )
    return fig


def _mesh_traces(go, d: ViewData) -> list:
    """One Mesh3d per zone's obstacles (one legend entry for all when there are many zones)."""
    traces: list = []
    grouped = len(d.meshes) > LEGEND_ZONES  # one legend entry for all zones: the legend stays short
    for n, m in enumerate(d.meshes):
        if grouped:
            name = f"obstacles ({len(d.meshes)} zones, {sum(len(x.names) for x in d.meshes)} obstacles)"
        elif m.label in ("obstacles", "other obstacles"):
            name = f"{m.label} ({len(m.names)})"
        else:
            name = f"zone {m.label} ({len(m.names)} obstacles)"
        traces.append(go.Mesh3d(
            **_xyz(m.vertices),
            i=m.triangles[:, 0].astype(np.int32), j=m.triangles[:, 1].astype(np.int32),
            k=m.triangles[:, 2].astype(np.int32),
            name=name, legendgroup="obstacles" if grouped else None, showlegend=not grouped or n == 0,
            color=_ZONE_COLOURS[n % len(_ZONE_COLOURS)], opacity=1.0, flatshading=True,
            lighting={"ambient": 0.55, "diffuse": 0.7, "specular": 0.05}, lightposition={"x": 3e4, "y": 6e4, "z": 1e5},
            hovertemplate=f"zone {m.label}<extra></extra>",
        ))
    for m in d.parts:  # a mesh's convex parts, translucent over its triangles
        traces.append(go.Mesh3d(
            **_xyz(m.vertices), i=m.triangles[:, 0].astype(np.int32), j=m.triangles[:, 1].astype(np.int32),
            k=m.triangles[:, 2].astype(np.int32), name=f"{m.label} ({len(m.names)} convex)", color=PARTS_COLOUR,
            opacity=0.35, flatshading=True, hovertemplate=f"{m.label}<extra></extra>",
        ))
    return traces


def _region_roadmap_traces(go, d: ViewData) -> list:
    """Zone regions and roadmaps, hidden until picked in the legend."""
    traces: list = []
    if d.regions:
        a = [box_edges(lo, hi) for _, lo, hi in d.regions]
        traces.append(go.Scatter3d(
            **_xyz(segments_with_gaps(np.vstack([p for p, _ in a]), np.vstack([q for _, q in a]))),
            mode="lines", name=f"zone regions ({len(d.regions)})", line={"width": 2, "color": "#9467bd", "dash": "dash"},
            hoverinfo="skip", visible="legendonly",
        ))
    for n, r in enumerate(d.roadmaps):
        shown = f"{len(r.edges)} of {r.total_edges} edges" if r.decimated else f"{r.total_edges} edges"
        traces.append(go.Scatter3d(
            **_xyz(segments_with_gaps(r.nodes[r.edges[:, 0]], r.nodes[r.edges[:, 1]]) if len(r.edges) else np.zeros((0, 3))),
            mode="lines", name=f"roadmap {r.label} ({shown})",
            line={"width": 1, "color": _ROADMAP_COLOURS[n % len(_ROADMAP_COLOURS)]},
            opacity=0.5, hoverinfo="skip", visible="legendonly",
        ))
    return traces


def html_page(scene, plan=None, mission=None, *, width: int | None = None, height: int | None = None,
              parts: bool = False) -> str:
    """The self-contained HTML page of :func:`figure` (plotly.js inlined, no network).

    Parameters
    ----------
    width, height : int, optional
        Plot size in CSS pixels; by default it fills the browser window.
    """
    import plotly.io as pio

    fig = figure(scene, plan, mission, parts=parts)
    html = pio.to_html(
        fig,
        include_plotlyjs=True,
        include_mathjax=False,
        full_html=True,
        div_id=DIV_ID,
        default_width=f"{int(width)}px" if width else "100%",
        default_height=f"{int(height)}px" if height else "100%",
        config={"displaylogo": False, "responsive": True,
                "toImageButtonOptions": {"filename": "missionplan-view"}},
        validate=True,
    )
    # A page title, and no body margin: the plot fills the window without scrollbars.
    title = _escape(f"{scene.name}: missionplan view")
    html = html.replace('<meta charset="utf-8" />', f'<meta charset="utf-8" />\n    <title>{title}</title>', 1)
    html = html.replace("<style>html, body {height: 100%;}</style>",
                        "<style>html, body { height: 100%; margin: 0; overflow: hidden; }</style>", 1)
    return html


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
