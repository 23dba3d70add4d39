"""Surface samples: areas add up to the faces, ground and contact faces are not targets."""

from __future__ import annotations

import numpy as np
import pytest

from missionplan.coverage.surfaces import sample_surfaces


def test_box_faces_add_up_and_the_ground_face_is_left_out(make_scene):
    """A 4 x 2 x 5 box on the ground: five faces, 68 m^2; per side the exact face area; unit outward normals."""
    s = make_scene()
    smp = sample_surfaces(s, s.coverage)
    per = {lab: smp.area[smp.surface == k].sum() for k, lab in enumerate(smp.labels)}
    assert per == pytest.approx({"block:east": 10.0, "block:west": 10.0, "block:north": 20.0,
                                 "block:south": 20.0, "block:top": 8.0})
    assert len(smp) >= 68 / 0.25**2
    assert np.allclose(np.linalg.norm(smp.normals, axis=1), 1.0)
    # Each sample lies on the box surface, on the face its normal says.
    lo, hi = np.array([-2.0, -1.0, 0.0]), np.array([2.0, 1.0, 5.0])
    on = np.where(smp.normals > 0.5, np.abs(smp.points - hi), np.where(smp.normals < -0.5, np.abs(smp.points - lo), 0))
    assert on.max() < 1e-9


def test_slanted_faces_of_a_hull(make_scene):
    """A square pyramid from its vertices: 4 slanted triangles sampled, their area the closed form."""
    pyramid = [[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0], [2, 2, 3]]
    s = make_scene(obstacles=[{"name": "pyr", "vertices": pyramid}])
    smp = sample_surfaces(s, s.coverage)
    slant = np.sqrt(3.0**2 + 2.0**2)
    assert smp.total_area == pytest.approx(4 * 0.5 * 4 * slant)
    assert set(smp.labels) == {"pyr:east", "pyr:west", "pyr:north", "pyr:south"}  # each slant leans more sideways than up


def test_contact_with_another_obstacle_is_not_a_target(make_scene):
    """A post standing under a slab: the slab's underside loses the post's footprint, the post its top."""
    obstacles = [{"name": "slab", "box": {"min": [0, 0, 3], "max": [4, 4, 3.5]}},
                 {"name": "post", "box": {"min": [1, 1, 0], "max": [2, 2, 3]}}]
    s = make_scene(obstacles=obstacles, coverage={"resolution": 0.1})
    smp = sample_surfaces(s, s.coverage)
    per = {lab: smp.area[smp.surface == k].sum() for k, lab in enumerate(smp.labels)}
    assert "post:top" not in per
    assert per["slab:bottom"] == pytest.approx(16.0 - 1.0, abs=0.2)
