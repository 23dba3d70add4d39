"""The scene loader enforces every rule of the scene format, and the shipped scenes follow it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from missionplan import examples
from missionplan.errors import SceneError
from missionplan.geometry.polytope import point_distance
from missionplan.scene import LIMITS, Camera, Geofence, PlannerParams, Vehicle, load_scene, parse_scene

SCENES = Path(__file__).resolve().parent / "data" / "scenes"
MISSIONS = Path(__file__).resolve().parents[1] / "missions"
BAD = sorted((SCENES / "bad").glob("*.yaml"))


def _expectations(path: Path) -> tuple[str, str | None]:
    """The ``# expect: FIELD`` and optional ``# message: TEXT`` header of a bad scene."""
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# expect: "), f"{path.name} lacks its '# expect:' header"
    field = lines[0].removeprefix("# expect: ").strip()
    message = lines[1].removeprefix("# message: ").strip() if lines[1].startswith("# message: ") else None
    return field, message


def _minimal(**extra) -> dict:
    """A valid scene mapping: one block, two points; ``extra`` replaces top-level keys."""
    scene = {
        "missionplan": 1,
        "start": [-3.0, -3.0, 0.0],
        "ground": 0.0,
        "obstacles": [{"name": "block", "box": {"min": [0, 0, 0], "max": [2, 2, 3]}}],
        "inspection_points": [[-1.0, 1.0, 1.5], [3.0, 1.0, 1.5]],
    }
    scene.update(extra)
    return scene


# ----------------------------------------------------------------------------
# Bad scenes: one file per rule
# ----------------------------------------------------------------------------


def test_there_is_a_bad_scene_per_rule():
    """The bad-scene folder covers the rules (at least 25 files), each with its header."""
    assert len(BAD) >= 25
    for path in BAD:
        _expectations(path)


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_scene_is_refused_naming_the_field(path):
    """Each bad scene raises SceneError whose field names the broken field (and message says why)."""
    field, message = _expectations(path)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    err = info.value
    assert field in err.field, f"{path.name}: field {err.field!r}, message {err}"
    assert str(err).startswith(err.field + ": ")
    if message is not None:
        assert message in str(err), f"{path.name}: {err}"
    assert "\n" not in str(err)
    assert err.exit_code == 2


def test_unknown_key_without_close_match_lists_known_keys():
    """A key unlike any known one is refused and the known keys are listed."""
    with pytest.raises(SceneError, match=r"vehicle\.zzz: unknown key 'zzz'; known keys: max_speed, clearance"):
        parse_scene(_minimal(vehicle={"zzz": 1}))


def test_refusal_quotes_the_value():
    """The message carries the value the user gave."""
    with pytest.raises(SceneError) as info:
        parse_scene(_minimal(origin={"lat": 91.5, "lon": 9.0, "alt": 0.0}))
    assert info.value.field == "origin.lat"
    assert info.value.value == 91.5
    assert "91.5" in str(info.value)


def test_mapping_top_level_must_be_a_mapping():
    """parse_scene refuses a list as a scene."""
    with pytest.raises(SceneError, match="^scene: must be a mapping"):
        parse_scene([1, 2, 3])


def test_count_limits_are_refused_before_any_work():
    """A count just above LIMITS is refused; at the limit it is accepted."""
    limit = LIMITS["intermediate_points"]
    with pytest.raises(SceneError, match="planner.intermediate_points"):
        parse_scene(_minimal(planner={"intermediate_points": limit + 1}))
    assert parse_scene(_minimal(planner={"intermediate_points": limit})).planner.intermediate_points == limit
    too_many = [[-1.0, 1.0, 1.5]] * (LIMITS["inspection_points"] + 1)
    with pytest.raises(SceneError, match=f"inspection_points: has {LIMITS['inspection_points'] + 1} entries"):
        parse_scene(_minimal(inspection_points=too_many))


