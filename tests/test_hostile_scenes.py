"""Hostile scene files (issue 15, D2-D8, D12-D15): exit 2 with one line, bounded while reading.

Time and memory are measured in ``benchmarks/hostile.py``; here only the
behaviour: the right one-line refusal, no traceback, no file written.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from missionplan.errors import SceneError
from missionplan.scene import load_scene, parse_scene

from test_hostile_cli import _cli, one_line_error

HOSTILE = Path(__file__).resolve().parent / "data" / "hostile"
BASE = yaml.safe_load((HOSTILE / "base.yaml").read_text())


@pytest.mark.parametrize("name, needle", [
    ("D3_bigint_start.yaml", "an integer of 401 digits"),
    ("D4_deep_nesting.yaml", "nest"),  # ours (32 levels) or libyaml's own limit, whichever comes first
    ("D5_billion_laughs.yaml", "aliases counted expanded"),
    ("D6_far_coordinates_5e6.yaml", "scene extent limit"),
    ("D6_far_coordinates_1e12.yaml", "scene extent limit"),
    ("D12_hold_time_1e308.yaml", "vehicle.hold_time: must be at most 3600"),
    ("D15_octal_0300.yaml", "leading zero"),
    ("D2_no_ground_point_below_start.yaml", "inspection_points[1]"),
])
def test_refused_in_one_line_and_nothing_written(tmp_path, name, needle):
    out = tmp_path / "x.plan"
    line = one_line_error(_cli("build", HOSTILE / name, "-o", out))
    assert needle in line and len(line) < 400, line
    assert not out.exists()


def _write(tmp_path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


def test_a_long_list_is_refused_while_reading(tmp_path):
    """D8 at the real limit: 200,001 points (7 MB here; 2.5 million in the reproducer), one line, nothing written.

    The same refusal with the limit patched, by both ways of reading (the byte
    count and the composer), is in tests/test_scene_yaml.py.
    """
    row = "  - [12.345678, 23.456789, 4.5678]\n"
    p = _write(tmp_path, "missionplan: 1\nstart: [0, 0, 0]\ninspection_points:\n" + row * 210_000)
    out = tmp_path / "x.plan"
    line = one_line_error(_cli("build", p, "-o", out))
    assert line == f"error: {p}: line 200004, column 5: inspection_points: a list of more than 200000 entries"
    assert not out.exists()


@pytest.mark.parametrize("text, field", [("name: NO", "NO"), ("name: yes", "yes"), ("name: off", "off")])
def test_yaml_1_1_booleans_are_strings(tmp_path, text, field):
    s = load_scene(_write(tmp_path, yaml.safe_dump({k: v for k, v in BASE.items() if k != "name"}) + text + "\n"))
    assert s.name == field


def test_trigger_yes_is_refused_not_true(tmp_path):
    with pytest.raises(SceneError, match=r"camera.trigger: must be true or false \(got 'yes'\)"):
        load_scene(_write(tmp_path, yaml.safe_dump(BASE) + "camera: {trigger: yes}\n"))


def test_base_60_and_leading_zeros(tmp_path):
    with pytest.raises(SceneError, match="leading zero"):
        load_scene(_write(tmp_path, yaml.safe_dump(BASE).replace("seed: 0", "seed: 007")))
    s = load_scene(_write(tmp_path, yaml.safe_dump(BASE).replace("intermediate_points: 300", "intermediate_points: 1_000")))
    assert s.planner.intermediate_points == 1000 and s.planner.seed == 0
    with pytest.raises(SceneError, match="planner.global_edge_radius: must be a number"):  # 1:30 is not 90
        load_scene(_write(tmp_path, yaml.safe_dump(BASE).replace("global_edge_radius: 12.0", "global_edge_radius: 1:30")))


def test_json_nested_deeply_in_yaml_flow_style(tmp_path):
    with pytest.raises(SceneError, match="nested more than|maximum nesting depth"):
        load_scene(_write(tmp_path, "missionplan: 1\nname: " + "[" * 100_000 + "]" * 100_000 + "\n"))


def test_halfspaces_scaled_by_1e200_are_the_same_box():
    """D14: rows scaled by 1e200 describe the same box; it was refused as empty."""
    s = load_scene(HOSTILE / "D14_halfspaces_scaled_1e200.yaml")
    v = s.obstacles[0].polytope.vertices
    assert v.min(axis=0).tolist() == pytest.approx([0, 0, 0]) and v.max(axis=0).tolist() == pytest.approx([2, 2, 5])


def test_no_ground_means_the_plane_through_start():
    """D2: planner, check and the simulator agree: without `ground` it is the start's z."""
    d = {k: v for k, v in BASE.items() if k != "ground"}
    d["start"] = [0.0, -5.0, 1.0]
    assert parse_scene(d).ground == 1.0
    d["inspection_points"] = d["inspection_points"] + [[4.0, 4.0, 1.3]]
    with pytest.raises(SceneError, match=r"inspection_points\[3\].*above ground \(z 1\)"):
        parse_scene(d)


def test_extent_limit_inside_builds_and_checks(tmp_path):
    """Just inside the extent limit (9.9 km out) the mission builds and its own check passes, landing included."""
    d = json.loads(json.dumps(BASE))
    shift = 9_900.0
    d["start"][0] += shift
    for ob in d["obstacles"]:
        ob["box"]["min"][0] += shift
        ob["box"]["max"][0] += shift
    d["inspection_points"] = [[p[0] + shift, p[1], p[2]] for p in d["inspection_points"]]
    scene = tmp_path / "far.yaml"
    scene.write_text(yaml.safe_dump(d))
    out = tmp_path / "far.plan"
    assert _cli("build", scene, "-o", out).returncode == 0
    r = _cli("check", out, "--scene", scene)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("key, value", [("max_speed", 51), ("clearance", 1e6), ("max_flight_time", 1e9)])
def test_vehicle_values_are_bounded(key, value):
    with pytest.raises(SceneError, match=f"vehicle.{key}: must be at most"):
        parse_scene({**BASE, "vehicle": {key: value}})


def test_error_messages_never_format_a_whole_value():
    huge = [[float(i), 0.0] for i in range(40_000)]
    with pytest.raises(SceneError) as e:
        parse_scene({**BASE, "start": huge})
    assert len(str(e.value)) < 200


def test_nesting_limit_of_our_own_composer(tmp_path):
    """33 levels in block style (below libyaml's own limit): refused by the composer's depth count."""
    text = "missionplan: 1\nname:\n" + "".join("  " * k + "- \n" for k in range(1, 40)) + "  " * 40 + "- 1\n"
    with pytest.raises(SceneError, match="nested more than 32 levels"):
        load_scene(_write(tmp_path, text))
