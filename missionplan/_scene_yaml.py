"""The scene file's YAML loader (private; :func:`missionplan._scene_parse.read_yaml` uses it).

libyaml's event parser (C) under our own composer, which counts while it
reads and refuses what no scene needs (too deep, too long, too many values,
aliases counted at their expanded size, absurd integers) before anything is
built. Untagged, unanchored collections and plain scalars are built into
Python values by the composer itself, with no node and no mark kept per
value (a node per value cost about 300 bytes and 4 microseconds); a list of
plain scalars (a point) is kept as its texts until the whole file has been
composed, so a file refused for its size never reads its numbers. A block
list of point lines is counted in the file's bytes first
(:mod:`missionplan._scene_skim`) where that count is certain: the 50 MB
reproducer is refused at entry :data:`MAX_SEQUENCE` without composing it
(figures in ``benchmarks/hostile.py``). Anchored, aliased and tagged nodes,
merge keys and unusual scalars (timestamps, ``.inf``, base 60) are left as
nodes for PyYAML's SafeConstructor, so what a file means is what PyYAML
reads (tests/test_scene_yaml.py), except that a value inside its own
anchor is refused as an undefined alias.
"""

from __future__ import annotations

import re

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.error import Mark
from yaml.events import AliasEvent, MappingEndEvent, MappingStartEvent, ScalarEvent, SequenceEndEvent, SequenceStartEvent
from yaml.nodes import CollectionNode, MappingNode, Node, ScalarNode, SequenceNode
from yaml.resolver import Resolver

from ._scene_skim import Skimmer

try:
    from yaml._yaml import CParser as _FastParser  # libyaml's event parser; the composer stays ours (it counts)
except ImportError:  # pragma: no cover - PyYAML without libyaml
    _FastParser = None

__all__ = ["SceneLoader", "Refused", "MAX_DEPTH", "MAX_SEQUENCE", "MAX_NODES", "MAX_DIGITS"]

#: Deepest nesting of YAML collections read (a scene needs 5).
MAX_DEPTH = 32
#: Most entries of any one YAML list, checked while reading: the longest list ``scene.LIMITS`` allows
#: (inspection points; tests/test_scene_yaml.py checks that the two agree).
MAX_SEQUENCE = 200_000
#: Most YAML nodes read, aliases counted at the size they expand to (refuses alias bombs while reading).
MAX_NODES = 2_000_000
#: Most digits of an integer (a longer one is refused while reading).
MAX_DIGITS = 30

_HERE = object()  # compose_node's index when the caller keeps the path itself
_VALUE = "tag:missionplan,2026:value"
_PACKED = "tag:missionplan,2026:packed-sequence"
_LEADING_ZERO = "tag:missionplan,2026:leading-zero"
_STR, _INT, _FLOAT = "tag:yaml.org,2002:str", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_BOOL, _NULL, _MERGE = "tag:yaml.org,2002:bool", "tag:yaml.org,2002:null", "tag:yaml.org,2002:merge"
_SEQ, _MAP = "tag:yaml.org,2002:seq", "tag:yaml.org,2002:map"
_NONSPECIFIC = (None, "!")
_CONTAINERS = (list, dict)  # and _Lazy, added below


class Refused(Exception):
    """A limit or rule of the loader; the message names line, column and path."""


class _Value(Node):
    """A value the composer built itself; the constructor returns it as it is."""

    def __init__(self, value, mark):
        super().__init__(_VALUE, value, mark, mark)

    @property
    def id(self) -> str:  # what PyYAML's messages call a node
        value = self.value
        return "mapping" if isinstance(value, dict) else "sequence" if isinstance(value, (list, _Lazy)) else "scalar"


class _Packed(CollectionNode):
    """A sequence whose entries are built values and nodes, mixed (a node where an entry needs the constructor)."""

    id = "sequence"


