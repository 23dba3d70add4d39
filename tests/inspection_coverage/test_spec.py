"""The coverage scene fields: defaults, and every bad input refused naming the field (exit 2 through the CLI)."""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
import yaml

from missionplan.coverage.spec import MAX_SAMPLES
from missionplan.errors import SceneError
from missionplan.scene import parse_scene

BASE = {
    "missionplan": 1, "start": [0.0, -6.0, 0.0], "ground": 0.0,
    "camera": {"hfov": 70.0, "vfov": 52.0}, "coverage": {},
    "obstacles": [{"name": "block", "box": {"min": [-2, -1, 0], "max": [2, 1, 5]}}],
}


def _with(section: str, **values):
    data = copy.deepcopy(BASE)
    data[section].update(values)
    return data


def test_defaults_and_no_points_needed():
    """``coverage: {}`` takes the documented defaults, and inspection_points may be omitted."""
    s = parse_scene(copy.deepcopy(BASE))
    c = s.coverage
    assert (c.targets, c.distance, c.max_incidence, c.min_views, c.goal, c.resolution) == (
        ("block",), (2.0, 4.0), 60.0, 1, 0.99, 0.25)
    assert s.points.shape == (0, 3) and (s.camera.hfov, s.camera.vfov) == (70.0, 52.0)


def test_scenes_without_coverage_are_unchanged():
    """No coverage section: points are still required, and the scene carries no coverage."""
    data = copy.deepcopy(BASE)
    del data["coverage"]
    with pytest.raises(SceneError, match="inspection_points"):
        parse_scene(data)
    data["inspection_points"] = [[0.0, -4.0, 2.0]]
    s = parse_scene(data)
    assert s.coverage is None and s.pitch is None and s.generated is None


BAD = [
    (_with("coverage", distance=[4.0, 2.0]), "coverage.distance", "increasing"),
    (_with("coverage", distance=[3.0]), "coverage.distance", "pair"),
    (_with("coverage", distance=[0.3, 2.0]), "coverage.distance", "clearance"),
    (_with("coverage", max_incidence=90.0), "coverage.max_incidence", "(0, 90)"),
    (_with("coverage", max_incidence=0), "coverage.max_incidence", "(0, 90)"),
    (_with("camera", hfov=180.0), "camera.hfov", "(0, 180)"),
    (_with("camera", vfov=0.0), "camera.vfov", "(0, 180)"),
    (_with("coverage", goal=0.0), "coverage.goal", "(0, 1]"),
    (_with("coverage", goal=1.5), "coverage.goal", "(0, 1]"),
    (_with("coverage", min_views=0), "coverage.min_views", "positive"),
    (_with("coverage", targets=["bridge"]), "coverage.targets[0]", "names no obstacle"),
    (_with("coverage", targets=[]), "coverage.targets", "names no obstacle"),
    (_with("coverage", resolution=0.001), "coverage.resolution", f"limit {MAX_SAMPLES}"),
    (_with("coverage", spacing=1.0), "coverage.spacing", "unknown key"),
    ({k: v for k, v in BASE.items() if k != "camera"}, "camera", "required with coverage"),
    ({**BASE, "inspection_points": [{"position": [0, -4, 2], "name": "cov-1"}]}, "inspection_points[0].name",
     "generated viewpoints"),
]


@pytest.mark.parametrize("data, field, words", BAD, ids=[b[1] + ":" + b[2] for b in BAD])
def test_bad_input_names_the_field(data, field, words):
    with pytest.raises(SceneError) as err:
        parse_scene(data)
    assert err.value.field == field
    assert words in str(err.value)


def test_resolution_limit_says_the_count():
    """The sample limit message gives the estimated count (all 76 m^2 of the box over 0.001^2) and the limit."""
    with pytest.raises(SceneError, match=r"gives about 76000000 surface samples, more than the limit"):
        parse_scene(_with("coverage", resolution=0.001))


@pytest.mark.parametrize("data, field, words", [BAD[0], BAD[5], BAD[12]], ids=["distance", "hfov", "resolution"])
def test_cli_exit_2_one_line(tmp_path, data, field, words):
    """Through ``missionplan build``: exit 2, one line naming the field, no output file."""
    scene = tmp_path / "s.yaml"
    scene.write_text(yaml.safe_dump(data))
    out = tmp_path / "out.plan"
    proc = subprocess.run([sys.executable, "-m", "missionplan", "build", str(scene), "-o", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in proc.stderr
    assert not out.exists()
