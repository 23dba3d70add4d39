"""Shared paths and session fixtures of the test suite.

Constants
---------
ROOT, MISSIONS, SCENES, BAD_SCENES
    The repository, its shipped ``missions/`` folder, the test scenes folder
    ``tests/data/scenes/`` and its ``bad/`` subfolder (one file per broken rule).

Fixtures (session-scoped: loaded once; a ``Scene`` is frozen, do not mutate its arrays)
--------
bridge_scene
    ``missions/bridge.yaml``: the paper's six pylons, 180 points.
gas_station_scene
    ``missions/gas_station.yaml``: the paper's Fig. 1, 20 points.
tiny_scene
    ``tests/data/scenes/tiny.yaml``: one block, four points, 200 roadmap points.

Add fixtures here only when several test modules share them; keep each documented.
"""

from __future__ import annotations

import os
from pathlib import Path

# The one place MAVLINK20 is set. pymavlink's mavutil (which the tests use to
# talk to the vehicle, and mavwp imports) picks MAVLink 1 or 2 from it when it is
# first imported; the mission protocol needs MAVLink 2 (mission_type). The
# package itself encodes with pymavlink.dialects.v20 directly and never reads it.
os.environ.setdefault("MAVLINK20", "1")

import pytest

from missionplan.scene import Scene, load_scene

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "missions"
SCENES = ROOT / "tests" / "data" / "scenes"
BAD_SCENES = SCENES / "bad"


@pytest.fixture(scope="session")
def bridge_scene() -> Scene:
    """The shipped bridge scene (6 pylons, 30 points each)."""
    return load_scene(MISSIONS / "bridge.yaml")


@pytest.fixture(scope="session")
def gas_station_scene() -> Scene:
    """The shipped gas station scene (all three obstacle forms)."""
    return load_scene(MISSIONS / "gas_station.yaml")


@pytest.fixture(scope="session")
def tiny_scene() -> Scene:
    """The tiny test scene: one 2 x 2 x 3 m block, four points, small planner counts."""
    return load_scene(SCENES / "tiny.yaml")


@pytest.fixture(autouse=True)
def _no_interrupt_left_recorded():
    """A test that leaves a Ctrl-C recorded (missionplan._interrupt) fails, and the record is cleared.

    Importing the command line installs its SIGINT handler in this process;
    once it has recorded an interrupt, every later atomic write refuses with
    KeyboardInterrupt, which stops the whole pytest session (seen once in CI).
    """
    from missionplan import _interrupt

    yield
    if _interrupt._state["received"]:
        _interrupt._state.update(received=False, reported=False)
        pytest.fail("the test left a Ctrl-C recorded in missionplan._interrupt", pytrace=False)