def test_later_unnamed_obstacle_cannot_take_an_explicit_default_name():
    """An explicit name 'obstacle-1' collides with the default name of unnamed obstacles[1]."""
    obstacles = [
        {"name": "obstacle-1", "box": {"min": [0, 0, 0], "max": [2, 2, 3]}},
        {"box": {"min": [5, 5, 0], "max": [6, 6, 3]}},
    ]
    with pytest.raises(SceneError, match=r"obstacles\[1\]: its default name 'obstacle-1'"):
        parse_scene(_minimal(obstacles=obstacles))


# ----------------------------------------------------------------------------
# Files that cannot be read
# ----------------------------------------------------------------------------


def test_missing_file(tmp_path):
    """A missing file is a SceneError naming the path."""
    path = tmp_path / "nope.yaml"
    with pytest.raises(SceneError, match="nope.yaml: no such file"):
        load_scene(path)


def test_directory(tmp_path):
    """A folder is not a scene."""
    with pytest.raises(SceneError, match="is a folder"):
        load_scene(tmp_path)


def test_unreadable_file(tmp_path, monkeypatch):
    """A file that cannot be read (permission denied) is a SceneError."""
    path = tmp_path / "locked.yaml"
    path.write_text("missionplan: 1\n")

    def refuse(self, *args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "open", refuse)  # the loader streams the file (Path.open), it never reads it whole
    with pytest.raises(SceneError, match="locked.yaml: cannot be read"):
        load_scene(path)


def test_not_utf8(tmp_path):
    """Bytes that are not UTF-8 are refused with their position."""
    path = tmp_path / "latin.yaml"
    path.write_bytes("name: caf\xe9\n".encode("latin-1"))
    with pytest.raises(SceneError, match=r"not UTF-8 text \(byte 9\)"):
        load_scene(path)


def test_too_large(tmp_path, monkeypatch):
    """Files above the size limit are refused before reading."""
    from missionplan import _scene_parse

    monkeypatch.setattr(_scene_parse, "MAX_FILE_BYTES", 10)
    path = tmp_path / "big.yaml"
    path.write_text("missionplan: 1\n" * 4)
    with pytest.raises(SceneError, match="larger than"):
        load_scene(path)


def test_duplicate_key_reports_both_lines():
    """A repeated key is refused with the line of each occurrence."""
    with pytest.raises(SceneError, match=r"line 6, column 1: duplicate key 'ground' \(first given on line 5\)"):
        load_scene(SCENES / "bad" / "duplicate-key.yaml")


def test_merge_keys_are_not_duplicates(tmp_path):
    """YAML merge keys (``<<``) may override merged entries without a duplicate-key error."""
    path = tmp_path / "merge.yaml"
    text = (SCENES / "tiny.yaml").read_text()
    text = text.replace("vehicle:\n  max_speed: 1.1\n", "vehicle:\n  <<: {max_speed: 2.0, hold_time: 1.0}\n  max_speed: 1.5\n")
    path.write_text(text)
    v = load_scene(path).vehicle
    assert (v.max_speed, v.hold_time) == (1.5, 1.0)


def test_exponent_numbers_read_as_numbers(tmp_path):
    """``5e-1`` is the number 0.5 (YAML 1.2 reading), not the string PyYAML's 1.1 rules give."""
    path = tmp_path / "exp.yaml"
    path.write_text((SCENES / "tiny.yaml").read_text().replace("clearance: 0.6", "clearance: 5e-1"))
    assert load_scene(path).vehicle.clearance == 0.5


# ----------------------------------------------------------------------------
# Good scenes
# ----------------------------------------------------------------------------


def test_tiny_scene_values(tiny_scene):
    """The tiny scene loads with its values, defaults where it is silent, and the listed order."""
    s = tiny_scene
    assert s.name == "tiny"
    assert (s.origin.lat, s.origin.lon, s.origin.alt) == (45.4785, 9.2272, 122.0)
    assert s.start.tolist() == [-3.0, -3.0, 0.0]
    assert s.ground == 0.0
    assert s.vehicle == Vehicle(max_speed=1.1, clearance=0.6)
    assert s.planner == PlannerParams(intermediate_points=200, global_intermediate_points=200, global_edge_radius=8.0)
    assert s.camera is None and s.geofence is None
    assert s.points.shape == (4, 3)
    assert s.points[3].tolist() == [1.0, 3.0, 2.0]
    assert s.point_names == ("p0", "p1", "p2", "north-face")
    assert np.isnan(s.yaw[:3]).all() and s.yaw[3] == 180.0
    assert [o.name for o in s.obstacles] == ["block"] and s.obstacles[0].zone is None
    assert s.source.endswith("tiny.yaml")


