"""Checking helpers behind :func:`missionplan.scene.parse_scene` (private).

Each helper checks one value against one kind of rule and raises
:class:`~missionplan.errors.SceneError` naming the field path and the value
it got. They return plain Python values (floats, ints, tuples) or small
numpy arrays; nothing here knows the scene's layout.
"""

from __future__ import annotations

import difflib
import math
import numbers
from pathlib import Path

import numpy as np
import yaml

from ._scene_yaml import SceneLoader, Refused
from .errors import SceneError

__all__ = [
    "read_yaml",
    "mapping",
    "check_keys",
    "require",
    "number",
    "integer",
    "boolean",
    "string",
    "choice",
    "coordinate",
    "coordinate_list",
    "sized_list",
]

#: Scene files larger than this are refused before parsing (bytes).
MAX_FILE_BYTES = 64 * 1024 * 1024
_MISSING = object()


# ----------------------------------------------------------------------------
# YAML (the loader and its limits: missionplan/_scene_yaml.py)
# ----------------------------------------------------------------------------


def read_yaml(path) -> object:
    """Read one YAML document from ``path``.

    Raises
    ------
    SceneError
        With the path as field: missing, a folder, unreadable, too large,
        not UTF-8, malformed YAML (line and column) or a duplicate key.
    """
    where = str(path)
    p = Path(path)
    try:
        if p.is_dir():
            raise SceneError(where, "is a folder, not a scene file")
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise SceneError(where, f"is larger than {MAX_FILE_BYTES // (1024 * 1024)} MiB", size)
        fh = p.open("r", encoding="utf-8-sig", newline="")
    except FileNotFoundError:
        raise SceneError(where, "no such file") from None
    except PermissionError:
        raise SceneError(where, "cannot be read (permission denied)") from None
    except OSError as exc:
        raise SceneError(where, f"cannot be read ({exc.strerror or exc})") from None
    # Read as a stream: PyYAML checks a whole string for unprintable characters before parsing (seconds for
    # 50 MB), a stream chunk by chunk, so the limits above stop a huge file early.
    try:
        with fh:
            loader = SceneLoader(fh, p)
            try:
                return loader.get_single_data()
            finally:
                loader.close()
                loader.dispose()
    except UnicodeDecodeError:
        try:
            p.read_bytes().decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise SceneError(where, f"is not UTF-8 text (byte {exc.start})") from None
        raise SceneError(where, "is not UTF-8 text") from None
    except Refused as exc:
        raise SceneError(where, str(exc)) from None
    except RecursionError:  # not reached with MAX_DEPTH; kept so that no input gives a traceback
        raise SceneError(where, "nested too deeply") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "malformed YAML"
        at = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        raise SceneError(where, f"malformed YAML: {at}{problem}") from None
    except yaml.YAMLError as exc:
        raise SceneError(where, f"malformed YAML: {exc}") from None


# ----------------------------------------------------------------------------
# Values
# ----------------------------------------------------------------------------


def mapping(value, path: str, *, optional: bool = False) -> dict:
    """``value`` as a dict with string keys; ``None`` gives ``{}`` when optional."""
    if value is None and optional:
        return {}
    if not isinstance(value, dict):
        raise SceneError(path, "must be a mapping", value)
    return value


def check_keys(value: dict, known, path: str) -> None:
    """Refuse keys not in ``known``, suggesting the closest known one."""
    known = list(known)
    for key in value:
        if key in known:
            continue
        where = f"{path}.{key}" if path else str(key)
        hint = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
        if not hint and len(str(key)) >= 3:  # an abbreviation: 'pos' for 'position'
            hint = [k for k in known if str(key).lower() in k][:1]
        text = f"unknown key {key!r}"
        text += f"; did you mean {hint[0]!r}?" if hint else f"; known keys: {', '.join(known)}"
        raise SceneError(where, text)


def require(value: dict, key: str, path: str):
    """``value[key]``, or a SceneError saying it is missing."""
    if key not in value:
        raise SceneError(f"{path}.{key}" if path else key, "is required")
    return value[key]


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _float(value) -> float:
    """``float(value)``; inf for an integer too large for a float (which ``float`` refuses with OverflowError)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf


def number(
    value,
    path: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    lo: float | None = None,
    hi: float | None = None,
) -> float:
    """A finite real number (not a bool, not a string), optionally bounded."""
    if not _is_number(value):
        raise SceneError(path, "must be a number", value)
    x = _float(value)
    if not math.isfinite(x):
        raise SceneError(path, "must be finite", value)
    if positive and not x > 0:
        raise SceneError(path, "must be positive", value)
    if nonnegative and x < 0:
        raise SceneError(path, "must not be negative", value)
    if lo is not None and hi is not None and not lo <= x <= hi:
        raise SceneError(path, f"must be in [{lo:g}, {hi:g}]", value)
    return x


def integer(value, path: str, *, minimum: int = 1, maximum: int | None = None) -> int:
    """An integer (``1.5``, ``1e3``, ``true`` and ``"3"`` are refused) in [minimum, maximum]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise SceneError(path, "must be an integer", value)
    n = int(value)
    if n < minimum:
        raise SceneError(path, "must be positive" if minimum == 1 else f"must be at least {minimum}", value)
    if maximum is not None and n > maximum:
        raise SceneError(path, f"must be at most {maximum}", value)
    return n


def boolean(value, path: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise SceneError(path, "must be true or false", value)
    return bool(value)


def string(value, path: str) -> str:
    """A non-empty string."""
    if not isinstance(value, str):
        raise SceneError(path, "must be a string", value)
    if not value.strip():
        raise SceneError(path, "must not be empty", value)
    return value


def choice(value, path: str, options) -> str:
    options = tuple(options)
    if not isinstance(value, str) or value not in options:
        raise SceneError(path, "must be one of " + ", ".join(options), value)
    return value


def coordinate(value, path: str, *, what: str = "[x, y, z]") -> np.ndarray:
    """Three finite numbers, as a float (3,) array (metres, local ENU)."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise SceneError(path, f"must be a list of three numbers {what}", value)
    for v in value:
        if not _is_number(v) or not math.isfinite(_float(v)):
            raise SceneError(path, f"must be three finite numbers {what}", value)
    return np.array([float(v) for v in value])


def sized_list(value, path: str, *, limit: int | None, what: str = "list") -> list:
    """A list, refused up front when longer than ``limit``."""
    if not isinstance(value, (list, tuple)):
        raise SceneError(path, f"must be a {what}", value)
    if limit is not None and len(value) > limit:
        raise SceneError(path, f"has {len(value)} entries, more than the limit {limit}")
    return list(value)


def coordinate_list(value, path: str, *, limit: int | None) -> np.ndarray:
    """A list of coordinates, as an (n, 3) float array."""
    items = sized_list(value, path, limit=limit, what="list of [x, y, z]")
    if not items:
        return np.zeros((0, 3))
    return np.array([coordinate(v, f"{path}[{i}]") for i, v in enumerate(items)])
