"""The PNG figure: the requested size, obstacles and tour actually drawn, same bytes each time."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from missionplan.errors import ExportError
from missionplan.view import write_view
from missionplan.view.png import png_bytes

_TOUR = np.array([0x1F, 0x4F, 0xD1])  # the tour's blue


def _rgb(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB")).astype(int)


def _near(img: np.ndarray, colour: np.ndarray, tol: int = 40) -> float:
    return float((np.abs(img - colour).max(axis=2) <= tol).mean())


def test_png_has_requested_size(small, tmp_path):
    """Width and height are pixels, whatever the dpi; a missing one keeps the default aspect."""
    path = write_view(tmp_path / "v.png", *small, width=640, height=480)
    with Image.open(path) as im:
        assert im.format == "PNG" and im.size == (640, 480)
    assert Image.open(io.BytesIO(png_bytes(*small, width=500, height=300, dpi=200))).size == (500, 300)
    assert Image.open(io.BytesIO(png_bytes(*small, width=800))).size == (800, 600)


def test_png_draws_obstacles_and_tour(small):
    """Obstacle fill and tour blue cover real parts of the image; without the tour, the blue is gone."""
    scene, plan, mission = small
    with_tour = _rgb(png_bytes(scene, plan, mission, width=800, height=600))
    scene_only = _rgb(png_bytes(scene, width=800, height=600))
    assert (with_tour.min(axis=2) < 200).mean() > 0.05  # not a blank figure
    shaded_grey = np.abs(with_tour - with_tour.mean(axis=2, keepdims=True)).max(axis=2) < 6
    dark = with_tour.mean(axis=2) < 200
    assert (shaded_grey & dark).mean() > 0.02  # the grey pylon, shaded darker than the background
    assert _near(with_tour, _TOUR) > 0.002
    assert _near(scene_only, _TOUR) < 0.0002


def test_png_is_deterministic(small):
    """Same inputs, same bytes (no timestamp or version in the PNG)."""
    assert png_bytes(*small, width=300, height=200) == png_bytes(*small, width=300, height=200)


@pytest.mark.parametrize("kw", [{"width": 0}, {"height": -3}, {"dpi": 0}])
def test_bad_size_refused_and_nothing_written(small, tmp_path, kw):
    """A size that is not a positive whole number of pixels is an ExportError; no file appears."""
    with pytest.raises(ExportError):
        write_view(tmp_path / "v.png", *small, **kw)
    assert not (tmp_path / "v.png").exists()


def test_unknown_suffix_refused(small, tmp_path):
    """Only .html/.htm and .png are views."""
    with pytest.raises(ExportError, match="use .html or .png"):
        write_view(tmp_path / "v.svg", *small)
