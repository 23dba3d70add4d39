"""Sortie files: ``OUT-1.plan ... OUT-k.plan`` beside ``OUT.plan``, written all or none.

`write_sorties` checks every target, writes each mission to a temporary file
in the same folder, and renames them into place only when all are written;
if a rename fails, the files already renamed are removed (and the
temporaries), so a failure leaves no partial set.

Files of an earlier run with more sorties (``OUT-(k+1)``, ``OUT-(k+2)``, ...
consecutively, same suffix) would read as part of the new set: once the new
set is in place they are removed, and named in the result (the build
report's ``removed``). `remove_stale_sorties` does the same for a build that
writes one mission (k = 0).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ExportError
from ..export import write as export_write
from ..export.write import Dialect, check_output

__all__ = ["SortieFiles", "sortie_paths", "write_sorties", "remove_stale_sorties"]


@dataclass(frozen=True)
class SortieFiles:
    """What `write_sorties` did: the files written (``Written``, in sortie order) and the stale ones removed."""

    written: tuple
    removed: tuple = field(default=())


def sortie_paths(output: Path, n: int, first: int = 1) -> list[Path]:
    """``OUT-<first>.plan`` ... ``OUT-<n>.plan`` beside ``output``, same suffix."""
    output = Path(output)
    return [output.with_name(f"{output.stem}-{i}{output.suffix}") for i in range(first, n + 1)]


def remove_stale_sorties(output: Path, k: int) -> tuple:
    """Remove ``OUT-(k+1)``, ``OUT-(k+2)``, ... while they exist; the paths removed."""
    removed = []
    i = k + 1
    while True:
        (stale,) = sortie_paths(output, i, first=i)
        if not stale.is_file():
            return tuple(removed)
        try:
            stale.unlink()
        except OSError as exc:
            raise ExportError(f"output {str(stale)!r}: a sortie file of an earlier run, cannot remove it "
                              f"({exc.strerror})") from None
        removed.append(stale)
        i += 1


def write_sorties(missions, output: Path, scene, dialect: Dialect | None = None) -> SortieFiles:
    """Write each sortie's mission to ``OUT-i``: all or none; then remove stale sortie files."""
    targets = sortie_paths(output, len(missions))
    for t in targets:
        check_output(t)
    temps, renamed = [], []
    try:
        for m, t in zip(missions, targets):
            tmp = t.with_name(f".{t.stem}.{os.getpid()}.tmp{t.suffix}")
            temps.append((tmp, t, export_write.write_mission(m, tmp, scene, dialect)))
        for tmp, t, _ in temps:
            os.replace(tmp, t)
            renamed.append(t)
    except BaseException:
        for path in [tmp for tmp, _, _ in temps] + renamed:
            path.unlink(missing_ok=True)
        raise
    written = tuple(export_write.Written(t, w.items, w.warnings) for _, t, w in temps)
    return SortieFiles(written, remove_stale_sorties(output, len(missions)))
