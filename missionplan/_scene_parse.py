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
import re
from pathlib import Path

import numpy as np
import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.resolver import Resolver

try:
    from yaml._yaml import CParser as _FastParser  # libyaml's event parser; the composer stays ours (it counts)
except ImportError:  # pragma: no cover - PyYAML without libyaml
    _FastParser = None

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
#: Deepest nesting of YAML collections read (a scene needs 5).
MAX_DEPTH = 32
#: Most entries of any one YAML list, checked while reading (the largest list limit, inspection points).
MAX_SEQUENCE = 50_000
#: Most YAML nodes read, aliases counted at the size they expand to (refuses alias bombs while reading).
MAX_NODES = 2_000_000
#: Most digits of an integer (a longer one is refused while reading).
MAX_DIGITS = 30

_MISSING = object()


# ----------------------------------------------------------------------------
# YAML
# ----------------------------------------------------------------------------


class _Bounded:
    """Mixin of the scene loader: refuses duplicate keys, reads scalars as YAML 1.2 does, and bounds what it reads.

    PyYAML follows YAML 1.1, where a float needs a dot (``1e3`` is a string),
    ``yes``/``no``/``on``/``off`` are booleans and ``0300`` is octal 192.
    Scene files use the YAML 1.2 reading: ``5e-1`` is 0.5, only
    ``true``/``false`` are booleans (``name: NO`` is the string "NO"), and an
    integer with a leading zero is refused as ambiguous. While composing,
    nesting deeper than :data:`MAX_DEPTH`, a list longer than
    :data:`MAX_SEQUENCE`, more than :data:`MAX_NODES` nodes (an alias counts
    as the whole value it repeats) and integers of more than
    :data:`MAX_DIGITS` digits are refused before anything is built.
    """

    def _reset(self) -> None:
        self._depth = 0
        self._nodes = 0
        self._weights: dict = {}
        self._path: list = []

    def _refuse(self, what: str, mark) -> None:
        at = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        where = "".join(self._path).lstrip(".")
        raise _Refused(f"{at}{where}: {what}" if where else f"{at}{what}")

    def compose_node(self, parent, index):
        step = f"[{index}]" if isinstance(index, int) else (f".{index.value}" if isinstance(index, yaml.ScalarNode)
                                                            else "")
        self._path.append(step)
        self._depth += 1
        event = self.peek_event()
        if self._depth > MAX_DEPTH:
            self._refuse(f"nested more than {MAX_DEPTH} levels deep", event.start_mark)
        if isinstance(index, int) and index >= MAX_SEQUENCE:
            self._path.pop()
            self._refuse(f"a list of more than {MAX_SEQUENCE} entries", event.start_mark)
        before = self._nodes
        self._nodes += self._weights.get(event.anchor, 1) if isinstance(event, yaml.AliasEvent) else 1
        if self._nodes > MAX_NODES:
            self._refuse(f"more than {MAX_NODES} values (aliases counted expanded)", event.start_mark)
        node = super().compose_node(parent, index)
        if not isinstance(event, yaml.AliasEvent) and event.anchor is not None:
            self._weights[event.anchor] = self._nodes - before
        self._depth -= 1
        self._path.pop()
        return node

    def construct_yaml_int(self, node):
        digits = node.value.lstrip("+-").replace("_", "")
        if len(digits) > MAX_DIGITS:
            self._path = []
            self._refuse(f"an integer of {len(digits)} digits (at most {MAX_DIGITS})", node.start_mark)
        return int(node.value.replace("_", ""))

    def construct_leading_zero(self, node):
        self._path = []
        self._refuse(f"{node.value!r}: an integer with a leading zero is ambiguous (YAML 1.1 reads it as octal); "
                     f"write {node.value.lstrip('+-').lstrip('0') or '0'}", node.start_mark)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    continue  # the base class reports unhashable keys
                if key in seen:
                    mark = key_node.start_mark
                    first = seen[key]
                    raise _DuplicateKey(
                        f"line {mark.line + 1}, column {mark.column + 1}: duplicate key {key!r} "
                        f"(first given on line {first.line + 1})"
                    )
                seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


if _FastParser is not None:
    class _SceneLoader(_Bounded, Composer, _FastParser, SafeConstructor, Resolver):
        """libyaml's parser (events in C, about ten times PyYAML's) under our counting composer."""

        def __init__(self, stream):
            _FastParser.__init__(self, stream)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            self._reset()
else:  # pragma: no cover - PyYAML built without libyaml
    class _SceneLoader(_Bounded, yaml.SafeLoader):
        def __init__(self, stream):
            super().__init__(stream)
            self._reset()


class _DuplicateKey(Exception):
    pass


class _Refused(Exception):
    pass


_LEADING_ZERO = "tag:missionplan,2026:leading-zero"
# YAML 1.2 core schema for booleans and integers: drop YAML 1.1's yes/no/on/off, octal and base-60 forms.
_SceneLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in rules if tag not in ("tag:yaml.org,2002:bool", "tag:yaml.org,2002:int")]
    for first, rules in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_SceneLoader.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                   list("tTfF"))
_SceneLoader.add_implicit_resolver(_LEADING_ZERO, re.compile(r"^[-+]?0[0-9_]+$"), list("-+0"))
_SceneLoader.add_implicit_resolver("tag:yaml.org,2002:int", re.compile(r"^[-+]?(?:0|[1-9][0-9_]*)$"),
                                   list("-+0123456789"))
_SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)
_SceneLoader.add_constructor("tag:yaml.org,2002:int", _SceneLoader.construct_yaml_int)
_SceneLoader.add_constructor(_LEADING_ZERO, _SceneLoader.construct_leading_zero)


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
            return yaml.load(fh, Loader=_SceneLoader)  # noqa: S506 - a SafeLoader subclass
    except UnicodeDecodeError:
        try:
            p.read_bytes().decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise SceneError(where, f"is not UTF-8 text (byte {exc.start})") from None
        raise SceneError(where, "is not UTF-8 text") from None
    except (_DuplicateKey, _Refused) as exc:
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
