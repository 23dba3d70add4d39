"""Command line: ``missionplan build | fly | upload | sitl | show | check | coverage``.

Each command lives in its own module and registers itself on :data:`app`
when imported; the commands parse, call the library, print, and exit. The
modules load lazily (:data:`missionplan.cli.app.COMMANDS`): ``missionplan
--help`` imports none of them, ``missionplan build`` only ``build``.
"""

from __future__ import annotations

import os

# The planner's matrix products are tiny ((n, 3) by (3, 6) and the like): OpenBLAS's worker threads bring
# nothing there and spin between calls, burning the CPU of a shared machine (build of the bridge: 1.55 ->
# 1.27 CPU s, 1.53 -> 1.41 s wall). One thread unless the user chose; numpy is not imported yet here.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .. import _interrupt  # noqa: E402 - after the thread setting, which must precede any numpy import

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
