"""Battery sorties end to end: split, VRP, the build CLI's OUT-i files, MAVSDK import, check."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from missionplan.cli import app
from missionplan.sorties.files import sortie_paths, write_sorties
from missionplan.sorties.plan import plan_sorties
from missionplan.examples import bridge, dump
from missionplan.sorties.split import DEPOT, split_sorties
from missionplan.mission.estimate import path_flight_time
from missionplan.report import mission_flight_time
from missionplan.mission import from_plan
from missionplan.planning.planner import plan
from missionplan.scene import parse_scene
from missionplan.verify.legs import assert_mission_clear

runner = CliRunner()
FRACTION = 0.45  # battery as a fraction of the unsplit tour's estimate: about three sorties


def _tour_time(scene, p):
    return path_flight_time(scene, p.path, p.path_point)


@pytest.fixture(scope="module")
def battery():
    """Two-pylon bridge (60 points), planned once; its battery 40 % of the unsplit estimate."""
    raw = bridge(2, 30)
    scene = parse_scene(raw)
    p = plan(scene)
    T = _tour_time(scene, p)
    raw["vehicle"]["max_flight_time"] = round(FRACTION * T, 1)
    limited = parse_scene(raw)
    return raw, limited, dataclasses.replace(p, scene=limited), T


def _sortie_mission(p, s):
    return from_plan(dataclasses.replace(p, path=s.path, path_point=s.path_point, order=s.order))


def test_three_batteries_cover_every_point_once_within_the_battery_clear(battery):
    """About three sorties; every point exactly once; each within max_flight_time by the same
    estimate; every leg clear (fcl); the total within 5 % of the best of split and VRP."""
    from missionplan.sorties.vrp import vrp_sorties

    _, scene, p, T = battery
    split = split_sorties(p.path, p.path_point, scene, p.legs.leg)
    vrp = vrp_sorties(p, split, seed=0)
    sp = plan_sorties(p, scene)
    sorties, choice = sp.sorties, sp.choice
    assert 3 <= len(sorties) <= 4, [s.time for s in sorties]
    visits = np.concatenate([s.order for s in sorties])
    assert np.array_equal(np.sort(visits), np.arange(len(scene.points))), visits
    limit = scene.vehicle.max_flight_time
    for s, m in zip(sorties, sp.missions):
        assert np.array_equal(m.polyline, _sortie_mission(p, s).polyline)
        t = mission_flight_time(m, scene.vehicle)
        assert t == pytest.approx(s.time) and t <= limit, (t, limit)
        assert_mission_clear(m, scene)
        assert np.allclose(s.path[0], scene.depot) and np.allclose(s.path[-1], scene.depot)
    split_total = sum(s.time for s in split)
    best = min(split_total, vrp.total if vrp.feasible else np.inf)
    total = sum(s.time for s in sorties)
    assert total <= 1.05 * best, f"total {total:.1f} s; split {split_total:.1f} s, VRP {vrp.total:.1f} s (unsplit {T:.1f} s)"
    assert choice["split_total_time"] == pytest.approx(split_total, abs=0.06)
    assert choice["method"] == ("vrp" if vrp.feasible and vrp.total < split_total else "split")


def test_vrp_sorties_are_feasible_and_no_worse_than_its_warm_start(battery):
    """The VRP, seeded with the split, returns routes visiting each point once, each re-estimated
    within the battery, with the legs between them clear."""
    from missionplan.sorties.vrp import vrp_sorties

    _, scene, p, _ = battery
    split = split_sorties(p.path, p.path_point, scene, p.legs.leg)
    vrp = vrp_sorties(p, split, seed=0)
    assert vrp.feasible
    visits = np.concatenate([s.order for s in vrp.sorties])
    assert np.array_equal(np.sort(visits), np.arange(len(scene.points)))
    for s in vrp.sorties:
        assert s.time <= scene.vehicle.max_flight_time
        assert_mission_clear(_sortie_mission(p, s), scene)
    assert vrp.pairs["clear"] > 0 and vrp.pairs["legs"] > 0
    # The VRP plans within SHIFT_MARGIN (97 %) of the battery, the split within all of it, so the fair
    # yardstick is the split of the same tour within 97 % of the battery (often one sortie more: on the
    # tour since the re-ordering LKH runs without its ascent, the VRP came out 7.9 %, 12.7 % and 9.5 %
    # above the full-battery split for PyVRP seeds 0-2, and -1.6 %, +2.8 %, -0.1 % against this one).
    # PyVRP optimises its duration matrix, not the flown re-estimate (warm-started from the 97 % split
    # itself it re-estimates up to 4.2 % above it), and build keeps the better of VRP and split
    # (sorties.plan), so only gross regressions are caught here: 6 % leeway.
    from missionplan.sorties.vrp import SHIFT_MARGIN

    v = scene.vehicle
    tight = dataclasses.replace(scene, vehicle=dataclasses.replace(v, max_flight_time=SHIFT_MARGIN * v.max_flight_time))
    fair = sum(s.time for s in split_sorties(p.path, p.path_point, tight, p.legs.leg))
    assert vrp.total <= 1.06 * fair, (vrp.total, fair, sum(s.time for s in split))


def test_build_writes_sortie_files_mavsdk_imports_and_check_passes(tmp_path, battery):
    """build -o OUT.plan writes OUT-1.plan..OUT-n.plan (not OUT.plan); MAVSDK imports each;
    `missionplan check` passes on each; --json lists the sorties and both totals."""
    from missionplan.export.mavsdk import mavsdk_import_plan

    raw = dict(battery[0])
    raw["camera"] = {"trigger": True, "gimbal_pitch": "auto"}
    raw["geofence"] = {"margin": 5.0}
    scene_file = tmp_path / "bridge.yaml"
    scene_file.write_text(dump(raw))
    out = tmp_path / "bridge.plan"
    r = runner.invoke(app, ["build", str(scene_file), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.output + r.stderr
    rep = json.loads(r.stdout)
    n = len(rep["sorties"])
    assert n >= 3 and not out.exists()
    files = sortie_paths(out, n)
    assert [row["file"] for row in rep["sorties"]] == [str(f) for f in files]
    assert not sortie_paths(out, n + 1)[-1].exists()
    assert sum(row["points"] for row in rep["sorties"]) == len(raw["inspection_points"])
    c = rep["sortie_choice"]
    assert c["split_total_time"] > 0 and c["vrp_total_time"] > 0
    # The winner is the better of the two (totals rounded to 0.1 s in the report, so ties may go either way).
    better = "vrp" if c["vrp_feasible"] and c["vrp_total_time"] < c["split_total_time"] else "split"
    if c["vrp_total_time"] != c["split_total_time"]:
        assert c["method"] == better, c
    assert "max_flight_time" in c["reason"]
    for row, f in zip(rep["sorties"], files):
        items = mavsdk_import_plan(f)
        assert len(items) == row["items"], (f, len(items), row)
        chk = runner.invoke(app, ["check", str(f), "--scene", str(scene_file), "--json"])
        assert chk.exit_code == 0, chk.output
        assert json.loads(chk.stdout)["passed"]
    text = runner.invoke(app, ["build", str(scene_file)])
    assert text.exit_code == 0 and "sorties" in text.stdout and "split" in text.stdout and "vrp" in text.stdout


def test_point_beyond_one_battery_is_a_clear_error(tmp_path, battery):
    """A point whose there-and-back alone exceeds the battery: exit 1, one line naming it, no file."""
    raw = dict(battery[0])
    raw["inspection_points"] = list(raw["inspection_points"]) + [{"position": [45.0, -3.0, 6.0], "name": "far-end"}]
    scene = parse_scene(raw)
    # Battery: above every other point's there-and-back, below this one's.
    p = plan(dataclasses.replace(scene, vehicle=dataclasses.replace(scene.vehicle, max_flight_time=None)))
    rt = []
    for i in range(len(scene.points)):
        pl = np.vstack([p.legs.leg(DEPOT, i), p.legs.leg(i, DEPOT)[1:]])
        label = np.full(len(pl), -1)
        label[len(p.legs.leg(DEPOT, i)) - 1] = i
        rt.append(path_flight_time(scene, pl, label))
    rt = np.array(rt)
    assert int(np.argmax(rt)) == len(scene.points) - 1, rt
    raw["vehicle"]["max_flight_time"] = round(float((rt[-1] + np.sort(rt)[-2]) / 2), 1)
    scene_file = tmp_path / "far.yaml"
    scene_file.write_text(dump(raw))
    out = tmp_path / "far.plan"
    r = runner.invoke(app, ["build", str(scene_file), "-o", str(out)])
    assert r.exit_code == 1, (r.exit_code, r.output)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "'far-end'" in lines[0] and "max_flight_time" in lines[0], r.stderr
    assert not list(tmp_path.glob("far*.plan")) and not list(tmp_path.glob(".far*"))


def test_max_items_splits_and_each_file_fits(tmp_path, battery):
    """max_items alone splits the mission: every sortie file within it, the reason says so."""
    from missionplan.export.mavsdk import mavsdk_import_plan

    raw = dict(battery[0])
    raw["vehicle"] = {k: v for k, v in raw["vehicle"].items() if k != "max_flight_time"}
    raw["vehicle"]["max_items"] = 30
    scene_file = tmp_path / "items.yaml"
    scene_file.write_text(dump(raw))
    out = tmp_path / "items.plan"
    r = runner.invoke(app, ["build", str(scene_file), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.output + r.stderr
    rep = json.loads(r.stdout)
    assert len(rep["sorties"]) >= 3 and "max_items" in rep["sortie_choice"]["reason"]
    assert any("max_items" in row["reason"] for row in rep["sorties"])
    for f in sortie_paths(out, len(rep["sorties"])):
        assert len(mavsdk_import_plan(f)) <= 30


def test_no_limits_build_is_unchanged(tmp_path, battery):
    """Without the limits: one OUT.plan, no sortie keys in the report."""
    raw = dict(battery[0])
    raw["vehicle"] = {k: v for k, v in raw["vehicle"].items() if k != "max_flight_time"}
    scene_file = tmp_path / "plain.yaml"
    scene_file.write_text(dump(raw))
    out = tmp_path / "plain.plan"
    r = runner.invoke(app, ["build", str(scene_file), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.output + r.stderr
    rep = json.loads(r.stdout)
    assert "sorties" not in rep and "sortie_choice" not in rep
    assert out.is_file() and not sortie_paths(out, 1)[0].exists()


def test_sortie_files_are_all_or_none(tmp_path, battery, monkeypatch):
    """A failure writing the second sortie leaves no sortie file and no temporary file behind."""
    import missionplan.export.write as w
    from missionplan.errors import ExportError

    _, scene, p, _ = battery
    sorties = split_sorties(p.path, p.path_point, scene, p.legs.leg)
    missions = [_sortie_mission(p, s) for s in sorties]
    real = w.write_mission
    calls = []

    def flaky(m, path, sc=None, dialect=None):
        calls.append(path)
        if len(calls) == 2:
            raise ExportError(f"output {str(path)!r}: cannot write (disk full)")
        return real(m, path, sc, dialect)

    monkeypatch.setattr(w, "write_mission", flaky)
    with pytest.raises(ExportError):
        write_sorties(missions, tmp_path / "x.plan", scene)
    assert len(calls) == 2
    assert list(tmp_path.iterdir()) == []


def test_a_failed_rename_removes_the_sorties_already_renamed(tmp_path, battery, monkeypatch):
    """All written, the second rename fails: the first (renamed) and the rest (temporaries) are gone."""
    import missionplan.sorties.files as f

    _, scene, p, _ = battery
    sorties = split_sorties(p.path, p.path_point, scene, p.legs.leg)
    assert len(sorties) >= 3
    missions = [_sortie_mission(p, s) for s in sorties]
    real = f.os.replace
    renames = []

    def flaky(a, b):
        if Path(b).name.startswith("."):  # the exporter's own atomic write of a temporary
            return real(a, b)
        renames.append(b)
        if len(renames) == 2:
            raise OSError(28, "No space left on device")
        return real(a, b)

    monkeypatch.setattr(f.os, "replace", flaky)
    with pytest.raises(OSError):
        write_sorties(missions, tmp_path / "x.plan", scene)
    assert len(renames) == 2
    assert list(tmp_path.iterdir()) == []


def test_stale_sortie_files_of_an_earlier_run_are_removed_and_named(tmp_path, battery):
    """An earlier run left x-1 .. x-6 and an unrelated x-8: the new set replaces 1..k, removes k+1..6, keeps x-8."""
    _, scene, p, _ = battery
    sorties = split_sorties(p.path, p.path_point, scene, p.legs.leg)
    k = len(sorties)
    assert k < 6
    out = tmp_path / "x.plan"
    for old in sortie_paths(out, 6) + sortie_paths(out, 8, first=8):
        old.write_text("old")
    other = tmp_path / "x-1.waypoints"  # another format: not part of the .plan set
    other.write_text("old")
    files = write_sorties([_sortie_mission(p, s) for s in sorties], out, scene)
    assert [w.path for w in files.written] == sortie_paths(out, k)
    assert all(w.path.read_text() != "old" for w in files.written)
    assert list(files.removed) == sortie_paths(out, 6, first=k + 1)
    assert not any(f.exists() for f in files.removed)
    assert sortie_paths(out, 8, first=8)[0].read_text() == "old" and other.read_text() == "old"


def test_one_mission_build_removes_the_sortie_files_of_an_earlier_split(tmp_path, battery):
    """A build that fits one battery after a split run: OUT-1.., left by the split, are removed and reported."""
    raw = dict(battery[0])
    scene_file = tmp_path / "bridge.yaml"
    out = tmp_path / "bridge.plan"
    scene_file.write_text(dump(raw))
    first = runner.invoke(app, ["build", str(scene_file), "-o", str(out), "--json"])
    assert first.exit_code == 0, first.output
    n = len(json.loads(first.stdout)["sorties"])
    assert all(f.is_file() for f in sortie_paths(out, n))
    raw["vehicle"] = {**raw["vehicle"], "max_flight_time": None}
    scene_file.write_text(dump(raw))
    second = runner.invoke(app, ["build", str(scene_file), "-o", str(out), "--json"])
    assert second.exit_code == 0, second.output
    rep = json.loads(second.stdout)
    assert "sorties" not in rep and out.is_file()
    assert rep["removed"] == [str(f) for f in sortie_paths(out, n)]
    assert not any(f.exists() for f in sortie_paths(out, n))


def test_vrp_too_big_for_memory_keeps_the_split(tmp_path, battery, monkeypatch):
    """Dense VRP matrices that would not fit are not built: the split is kept, the report says why."""
    import missionplan.sorties.plan as sp

    raw, limited, p, _ = battery
    m = 1 + len(limited.points)
    monkeypatch.setattr(sp, "available_memory", lambda: sp.VRP_BYTES_PER_ENTRY * m * m)  # needs twice the share
    out = plan_sorties(p)
    split = split_sorties(p.path, p.path_point, limited, sp._batched_legs(p))
    assert out.choice["method"] == "split" and "vrp_total_time" not in out.choice
    assert f"{m} x {m} matrices" in out.choice["vrp_skipped"]
    assert [s.order.tolist() for s in out.sorties] == [s.order.tolist() for s in split]
    scene_file = tmp_path / "bridge.yaml"
    scene_file.write_text(dump(raw))
    r = runner.invoke(app, ["build", str(scene_file), "-o", str(tmp_path / "b.plan")])
    assert r.exit_code == 0, r.output
    assert "vrp          not run:" in r.stdout and "kept         split" in r.stdout
    monkeypatch.setattr(sp, "available_memory", lambda: 4.0 * sp.VRP_BYTES_PER_ENTRY * m * m)  # fits: the VRP runs
    assert "vrp_total_time" in plan_sorties(p).choice
