"""Keep numba's on-disk cache of the kernels consistent across their source files.

numba (``cache=True``) invalidates a cached function when *its own* file
changes, not when a jitted function it calls from another file changes
(``_legs`` calls ``_kernel``, which calls ``px4``). So the cache files of
these modules are dropped together whenever any of their sources changes.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_HERE = Path(__file__).resolve().parent
_SOURCES = ("_kernel.py", "_legs.py", "px4.py")


def sync() -> None:
    """Delete the kernels' ``.nbi``/``.nbc`` files in ``__pycache__`` if their sources changed."""
    cache = _HERE / "__pycache__"
    digest = hashlib.sha256(b"".join((_HERE / name).read_bytes() for name in _SOURCES)).hexdigest()
    stamp = cache / "kernels.sha256"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    try:
        cache.mkdir(exist_ok=True)
        for name in _SOURCES:
            for f in cache.glob(f"{name[:-3]}.*.nb[ic]"):
                f.unlink(missing_ok=True)
        stamp.write_text(digest)
    except OSError:  # read-only install: numba then caches elsewhere or not at all
        pass