class _Lazy(list):
    """A list of plain scalars, kept as their text until the whole file has been composed.

    Reading a point's numbers costs as much as composing it; a file refused
    for its size never pays it. ``mark`` is where the list starts (the place
    a bad number in it is reported). A list subclass without ``__init__``:
    made at C speed, one per point.
    """

    __slots__ = ("mark",)


_CONTAINERS += (_Lazy,)


def _as_node(item, mark=None, levels: int = 2) -> Node:
    """``item`` (a built value, a :class:`_Value` or :class:`_Packed`) as PyYAML's nodes ``levels`` levels down.

    Merge keys and tagged collections (``!!omap``, ``!!set``) need real
    mapping and sequence nodes, and sequences of mapping nodes; deeper
    entries may stay built values.
    """
    if isinstance(item, _Value):
        item, mark = item.value, item.start_mark
    if isinstance(item, _Packed):
        return SequenceNode(_SEQ, [_as_node(v, item.start_mark, levels - 1) for v in item.value],
                            item.start_mark, item.end_mark, item.flow_style)
    if isinstance(item, Node) or levels <= 0 or type(item) is _Lazy:
        return item if isinstance(item, Node) else _Value(item, mark)
    if isinstance(item, dict):
        return MappingNode(_MAP, [(_Value(k, mark), _as_node(v, mark, levels - 1)) for k, v in item.items()], mark, mark)
    if isinstance(item, list):
        return SequenceNode(_SEQ, [_as_node(v, mark, levels - 1) for v in item], mark, mark)
    return _Value(item, mark)


