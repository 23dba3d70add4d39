"""The Typer application and what every command shares: error handling, output."""

from __future__ import annotations

import contextlib
import json
import math
import sys

import typer
from rich.console import Console
from typer._click import exceptions as click_errors  # typer 0.2x vendors click: its exceptions live here

from ..errors import MissionPlanError
from .. import __version__

__all__ = ["app", "stderr", "stdout", "fail_cleanly", "json_text"]


class _OneLineErrors(typer.core.TyperGroup):
    """Usage errors (a bad option value, a missing file) as one ``error:`` line, exit 2.

    Click draws a usage box for them; every other error of ours is one line,
    so these are too.
    """

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click_errors.NoArgsIsHelpError as exc:
            typer.echo(exc.ctx.get_help() if exc.ctx is not None else str(exc))
            sys.exit(0)
        except click_errors.ClickException as exc:
            print(f"error: {exc.format_message()}", file=sys.stderr)
            sys.exit(exc.exit_code)
        except typer.Abort:
            print("aborted", file=sys.stderr)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)


app = typer.Typer(
    cls=_OneLineErrors,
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


def _finite(obj):
    """``obj`` with every non-finite float replaced by None (JSON has no Infinity or NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def json_text(obj, **kw) -> str:
    """Strict JSON of ``obj`` (``--json`` output): inf and nan become null."""
    return json.dumps(_finite(obj), allow_nan=False, **kw)


def version_callback(value: bool) -> None:
    if value:

        typer.echo(f"missionplan {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=version_callback, is_eager=True, help="Print the version and exit."),
) -> None:
    """Plan drone inspection missions around convex obstacles."""


def is_tty() -> bool:
    return sys.stderr.isatty()
