"""Counting a block list of points in the file's bytes (private; the scene loader's shortcut).

A scene of millions of points (``  - [x, y, z]`` lines) is refused at entry
``limit`` of its list. Composing that many entries costs about a second of
CPU; the lines themselves can be counted by one regular expression over the
bytes in a few hundredths. :func:`entries` does only that, and only where
the count is certain: from the line where the YAML parser found the list's
first ``-``, each line must be exactly ``<indent>- [n, n, ...]`` with
plain numbers-like scalars (digits, sign, dot, exponent, underscore), or
exactly ``<indent>- {position: [n, ...], name: word, yaw: n}`` (name and
yaw optional, in that order, so no key repeats), so it is one complete
entry and the next such line at the same indentation is the next entry of
the same block list. Blank lines and comment lines (printable ASCII) may
come between entries: the parser skips them. A tab, a quote, a comment
after an entry, a nested collection or any other byte ends the run, and
the loader then reads on as usual. The file before the list must be ASCII (libyaml's marks
count characters, the scan counts bytes).
"""

from __future__ import annotations

import mmap
import re
from functools import lru_cache
from pathlib import Path

__all__ = ["Skimmer"]

#: A plain scalar made only of number characters: never an indicator, never a key, always one scalar.
_NUMBER = rb"[-+]?[0-9][0-9_.eE+-]*"
_NON_ASCII = re.compile(rb"[\x80-\xff]")


#: Lines matched by one regular expression call (the engine keeps backtracking state per repeat: bounded so).
_CHUNK = 1000


#: A plain scalar that is one word: a letter or underscore first, never an indicator, a number or a key.
_WORD = rb"[A-Za-z_][A-Za-z0-9_.-]*"
_POINTS = rb"\[ *%s(?: *, *%s)* *\]" % (_NUMBER, _NUMBER)
#: The entry forms counted: a point ``[n, n, ...]``, or a point mapping with its keys in this order, each
#: at most once: ``{position: [n, ...], name: word, yaw: n}`` (name and yaw optional).
_ENTRY = {
    "list": _POINTS,
    "mapping": rb"\{ *position: +%s(?: *, *name: +%s)?(?: *, *yaw: +%s)? *\}" % (_POINTS, _WORD, _NUMBER),
}


#: A line the YAML parser skips inside a block list: blank, or a comment of printable ASCII (any indentation).
_QUIET = rb"(?: *(?:#[ -~]*)?\r?\n)"
_QUIET_LINE = re.compile(rb"^%s" % _QUIET, re.M)


@lru_cache(maxsize=16)
def _lines(indent: int, count: int, form: str = "list") -> re.Pattern:
    """``count`` entry lines ``<indent spaces>- <entry>`` of one :data:`_ENTRY` form, each after any quiet lines."""
    line = rb"%s* {%d}- %s *\r?\n" % (_QUIET, indent, _ENTRY[form])
    return re.compile(rb"(?:%s){%d}" % (line, count))


def _run_end(mm, start: int, indent: int, count: int, form: str) -> int | None:
    """The end of ``count`` entry lines from ``start``, or None if the run is shorter."""
    pos = start
    while count:
        size = min(count, _CHUNK)
        run = _lines(indent, size, form).match(mm, pos)
        if run is None:
            return None
        pos, count = run.end(), count - size
    return pos


class Skimmer:
    """The scene file's bytes, mapped once, asked about block lists of points."""

    def __init__(self, path) -> None:
        self._file = Path(path).open("rb")
        try:
            self._map = mmap.mmap(self._file.fileno(), 0, access=mmap.ACCESS_READ)
        except (ValueError, OSError):  # an empty file; a pipe (/dev/stdin, a shell's <(...)) cannot be mapped
            self._map = None
        self._ascii_to = 0  # the bytes before this offset are known to be ASCII

    def close(self) -> None:
        if self._map is not None:
            self._map.close()
        self._file.close()

    def entries(self, mark, limit: int, form: str = "list") -> tuple[int, int] | None:
        """``(values, lines)`` for the block list whose first ``-`` is at ``mark``, when the file certainly
        holds more than ``limit`` entry lines of ``form`` there (blank and comment lines between them
        allowed); else None.

        ``values`` are the nodes the composer counts in the first ``limit``
        entries: a point is its list and its numbers (commas + 2 per
        entry); a point mapping is itself, each key with its value, and the
        point's numbers (commas + colons + 3 per entry). ``lines`` is how
        many lines below ``mark`` entry ``limit`` (0-based) starts.
        """
        mm = self._map
        start = mark.index - mark.column  # the line's start, in characters
        if mm is None or start < 0 or len(mm) - start < 6 * (limit + 1):
            return None
        if start > self._ascii_to >= 0:
            if _NON_ASCII.search(mm, self._ascii_to, start):
                self._ascii_to = -1  # characters and bytes differ from here on: never again in this file
            else:
                self._ascii_to = start
        if self._ascii_to < start:
            return None
        if start and mm[start - 1:start] != b"\n":
            return None
        end = _run_end(mm, start, mark.column, limit, form)
        following = None if end is None else _lines(mark.column, 1, form).match(mm, end)
        if following is None:
            return None
        run = mm[start:end]
        quiet = b"".join(_QUIET_LINE.findall(run))  # their commas and colons are no values
        commas = run.count(b",") - quiet.count(b",")
        lines = run.count(b"\n") + mm[end:following.end()].count(b"\n") - 1
        if form == "list":
            return 2 * limit + commas, lines
        return 3 * limit + commas + run.count(b":") - quiet.count(b":"), lines