def _step(s) -> str:
    if isinstance(s, int):
        return f"[{s}]"
    if isinstance(s, ScalarNode):
        return f".{s.value}"
    return s if isinstance(s, str) else ""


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

    _rules: dict = {}  # first character -> [(tag, regex)], filled below from the implicit resolvers

    def _reset(self, path) -> None:
        self._skimmer = Skimmer(path) if path is not None else None
        self._depth = 0
        self._nodes = 0
        self._weights: dict = {}
        self._path: list = []

    def _refuse(self, what: str, mark) -> None:
        at = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        where = "".join(_step(s) for s in self._path).lstrip(".")
        raise Refused(f"{at}{where}: {what}" if where else f"{at}{what}")

    def _enter(self, event) -> None:
        """Count one more node at one level deeper (a built value; :meth:`compose_node` counts the others)."""
        self._nodes += 1
        if self._nodes > MAX_NODES:
            self._refuse(f"more than {MAX_NODES} values (aliases counted expanded)", event.start_mark)
        if self._depth + 1 > MAX_DEPTH:
            self._refuse(f"nested more than {MAX_DEPTH} levels deep", event.start_mark)

    def compose_node(self, parent, index):
        own = index is not _HERE  # from PyYAML's composer (tagged collections): the step is ours to keep
        if own:
            self._path.append(index)
        self._depth += 1
        event = self.peek_event()
        if self._depth > MAX_DEPTH:
            self._refuse(f"nested more than {MAX_DEPTH} levels deep", event.start_mark)
        if own and isinstance(index, int) and index >= MAX_SEQUENCE:
            self._path.pop()
            self._refuse(f"a list of more than {MAX_SEQUENCE} entries", event.start_mark)
        before = self._nodes
        alias = isinstance(event, AliasEvent)
        self._nodes += self._weights.get(event.anchor, 1) if alias else 1
        if self._nodes > MAX_NODES:
            self._refuse(f"more than {MAX_NODES} values (aliases counted expanded)", event.start_mark)
        node = super().compose_node(parent, None)
        if not alias and event.anchor is not None:
            self._weights[event.anchor] = self._nodes - before
        self._depth -= 1
        if own:
            self._path.pop()
        return node

    def compose_sequence_node(self, anchor):
        return self._collection(anchor, False)

    def compose_mapping_node(self, anchor):
        return self._collection(anchor, True)

    def _collection(self, anchor, mapping: bool):
        event = self.peek_event()
        value = self._mapping() if mapping else self._sequence(self.get_event())
        if event.tag in _NONSPECIFIC:
            node = value if isinstance(value, Node) else _Value(value, event.start_mark)
        else:  # !!omap, !!set, ...: PyYAML's constructors want their nodes
            node = _as_node(value, event.start_mark)
            node.tag = event.tag
        if anchor is not None:  # registered once built: an alias inside its own anchor is "undefined"
            self.anchors[anchor] = node
        return node

    def _child(self, event):
        """The next node: a built value for an untagged, unanchored collection, else PyYAML's node."""
        if type(event) is AliasEvent or event.anchor is not None or event.tag not in _NONSPECIFIC:
            return self.compose_node(None, _HERE)
        self._enter(event)
        self._depth += 1
        value = self._sequence(self.get_event()) if type(event) is SequenceStartEvent else self._mapping()
        self._depth -= 1
        return value

    def _sequence(self, start, items: list | None = None):
        """The sequence after ``start`` (its first ``items`` read): a list, or :class:`_Packed` if an entry is a node.

        The hot loop of a large scene. Entries that are lists of plain scalars
        (points) are read by :meth:`_flat`; a run of scalar entries is counted
        when it ends (a list holds at most :data:`MAX_SEQUENCE`), other
        entries count themselves.
        """
        peek, get, path, scalar, flat = self.peek_event, self.get_event, self._path, self._scalar, self._flat
        if items is None and self._skimmer is not None and not start.flow_style:
            self._skim(start)
        items = [] if items is None else items
        append = items.append
        mixed = any(isinstance(v, Node) for v in items)
        index = len(items)
        scalars = 0
        path.append(index)
        while True:
            event = peek()
            cls = type(event)
            if cls is SequenceEndEvent:
                break
            if index >= MAX_SEQUENCE:
                path.pop()
                self._refuse(f"a list of more than {MAX_SEQUENCE} entries", event.start_mark)
            path[-1] = index
            if cls is ScalarEvent and event.anchor is None:
                if not scalars:
                    self._enter(event)  # counts the first, checks the depth
                scalars += 1
                get()
                value = scalar(event)
            else:
                if scalars:
                    self._nodes += scalars - 1
                    scalars = 0
                value = flat(event) if cls is SequenceStartEvent else self._child(event)
            if not mixed and isinstance(value, Node):
                mixed = True
            append(value)
            index += 1
        self._nodes += scalars - (scalars > 0)
        if self._nodes > MAX_NODES:
            self._refuse(f"more than {MAX_NODES} values (aliases counted expanded)", event.start_mark)
        end = get()
        path.pop()
        return _Packed(_PACKED, items, start.start_mark, end.end_mark, start.flow_style) if mixed else items

    def _skim(self, start) -> None:
        """Refuse a block list of more than :data:`MAX_SEQUENCE` point lines counted in the file's bytes.

        Only where the composer would certainly refuse it with the same
        message at the same place (:mod:`missionplan._scene_skim`): every line an
        entry, the values they hold within :data:`MAX_NODES`, the depth within
        :data:`MAX_DEPTH`.
        """
        first = self.peek_event()
        form = {SequenceStartEvent: "list", MappingStartEvent: "mapping"}.get(type(first))
        if (form is None or first.anchor is not None or first.tag not in _NONSPECIFIC
                or self._depth + (2 if form == "list" else 3) > MAX_DEPTH):
            return
        counted = self._skimmer.entries(start.start_mark, MAX_SEQUENCE, form)
        if counted is None or self._nodes + counted[0] > MAX_NODES:
            return
        m = start.start_mark
        self._refuse(f"a list of more than {MAX_SEQUENCE} entries",
                     Mark(m.name, -1, m.line + counted[1], m.column + 2, None, None))

    def close(self) -> None:
        if self._skimmer is not None:
            self._skimmer.close()

    def _flat(self, event):
        """An entry that is a sequence: plain scalars kept as text (:class:`_Lazy`), anything else by :meth:`_sequence`."""
        if event.anchor is not None or event.tag not in _NONSPECIFIC or self._depth + 2 > MAX_DEPTH:
            return self._child(event)
        start = self.get_event()
        peek, get = self.peek_event, self.get_event
        texts = _Lazy()
        texts.mark = start.start_mark
        append = texts.append
        room = MAX_SEQUENCE
        while True:
            event = peek()
            cls = type(event)
            if cls is ScalarEvent and event.implicit[0] and event.anchor is None and room:  # plain (tag none or !)
                get()
                append(event.value)
                room -= 1
            elif cls is SequenceEndEvent:
                get()
                self._nodes += 1 + len(texts)
                if self._nodes > MAX_NODES:
                    self._refuse(f"more than {MAX_NODES} values (aliases counted expanded)", event.start_mark)
                return texts
            else:  # not a plain scalar, or too long: read as it comes from here on
                self._enter(start)
                self._nodes += len(texts)
                self._depth += 1
                value = self._sequence(start, [self._plain(t, start.start_mark) for t in texts])
                self._depth -= 1
                return value

    def _mapping(self):
        """The mapping starting at the next event: a dict, or a MappingNode if a key or value is a node."""
        start = self.get_event()
        peek, path = self.peek_event, self._path
        entries: list = []  # (key, its mark, value, its mark)
        first: dict = {}  # key -> the mark where it was first given
        mixed = False
        path.append("")
        while type(event := peek()) is not MappingEndEvent:
            path[-1] = ""
            kmark = event.start_mark
            key = self._entry(event)
            event = peek()
            if isinstance(key, Node):
                path[-1] = _step(key)
                value = self.compose_node(None, _HERE) if key.tag == _MERGE else self._entry(event)
            else:
                path[-1] = "." + key if type(key) is str else f".{key}"
                value = self._entry(event)
            entries.append((key, kmark, value, event.start_mark))
            mixed = mixed or isinstance(key, (Node, list, dict)) or isinstance(value, Node)
            if not mixed:
                if key in first:
                    _duplicate(key, kmark, first[key])
                first[key] = kmark
        end = self.get_event()
        path.pop()
        if not mixed:
            return {k: v for k, _, v, _ in entries}
        pairs = [(k if isinstance(k, Node) else _Value(k, km), v if isinstance(v, Node) else _Value(v, vm))
                 for k, km, v, vm in entries]
        return MappingNode(_MAP, pairs, start.start_mark, end.end_mark, start.flow_style)

    def _entry(self, event):
        """A key or value of a mapping: a plain scalar's value read here, anything else by :meth:`_child`."""
        if type(event) is ScalarEvent and event.anchor is None:
            self._enter(event)
            self.get_event()
            return self._scalar(event)
        return self._child(event)

    def _scalar(self, event):
        """The value of an unanchored scalar (already taken from the stream), or its node for the constructor."""
        tag = event.tag
        if tag is None or tag == "!":
            if event.implicit[0]:
                return self._plain(event.value, event.start_mark, event)
            return event.value  # quoted or literal: a string
        return self._typed(tag, event.value, event.start_mark, event)

    def _plain(self, text: str, mark, event=None):
        """A plain scalar's value, as the YAML 1.2 rules above resolve it (or its node for the constructor)."""
        for rule, rx in self._rules.get(text[:1], ()):
            if rx.match(text):
                return self._typed(rule, text, mark, event)
        return text

    def _typed(self, tag: str, text: str, mark, event=None):
        if tag == _STR:
            return text
        if tag == _FLOAT:
            try:
                return float(text.replace("_", ""))
            except ValueError:  # .inf, .nan, base 60: SafeConstructor's reading
                pass
        elif tag == _INT:
            return self._integer(text, mark)
        elif tag == _NULL:
            return None
        elif tag == _BOOL:
            return text in ("true", "True", "TRUE")
        node = ScalarNode(tag, text, mark, event.end_mark if event is not None else mark,
                          style=event.style if event is not None else None)
        if tag == _LEADING_ZERO:
            self.construct_leading_zero(node)
        return node

    def _finish(self, value):
        """``value`` with every :class:`_Lazy` list read (in place); a node in one is constructed."""
        if type(value) is _Lazy:
            out = [self._plain(t, value.mark) for t in value]
            return [self.construct_object(v, deep=True) if isinstance(v, Node) else v for v in out]
        if type(value) is list:
            for i, v in enumerate(value):
                if type(v) in _CONTAINERS:
                    value[i] = self._finish(v)
        elif type(value) is dict:
            for k, v in value.items():
                if type(v) in _CONTAINERS:
                    value[k] = self._finish(v)
        return value

    def _integer(self, text: str, mark) -> int:
        digits = text.lstrip("+-").replace("_", "")
        if len(digits) > MAX_DIGITS:
            self._refuse(f"an integer of {len(digits)} digits (at most {MAX_DIGITS})", mark)
        try:
            return int(text.replace("_", ""))
        except ValueError:  # !!int 0x1f: only decimal integers
            self._refuse(f"{text!r} is not a decimal integer", mark)

    def construct_yaml_int(self, node):
        return self._integer(node.value, node.start_mark)

    def construct_leading_zero(self, node):
        self._refuse(f"{node.value!r}: an integer with a leading zero is ambiguous (YAML 1.1 reads it as octal); "
                     f"write {node.value.lstrip('+-').lstrip('0') or '0'}", node.start_mark)

    def construct_value(self, node):
        return self._finish(node.value)

    def construct_packed(self, node):
        data: list = []
        yield data
        data.extend(self._finish(v) if not isinstance(v, Node) else self.construct_object(v) for v in node.value)

    def flatten_mapping(self, node):
        node.value = [(k, _as_node(v) if k.tag == _MERGE else v) for k, v in node.value]
        super().flatten_mapping(node)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == _MERGE:
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    continue  # the base class reports unhashable keys
                if key in seen:
                    _duplicate(key, key_node.start_mark, seen[key])
                seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


