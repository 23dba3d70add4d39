"""The scene loader's YAML reading (issue 15, D8): what a file means, and its list limit by both ways of reading.

Large lists of points are counted in the file's bytes when that count is
certain (missionplan/_scene_skim.py), else by the composer. Both must give
the same refusal at the same place; the values read must be what PyYAML's
own SafeLoader reads (with the YAML 1.2 scalars of the scene format).
Timing is in benchmarks/hostile.py.
"""

from __future__ import annotations

import math

import pytest
import yaml

from missionplan import _scene_parse, _scene_yaml
from missionplan.errors import SceneError
from missionplan.scene import load_scene
from missionplan.scene.model import LIMITS

LIMIT = 1000  # MAX_SEQUENCE in these tests


@pytest.fixture()
def small_limit(monkeypatch):
    monkeypatch.setattr(_scene_yaml, "MAX_SEQUENCE", LIMIT)


def _refusal(path, *, skim: bool) -> str:
    """read_yaml's message, with or without the byte count."""
    with pytest.MonkeyPatch.context() as mp:
        if not skim:
            mp.setattr(_scene_yaml, "Skimmer", lambda path: None)
        with pytest.raises(SceneError) as e:
            _scene_parse.read_yaml(path)
    return str(e.value)


def _points(tmp_path, n, *, row="  - [12.5, -3.25, 4e1]\n", head="missionplan: 1\nstart: [0, 0, 0]\ninspection_points:\n",
            name="s.yaml", newline="\n", at=None, insert=""):
    rows = [row] * n
    if at is not None:
        rows.insert(at, insert)
    p = tmp_path / name
    p.write_bytes((head + "".join(rows)).replace("\n", newline).encode())
    return p


def test_the_reading_limit_is_the_longest_list_a_scene_allows(tmp_path):
    """The composer's list limit is LIMITS' largest list, so a 60,000-point scene file is read (it was refused at 50,000)."""
    assert _scene_yaml.MAX_SEQUENCE == max(LIMITS[k] for k in ("obstacles", "inspection_points", "vertices",
                                                                "halfspaces"))
    data = _scene_parse.read_yaml(_points(tmp_path, 60_000))
    assert len(data["inspection_points"]) == 60_000 and data["inspection_points"][-1] == [12.5, -3.25, 40.0]


def test_the_2_5_million_point_file_shape_is_refused_in_one_line(tmp_path, small_limit):
    """The reproducer's shape, 25 times the (patched) limit: refused at entry LIMIT + 1 by both ways of reading."""
    p = _points(tmp_path, 25 * LIMIT, row="  - [12.345678, 23.456789, 4.5678]\n")
    want = f"{p}: line {LIMIT + 4}, column 5: inspection_points: a list of more than {LIMIT} entries"
    flat = _scene_yaml._Bounded._flat
    read = []

    def counting(self, event):
        read.append(1)
        return flat(self, event)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_scene_yaml._Bounded, "_flat", counting)
        assert _refusal(p, skim=True) == want
        assert not read  # counted in the bytes: no entry composed
        assert _refusal(p, skim=False) == want
        assert len(read) == LIMIT
    with pytest.raises(SceneError, match="a list of more than"):
        load_scene(p)


@pytest.mark.parametrize("case", [
    dict(),  # counted in the bytes
    dict(newline="\r\n"),
    dict(head="inspection_points:\n", row="- [1, 2, 3]\n"),  # indentation 0
    dict(head="# \u00e9t\u00e9\ninspection_points:\n"),  # not ASCII before the list: read by the composer
    dict(at=500, insert="  # a comment\n"),
    dict(at=500, insert="\n"),
    dict(at=500, insert='  - ["1", 2, 3]\n'),
    dict(at=500, insert="  - [[1], 2, 3]\n"),
    dict(at=500, insert="  - {x: 1}\n"),
    dict(at=500, insert="  - 7\n"),
    dict(at=0, insert="  - &a [1, 2, 3]\n"),
    dict(at=2, insert="  - *a\n"),  # an undefined alias: the composer's error comes first
    dict(at=900, insert="  - [1, 2, 3\n"),  # malformed
    dict(at=1200, insert="  - [1, 2, 3\n"),  # malformed after the limit: refused for its length first
    dict(at=500, insert="    - [1, 2]\n"),  # a different indentation: malformed
    dict(row="  - [1,2,3]   \n"),
    dict(row="  - [ -1_000.5 , +2e-3,3 ]\n"),
    dict(row="  - [0300, 1, 2]\n"),  # a leading zero: refused for the length first (numbers are read after)
])
def test_byte_count_and_composer_refuse_alike(tmp_path, small_limit, case):
    p = _points(tmp_path, 2 * LIMIT, **case)
    assert _refusal(p, skim=True) == _refusal(p, skim=False)


_MAPPING = "  - {position: [12.5, -3.25, 4e1], name: p}\n"


