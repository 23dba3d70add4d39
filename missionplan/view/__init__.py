"""Views of a scene, its roadmaps and its tour: an interactive HTML page or a PNG.

:func:`write_view` picks the format from the file suffix (``.html`` /
``.htm`` or ``.png``) and writes atomically. See ``docs/show.md`` for what
each layer shows and what is decimated.
"""

from __future__ import annotations

from pathlib import Path

from ..atomic import write_atomic
from ..errors import ExportError
from .layers import EXTENT_MARGIN, HOME_TOLERANCE, ROADMAP_EDGE_BUDGET, ViewData, check_mission, view_data
from .html import html_page
from .png import DEFAULT_DPI, png_bytes

__all__ = [
    "write_view",
    "view_format",
    "check_mission",
    "view_data",
    "ViewData",
    "HOME_TOLERANCE",
    "EXTENT_MARGIN",
    "ROADMAP_EDGE_BUDGET",
]

_SUFFIXES = {".html": "html", ".htm": "html", ".png": "png"}


def view_format(path) -> str:
    """``"html"`` or ``"png"`` from the suffix of ``path``.

    Raises
    ------
    ExportError
        Any other suffix.

    Examples
    --------
    >>> view_format("out/view.HTML")
    'html'
    """
    suffix = Path(path).suffix.lower()
    if suffix not in _SUFFIXES:
        raise ExportError(f"output {str(path)!r}: view format not understood (use .html or .png)")
    return _SUFFIXES[suffix]


def write_view(path, scene, plan=None, mission=None, *, width: int | None = None, height: int | None = None,
               dpi: int | None = None, parts: bool = False) -> Path:
    """Write the view of ``scene`` (and ``plan`` / ``mission``) to ``path``.

    Parameters
    ----------
    path : path-like
        ``.html`` / ``.htm``: the interactive page (self-contained, offline);
        ``.png``: the static figure.
    scene : Scene
    plan : Plan, optional
        Adds zones and roadmaps; gives the tour when there is no mission.
    mission : Mission, optional
        The tour flown; refused if it does not belong to the scene.
    width, height : int, optional
        Pixels (PNG), CSS pixels (HTML; default: the whole window).
    dpi : int, optional
        PNG only: dots per inch (default 100).
    parts : bool
        Also draw the convex parts of each mesh obstacle (its triangles are always drawn).

    Returns
    -------
    Path
        ``path``, written atomically (nothing is written on error).

    Raises
    ------
    ExportError
        Unknown suffix, or the folder cannot be written.
    MissionFileError
        ``mission`` does not belong to ``scene`` (see :func:`check_mission`).
    """
    fmt = view_format(path)
    for name, value in (("width", width), ("height", height), ("dpi", dpi)):
        if value is not None and not (isinstance(value, int) and 0 < value <= 20_000):
            raise ExportError(f"{name}: must be a whole number of pixels in 1..20000 (got {value!r})")
    if fmt == "html":

        data: str | bytes = html_page(scene, plan, mission, width=width, height=height, parts=parts)
    else:

        data = png_bytes(scene, plan, mission, width=width, height=height, dpi=dpi or DEFAULT_DPI, parts=parts)
    return write_atomic(path, data)
