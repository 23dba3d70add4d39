"""``python -m missionplan``: the command line."""

try:
    from .cli import main
except KeyboardInterrupt:  # Ctrl-C while starting up: no traceback
    raise SystemExit(130) from None

main()
