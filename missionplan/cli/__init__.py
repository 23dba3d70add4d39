"""Command line: ``missionplan build | fly | upload | sitl | show | check | coverage``.

Each command lives in its own module and registers itself on :data:`app`
when imported; the commands parse, call the library, print, and exit. The
modules load lazily (:data:`missionplan.cli.app.COMMANDS`): ``missionplan
--help`` imports none of them, ``missionplan build`` only ``build``.
"""

from __future__ import annotations

from .app import app

__all__ = ["app", "main"]


def main() -> None:
    """Console entry point (Ctrl-C before a command's own handling: exit 130, no traceback)."""
    try:
        app()
    except KeyboardInterrupt:
        import sys

        sys.stderr.write("interrupted\n")
        raise SystemExit(130) from None
