"""Progress of a long build on stderr (rich): the phase, zones done out of all, elapsed, the rest."""

from __future__ import annotations

import contextlib

__all__ = ["build_progress"]


@contextlib.contextmanager
def build_progress(console, enabled: bool):
    """Yield ``(observer, progress)`` callbacks for :func:`missionplan.planning.plan`, or ``(None, None)``.

    Shown only when ``enabled`` (stderr is a terminal and not ``--quiet``);
    it disappears when the build ends, so the report stands alone.
    """
    if not enabled:
        yield None, None
        return
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    bar = Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TextColumn("elapsed"), TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(),
                   console=console, transient=True)
    task = bar.add_task("planning", total=None)

    def observer(msg: str) -> None:
        bar.update(task, description=msg)

    def progress(phase: str, done: int, total: int) -> None:
        bar.update(task, description=phase, completed=done, total=total)

    with bar:
        yield observer, progress