def test_defaults_of_a_minimal_scene():
    """Without vehicle, planner and optional sections, the documented defaults apply."""
    s = parse_scene({"missionplan": 1, "start": [0, 0, 0], "inspection_points": [[1, 1, 1]]})
    assert s.name == "scene" and s.source == "<mapping>"
    assert s.origin is None and s.ground == 0.0 and s.obstacles == ()
    assert s.vehicle == Vehicle() and s.vehicle.max_flight_time is None and s.vehicle.max_items is None
    assert s.planner == PlannerParams()
    assert (s.planner.intermediate_points, s.planner.edge_radius, s.planner.seed, s.planner.cost) == (1000, 3.0, 0, "distance")
    assert s.takeoff_height == 1.0 and s.depot.tolist() == [0.0, 0.0, 1.0]


def test_name_defaults_to_file_stem(tmp_path):
    """A scene file without ``name`` is named after its file."""
    path = tmp_path / "my-bridge.yaml"
    path.write_text((SCENES / "tiny.yaml").read_text().replace("name: tiny\n", ""))
    assert load_scene(path).name == "my-bridge"


def test_unnamed_obstacles_are_named_by_index():
    """Obstacles without ``name`` are called obstacle-<index> (0-based, as listed)."""
    obstacles = [
        {"name": "a", "box": {"min": [0, 0, 0], "max": [2, 2, 3]}},
        {"box": {"min": [5, 5, 0], "max": [6, 6, 3]}, "zone": "east"},
    ]
    s = parse_scene(_minimal(obstacles=obstacles))
    assert [(o.name, o.zone) for o in s.obstacles] == [("a", None), ("obstacle-1", "east")]


def test_yaw_is_taken_modulo_360():
    """Yaw is compass degrees in [0, 360): -90 is 270, 720 is 0, a tiny negative is 0."""
    pts = [{"position": [-1.0, 1.0, 1.5 + i * 0.1], "yaw": y} for i, y in enumerate((-90, 720, -1e-20, 359.5))]
    s = parse_scene(_minimal(inspection_points=pts))
    assert s.yaw.tolist() == [270.0, 0.0, 0.0, 359.5]


def test_arrays_are_read_only(tiny_scene):
    """The frozen Scene's arrays cannot be changed in place."""
    for array in (tiny_scene.start, tiny_scene.points, tiny_scene.yaw):
        with pytest.raises(ValueError):
            array[0] = 1.0


def test_clearance_is_exact_near_edges():
    """A point 0.65 m diagonally off a vertical edge is accepted (face planes pushed out would refuse it)."""
    d = 0.65 / math.sqrt(2)
    s = parse_scene(_minimal(inspection_points=[[2 + d, 2 + d, 1.5]]))
    assert point_distance(s.points, s.obstacles[0].polytope)[0] == pytest.approx(0.65)


def test_point_exactly_at_clearance_is_accepted():
    """The rule is 'at least clearance': a point exactly 0.6 m from a face passes, 0.599 does not."""
    assert parse_scene(_minimal(inspection_points=[[2.6, 1.0, 1.5]])).points.shape == (1, 3)
    with pytest.raises(SceneError, match=r"inspection_points\[0\]"):
        parse_scene(_minimal(inspection_points=[[2.599, 1.0, 1.5]]))


def test_start_on_ground_below_an_obstacle_free_column_is_accepted():
    """start at ground level is fine; its take-off height puts the depot clearance above ground."""
    s = parse_scene(_minimal(ground=0.0, vehicle={"clearance": 1.5}, inspection_points=[[-2.0, 1.0, 2.0]]))
    assert s.takeoff_height == 1.5 and s.depot.tolist() == [-3.0, -3.0, 1.5]


