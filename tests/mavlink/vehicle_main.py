"""``missionplan sitl`` with the kinematic stand-in simulator (used only while ``sitl`` cannot load)."""

from __future__ import annotations

import sys

import typer

from missionplan.cli import sitl_cmd
from tests.mavlink import kinematic


def main() -> None:
    import sitl.mavlink_vehicle as mv

    original = mv.MavlinkVehicle.__init__

    def init(self, *a, **kw):
        kw["sim"] = kinematic
        kw.setdefault("params", kinematic.QuadrotorParams())
        if kw.get("params") is None:
            kw["params"] = kinematic.QuadrotorParams()
        original(self, *a, **kw)

    mv.MavlinkVehicle.__init__ = init
    app = typer.Typer()
    app.command()(sitl_cmd.sitl)
    app(sys.argv[1:])


if __name__ == "__main__":
    main()
