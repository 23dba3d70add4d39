"""Small coverage scenes shared by the coverage tests (one box on the ground), as the ``make_scene`` fixture."""

from __future__ import annotations

import copy

from missionplan.scene import parse_scene

BOX = {
    "missionplan": 1,
    "name": "box",
    "origin": {"lat": 45.0, "lon": 9.0, "alt": 100.0},
    "start": [0.0, -6.0, 0.0],
    "ground": 0.0,
    "camera": {"hfov": 70.0, "vfov": 52.0},
    "coverage": {"distance": [2.0, 4.0], "resolution": 0.25},
    "obstacles": [{"name": "block", "box": {"min": [-2, -1, 0], "max": [2, 1, 5]}}],
    "planner": {"intermediate_points": 300, "global_intermediate_points": 200},
}


def scene(over: dict | None = None, **sections):
    """``BOX`` with top-level keys replaced (``over``) and sections merged key by key (``sections``)."""
    data = copy.deepcopy(BOX)
    data.update(copy.deepcopy(over or {}))
    for key, value in sections.items():
        data[key] = {**data.get(key, {}), **value} if isinstance(value, dict) else value
    return parse_scene(data)


import pytest  # noqa: E402


@pytest.fixture()
def make_scene():
    """:func:`scene`: the box scene with changes."""
    return scene


@pytest.fixture()
def box_mapping() -> dict:
    """The box scene as a mapping (a fresh copy)."""
    return copy.deepcopy(BOX)
