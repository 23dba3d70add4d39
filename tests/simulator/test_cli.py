"""``missionplan fly --sitl`` through Typer's CliRunner, on a hand-made mission and scene."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from missionplan.cli import app
from missionplan.export.qgc_plan import write_qgc_plan
from missionplan.mission import Mission
from missionplan.scene import Origin

runner = CliRunner()

SCENE = """\
missionplan: 1
name: one-box
origin: {lat: 45.0, lon: 9.0, alt: 100.0}
start: [0.0, 0.0, 0.0]
ground: 0.0
vehicle: {max_speed: 1.1, clearance: 0.6, acceptance_radius: 0.3, hold_time: 1.0}
obstacles:
  - name: box
    box: {min: [2.0, 2.0, 0.0], max: [4.0, 4.0, 5.0]}
inspection_points:
  - {position: [3.0, 5.0, 3.0], yaw: 180.0}
  - {position: [5.0, 3.0, 3.0], yaw: 270.0}
"""


def _mission(corner=(5.0, 5.0, 3.0)) -> Mission:
    pos = np.array([[0.0, 0.0, 1.0], [0.0, 5.0, 3.0], [3.0, 5.0, 3.0], corner, [5.0, 3.0, 3.0], [5.0, 0.0, 3.0],
                    [0.0, 0.0, 1.0]])
    n = len(pos)
    stop = np.array([False, False, True, False, True, False, False])
    return Mission(
        name="hand", origin=Origin(45.0, 9.0, 100.0), start=np.zeros(3), takeoff_height=1.0, speed=1.1,
        positions=pos, yaw=np.array([0.0, 0.0, 180.0, 180.0, 270.0, 270.0, 270.0]), stop=stop,
        hold=np.where(stop, 1.0, 0.0), acceptance=np.full(n, 0.3), point=np.array([-1, -1, 0, -1, 1, -1, -1]),
        point_names=("", "", "p0", "", "p1", "", ""),
    )


@pytest.fixture()
def files(tmp_path):
    scene = tmp_path / "scene.yaml"
    scene.write_text(SCENE)
    plan = tmp_path / "m.plan"
    write_qgc_plan(_mission(), plan)
    return tmp_path, scene, plan


def test_fly_json_csv_png(files):
    """--json prints one object with the flight's figures; the CSV and PNG are valid."""
    tmp, scene, plan = files
    csv, png = tmp / "t.csv", tmp / "p.png"
    res = runner.invoke(app, ["fly", "--sitl", str(plan), "--scene", str(scene), "--json",
                              "--trajectory", str(csv), "--plot", str(png)])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["landed"] and out["finished"]
    assert out["waypoints_reached"] == out["waypoints"] == 9  # take-off, 7 waypoints, landing
    # short legs and four stops: each stop costs ~1.5 s more than cruising, plus the 2 s of holds
    assert out["path_length"] / 1.1 <= out["flight_time"] <= 1.5 * out["path_length"] / 1.1 + 4 * 1.5 + 2.0
    assert 0.6 < out["min_clearance"] < 1.5
    assert len(out["leg_times"]) == 4  # take-off, two stops, landing
    lines = csv.read_text().splitlines()
    assert lines[0] == "t,x,y,z,roll,pitch,yaw,vx,vy,vz,active"
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert rows[-1, 0] == pytest.approx(out["flight_time"], abs=1e-3)
    assert np.all(np.diff(rows[:, 0]) > 0)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fly_table_without_scene(files):
    """Without --scene the times come alone, and the output says so."""
    _, _, plan = files
    res = runner.invoke(app, ["fly", "--sitl", str(plan)])
    assert res.exit_code == 0, res.output
    assert "flight time" in res.stdout and "not measured" in res.stdout


def test_too_near_an_obstacle_fails(files):
    """A corner cut past the box's edge below half the clearance fails with exit 1 and says where."""
    tmp, scene, _ = files
    plan = tmp / "near.plan"
    write_qgc_plan(_mission(corner=(4.1, 4.1, 3.0)), plan)
    res = runner.invoke(app, ["fly", "--sitl", str(plan), "--scene", str(scene), "--json"])
    assert res.exit_code == 1
    assert "from an obstacle at t =" in res.output


def test_bad_model_and_output_exit_2(files, tmp_path):
    """An unknown model key or a missing output folder exits 2 before flying, writing nothing."""
    _, scene, plan = files
    model = tmp_path / "model.yaml"
    model.write_text("massa: 3\n")
    res = runner.invoke(app, ["fly", "--sitl", str(plan), "--model", str(model)])
    assert res.exit_code == 2 and "massa" in res.output
    res = runner.invoke(app, ["fly", "--sitl", str(plan), "--trajectory", str(tmp_path / "no" / "t.csv")])
    assert res.exit_code == 2 and "does not exist" in res.output
    res = runner.invoke(app, ["fly", str(plan)])
    assert res.exit_code == 2 and "--sitl" in res.output


def test_model_px4_and_scene_model(files, tmp_path):
    """--model px4 flies the PX4 trajectory model; a scene's vehicle.model px4 is the default; a bad name exits 2."""
    _, scene, plan = files
    times = {}
    for name in ("paper", "px4"):
        res = runner.invoke(app, ["fly", "--sitl", str(plan), "--scene", str(scene), "--json", "--model", name])
        assert res.exit_code == 0, res.output
        out = json.loads(res.stdout)
        assert out["landed"] and out["waypoints_reached"] == out["waypoints"]
        times[name] = out["flight_time"]
    assert times["paper"] != times["px4"]
    px4_scene = tmp_path / "px4.yaml"
    px4_scene.write_text(SCENE.replace("hold_time: 1.0}", "hold_time: 1.0, model: px4}"))
    res = runner.invoke(app, ["fly", "--sitl", str(plan), "--scene", str(px4_scene), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["flight_time"] == times["px4"]
    res = runner.invoke(app, ["fly", "--sitl", str(plan), "--model", "ardupilot"])
    assert res.exit_code == 2 and "paper, px4" in res.output and "Traceback" not in res.output
    bad = tmp_path / "bad.yaml"
    bad.write_text(SCENE.replace("hold_time: 1.0}", "hold_time: 1.0, model: dji}"))
    res = runner.invoke(app, ["fly", "--sitl", str(plan), "--scene", str(bad)])
    assert res.exit_code == 2 and "vehicle.model" in res.output and "dji" in res.output
