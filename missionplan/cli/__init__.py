"""Command line: ``missionplan build | fly | upload | sitl | show | check``.

Each command lives in its own module and registers itself on :data:`app`;
the commands parse, call the library, print, and exit.
"""

from __future__ import annotations

import importlib

from .app import app

__all__ = ["app", "main"]

_COMMANDS = ("build", "fly", "upload", "sitl_cmd", "show", "check")
for _name in _COMMANDS:
    try:
        importlib.import_module(f"{__name__}.{_name}")
    except ModuleNotFoundError as _exc:  # a command not written yet
        if _exc.name != f"{__name__}.{_name}":
            raise


def main() -> None:
    """Console entry point."""
    app()