@pytest.mark.parametrize("case", [
    dict(row=_MAPPING),  # counted in the bytes
    dict(row="  - {position: [1, 2, 3]}\n"),
    dict(row="  - {position: [1, 2, 3], name: p_1.a-b, yaw: -90}\n"),
    dict(row="  - {position: [1,2,3],name: p}   \n"),
    dict(row="  - {position: [1, 2, 3], yaw: 90}\n"),
    dict(row=_MAPPING, newline="\r\n"),
    dict(row=_MAPPING, at=500, insert="  - {name: p, position: [1, 2, 3]}\n"),  # another key order: the composer
    dict(row=_MAPPING, at=500, insert="  - {position: [1, 2, 3], position: [1, 2, 3]}\n"),  # a repeated key
    dict(row=_MAPPING, at=500, insert='  - {position: [1, 2, 3], name: "p"}\n'),
    dict(row=_MAPPING, at=500, insert="  - {position: [1, 2, 3], name: 7}\n"),
    dict(row=_MAPPING, at=500, insert="  - {position: [1, 2, 3], name: p\n"),  # malformed
    dict(row=_MAPPING, at=500, insert="  - [1, 2, 3]\n"),  # the other form in the run
    dict(row=_MAPPING, at=0, insert="  - &a {position: [1, 2, 3]}\n"),
    dict(row=_MAPPING, at=500, insert="  - {position: [1, 2, 3], name: p} # a comment\n"),
    dict(row="  - {position: [1, 2, 3], name: NO}\n"),
    dict(row="  - {position:[1, 2, 3]}\n"),  # no space after the colon: not counted
])
def test_point_mappings_counted_in_the_bytes_refuse_like_the_composer(tmp_path, small_limit, case):
    """Points written as mappings (D8's other shape): the byte count and the composer give the same message."""
    p = _points(tmp_path, 2 * LIMIT, **case)
    assert _refusal(p, skim=True) == _refusal(p, skim=False)


@pytest.mark.parametrize("case", [
    dict(at=999, insert="  # just before the entry the limit refuses\n"),
    dict(at=1000, insert="  # at the entry the limit refuses\n"),
    dict(at=1001, insert="# after it, at column 0\n"),
    dict(at=500, insert="# a, comment: with, commas: and colons\n"),
    dict(at=500, insert="\n\n   \n"),
    dict(at=500, insert="  # a comment\n", newline="\r\n"),
    dict(at=500, insert="  #\ttab\n"),  # a tab: read by the composer
    dict(at=500, insert="  # \u00e9t\u00e9\n"),  # not ASCII: read by the composer
    dict(at=500, insert="  - [1, 2, 3] # after an entry\n"),
    dict(row=_MAPPING, at=500, insert="# x: 1, y: 2\n"),
])
def test_quiet_lines_between_entries_count_like_the_composer(tmp_path, small_limit, case):
    p = _points(tmp_path, 2 * LIMIT, **case)
    assert _refusal(p, skim=True) == _refusal(p, skim=False)


def test_a_comment_every_hundred_points_is_counted_without_composing(tmp_path, small_limit, monkeypatch):
    # 3 header lines, then blocks of a comment line and 100 points: entry LIMIT is block 10's first point
    rows = "".join(f"# block {k}: next, points\n" + "  - [1.5, 2.5, 3.5]\n" * 100 for k in range(25))
    p = tmp_path / "c.yaml"
    p.write_text("missionplan: 1\nstart: [0, 0, 0]\ninspection_points:\n" + rows)
    want = f"{p}: line {3 + LIMIT + LIMIT // 100 + 2}, column 5: inspection_points: a list of more than {LIMIT} entries"
    read = []
    flat = _scene_yaml._Bounded._flat
    monkeypatch.setattr(_scene_yaml._Bounded, "_flat", lambda self, event: read.append(1) or flat(self, event))
    assert _refusal(p, skim=True) == want
    assert not read
    assert _refusal(p, skim=False) == want


def test_point_mappings_are_counted_without_composing(tmp_path, small_limit, monkeypatch):
    p = _points(tmp_path, 25 * LIMIT, row=_MAPPING)
    want = f"{p}: line {LIMIT + 4}, column 5: inspection_points: a list of more than {LIMIT} entries"
    composed = []
    mapping = _scene_yaml._Bounded._mapping

    def counting(self):
        composed.append(1)
        return mapping(self)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_scene_yaml._Bounded, "_mapping", counting)
        assert _refusal(p, skim=True) == want
        assert len(composed) == 1  # the scene's own top-level mapping only
    # the value limit reached first is left to the composer, which gives its own message
    monkeypatch.setattr(_scene_yaml, "MAX_NODES", 8 * LIMIT)
    assert "more than 8000 values" in _refusal(p, skim=True) == _refusal(p, skim=False)
    monkeypatch.setattr(_scene_yaml, "MAX_NODES", 8 * LIMIT + 20)
    assert _refusal(p, skim=True) == want == _refusal(p, skim=False)


def test_exactly_at_the_limit_is_read(tmp_path, small_limit):
    data = _scene_parse.read_yaml(_points(tmp_path, LIMIT))
    assert len(data["inspection_points"]) == LIMIT