def _duplicate(key, mark, first) -> None:
    raise Refused(f"line {mark.line + 1}, column {mark.column + 1}: duplicate key {key!r} "
                  f"(first given on line {first.line + 1})")


if _FastParser is not None:
    class SceneLoader(_Bounded, Composer, _FastParser, SafeConstructor, Resolver):
        """libyaml's parser (events in C) under our counting, value-building composer."""

        def __init__(self, stream, path=None):
            _FastParser.__init__(self, stream)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            self._reset(path)
else:  # pragma: no cover - PyYAML built without libyaml
    class SceneLoader(_Bounded, yaml.SafeLoader):
        def __init__(self, stream, path=None):
            super().__init__(stream)
            self._reset(path)


# YAML 1.2 core schema for booleans and integers: drop YAML 1.1's yes/no/on/off, octal and base-60 forms.
SceneLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in rules if tag not in (_BOOL, _INT)]
    for first, rules in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
SceneLoader.add_implicit_resolver(_BOOL, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
SceneLoader.add_implicit_resolver(_LEADING_ZERO, re.compile(r"^[-+]?0[0-9_]+$"), list("-+0"))
SceneLoader.add_implicit_resolver(_INT, re.compile(r"^[-+]?(?:0|[1-9][0-9_]*)$"), list("-+0123456789"))
SceneLoader.add_implicit_resolver(_FLOAT, re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
                                  list("-+0123456789"))
SceneLoader._rules = {first: rules + SceneLoader.yaml_implicit_resolvers.get(None, [])
                      for first, rules in SceneLoader.yaml_implicit_resolvers.items() if first is not None}
SceneLoader.add_constructor(_INT, SceneLoader.construct_yaml_int)
SceneLoader.add_constructor(_LEADING_ZERO, SceneLoader.construct_leading_zero)
SceneLoader.add_constructor(_VALUE, SceneLoader.construct_value)
SceneLoader.add_constructor(_PACKED, SceneLoader.construct_packed)
