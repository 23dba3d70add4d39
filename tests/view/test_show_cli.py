"""``missionplan show``: plans and draws a scene, or draws a mission file of it; refuses foreign missions."""

from __future__ import annotations

import pytest
from PIL import Image
from typer.testing import CliRunner

from missionplan.cli import app
from missionplan.scene import load_scene
from missionplan.view.html import DIV_ID
from viewkit import make_mission, make_plan

SCENE = """\
missionplan: 1
name: cli-one-pylon
origin: {lat: 45.4785, lon: 9.2272, alt: 122.0}
start: [10.0, -1.0, 0.0]
ground: 0.0
obstacles:
  - {name: pylon-1, box: {min: [0, 0, 0], max: [2, 4, 12]}, zone: pier-1}
inspection_points:
  - [-1.5, 2.0, 3.0]
  - {position: [3.5, 2.0, 6.0], yaw: 270.0, name: crack-7}
  - [1.0, 5.5, 9.0]
planner: {intermediate_points: 150, global_intermediate_points: 100, seed: 3}
"""

runner = CliRunner()


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE)
    return path


def _mission_file(scene_file, tmp_path, shift=(0.0, 0.0, 0.0)):
    from missionplan.export.qgc_plan import write_qgc_plan

    scene = load_scene(scene_file)
    mission = make_mission(scene, make_plan(scene, nodes_per_zone=20), shift=shift)
    return write_qgc_plan(mission, tmp_path / "m.plan")


def test_show_plans_and_writes_html(scene_file, tmp_path):
    """Without --mission the scene is planned; the page holds the zones and roadmaps."""
    out = tmp_path / "view.html"
    res = runner.invoke(app, ["show", str(scene_file), "-o", str(out)])
    assert res.exit_code == 0, res.output
    page = out.read_text()
    assert f'id="{DIV_ID}"' in page
    assert "roadmap pier-1" in page and "crack-7" in page
    assert "wrote" in res.output


def test_show_writes_png_of_requested_size(scene_file, tmp_path):
    """``-o x.png`` with --width/--height gives a PNG of exactly that size."""
    out = tmp_path / "view.png"
    res = runner.invoke(app, ["show", str(scene_file), "-o", str(out), "--width", "400", "--height", "300"])
    assert res.exit_code == 0, res.output
    assert Image.open(out).size == (400, 300)


def test_show_draws_a_mission_file_of_the_scene(scene_file, tmp_path):
    """A .plan of this scene is drawn (stops matched back to the scene's points)."""
    plan_file = _mission_file(scene_file, tmp_path)
    out = tmp_path / "view.html"
    res = runner.invoke(app, ["show", str(scene_file), "--mission", str(plan_file), "-o", str(out)])
    assert res.exit_code == 0, res.output
    page = out.read_text()
    assert "tour #1 of 3" in page and "tour #3 of 3" in page
    assert "roadmap pier-1" not in page  # a mission file has no roadmap to show


def test_show_refuses_a_mission_of_elsewhere(scene_file, tmp_path):
    """A mission whose home is 200 m from start: one-line error, exit 2, the old output untouched."""
    plan_file = _mission_file(scene_file, tmp_path, shift=(200.0, 0.0, 0.0))
    out = tmp_path / "view.html"
    out.write_text("old")
    res = runner.invoke(app, ["show", str(scene_file), "--mission", str(plan_file), "-o", str(out)])
    assert res.exit_code == 2
    assert "does not belong to scene 'cli-one-pylon'" in res.output
    assert "Traceback" not in res.output
    assert out.read_text() == "old"


def test_show_refuses_unknown_suffix_before_planning(scene_file, tmp_path):
    """An output that is neither .html nor .png: exit 2, nothing written."""
    res = runner.invoke(app, ["show", str(scene_file), "-o", str(tmp_path / "view.svg")])
    assert res.exit_code == 2
    assert "use .html or .png" in res.output
    assert not (tmp_path / "view.svg").exists()
