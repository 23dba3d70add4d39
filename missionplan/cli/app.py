"""The Typer application and what every command shares: error handling, output."""

from __future__ import annotations

import contextlib
import sys

import typer
from rich.console import Console

from ..errors import MissionPlanError

__all__ = ["app", "stderr", "stdout", "fail_cleanly"]

app = typer.Typer(
    name="missionplan",
    help="Plan drone inspection missions around convex obstacles, export them for "
    "QGroundControl / PX4, and fly them in a built-in simulator.",
    no_args_is_help=True,
    pretty_exceptions_show_locals=False,
    add_completion=False,
)

stderr = Console(stderr=True, highlight=False, soft_wrap=True)
stdout = Console(highlight=False, soft_wrap=True)


@contextlib.contextmanager
def fail_cleanly():
    """Turn library errors into one line on stderr and their exit status.

    Bad input exits 2, a valid input that cannot be planned or flown exits 1.
    Only :class:`MissionPlanError` is caught: anything else is a bug and
    keeps its traceback.
    """
    try:
        yield
    except MissionPlanError as exc:
        stderr.print(f"error: {exc}", markup=False)
        raise typer.Exit(exc.exit_code) from None
    except KeyboardInterrupt:
        stderr.print("interrupted", markup=False)
        raise typer.Exit(130) from None
    except SystemError as exc:  # Ctrl-C inside a numba kernel surfaces as "returned a result with an exception set"
        if not isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
            raise
        stderr.print("interrupted", markup=False)
        raise typer.Exit(130) from None


def version_callback(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"missionplan {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=version_callback, is_eager=True, help="Print the version and exit."),
) -> None:
    """Plan drone inspection missions around convex obstacles."""


def is_tty() -> bool:
    return sys.stderr.isatty()
