"""Ctrl-C at the command line: one ``interrupted`` line and exit 130, whatever the interrupt became.

Three things turned an interrupt into something else (issue 12, about one
build in six interrupted in its first seconds):

* ``python -m missionplan`` died from SIGINT itself (status -2, nothing
  printed) even though the interrupt was caught: CPython's ``exec()`` of a
  string (every ``@dataclass`` and ``namedtuple`` made while modules import)
  sets an "unhandled KeyboardInterrupt" flag when a KeyboardInterrupt leaves
  it, *even if it is caught later*, and ``Py_RunMain`` (``-m``, not a script)
  then kills the process with SIGINT at exit. Any later ``exec()`` of a
  string that completes clears the flag; :func:`report` runs one.
* Typer turns a KeyboardInterrupt during argument parsing or a command's
  lazy import into a silent ``Exit(130)``; numba's C import code turns one
  into ``ImportError: numba._devicearray failed to import``, and one inside a
  numba kernel surfaces as SystemError.
* An interrupt swallowed on the way could still let a build write its file.

* An interrupt in the middle of starting or stopping a process pool left
  worker processes running (254 of 300 interrupts at random moments of a
  small pool's life); they kept the command's stdout and stderr open, so
  whoever ran it waited on them after ``interrupted`` (a CI run hung 60 s).
* An interrupt inside a ``__del__`` or a weakref callback is "ignored" by
  Python with a traceback on stderr.

So :func:`install` records that SIGINT arrived (then raises
KeyboardInterrupt as Python's own handler does), the command line's
outermost layers ask :func:`received` whatever came out, and
:func:`missionplan.atomic.write_atomic` refuses to put a file in place
after one. :func:`deferred` holds an interrupt back until a critical
section (a pool's start, its stop) is over. An interrupt Python could only
ignore is ignored silently: it was recorded, so nothing is written after it.
Imports nothing (it runs before the command line is imported).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading

__all__ = ["install", "received", "report", "deferred"]

_state = {"received": False, "reported": False}


def _on_sigint(signum, frame):
    _state["received"] = True
    raise KeyboardInterrupt


@contextlib.contextmanager
def deferred():
    """Inside, a Ctrl-C is held back and raised when the block ends (main thread only; nests).

    A second Ctrl-C inside the block is raised at once. Works with or
    without :func:`install`; a SIGINT handler someone else set (or SIG_IGN)
    stays theirs. An exception already leaving the block wins.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.getsignal(signal.SIGINT)
    if old is not _on_sigint and old is not signal.default_int_handler:
        yield  # nested (ours is holding), or someone else's handler
        return
    pending = []

    def hold(signum, frame):
        if old is _on_sigint:
            _state["received"] = True
        pending.append(signum)
        if len(pending) > 1:  # a second Ctrl-C: the user insists (a stop that hangs must not trap them)
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, hold)
    try:
        yield
    except BaseException:
        signal.signal(signal.SIGINT, old)
        raise
    signal.signal(signal.SIGINT, old)
    if pending:
        raise KeyboardInterrupt


def _unraisable(hook):
    def quiet(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and _state["received"]:
            return  # ours, already recorded (nothing is written after it); Python cannot raise it here
        hook(unraisable)  # anyone else's (Python's own handler while it was in place): as Python would

    return quiet


def install() -> None:
    """Record SIGINT from now on (main thread only; a SIGINT someone ignores or handles stays theirs)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _on_sigint)
        sys.unraisablehook = _unraisable(sys.unraisablehook)


def received() -> bool:
    """A SIGINT arrived since :func:`install`."""
    return _state["received"]


def report() -> int:
    """Print ``interrupted`` (once), clear CPython's unhandled-interrupt flag, return the exit status 130."""
    if not _state["reported"]:
        _state["reported"] = True
        try:
            sys.stderr.write("interrupted\n")
            sys.stderr.flush()
        except (OSError, ValueError):  # stderr closed: the status still says it
            pass
    exec("pass")  # noqa: S102 - a completed exec() of a string resets the flag that makes `-m` die by SIGINT
    return 130
