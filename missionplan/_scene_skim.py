"""Counting a block list of points in the file's bytes (private; the scene loader's shortcut).

A scene of millions of points (``  - [x, y, z]`` lines) is refused at entry
``limit`` of its list. Composing that many entries costs about a second of
CPU; the lines themselves can be counted by one regular expression over the
bytes in a few hundredths. :func:`entries` does only that, and only where
the count is certain: from the line where the YAML parser found the list's
first ``-``, each line must be exactly ``<indent>- [n, n, ...]`` with
plain numbers-like scalars (digits, sign, dot, exponent, underscore), so it
is one complete entry and the next such line at the same indentation is the
next entry of the same block list. A comment, a blank line, a tab, a quote,
a nested collection or any other byte ends the run, and the loader then
reads on as usual. The file before the list must be ASCII (libyaml's marks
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


@lru_cache(maxsize=16)
def _lines(indent: int, count: int) -> re.Pattern:
    """``count`` consecutive entry lines ``<indent spaces>- [n, n, ...]``."""
    line = rb" {%d}- \[ *%s(?: *, *%s)* *\] *\r?\n" % (indent, _NUMBER, _NUMBER)
    return re.compile(rb"(?:%s){%d}" % (line, count))


def _run_end(mm, start: int, indent: int, count: int) -> int | None:
    """The end of ``count`` entry lines from ``start``, or None if the run is shorter."""
    pos = start
    while count:
        size = min(count, _CHUNK)
        run = _lines(indent, size).match(mm, pos)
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
        except ValueError:  # an empty file
            self._map = None
        self._ascii_to = 0  # the bytes before this offset are known to be ASCII

    def close(self) -> None:
        if self._map is not None:
            self._map.close()
        self._file.close()

    def entries(self, mark, limit: int) -> int | None:
        """The number of commas in the first ``limit`` entries of the block list whose first ``-`` is at
        ``mark``, when the file certainly holds more than ``limit`` such entry lines there; else None.

        Entries, commas + entries scalars: the caller knows how many values
        the composer would have counted before it refused.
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
        end = _run_end(mm, start, mark.column, limit)
        if end is None or _lines(mark.column, 1).match(mm, end) is None:
            return None
        return mm[start:end].count(b",")
