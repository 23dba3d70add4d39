"""``python -m missionplan``: the command line."""

from ._interrupt import install, report

install()  # before anything heavy imports: an interrupt from here on is "interrupted", exit 130
try:
    from .cli import main
except KeyboardInterrupt:  # Ctrl-C while starting up: no traceback
    raise SystemExit(report()) from None

main()
