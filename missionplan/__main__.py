"""``python -m missionplan``: the command line."""

from .cli import main

main()