def test_polytopes_of_the_three_forms():
    """box, vertices and halfspaces give the polytopes they describe (the format page's examples)."""
    obstacles = [
        {"name": "pylon-1", "box": {"min": [0, 0, 0], "max": [2, 4, 12]}},
        {
            "name": "canopy",
            "vertices": [[0, 0, 5], [8, 0, 5], [8, 6, 5], [0, 6, 5], [0, 0, 5.4], [8, 0, 5.4], [8, 6, 5.4], [0, 6, 5.4]],
        },
        {
            "name": "wedge",
            "halfspaces": {
                "A": [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [1, 1, 0]],
                "b": [30, -25, 5, 0, 3, 0, 33],
            },
        },
    ]
    s = parse_scene(_minimal(start=[10.0, -1.0, 0.0], obstacles=obstacles, inspection_points=[[12.0, 1.0, 4.0]]))
    pylon, canopy, wedge = (o.polytope for o in s.obstacles)
    assert pylon.lower.tolist() == [0, 0, 0] and pylon.upper.tolist() == [2, 4, 12]
    assert pylon.contains([[1, 2, 6]])[0] and not pylon.contains([[2.1, 2, 6]])[0]
    assert canopy.lower.tolist() == [0, 0, 5] and canopy.upper.tolist() == [8, 6, 5.4]
    assert len(canopy.A) == 6
    # The wedge: 25 <= x <= 30, 0 <= y <= 5, 0 <= z <= 3, cut by x + y <= 33.
    assert wedge.contains([[26, 4, 1], [29, 3.9, 1]]).tolist() == [True, True]
    assert wedge.contains([[29.5, 4, 1]]).tolist() == [False]
    corners = {tuple(v) for v in np.round(wedge.vertices[:, :2], 9).tolist()}
    assert corners == {(25.0, 0.0), (30.0, 0.0), (30.0, 3.0), (28.0, 5.0), (25.0, 5.0)}


def test_optional_sections():
    """camera, geofence, planner.cost and the vehicle's battery and item limits are read and checked."""
    s = parse_scene(
        _minimal(
            vehicle={"max_flight_time": 900, "max_items": 500, "hold_time": 0},
            camera={"trigger": False, "gimbal_pitch": "auto", "protocol": "mount"},
            geofence={"margin": 3, "max_altitude": 50},
            planner={"cost": "simulated"},
        )
    )
    assert (s.vehicle.max_flight_time, s.vehicle.max_items, s.vehicle.hold_time) == (900.0, 500, 0.0)
    assert s.camera == Camera(trigger=False, gimbal_pitch=None, protocol="mount")
    assert s.geofence == Geofence(margin=3.0, max_altitude=50.0)
    assert s.planner.cost == "simulated"
    assert parse_scene(_minimal(camera={"gimbal_pitch": -45})).camera == Camera(gimbal_pitch=-45.0)
    assert parse_scene(_minimal(camera={})).camera == Camera()
    assert parse_scene(_minimal(camera=None, geofence=None)).camera is None


def test_parse_scene_does_not_change_its_input():
    """The mapping given to parse_scene is left as it was."""
    m = _minimal(vehicle={"clearance": 0.6})
    before = yaml.safe_dump(m)
    parse_scene(m)
    assert yaml.safe_dump(m) == before


# ----------------------------------------------------------------------------
# Shipped scenes
# ----------------------------------------------------------------------------


