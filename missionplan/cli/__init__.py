"""Command line: ``missionplan build | fly | upload | sitl | show | check | coverage``.

Each command lives in its own module and registers itself on :data:`app`
when imported; the commands parse, call the library, print, and exit. The
modules load lazily (:data:`missionplan.cli.app.COMMANDS`): ``missionplan
--help`` imports none of them, ``missionplan build`` only ``build``.
"""

from __future__ import annotations

from .. import _interrupt

_interrupt.install()  # the console script imports this package first: Ctrl-C is recorded from here on

from .app import app  # noqa: E402 - after the handler, so an interrupt while it imports is recorded too

__all__ = ["app", "main"]


def main() -> None:
    """Console entry point: Ctrl-C anywhere, whatever it became, is ``interrupted`` and exit 130."""
    try:
        app()
    except SystemExit as exc:
        if _interrupt.received() and exc.code != 130:
            raise SystemExit(_interrupt.report()) from None
        if exc.code == 130:
            _interrupt.report()
        raise
    except BaseException:
        if not _interrupt.received():
            raise
        raise SystemExit(_interrupt.report()) from None
