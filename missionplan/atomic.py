"""Atomic file output: a temporary file in the same folder, then a rename."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from . import _interrupt
from .errors import ExportError

__all__ = ["write_atomic", "check_output_path"]


def check_output_path(path, what: str = "output", *, writable: bool = False) -> Path:
    """Refuse an output path whose folder is missing, that is a folder, or (``writable``) cannot be written.

    The one output-path check: the exporters, ``build`` and ``fly`` call it
    before any work. ``what`` starts the message (``"output"``, ``"--plot"``).

    Raises
    ------
    ExportError
        Naming the path and what is wrong.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ExportError(f"{what} {str(path)!r}: folder {str(folder)!r} does not exist")
    if path.is_dir():
        raise ExportError(f"{what} {str(path)!r}: is a folder")
    if writable and (not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK))):
        raise ExportError(f"{what} {str(path)!r}: not writable")
    return folder


def write_atomic(path, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` so that a failure never leaves a partial file.

    Raises
    ------
    ExportError
        The folder does not exist or cannot be written.
    """
    path = Path(path)
    folder = check_output_path(path)
    mode = "wb" if isinstance(data, bytes) else "w"
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise ExportError(f"output {str(path)!r}: cannot write ({exc.strerror})") from None
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8", "newline": ""})) as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        if _interrupt.received():  # Ctrl-C came and something swallowed it: never put a file in place after one
            raise KeyboardInterrupt
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise ExportError(f"output {str(path)!r}: cannot write ({exc.strerror})") from None
    except BaseException:  # Ctrl-C between the temporary and the rename: no temporary left behind
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