def test_the_value_count_refuses_first_when_it_is_reached_first(tmp_path, small_limit, monkeypatch):
    """Entries within the list limit would exceed MAX_NODES: the byte count leaves the refusal to the composer."""
    monkeypatch.setattr(_scene_yaml, "MAX_NODES", 3 * LIMIT)
    p = _points(tmp_path, 2 * LIMIT)
    assert "more than 3000 values" in _refusal(p, skim=True) == _refusal(p, skim=False)


def test_nested_block_lists_are_counted_too(tmp_path, small_limit):
    head = "obstacles:\n  - name: a\n    vertices:\n"
    p = _points(tmp_path, 2 * LIMIT, head=head, row="      - [1.0, 2.0, 3.0]\n")
    want = f"{p}: line {LIMIT + 4}, column 9: obstacles[0].vertices: a list of more than {LIMIT} entries"
    assert _refusal(p, skim=True) == want == _refusal(p, skim=False)


# ----------------------------------------------------------------------------
# What a file means: the same values as PyYAML's SafeLoader (YAML 1.2 scalars aside)
# ----------------------------------------------------------------------------

SAME = {
    "anchors": "a: &x [1, 2.5, {b: 3}]\nc: *x\nd: &y {p: 1, q: [1, 2]}\ne: *y\n",
    "merge": "base: &b {x: 1, y: 2}\nm:\n  <<: *b\n  y: 3\n",
    "merge list": "b1: &b1 {x: 1}\nb2: &b2 {y: 2}\nm:\n  <<: [*b1, *b2]\n  z: 3\n",
    "merge inline": "m:\n  <<: [{x: 1}, {y: 2}]\n  z: 3\n",
    "merge anchored list": "l: &l [{x: 1}, {y: 2}]\nm:\n  <<: *l\n",
    "merge chain": "b: &b {x: 1}\nc: &c {<<: *b, y: 2}\nd: {<<: *c, z: 3}\n",
    "omap": "o: !!omap [{a: 1}, {b: 2}]\np: !!pairs [{a: 1}, {a: 2}]\ns: !!set {a, b}\n",
    "tags": "a: !!str 123\nb: !!float 1\nc: !!int '42'\nd: !!bool 'true'\ne: !!null ''\nf: !!binary aGVsbG8=\n",
    "timestamps": "a: 2001-12-14\nb: [2001-12-14t21:59:43.10-05:00, 1]\n",
    "floats": "a: [.inf, -.inf, +.inf, 1:30.5, 1_000.5, 1.5e3, -0.0, 0.0, .5, 1., +1.5, 190:20:30.15]\nb: .inf\n",
    "strings": "'a': \"1\"\n\"b\": '2.5'\nc: \"true\"\nd: 'null'\ne: |\n  l1\n  l2\nf: >\n  fo\n  ld\n",
    "nulls": "a: [~, null, Null, NULL, '', \"\"]\nb:\nc: [1, ~]\n",
    "anchored scalars": "a: [&s 5, *s, 7]\nb: [1, &q {x: 1}, *q, [*q]]\n",
    "empty": "a: []\nb: {}\nc: [[], {}]\nd: [[1, 2], [], [3]]\n",
    "documents": "--- \na: [1, 2]\n...\n",
    "top list": "- 1\n- [2, 3]\n- {a: [4]}\n",
    "block lists": "a:\n  - - 1\n    - 2\n  - [3, 4]\n  - x: [5, 6]\n",
}


class _Reference(yaml.SafeLoader):
    """PyYAML's own pure-Python loader (its composer and constructor) with the scene format's YAML 1.2 resolvers."""


_Reference.yaml_implicit_resolvers = _scene_yaml.SceneLoader.yaml_implicit_resolvers


def _safe(text):
    return yaml.load(text, Loader=_Reference)  # noqa: S506 - a SafeLoader


def _same(a, b) -> bool:
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return (a == b and math.copysign(1, a) == math.copysign(1, b)) or (a != a and b != b)
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


@pytest.mark.parametrize("name", sorted(SAME))
def test_values_are_pyyamls(tmp_path, name):
    p = tmp_path / "s.yaml"
    p.write_text(SAME[name])
    assert _same(_scene_parse.read_yaml(p), _safe(SAME[name]))


@pytest.mark.parametrize("text, needle", [
    ("a: &x [*x]\n", "undefined alias"),  # a value inside itself: refused, not a recursive list
    ("a: !!int 0x1f\n", "'0x1f' is not a decimal integer"),
    ("a: [[1, 2, " + "9" * 40 + "]]\n", "an integer of 40 digits"),
    ("m:\n  <<: [1]\n", "expected a mapping for merging"),
    ("a: !custom [1]\n", "could not determine a constructor"),
    ("x:\n  - {p: 1, p: 2}\n", "duplicate key 'p'"),
    ("z: &z 1\nx: {a: 2, b: *z, a: 3}\n", "duplicate key 'a'"),
    ("? [1, 2]\n: x\n", "unhashable"),
    ("a: [1, 2\n", "malformed YAML"),
])
def test_bad_files_are_one_scene_error(tmp_path, text, needle):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    with pytest.raises(SceneError, match=needle) as e:
        _scene_parse.read_yaml(p)
    assert "\n" not in str(e.value)