def test_bridge_scene_is_the_papers(bridge_scene):
    """Six 2 x 4 x 12 m pylons in a row, 30 points each in their confined regions, the paper's knobs."""
    s = bridge_scene
    assert [o.name for o in s.obstacles] == [f"pylon-{i}" for i in range(1, 7)]
    assert all(o.zone is None for o in s.obstacles)
    for i, o in enumerate(s.obstacles):
        assert o.polytope.lower.tolist() == [15.0 + 11.0 * i, 0.0, 0.0]
        assert o.polytope.upper.tolist() == [17.0 + 11.0 * i, 4.0, 12.0]
    assert s.points.shape == (180, 3)
    assert s.start.tolist() == [10.0, -1.0, 0.0] and s.ground == 0.0
    assert s.vehicle == Vehicle(max_speed=1.1, clearance=0.6, acceptance_radius=0.3)
    assert s.planner == PlannerParams(1000, 3.0, 1000, 12.0, 0)
    assert (s.origin.lat, s.origin.lon, s.origin.alt) == (45.4785, 9.2272, 122.0)
    d = np.stack([point_distance(s.points, o.polytope) for o in s.obstacles], axis=1)
    own = d.argmin(axis=1)
    assert np.bincount(own).tolist() == [30] * 6
    assert d.min(axis=1).min() >= 0.9 - 1e-3 and d.min(axis=1).max() <= 1.8
    assert s.points[:, 2].min() >= 1.0 and s.points[:, 2].max() <= 11.0
    for k, o in enumerate(s.obstacles):  # every pylon is inspected on all four sides
        p = s.points[own == k]
        lo, hi = o.polytope.lower, o.polytope.upper
        sides = {(p[:, 0] < lo[0]).any(), (p[:, 0] > hi[0]).any(), (p[:, 1] < lo[1]).any(), (p[:, 1] > hi[1]).any()}
        assert sides == {True}


def test_bridge_extends_the_row_and_is_seeded():
    """More pylons continue the row at 11 m; the same seed gives the same points, another seed others."""
    s = parse_scene(examples.bridge(n_pylons=48, points_per_pylon=2))
    assert len(s.obstacles) == 48 and s.points.shape == (96, 3)
    assert s.obstacles[47].polytope.lower.tolist() == [15.0 + 11.0 * 47, 0.0, 0.0]
    assert examples.bridge(seed=3) == examples.bridge(seed=3)
    assert examples.bridge(seed=3)["inspection_points"] != examples.bridge(seed=4)["inspection_points"]


def test_gas_station_scene(gas_station_scene):
    """The gas station uses all three obstacle forms and has points under the canopy."""
    raw = examples.gas_station()
    forms = {next(k for k in ("box", "vertices", "halfspaces") if k in o) for o in raw["obstacles"]}
    assert forms == {"box", "vertices", "halfspaces"}
    s = gas_station_scene
    names = [o.name for o in s.obstacles]
    assert {"canopy", "shop", "shop-roof", "pump-1", "column-4"} <= set(names)
    canopy = s.obstacles[names.index("canopy")].polytope
    under = (
        (s.points[:, 0] > canopy.lower[0]) & (s.points[:, 0] < canopy.upper[0])
        & (s.points[:, 1] > canopy.lower[1]) & (s.points[:, 1] < canopy.upper[1])
        & (s.points[:, 2] < canopy.lower[2])
    )
    assert under.sum() >= 5
    assert len(s.points) == 20 and s.origin is not None
    assert "pump-1-display" in s.point_names and not np.isnan(s.yaw).all()
    assert {o.zone for o in s.obstacles} == {"forecourt", "shop"}


def test_shipped_scenes_are_regenerated_byte_for_byte(tmp_path):
    """``python -m missionplan.examples`` reproduces the committed missions/*.yaml exactly."""
    assert examples.main(["--out", str(tmp_path)]) == 0
    for name in ("bridge.yaml", "gas_station.yaml"):
        assert (tmp_path / name).read_bytes() == (MISSIONS / name).read_bytes(), name
        assert (tmp_path / name).read_text().startswith("# Generated by `python -m missionplan.examples`")


def test_generated_mapping_and_file_agree(bridge_scene):
    """The YAML file holds exactly the mapping bridge() returns."""
    direct = parse_scene(examples.bridge())
    assert np.array_equal(direct.points, bridge_scene.points)
    assert direct.name == bridge_scene.name == "bridge-6-pylons"
