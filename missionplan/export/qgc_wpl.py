"""Plain-text ``QGC WPL 110`` missions (.waypoints): generate lines, then write.

Line 0 after the header is home (``start``: AMSL altitude, frame 0,
current 1); the rest are `~missionplan.export.items.mission_items` with
sequence numbers from 1, in the same frames as the .plan. Fields are
tab separated, lines end in LF::

    seq current frame command p1 p2 p3 p4 x/lat y/lon z/alt autocontinue

Latitude and longitude are written with 10 decimals (0.01 mm), every other
number with 6; NaN is written ``nan``.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..atomic import write_atomic
from ..errors import MissionFileError
from .dialects import dialect_items
from .items import FRAME_GLOBAL, NAV_WAYPOINT, MavItem, home_position

__all__ = ["qgc_wpl_lines", "write_qgc_wpl", "read_qgc_wpl", "parse_qgc_wpl"]

HEADER = "QGC WPL 110"


def _num(v: float, decimals: int = 6) -> str:
    v = float(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    text = f"{v:.{decimals}f}"
    return "0." + "0" * decimals if text == "-0." + "0" * decimals else text


def _line(seq: int, current: int, item: MavItem) -> str:
    xy = 10 if item.positional else 6
    fields = [str(seq), str(current), str(item.frame), str(item.command),
              *(_num(p) for p in item.params),
              _num(item.x, xy), _num(item.y, xy), _num(item.z),
              "1" if item.autocontinue else "0"]
    return "\t".join(fields)


def qgc_wpl_lines(mission, autopilot: str = "px4"):
    """Yield the lines (without line ends) of ``mission`` as a QGC WPL 110 file.

    ``autopilot`` ("px4" or "ardupilot") picks the item layout.

    Raises
    ------
    ExportError
        The mission has no ``origin``.
    """
    items = dialect_items(mission, autopilot)
    lat, lon, alt = home_position(mission)
    yield HEADER
    yield _line(0, 1, MavItem(NAV_WAYPOINT, FRAME_GLOBAL, (0.0, 0.0, 0.0, 0.0), lat, lon, alt))
    for k, item in enumerate(items, start=1):
        yield _line(k, 0, item)


def write_qgc_wpl(mission, path, autopilot: str = "px4") -> Path:
    """Write ``mission`` as a QGC WPL 110 file, atomically (LF line ends, final newline).

    Raises
    ------
    ExportError
        No ``origin``, or the path cannot be written.
    """
    return write_atomic(path, "".join(line + "\n" for line in qgc_wpl_lines(mission, autopilot)))


def parse_qgc_wpl(text: str, where: str = "waypoints") -> tuple[tuple[float, float, float], list[MavItem]]:
    """Home and items of QGC WPL text; see `read_qgc_wpl`."""
    lines = [ln for ln in text.replace("\r\n", "\n").split("\n") if ln.strip()]
    if not lines or not lines[0].strip().startswith("QGC WPL"):
        raise MissionFileError(f"{where}: not a QGC WPL file (first line must be 'QGC WPL 110')")
    if lines[0].split() != ["QGC", "WPL", "110"]:
        raise MissionFileError(f"{where}: only 'QGC WPL 110' is supported (got {lines[0].strip()!r})")
    rows = []
    for n, ln in enumerate(lines[1:], start=2):
        f = ln.split()
        if len(f) != 12:
            raise MissionFileError(f"{where}: line {n}: 12 fields expected (got {len(f)})")
        try:
            seq, current, frame, command = (int(v) for v in f[:4])
            nums = [float(v) for v in f[4:11]]
            auto = int(float(f[11]))
        except ValueError:
            raise MissionFileError(f"{where}: line {n}: not numbers ({ln.strip()!r})") from None
        if seq != len(rows):
            raise MissionFileError(f"{where}: line {n}: sequence number {seq}, expected {len(rows)}")
        rows.append((current, MavItem(command, frame, tuple(nums[:4]), nums[4], nums[5], nums[6], bool(auto))))
    if not rows:
        raise MissionFileError(f"{where}: no home line (item 0)")
    home_item = rows[0][1]
    home = (home_item.x, home_item.y, home_item.z)
    return home, [item for _, item in rows[1:]]


def read_qgc_wpl(path) -> tuple[tuple[float, float, float], list[MavItem]]:
    """Read a QGC WPL 110 file: home (item 0: lat, lon, alt AMSL) and the other items.

    Raises
    ------
    MissionFileError
        Unreadable, no header, a malformed line or out-of-order sequence numbers.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionFileError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    return parse_qgc_wpl(text, where=str(path))
