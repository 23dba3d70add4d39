"""Fixtures of the view tests: a small hand-made scene, plan and mission."""

from __future__ import annotations

import os

import pytest

from viewkit import chromium_binary, make_mission, make_plan, make_scene


@pytest.fixture(scope="session")
def small():
    """(scene, plan, mission): two pylons, twelve points, roadmaps of 60 nodes per zone."""
    scene = make_scene()
    plan = make_plan(scene)
    return scene, plan, make_mission(scene, plan)


@pytest.fixture(scope="session")
def chromium():
    """Path of the headless browser; skips the test when it is not installed, fails instead under CI.

    ``.ci/run`` sets ``MISSIONPLAN_CI=1``: there a missing browser is a
    broken CI set-up, not a reason to skip.
    """
    path = chromium_binary()
    if path is None:
        message = "no chromium binary on PATH (Debian: apt-get install -y chromium)"
        if os.environ.get("MISSIONPLAN_CI"):
            pytest.fail(f"{message}; MISSIONPLAN_CI is set, so the browser test must run")
        pytest.skip(message)
    return path
