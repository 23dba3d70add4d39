"""Fixtures of the view tests: a small hand-made scene, plan and mission."""

from __future__ import annotations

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
    """Path of the headless browser; skips the test when it is not installed."""
    path = chromium_binary()
    if path is None:
        pytest.skip("no chromium binary on PATH (Debian: apt-get install -y chromium)")
    return path
