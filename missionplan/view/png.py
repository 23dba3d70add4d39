"""A static figure for reports (matplotlib, Agg), after the paper's Figs. 8 and 12.

Obstacles as shaded solids, inspection points as dots, ``start`` as a black
dot, the tour as a blue line whose last segment (the landing) is dotted to
show the direction, with a few arrowheads along it.
"""

from __future__ import annotations

import io

import numpy as np

from .layers import ViewData, view_data, yaw_vectors

__all__ = ["DEFAULT_DPI", "DEFAULT_SIZE", "png_bytes"]

#: Dots per inch of the figure (scales text and line widths).
DEFAULT_DPI = 100

#: Default image size, pixels (width, height).
DEFAULT_SIZE = (1200, 900)

#: Colour of the convex parts of mesh obstacles (``show --parts``).
PARTS_COLOUR = "#ff7f0e"
_ZONE_COLOURS = ("#b0b0b0", "#c9a66b", "#a09cd0", "#9cc97a", "#e79ac4", "#7fc7b1", "#e8a46a", "#999999")


def png_bytes(scene, plan=None, mission=None, *, width: int | None = None, height: int | None = None,
              dpi: int = DEFAULT_DPI, data: ViewData | None = None, parts: bool = False) -> bytes:
    """The PNG image of a scene and its tour.

    Parameters
    ----------
    scene, plan, mission
        As for :func:`missionplan.view.html.figure`.
    width, height : int, optional
        Image size in pixels; a missing one follows :data:`DEFAULT_SIZE`'s
        aspect ratio (both missing: :data:`DEFAULT_SIZE`).
    dpi : int
        Dots per inch: text and lines grow with it, the pixel size does not.

    Returns
    -------
    bytes
        A PNG of exactly ``width`` x ``height`` pixels (no metadata that
        varies between runs).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415 - matplotlib, loaded for a PNG only
    from matplotlib.figure import Figure  # noqa: PLC0415 - as above
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: PLC0415 - as above

    w, h = _size(width, height)
    d = data if data is not None else view_data(scene, plan, mission, parts=parts)
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    for n, m in enumerate(d.meshes):
        coll = Poly3DCollection(m.vertices[m.triangles], facecolors=_ZONE_COLOURS[n % len(_ZONE_COLOURS)],
                                edgecolors=_ZONE_COLOURS[n % len(_ZONE_COLOURS)], linewidths=0.2, shade=True)
        coll.set_label(m.label)
        ax.add_collection3d(coll)
    for m in d.parts:  # a mesh's convex parts, translucent, in another colour
        coll = Poly3DCollection(m.vertices[m.triangles], facecolors=PARTS_COLOUR, edgecolors=PARTS_COLOUR,
                                linewidths=0.3, alpha=0.3)
        coll.set_label(m.label)
        ax.add_collection3d(coll)
    if len(d.points):
        ax.scatter(*d.points.T, s=8, c="#d62728", depthshade=False, label="inspection points", zorder=3)
        known = np.flatnonzero(np.isfinite(d.yaw))
        if len(known) and len(known) <= 500:
            v = yaw_vectors(d.yaw[known]) * d.arrow
            ax.quiver(*d.points[known].T, *v.T, color="#d62728", linewidth=0.8, arrow_length_ratio=0.35, zorder=3)
    _draw_tour(ax, d)
    ax.scatter(*d.start[:, None], s=40, c="#000000", depthshade=False, label="start", zorder=6)
    _set_axes(ax, d)
    ax.set_title(d.title)
    ax.legend(loc="upper left", fontsize="small")
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.95)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


def _draw_tour(ax, d: ViewData) -> None:
    """The tour (the return leg dotted) with a dozen direction arrows along it."""
    if d.tour is None or len(d.tour) < 2:
        return
    t = d.tour
    ax.plot(*t[:-1].T, color="#1f4fd1", linewidth=1.2, label="tour", zorder=4)
    ax.plot(*t[-2:].T, color="#1f4fd1", linewidth=1.2, linestyle=":", zorder=4)
    seg = np.diff(t, axis=0)
    length = np.linalg.norm(seg, axis=1)
    moving = np.flatnonzero(length > 1e-6)
    if len(moving):
        pick = moving[max(1, len(moving) // 12) // 2 :: max(1, len(moving) // 12)]
        a = 0.03 * d.size
        v = seg[pick] / length[pick, None] * a
        ax.quiver(*(t[pick] + 0.5 * seg[pick]).T, *v.T, color="#1f4fd1", linewidth=1.2,
                  arrow_length_ratio=0.6, zorder=5)


def _set_axes(ax, d: ViewData) -> None:
    """Limits with equal scale, labels in metres, the paper's viewing angle."""
    lo, hi = _bounds(d)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(np.maximum(hi - lo, 1e-3))
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_zlabel("up (m)")
    ax.view_init(elev=25, azim=-60)


def _size(width: int | None, height: int | None) -> tuple[int, int]:
    dw, dh = DEFAULT_SIZE
    if width is None and height is None:
        return dw, dh
    if width is None:
        return max(1, round(height * dw / dh)), int(height)
    if height is None:
        return int(width), max(1, round(width * dh / dw))
    return int(width), int(height)


def _bounds(d: ViewData) -> tuple[np.ndarray, np.ndarray]:
    parts = [d.start[None], d.points] + [m.vertices for m in d.meshes]
    if d.tour is not None:
        parts.append(d.tour)
    allp = np.vstack([p for p in parts if len(p)])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.03 * max(float((hi - lo).max()), 1.0)
    return lo - pad, hi + pad
