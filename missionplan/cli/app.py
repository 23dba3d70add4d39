"""The Typer application and what every command shares: error handling, output."""

from __future__ import annotations

import contextlib
import importlib
import json
import math
import sys
from typing import NamedTuple

import typer
from rich.console import Console
from typer._click import exceptions as click_errors  # typer 0.2x vendors click: its exceptions live here

from ..errors import MissionPlanError
from .. import __version__, _interrupt

__all__ = ["app", "stderr", "stdout", "fail_cleanly", "json_text", "COMMANDS", "Command"]


class Command(NamedTuple):
    """A command as ``missionplan --help`` lists it: its module, the first paragraph of its help, its panel."""

    module: str
    summary: str
    panel: str | None = None


#: Every command, in the order ``--help`` lists them. A command's module (and the stacks it imports: scipy,
#: the planner, plotly, MAVSDK...) loads only when that command runs, so ``--help`` imports none of them;
#: tests/test_cli_lazy.py checks each summary against its command's docstring.
COMMANDS = {
    "build": Command("build", "Plan the inspection tour of SCENE and write it as a mission."),
    "check": Command("check", "Check every leg's clearance, the fence, altitude, item count, flight time and "
                              "landing of MISSION."),
    "coverage": Command("coverage", "Measure how much of the scene's coverable surface the camera stops of "
                                    "MISSION photograph."),
    "fly": Command("fly", "Fly MISSION and report its flight time (the paper's cost c), distance and clearance."),
    "show": Command("show", "Draw the scene, its roadmap and its tour: an interactive HTML page or a PNG.",
                    "Inspect"),
    "sitl": Command("sitl_cmd", "Run the built-in SITL quadrotor as a MAVLink vehicle until interrupted."),
    "upload": Command("upload", "Upload MISSION to a MAVLink vehicle through MAVSDK, download it back and compare "
                                "item by item."),
}


def _load_command(name: str):
    """Import the module of command ``name`` (it registers itself on :data:`app`) and build its click command."""
    importlib.import_module(f"{__package__}.{COMMANDS[name].module}")
    for info in app.registered_commands:
        if (info.name or typer.main.get_command_name(info.callback.__name__)) == name:
            return typer.main.get_command_from_info(info, pretty_exceptions_short=app.pretty_exceptions_short,
                                                    rich_markup_mode=app.rich_markup_mode)
    raise LookupError(f"module {COMMANDS[name].module} registers no command {name!r}")


class _OneLineErrors(typer.core.TyperGroup):
    """Usage errors (a bad option value, a missing file) as one ``error:`` line, exit 2; commands loaded lazily.

    Click draws a usage box for usage errors; every other error of ours is
    one line, so these are too. The commands of :data:`COMMANDS` are listed
    by their summaries and imported only when one of them runs.
    """

    _listing = False

    def list_commands(self, ctx):
        return list(COMMANDS) + [n for n in self.commands if n not in COMMANDS]

    def get_command(self, ctx, cmd_name):
        cmd = self.commands.get(cmd_name)
        if cmd is not None or cmd_name not in COMMANDS:
            return cmd
        entry = COMMANDS[cmd_name]
        if self._listing:  # the help page needs only the name, the summary and the panel
            return typer.core.TyperCommand(cmd_name, help=entry.summary, rich_help_panel=entry.panel)
        self.commands[cmd_name] = cmd = _load_command(cmd_name)
        return cmd

    def format_help(self, ctx, formatter):
        self._listing = True
        try:
            return super().format_help(ctx, formatter)
        finally:
            self._listing = False

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            rv = self._one_line(args, prog_name, complete_var, **extra)
        except SystemExit:
            raise
        except BaseException:
            if _interrupt.received():  # an interrupt, whatever it became (ImportError inside numba's import...)
                sys.exit(_interrupt.report())
            raise
        if rv == 130 or _interrupt.received():  # typer's silent Exit(130) for an interrupt while parsing
            sys.exit(_interrupt.report())
        sys.exit(rv if isinstance(rv, int) else 0)

    def _one_line(self, args, prog_name, complete_var, **extra):
        """Click's main without its standalone error handling: usage errors as one line."""
        try:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click_errors.NoArgsIsHelpError as exc:
            typer.echo(exc.ctx.get_help() if exc.ctx is not None else str(exc))
            sys.exit(0)
        except click_errors.ClickException as exc:
            print(f"error: {exc.format_message()}", file=sys.stderr)
            sys.exit(exc.exit_code)
        except typer.Abort:
            print("aborted", file=sys.stderr)
            sys.exit(1)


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
        raise typer.Exit(_interrupt.report()) from None
    except SystemError as exc:  # Ctrl-C inside a numba kernel surfaces as "returned a result with an exception set"
        if not isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt) and not _interrupt.received():
            raise
        raise typer.Exit(_interrupt.report()) from None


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
